// The p-subproblem (eq. 15), edge by edge: with v = [N]_e − λ_e / r,
// p_e = (1 − w_e / (r ‖v‖)) v if ‖v‖ > w_e / r, else 0. Mirrors filter::shrink.
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> jumps: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> lambda: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> weights: array<f32>;
@group(0) @binding(4) var<storage, read_write> p: array<vec4<f32>>;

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
    let v = jumps[e].xyz - lambda[e].xyz / params.r;
    let nv = length(v);
    let t = weights[e] / params.r;
    var out = vec3<f32>(0.0);
    if (nv > t) {
        out = (1.0 - t / nv) * v;
    }
    p[e] = vec4<f32>(out, 0.0);
}
