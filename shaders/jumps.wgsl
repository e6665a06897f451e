// The jump over every jump edge (eq. 2): [N]_e = N_τ1 − σ_e N_τ2, i.e. D N.
// Mirrors operators::jump. One invocation per jump edge. The w lane is written 0.
// `jump_faces` holds (τ1, τ2) and `jump_sign_len` (σ_e, l_e) per jump edge.

@compute @workgroup_size(64)
fn jumps_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let e = flat_index(wg, nwg, lid);
    if (e >= params.n_jumps) {
        return;
    }
    let f = jump_faces_at(e);
    let sign = jump_sign_len_at(e).x;
    let a = normals_at(f.x).xyz;
    let b = normals_at(f.y).xyz;
    jumps_put(e, vec4<f32>(a - sign * b, 0.0));
}
