// The CG update with per-channel step lengths read from the Steer buffer:
// x ← x + α_c p, r ← r − α_c A p. A no-op (α = 0) once the solve has stopped.

@compute @workgroup_size(64)
fn cg_update_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_faces) {
        return;
    }
    let s = steer.step.xyz;
    x_put(i, vec4<f32>(x_at(i).xyz + s * p_at(i).xyz, 0.0));
    r_put(i, vec4<f32>(r_at(i).xyz - s * q_at(i).xyz, 0.0));
}
