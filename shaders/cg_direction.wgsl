// The CG direction update with per-channel β_c from the Steer buffer: p ← z + β_c p.
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> steer: Steer;
@group(0) @binding(2) var<storage, read> z: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> p: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cg_direction_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_faces) {
        return;
    }
    p[i] = vec4<f32>(z[i].xyz + steer.beta.xyz * p[i].xyz, 0.0);
}
