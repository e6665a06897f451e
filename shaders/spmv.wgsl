// y = A x on the fixed N-subproblem matrix A = α S + r Dᵀ L D (eq. 14), CSR, the three
// channels per pass. Mirrors solver::SystemMatrix::mul. One invocation per row (face).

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
    let end = row_offsets_at(i + 1u);
    for (var k = row_offsets_at(i); k < end; k = k + 1u) {
        acc = acc + vals_at(k) * x_at(cols_at(k)).xyz;
    }
    y_put(i, vec4<f32>(acc, 0.0));
}
