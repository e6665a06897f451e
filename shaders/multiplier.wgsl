// The multiplier update of Algorithm 1: λ ← λ + r (p − D N).
// Mirrors filter::update_multiplier. One invocation per jump edge.
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> jumps: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> p: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> lambda: array<vec4<f32>>;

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
    let l = lambda[e].xyz + params.r * (p[e].xyz - jumps[e].xyz);
    lambda[e] = vec4<f32>(l, 0.0);
}
