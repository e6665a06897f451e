// First stage of the per-channel dot products: each workgroup sums a_i * b_i (and, when
// `reduce.pairs` is 2, c_i * d_i) over its WG faces by a tree in workgroup memory and writes
// one partial sum per pair: partials[g] and partials[face_groups + g]. reduce_final.wgsl
// sums the partials. Mirrors the `dot3` of solver.rs (in f32, summed as a tree).

var<workgroup> sum0: array<vec4<f32>, 64>;
var<workgroup> sum1: array<vec4<f32>, 64>;

@compute @workgroup_size(64)
fn reduce_partial_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    var s0 = vec4<f32>(0.0);
    var s1 = vec4<f32>(0.0);
    if (i < params.n_faces) {
        s0 = a_at(i) * b_at(i);
        if (reduce.pairs > 1u) {
            s1 = c_at(i) * d_at(i);
        }
    }
    sum0[lid] = s0;
    sum1[lid] = s1;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s >> 1u) {
        if (lid < s) {
            sum0[lid] = sum0[lid] + sum0[lid + s];
            sum1[lid] = sum1[lid] + sum1[lid + s];
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        let g = flat_group(wg, nwg);
        partials_put(g, sum0[0]);
        partials_put(params.face_groups + g, sum1[0]);
    }
}
