// Face centroids c_f = (v_a + v_b + v_c) / 3 at the current positions, the first pass of a
// Sun et al. vertex-update step (Sec. 4.1.2; operators::centroids).
@group(0) @binding(0) var<uniform> params: Params;
// Three vertex indices per face.
@group(0) @binding(1) var<storage, read> faces: array<u32>;
@group(0) @binding(2) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> centroids: array<vec4<f32>>;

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
    let a = positions[faces[3u * f]].xyz;
    let b = positions[faces[3u * f + 1u]].xyz;
    let c = positions[faces[3u * f + 2u]].xyz;
    centroids[f] = vec4<f32>((a + b + c) / 3.0, 0.0);
}
