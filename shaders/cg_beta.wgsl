// End of a CG iteration (one invocation): β_c = (r·z)_new / (r·z)_old for every live
// channel, counts the iteration, then applies the stopping test on the new r·r for the next
// iteration (solver::CgSolver). Once `go` is 0 nothing changes any more.

@compute @workgroup_size(1)
fn cg_beta_main() {
    var beta = vec4<f32>(0.0);
    if (steer.go != 0u) {
        let rz_new = steer.sums[SLOT_RZ];
        for (var c = 0u; c < 3u; c = c + 1u) {
            if (steer.live[c] != 0u && steer.rz[c] > 0.0) {
                beta[c] = rz_new[c] / steer.rz[c];
            }
        }
        steer.rz = rz_new;
        steer.iterations = steer.iterations + 1u;
        let live = still_active(steer.live, steer.sums[SLOT_RR], steer.sums[SLOT_BB], params.cg_tol2);
        steer.live = live;
        steer.go = keep_going(live, steer.iterations, params.cg_max_iterations);
    }
    steer.beta = beta;
}
