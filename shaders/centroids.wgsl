// Face centroids c_f = (v_a + v_b + v_c) / 3 at the current positions, the first pass of a
// Sun et al. vertex-update step (Sec. 4.1.2; operators::centroids), and in w the face's
// weight (vertex_update::face_weight: 1 where its floor in `face_floors` is 1).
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
    // The face's weight in the vertex update (vertex_update::face_weight), in w.
    let floor = face_floors_at(f);
    var w = 1.0;
    if (floor < 1.0) {
        let n = normals_at(f).xyz;
        let g = cross(b - a, c - a);
        let ln = length(n);
        let lg = length(g);
        var cs = 1.0;
        if (ln > 0.0 && lg > 0.0) {
            cs = min(abs(dot(n, g)) / (ln * lg), 1.0);
        }
        let t = acos(cs) / TRUST_ANGLE;
        w = max(exp(-(t * t)), floor);
    }
    centroids_put(f, vec4<f32>((a + b + c) / 3.0, w));
}
