// The p-subproblem (eq. 15), edge by edge: with v = [N]_e − λ_e / r,
// p_e = (1 − w_e / (r ‖v‖)) v if ‖v‖ > w_e / r, else 0. Mirrors filter::shrink.

@compute @workgroup_size(64)
fn shrink_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let e = flat_index(wg, nwg, lid);
    if (e >= params.n_jumps) {
        return;
    }
    let v = jumps_at(e).xyz - lambda_at(e).xyz / params.r;
    let nv = length(v);
    let t = weights_at(e) / params.r;
    var out = vec3<f32>(0.0);
    if (nv > t) {
        out = (1.0 - t / nv) * v;
    }
    p_put(e, vec4<f32>(out, 0.0));
}
