// The initial CG residual r = b − A x (with q = A x from spmv.wgsl), per channel.
// The warm start x is the previous N (solver::CgSolver::solve).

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
    r_put(i, vec4<f32>(b_at(i).xyz - q_at(i).xyz, 0.0));
}
