// y = A x on the fixed N-subproblem matrix A = α S + r Dᵀ L D (eq. 14), CSR, the three
// channels per pass. Mirrors solver::SystemMatrix::mul. One invocation per row (face).
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> row_offsets: array<u32>;
@group(0) @binding(2) var<storage, read> cols: array<u32>;
@group(0) @binding(3) var<storage, read> vals: array<f32>;
@group(0) @binding(4) var<storage, read> x: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> y: array<vec4<f32>>;

@compute @workgroup_size(64)
fn spmv_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_faces) {
        return;
    }
    var acc = vec3<f32>(0.0);
    let end = row_offsets[i + 1u];
    for (var k = row_offsets[i]; k < end; k = k + 1u) {
        acc = acc + vals[k] * x[cols[k]].xyz;
    }
    y[i] = vec4<f32>(acc, 0.0);
}
