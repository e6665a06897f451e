// Second stage of the per-channel dot products (and of the change ‖N^k − N^{k−1}‖²_V):
// one workgroup of WG_FINAL invocations sums the `params.face_groups` partial sums of each
// pair and writes them to Steer.sums[reduce.slot] (and [slot + 1]). Each invocation loops
// over face_groups / WG_FINAL partials, far below lavapipe's 65,535-iteration cap.

var<workgroup> sum0: array<vec4<f32>, 256>;
var<workgroup> sum1: array<vec4<f32>, 256>;

@compute @workgroup_size(256)
fn reduce_final_main(@builtin(local_invocation_index) lid: u32) {
    let n = params.face_groups;
    var s0 = vec4<f32>(0.0);
    var s1 = vec4<f32>(0.0);
    for (var k = lid; k < n; k = k + WG_FINAL) {
        s0 = s0 + partials_at(k);
        if (reduce.pairs > 1u) {
            s1 = s1 + partials_at(n + k);
        }
    }
    sum0[lid] = s0;
    sum1[lid] = s1;
    workgroupBarrier();
    for (var s = WG_FINAL / 2u; s > 0u; s = s >> 1u) {
        if (lid < s) {
            sum0[lid] = sum0[lid] + sum0[lid + s];
            sum1[lid] = sum1[lid] + sum1[lid + s];
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        steer.sums[reduce.slot] = sum0[0];
        if (reduce.pairs > 1u) {
            steer.sums[reduce.slot + 1u] = sum1[0];
        }
    }
}
