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
    /// [`jump_share`] of the input: how much crease survives averaging.
    pub feature_share: f64,
    /// True when `mean_jump / median_jump` says the noise is impulsive (few large jumps).
    pub impulsive: bool,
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

/// Averaging passes and jump threshold of the feature detector ([`jump_share`]).
pub const FEATURE_PASSES: usize = 8;
pub const FEATURE_THRESHOLD: f64 = 0.3;

/// `mean_jump / median_jump` above this means impulsive noise (Gaussian noise gave ≤ 1.37 on
/// all 18 Gaussian inputs of `../shared/data`, impulsive noise ≥ 2.15).
const IMPULSIVE_RATIO: f64 = 1.8;

/// Range of x over which the printed cubics (16), (17) are used; outside it they turn over
/// (both go negative near x = 5000), so α is extended in proportion to x and r held.
const X_FIT_MIN: f64 = 350.0;
const X_FIT_MAX: f64 = 2500.0;

/// α of eq. (16), extended in proportion to x beyond [`X_FIT_MAX`].
fn alpha_fitted(x: f64) -> f64 {
    if x > X_FIT_MAX {
        alpha_eq16(X_FIT_MAX) * x / X_FIT_MAX
    } else {
        alpha_eq16(x)
    }
}

/// The default rule (see README "Parameters" for the measurements behind each constant):
/// - α = max(eq. 16, c x) for Gaussian noise, c = 1.5 on smooth shapes and 1.25 on
///   piecewise-flat ones (the oracle's α / x was 1.6 on bunny, 1.3–1.6 on fandisk and 1.0 on
///   a generated cube; eq. 16 gives 0.8–1.2 x below x = 350); 0.7 x for impulsive noise;
/// - r on smooth shapes: 0.05 below x = 350, the x ≥ 350 branch of eq. (17) from x = 500,
///   a linear blend between; on piecewise-flat shapes `0.075 / ν²` (ν the mean jump,
///   clamped to [0.2, 1.3]); smooth and flat blended by [`jump_share`] between 1.5%
///   and 3%. Large r keeps creases and staircases smooth surfaces (Sec. 5.1): the oracle's r
///   was ≈ 0.05–0.08 on bunny, 0.4–1.5 on fandisk.
pub fn default_parameters(
    x: f64,
    mean_jump: f64,
    impulsive: bool,
    feature_share: f64,
) -> (f64, f64) {
    let x = if x.is_finite() { x } else { 1e6 };
    // How piecewise-flat the shape looks: 0 smooth, 1 CAD-like.
    let t = ((feature_share - 0.015) / 0.015).clamp(0.0, 1.0);
    let flat = t * t * (3.0 - 2.0 * t);
    let alpha = if impulsive {
        0.7 * x
    } else {
        alpha_fitted(x).max((1.5 - 0.25 * flat) * x)
    };
    let nu = mean_jump.max(1e-3);
    let r_cad = (0.075 / (nu * nu)).clamp(0.2, 1.3);
    // Smooth shapes: eq. (17) where it was fitted (x ≥ 500), 0.05 below 350 (bunny's oracle
    // r was 0.03–0.08 there), a linear blend between; impulsive noise always 0.05.
    let r_smooth = if impulsive {
        R_SMOOTH_LOW
    } else {
        let w = ((x - X_FIT_MIN) / 150.0).clamp(0.0, 1.0);
        R_SMOOTH_LOW
            + (r_eq17_upper(x.clamp(X_FIT_MIN, X_FIT_MAX)).max(R_SMOOTH_LOW) - R_SMOOTH_LOW) * w
    };
    let r = r_smooth + (r_cad - r_smooth) * flat;
    (alpha.max(1.0), r)
}

/// r on smooth shapes below the fitted range of eq. (17), and for impulsive noise.
const R_SMOOTH_LOW: f64 = 0.05;

/// Estimates α and r from the noisy normals' statistics.
pub fn estimate(
    n_edges: usize,
    tv_energy: f64,
    total_length: f64,
    jump_magnitudes: &mut [f64],
    feature_share: f64,
) -> Estimate {
    let (median_jump, tail_fraction) = jump_statistics(jump_magnitudes);
    let x = if tv_energy > 0.0 {
        n_edges as f64 / tv_energy
    } else {
        f64::INFINITY
    };
    let mean_jump = if total_length > 0.0 {
        tv_energy / total_length
    } else {
        0.0
    };
    let impulsive = median_jump > 0.0 && mean_jump / median_jump > IMPULSIVE_RATIO
        || median_jump == 0.0 && mean_jump > 0.0;
    let (alpha, r) = default_parameters(x, mean_jump, impulsive, feature_share);
    Estimate {
        x,
        tv_energy,
        n_edges,
        mean_jump,
        median_jump,
        tail_fraction,
        feature_share,
        impulsive,
        alpha,
        r,
    }
}

/// `passes` rounds of replacing each face normal by the area-weighted, renormalised mean of
/// itself and its neighbours across jump edges (respecting `σ_e`). Removes most of the
/// noise; used to detect creases ([`jump_share`]) and folded faces.
pub fn smooth_normals(
    topo: &crate::topology::Topology,
    areas: &[f64],
    normals: &[V3],
    passes: usize,
) -> Vec<V3> {
    use rayon::prelude::*;
    let mut n = normals.to_vec();
    for _ in 0..passes {
        n = (0..topo.n_faces)
            .into_par_iter()
            .map(|f| {
                let mut acc = [n[f][0] * areas[f], n[f][1] * areas[f], n[f][2] * areas[f]];
                for &j in topo.jumps_of_face(f) {
                    let e = &topo.jump_edges[j as usize];
                    let g = if e.faces[0] as usize == f {
                        e.faces[1] as usize
                    } else {
                        e.faces[0] as usize
                    };
                    for c in 0..3 {
                        acc[c] += e.sign * areas[g] * n[g][c];
                    }
                }
                let l = crate::operators::norm(acc);
                if l > 0.0 {
                    [acc[0] / l, acc[1] / l, acc[2] / l]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
    }
    n
}

/// Share of jump edges of the field `n` whose jump exceeds `threshold`. On the input normals
/// after [`FEATURE_PASSES`] rounds of [`smooth_normals`], the share of edges whose jump still
/// exceeds [`FEATURE_THRESHOLD`] tells how much crease survives averaging: a cheap sign of a
/// piecewise-flat (CAD-like) surface.
pub fn jump_share(topo: &crate::topology::Topology, n: &[V3], threshold: f64) -> f64 {
    let jumps = crate::operators::jump(topo, n);
    let count = jumps
        .iter()
        .filter(|j| crate::operators::norm(**j) > threshold)
        .count();
    count as f64 / jumps.len().max(1) as f64
}
