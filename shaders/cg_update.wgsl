// The CG update with per-channel step lengths read from the Steer buffer:
// x ← x + α_c p, r ← r − α_c A p. A no-op (α = 0) once the solve has stopped.
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> steer: Steer;
@group(0) @binding(2) var<storage, read> p: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> q: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> x: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> r: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cg_update_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = flat_index(wg, nwg, lid);
    if (i >= params.n_faces) {
        return;
    }
    let s = steer.step.xyz;
    x[i] = vec4<f32>(x[i].xyz + s * p[i].xyz, 0.0);
    r[i] = vec4<f32>(r[i].xyz - s * q[i].xyz, 0.0);
}
