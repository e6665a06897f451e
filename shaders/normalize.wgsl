// Normalises every face normal after the N-subproblem (Algorithm 1, step 1). A (near) zero
// or non-finite row becomes zero, as filter::normalize does (a degenerate face with no
// neighbours has no direction to take); the f32 threshold is 1e-30 instead of 1e-300.

@compute @workgroup_size(64)
fn normalize_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let f = flat_index(wg, nwg, lid);
    if (f >= params.n_faces) {
        return;
    }
    let v = normals_at(f).xyz;
    let l = length(v);
    var out = vec3<f32>(0.0);
    // NaN fails both comparisons, so it becomes zero too.
    if (l > 1e-30 && l <= 3.0e38) {
        out = v / l;
    }
    normals_put(f, vec4<f32>(out, 0.0));
}
