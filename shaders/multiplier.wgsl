// The multiplier update of Algorithm 1: λ ← λ + r (p − D N).
// Mirrors filter::update_multiplier. One invocation per jump edge.

@compute @workgroup_size(64)
fn multiplier_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let e = flat_index(wg, nwg, lid);
    if (e >= params.n_jumps) {
        return;
    }
    let l = lambda_at(e).xyz + params.r * (p_at(e).xyz - jumps_at(e).xyz);
    lambda_put(e, vec4<f32>(l, 0.0));
}
