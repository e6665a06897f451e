// The CG direction update with per-channel β_c from the Steer buffer: p ← z + β_c p.

@compute @workgroup_size(64)
fn cg_direction_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_faces) {
        return;
    }
    p_put(i, vec4<f32>(z_at(i).xyz + steer.beta.xyz * p_at(i).xyz, 0.0));
}
