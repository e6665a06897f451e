// The initial CG residual r = b − A x (with q = A x from spmv.wgsl), per channel.
// The warm start x is the previous N (solver::CgSolver::solve).
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> b: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> q: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> r: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cg_residual_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_faces) {
        return;
    }
    r[i] = vec4<f32>(b[i].xyz - q[i].xyz, 0.0);
}
