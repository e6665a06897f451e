// The right-hand side of the N-subproblem (eq. 14): b = α C S N_in + Dᵀ L (λ + r p).
// Mirrors filter::rhs (C = I) and NormalFilter::step (per-face fidelity factors c_τ of
// eq. 8): `fidelity_areas` holds c_τ s_τ, rounded once to f32 from the f64 product on the
// host, and is the `areas` buffer itself when there are no factors. One invocation per face gathers over its jump edges through the
// face→jump CSR (Topology::face_jump_offsets / face_jumps), so no atomics are needed.
// `face_jump_coef` holds d_{e,τ} l_e per CSR entry (+l_e on τ1, −σ_e l_e on τ2), prepared
// once on the host in f64.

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
    let end = face_jump_offsets_at(f + 1u);
    for (var k = face_jump_offsets_at(f); k < end; k = k + 1u) {
        let j = face_jumps_at(k);
        let q = lambda_at(j).xyz + params.r * p_at(j).xyz;
        acc = acc + face_jump_coef_at(k) * q;
    }
    acc = acc + (params.alpha * fidelity_areas_at(f)) * normals_in_at(f).xyz;
    b_put(f, vec4<f32>(acc, 0.0));
}
