// The weights of eq. (9) from the current jumps: w_e = exp(−‖[N]_e‖⁴).
// Mirrors filter::weights. One invocation per jump edge.

@compute @workgroup_size(64)
fn weights_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let e = flat_index(wg, nwg, lid);
    if (e >= params.n_jumps) {
        return;
    }
    let j = jumps_at(e).xyz;
    let n2 = dot(j, j);
    weights_put(e, exp(-(n2 * n2)));
}
