// Face centroids c_f = (v_a + v_b + v_c) / 3 at the current positions, the first pass of a
// Sun et al. vertex-update step (Sec. 4.1.2; operators::centroids).
// `faces` holds three vertex indices per face.

@compute @workgroup_size(64)
fn centroids_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let f = flat_index(wg, nwg, lid);
    if (f >= params.n_faces) {
        return;
    }
    let a = positions_at(faces_at(3u * f)).xyz;
    let b = positions_at(faces_at(3u * f + 1u)).xyz;
    let c = positions_at(faces_at(3u * f + 2u)).xyz;
    centroids_put(f, vec4<f32>((a + b + c) / 3.0, 0.0));
}
