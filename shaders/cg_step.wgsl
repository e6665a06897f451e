// The per-channel CG step length (one invocation): α_c = (r·z)_c / (p·Ap)_c for every
// live channel of a running solve, 0 otherwise (solver::CgSolver's `step`). Computed on
// the GPU so that no readback sits between the dot product and the update.

@compute @workgroup_size(1)
fn cg_step_main() {
    let pq = steer.sums[SLOT_PQ];
    var step = vec4<f32>(0.0);
    if (steer.go != 0u) {
        for (var c = 0u; c < 3u; c = c + 1u) {
            if (steer.live[c] != 0u && pq[c] > 0.0) {
                step[c] = steer.rz[c] / pq[c];
            }
        }
    }
    steer.step = step;
}
