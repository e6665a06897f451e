// The jump over every jump edge (eq. 2): [N]_e = N_τ1 − σ_e N_τ2, i.e. D N.
// Mirrors operators::jump. One invocation per jump edge. The w lane is written 0.
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> normals: array<vec4<f32>>;
// (τ1, τ2) per jump edge.
@group(0) @binding(2) var<storage, read> jump_faces: array<vec2<u32>>;
// (σ_e, l_e) per jump edge.
@group(0) @binding(3) var<storage, read> jump_sign_len: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> jumps: array<vec4<f32>>;

@compute @workgroup_size(64)
fn jumps_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let e = flat_index(wg, nwg, lid);
    if (e >= params.n_jumps) {
        return;
    }
    let f = jump_faces[e];
    let sign = jump_sign_len[e].x;
    let a = normals[f.x].xyz;
    let b = normals[f.y].xyz;
    jumps[e] = vec4<f32>(a - sign * b, 0.0);
}
