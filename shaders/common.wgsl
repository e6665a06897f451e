// Declarations shared by every compute kernel of the GPU path (src/gpu/). The loader
// (`tvdenoise::gpu::kernels::compose`) prepends this file to each kernel file listed in the
// binding table `src/gpu/kernels.rs::KERNELS`, so the kernels use these names without
// declaring them.
//
// Bindings are not declared in the kernel files either: the loader generates them from the
// table, after this file. A kernel reaches an array binding `x` only through `x_at(i)` (and
// `x_put(i, v)` when it is read_write), so that an array larger than the device's
// storage-binding limit can be split over several bindings (`x_0`, `x_1`, …, windows of one
// buffer) without changing the kernel; struct bindings (`params`, `reduce`, `steer`) are
// used by name.
//
// KEEP IN SYNC with the #[repr(C)] twins in src/gpu/layout.rs (same fields, same order;
// tests/shaders_validate.rs compares the sizes that naga computes with the Rust sizes).

// Invocations per workgroup of every element-wise kernel (faces, jump edges, vertices).
const WG: u32 = 64u;
// Invocations of the second reduction stage (reduce_final.wgsl), one workgroup.
const WG_FINAL: u32 = 256u;

// The vertex update's trust angle θ₀ (15°, in radians): a face's weight is
// max(floor, exp(−(θ/θ₀)²)) (centroids.wgsl). KEEP IN SYNC with
// vertex_update::TRUST_ANGLE_DEG (tests/shaders_validate.rs compares them).
const TRUST_ANGLE: f32 = 0.2617994;

// Slots of `Steer.sums`, written by reduce_final.wgsl.
const SLOT_BB: u32 = 0u;      // b·b per channel (once per solve)
const SLOT_PQ: u32 = 1u;      // p·Ap per channel
const SLOT_RZ: u32 = 2u;      // r·z per channel (z = M⁻¹ r)
const SLOT_RR: u32 = 3u;      // r·r per channel
const SLOT_CHANGE: u32 = 4u;  // ‖N^k − N^{k−1}‖²_V per channel (Algorithm 1, step 5)

// The per-mesh, per-run constants: one uniform buffer, bound at binding 0 of every kernel.
struct Params {
    n_faces: u32,
    n_jumps: u32,
    n_vertices: u32,
    // Workgroups of a face-sized dispatch (x·y of the 2D grid): the number of partial sums.
    face_groups: u32,
    // α and r of eq. (14).
    alpha: f32,
    r: f32,
    // CG: squared relative residual target per channel, and the iteration cap per solve.
    cg_tol2: f32,
    cg_max_iterations: u32,
};

// Which reduction a reduce_partial / reduce_final pass computes: `pairs` (1 or 2) dot
// products, written to `Steer.sums[slot]` (and `[slot + 1]`).
struct Reduce {
    slot: u32,
    pairs: u32,
    _pad0: u32,
    _pad1: u32,
};

// Everything that steers the iteration, kept on the GPU so that no readback is needed to
// compute the CG step lengths; the host reads this one small buffer to decide when to stop.
struct Steer {
    sums: array<vec4<f32>, 8>,
    // r·z of the previous CG iteration, per channel.
    rz: vec4<f32>,
    // Per-channel CG step length α_c and direction update β_c.
    step: vec4<f32>,
    beta: vec4<f32>,
    // 1 while channel c has not met ‖r_c‖ ≤ tol ‖b_c‖ (sticky, as in solver::CgSolver).
    live: vec4<u32>,
    // CG iterations done in the current solve.
    iterations: u32,
    // 1 while some channel is live and the cap is not reached; 0 makes every later CG
    // kernel of this solve a no-op (so the host may batch iterations past convergence).
    go: u32,
    _pad0: u32,
    _pad1: u32,
};

// The flat element index of an invocation in a 2D grid of WG-sized workgroups: dispatches
// larger than the device's per-dimension workgroup limit spill into y (src/gpu/filter.rs).
fn flat_index(wg: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wg.y * nwg.x + wg.x) * WG + lid;
}

// The flat workgroup index in the same 2D grid (used by the partial reductions).
fn flat_group(wg: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wg.y * nwg.x + wg.x;
}

// The per-channel CG stopping test of solver::CgSolver: channel c stays live while it was
// live and neither ‖r_c‖² ≤ tol² ‖b_c‖² nor b_c = 0 (sticky; the w lane is never live).
fn still_active(live: vec4<u32>, rr: vec4<f32>, bb: vec4<f32>, tol2: f32) -> vec4<u32> {
    var out = vec4<u32>(0u);
    for (var c = 0u; c < 3u; c = c + 1u) {
        let done = rr[c] <= tol2 * bb[c] || bb[c] == 0.0;
        if (live[c] != 0u && !done) {
            out[c] = 1u;
        }
    }
    return out;
}

// 1 while some channel is live and the iteration cap is not reached.
fn keep_going(live: vec4<u32>, iterations: u32, cap: u32) -> u32 {
    if ((live.x | live.y | live.z) != 0u && iterations < cap) {
        return 1u;
    }
    return 0u;
}
