//! The Rust twins of the structs that the compute kernels share (`shaders/common.wgsl`).
//!
//! KEEP IN SYNC with `shaders/common.wgsl`: same fields, same order, same types (`u32`/`f32`
//! scalars and 16-byte vectors only, so that the WGSL uniform/storage layout rules and
//! `#[repr(C)]` agree without hidden padding). `tests/shaders_validate.rs` checks that the
//! sizes naga computes for `Params`, `Reduce` and `Steer` equal `size_of` of these.

use bytemuck::{Pod, Zeroable};

/// Elements per workgroup of every element-wise kernel (`WG` in `common.wgsl`).
pub const WG: u32 = 64;

/// Slots of [`Steer::sums`] (`SLOT_*` in `common.wgsl`).
pub const SLOT_BB: u32 = 0;
pub const SLOT_PQ: u32 = 1;
pub const SLOT_RZ: u32 = 2;
pub const SLOT_RR: u32 = 3;
pub const SLOT_CHANGE: u32 = 4;

/// The per-run constants, bound as a uniform at binding 0 of every kernel.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct Params {
    pub n_faces: u32,
    pub n_jumps: u32,
    pub n_vertices: u32,
    /// Workgroups of a face-sized dispatch (x·y): the number of partial sums per pair.
    pub face_groups: u32,
    /// α and r of eq. (14).
    pub alpha: f32,
    pub r: f32,
    /// Squared CG relative residual target per channel.
    pub cg_tol2: f32,
    /// CG iteration cap per solve.
    pub cg_max_iterations: u32,
}

/// Which reduction a `reduce_partial` / `reduce_final` pass computes.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct Reduce {
    /// First slot of [`Steer::sums`] written.
    pub slot: u32,
    /// 1 or 2 dot products in the pass.
    pub pairs: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// The scalars that steer the iteration, kept on the GPU (storage, read_write); the host
/// reads this one buffer to decide when the CG solve and the ALM loop stop.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct Steer {
    /// Reduction results (see the `SLOT_*` constants); lane 3 is unused.
    pub sums: [[f32; 4]; 8],
    /// r·z of the previous CG iteration.
    pub rz: [f32; 4],
    /// Per-channel step lengths α_c.
    pub step: [f32; 4],
    /// Per-channel direction updates β_c.
    pub beta: [f32; 4],
    /// 1 while channel c is still iterating.
    pub live: [u32; 4],
    /// CG iterations of the current solve.
    pub iterations: u32,
    /// 1 while the current solve is running.
    pub go: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl Steer {
    /// `Σ_c sums[slot][c]` over the three channels, in f64.
    pub fn total(&self, slot: u32) -> f64 {
        let s = self.sums[slot as usize];
        s[0] as f64 + s[1] as f64 + s[2] as f64
    }

    /// The largest per-channel relative residual `‖r_c‖ / ‖b_c‖` of the current solve
    /// (channels with `b_c = 0` count as 0).
    pub fn relative_residual(&self) -> f64 {
        let (rr, bb) = (self.sums[SLOT_RR as usize], self.sums[SLOT_BB as usize]);
        (0..3)
            .map(|c| {
                if bb[c] > 0.0 {
                    (rr[c] as f64 / bb[c] as f64).max(0.0).sqrt()
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max)
    }
}
