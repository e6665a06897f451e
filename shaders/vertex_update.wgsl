// The second pass of a Sun et al. step (Sec. 4.1.2; vertex_update::step): for every vertex
// i, gathering over its faces F_i through the vertex→face CSR,
//     v_i ← v_i + (1/|F_i|) Σ_{f ∈ F_i} n_f (n_f · (c_f − v_i)).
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
    for (var k = start; k < end; k = k + 1u) {
        let f = vertex_faces_at(k);
        let n = normals_at(f).xyz;
        acc = acc + n * dot(n, centroids_at(f).xyz - v);
    }
    let inv = 1.0 / f32(end - start);
    positions_out_put(i, vec4<f32>(v + inv * acc, 0.0));
}
