// The second pass of a Sun et al. step (Sec. 4.1.2; vertex_update::step_weighted): for every
// vertex i, gathering over its faces F_i through the vertex→face CSR, with the face weights
// w_f that centroids.wgsl left in `centroids.w` (all 1: Sun et al.'s update as published),
//     v_i ← v_i + Σ_{f ∈ F_i} w_f n_f (n_f · (c_f − v_i)) / Σ_{f ∈ F_i} w_f.
// A vertex without faces keeps its position. Reads `positions`, writes `positions_out`
// (the host ping-pongs the two buffers).

@compute @workgroup_size(64)
fn vertex_update_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_vertices) {
        return;
    }
    let v = positions_at(i).xyz;
    let start = vertex_face_offsets_at(i);
    let end = vertex_face_offsets_at(i + 1u);
    if (end == start) {
        positions_out_put(i, vec4<f32>(v, 0.0));
        return;
    }
    var acc = vec3<f32>(0.0);
    var total = 0.0;
    for (var k = start; k < end; k = k + 1u) {
        let f = vertex_faces_at(k);
        let n = normals_at(f).xyz;
        let c = centroids_at(f);
        acc = acc + c.w * n * dot(n, c.xyz - v);
        total = total + c.w;
    }
    var inv = 0.0;
    if (total > 0.0) {
        inv = 1.0 / total;
    }
    positions_out_put(i, vec4<f32>(v + inv * acc, 0.0));
}
