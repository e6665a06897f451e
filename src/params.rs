//! Scale normalisation and the default parameters (Sec. 5.1, eqs. 16 and 17).
//!
//! # Normalisation
//! α has units of 1/length and ε of area, so the filter always runs on a normalised copy
//! of the mesh: translated so that the centre of its bounding box (of referenced vertices)
//! is the origin, and scaled so that the bounding-box diagonal is 1. The vertex update runs in
//! the same frame and the result is mapped back, so the output is in the input's frame.
//!
//! # Default α and r
//! Both are estimated from `x = E / tvEnergy`, `E` being the number of edges and `tvEnergy`
//! the vectorial TV (eq. 6) of the noisy face normals on the normalised mesh.
//! α follows eq. (16). For r, the printed x ≤ 350 branch of eq. (17) is negative for every
//! x > 0 (NOTES.md), so the x ≥ 350 branch is used for every x, clamped to stay positive;
//! see README "Parameters" for the measurements behind this rule.

use crate::operators::V3;

/// The similarity that maps input coordinates to the normalised frame: `(x − center) / scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalization {
    pub center: V3,
    pub scale: f64,
}

impl Normalization {
    /// Centre of the bounding box and its diagonal (1 for a degenerate, zero-size box).
    pub fn from_bbox(lo: V3, hi: V3) -> Self {
        let center = [
            (lo[0] + hi[0]) / 2.0,
            (lo[1] + hi[1]) / 2.0,
            (lo[2] + hi[2]) / 2.0,
        ];
        let d =
            ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
        Normalization {
            center,
            scale: if d > 0.0 && d.is_finite() { d } else { 1.0 },
        }
    }

    /// Input frame → normalised frame.
    pub fn forward(&self, p: V3) -> V3 {
        let s = 1.0 / self.scale;
        [
            (p[0] - self.center[0]) * s,
            (p[1] - self.center[1]) * s,
            (p[2] - self.center[2]) * s,
        ]
    }

    /// Normalised frame → input frame.
    pub fn inverse(&self, p: V3) -> V3 {
        [
            p[0] * self.scale + self.center[0],
            p[1] * self.scale + self.center[1],
            p[2] * self.scale + self.center[2],
        ]
    }
}

/// α of eq. (16) as a function of `x = E / tvEnergy`.
pub fn alpha_eq16(x: f64) -> f64 {
    if x <= 350.0 {
        2.4821014e-5 * x.powi(3) - 0.00791059836 * x.powi(2) + 1.42844258 * x - 4.0
    } else {
        -5.81273391e-7 * x.powi(3) + 0.00226508 * x.powi(2) - 0.2783605 * x + 436.0
    }
}

/// The x ≥ 350 branch of eq. (17) for r, as printed.
pub fn r_eq17_upper(x: f64) -> f64 {
    -2.51922e-10 * x.powi(3) + 1.3952e-6 * x.powi(2) - 0.0011917 * x + 0.3408
}

/// The parameters estimated from the input, with the quantities they came from.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// `x = E / tvEnergy`.
    pub x: f64,
    /// Vectorial TV of the noisy normals on the normalised mesh (eq. 6).
    pub tv_energy: f64,
    /// Number of unique edges `E`.
    pub n_edges: usize,
    /// Length-weighted mean jump `tvEnergy / Σ_e l_e`.
    pub mean_jump: f64,
    /// Median of the jump magnitudes `‖[N_in]_e‖` (a robust noise level).
    pub median_jump: f64,
    /// Share of jump edges whose jump exceeds three times the median (sharp features and
    /// impulses: the tail that Gaussian noise alone hardly produces).
    pub tail_fraction: f64,
    pub alpha: f64,
    pub r: f64,
}

/// Median and tail share of the jump magnitudes (see [`Estimate`]).
pub fn jump_statistics(magnitudes: &mut [f64]) -> (f64, f64) {
    if magnitudes.is_empty() {
        return (0.0, 0.0);
    }
    let mid = magnitudes.len() / 2;
    let (_, m, _) = magnitudes.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let median = *m;
    let tail = magnitudes.iter().filter(|&&v| v > 3.0 * median).count();
    (median, tail as f64 / magnitudes.len() as f64)
}

/// Smallest α and r the rule returns, so that extreme inputs still get a well-posed system.
const ALPHA_MIN: f64 = 1.0;
const R_MIN: f64 = 0.01;

/// Default α and r from `x` (see the module docs).
pub fn default_parameters(x: f64) -> (f64, f64) {
    let x = if x.is_finite() { x } else { 1e6 };
    (alpha_eq16(x).max(ALPHA_MIN), r_eq17_upper(x).max(R_MIN))
}

/// Estimates α and r from the TV energy of the noisy normals.
pub fn estimate(
    n_edges: usize,
    tv_energy: f64,
    total_length: f64,
    jump_magnitudes: &mut [f64],
) -> Estimate {
    let (median_jump, tail_fraction) = jump_statistics(jump_magnitudes);
    let x = if tv_energy > 0.0 {
        n_edges as f64 / tv_energy
    } else {
        f64::INFINITY
    };
    let (alpha, r) = default_parameters(x);
    Estimate {
        x,
        tv_energy,
        n_edges,
        mean_jump: if total_length > 0.0 {
            tv_energy / total_length
        } else {
            0.0
        },
        median_jump,
        tail_fraction,
        alpha,
        r,
    }
}
