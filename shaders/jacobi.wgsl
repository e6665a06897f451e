// The Jacobi preconditioner: z = diag(A)⁻¹ r, per channel. `inv_diag` is 1/A_ii (1 where
// A_ii ≤ 0), prepared on the host exactly as solver::CgSolver does.
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> inv_diag: array<f32>;
@group(0) @binding(2) var<storage, read> r: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> z: array<vec4<f32>>;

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
    z[i] = vec4<f32>(r[i].xyz * inv_diag[i], 0.0);
}
