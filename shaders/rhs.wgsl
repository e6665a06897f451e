// The right-hand side of the N-subproblem (eq. 14): b = α S N_in + Dᵀ L (λ + r p).
// Mirrors filter::rhs. One invocation per face gathers over its jump edges through the
// face→jump CSR (Topology::face_jump_offsets / face_jumps), so no atomics are needed.
// `face_jump_coef` holds d_{e,τ} l_e per CSR entry (+l_e on τ1, −σ_e l_e on τ2), prepared
// once on the host in f64.
@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> normals_in: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> areas: array<f32>;
@group(0) @binding(3) var<storage, read> face_jump_offsets: array<u32>;
@group(0) @binding(4) var<storage, read> face_jumps: array<u32>;
@group(0) @binding(5) var<storage, read> face_jump_coef: array<f32>;
@group(0) @binding(6) var<storage, read> lambda: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> p: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> b: array<vec4<f32>>;

@compute @workgroup_size(64)
fn rhs_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let f = flat_index(wg, nwg, lid);
    if (f >= params.n_faces) {
        return;
    }
    var acc = vec3<f32>(0.0);
    let end = face_jump_offsets[f + 1u];
    for (var k = face_jump_offsets[f]; k < end; k = k + 1u) {
        let j = face_jumps[k];
        let q = lambda[j].xyz + params.r * p[j].xyz;
        acc = acc + face_jump_coef[k] * q;
    }
    acc = acc + (params.alpha * areas[f]) * normals_in[f].xyz;
    b[f] = vec4<f32>(acc, 0.0);
}
