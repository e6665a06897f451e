// Starts a CG solve (one invocation): takes r·z, r·r and b·b of the warm start from
// Steer.sums (reduce_final.wgsl), marks every channel live, then applies the stopping test
// once, as solver::CgSolver does at the top of its loop.

@compute @workgroup_size(1)
fn cg_start_main() {
    steer.rz = steer.sums[SLOT_RZ];
    steer.step = vec4<f32>(0.0);
    steer.beta = vec4<f32>(0.0);
    steer.iterations = 0u;
    let live = still_active(vec4<u32>(1u, 1u, 1u, 0u), steer.sums[SLOT_RR], steer.sums[SLOT_BB], params.cg_tol2);
    steer.live = live;
    steer.go = keep_going(live, 0u, params.cg_max_iterations);
}
