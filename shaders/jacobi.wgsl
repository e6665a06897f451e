// The Jacobi preconditioner: z = diag(A)⁻¹ r, per channel. `inv_diag` is 1/A_ii (1 where
// A_ii ≤ 0), prepared on the host exactly as solver::CgSolver does.

@compute @workgroup_size(64)
fn jacobi_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_faces) {
        return;
    }
    z_put(i, vec4<f32>(r_at(i).xyz * inv_diag_at(i), 0.0));
}
