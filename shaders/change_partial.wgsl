// First stage of the ALM stopping quantity ‖N^k − N^{k−1}‖²_V = Σ_τ s_τ ‖N_τ − N_prev,τ‖²
// (Algorithm 1, step 5; operators::dist2_v): per-workgroup partial sums, per channel, into
// partials[g]; reduce_final.wgsl (pairs = 1) sums them into Steer.sums[SLOT_CHANGE].
// On the first iteration the host clears N_prev, giving ‖N^0‖²_V (N^{-1} = 0).
// The weights are the plain face areas s_τ even when the fidelity term of eq. (8) carries
// per-face factors c_τ (rhs.wgsl's `fidelity_areas`), as NormalFilter::step measures it, so
// that the stop reads the same field as an unweighted run's.

var<workgroup> sum0: array<vec4<f32>, 64>;

@compute @workgroup_size(64)
fn change_partial_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    var s = vec4<f32>(0.0);
    if (i < params.n_faces) {
        let d = normals_at(i) - normals_prev_at(i);
        s = areas_at(i) * d * d;
    }
    sum0[lid] = s;
    workgroupBarrier();
    for (var h = WG / 2u; h > 0u; h = h >> 1u) {
        if (lid < h) {
            sum0[lid] = sum0[lid] + sum0[lid + h];
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        partials_put(flat_group(wg, nwg), sum0[0]);
    }
}
