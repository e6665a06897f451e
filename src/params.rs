//! Scale normalisation and the default parameters (Sec. 5.1, eqs. 16 and 17).
//!
//! # Normalisation
//! α has units of 1/length and ε of area, so the filter always runs on a normalised copy
//! of the mesh: translated so that the centre of its bounding box (of referenced vertices)
//! is the origin, and scaled so that the bounding-box diagonal is 1. The vertex update runs in
//! the same frame and the result is mapped back, so the output is in the input's frame.
//!
//! # Default α and r
//! Estimated from the noisy input alone ([`estimate`], [`default_parameters`]): `x = E /
//! tvEnergy` (`E` the number of edges, `tvEnergy` the vectorial TV of eq. 6 of the noisy
//! normals on the normalised mesh) as in eqs. (16)/(17), plus three statistics that tell what
//! kind of surface it is: the [`normal_spread`] (piecewise-flat or smooth), the [`erosion`]
//! (detail or only noise) and the [`height_noise`] (the noise across the surface, which sets
//! α on piecewise-flat shapes). For r, the printed x ≤ 350 branch of eq. (17) is negative for
//! every x > 0 (NOTES.md), so only the x ≥ 350 branch is used. See README "Parameters" for
//! the measurements behind every constant.

use crate::operators::{dot, norm, Geometry, V3};
use crate::topology::Topology;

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
    /// [`normal_spread`] of the averaged normals: near 0 for a few planes (CAD), ≈ 0.7 for a
    /// scanned organic shape, ≈ 0.8–0.9 for a sphere.
    pub normal_spread: f64,
    /// [`facing`] of the input: 0 for a closed surface, towards 1 for one that faces one way
    /// (a single-view scan). The flatness reads the spread over the cap of directions such a
    /// surface can cover ([`cap_spread`]).
    pub facing: f64,
    /// [`erosion`] of the input: ≈ 0.5 where averaging removes only noise (a surface with no
    /// detail at the scale of the noise), ≥ 0.7 where it also erodes detail. `None` where
    /// not needed (piecewise-flat shapes).
    pub erosion: Option<f64>,
    /// [`geometric_erosion`] of the input: ≈ 0.3 on a surface with no detail whatever its
    /// triangulation and noise level. `None` where [`erosion`] is.
    pub geometric_erosion: Option<f64>,
    /// The 90th percentile of the jumps `‖[N]_e‖` after the [`geometric_erosion`]'s 64
    /// rounds of diffusion: how far neighbouring normals turn on the surface once the noise is
    /// gone (a sphere's jump is proportional to its edge length, a torus's tube turns faster).
    /// Sets the plain r ([`plain_r`]). `None` where the erosion is.
    pub curvature_jump: Option<f64>,
    /// How piecewise-flat the shape looks, 0..1 (from `normal_spread`).
    pub flatness: f64,
    /// How plain (free of detail) the shape looks, 0..1 (from `erosion` and
    /// `geometric_erosion`: the larger of [`plainness`] and [`geometric_plainness`]).
    pub plainness: f64,
    /// The height noise the rule reads, median and root mean square:
    /// [`curvature_free_height_noise`] of the two below.
    pub height_noise: (f64, f64),
    /// The height noise α reads ([`ShapeClass::height_noise`]): under Gaussian noise,
    /// [`curvature_free_height_noise`] of the umbrella's and [`bend_free_reading`] of the fit's
    /// and the [`detrended_height_noise`]; under impulsive noise the same as `height_noise`.
    pub alpha_height_noise: (f64, f64),
    /// [`height_noise`] (the umbrella offset) of the input: median and root mean square.
    pub umbrella_height_noise: (f64, f64),
    /// [`fitted_height_noise`] of the input (median and root mean square), `None` where too
    /// few vertices have a two-ring to fit.
    pub fitted_height_noise: Option<(f64, f64)>,
    /// [`detrended_height_noise`] of the input (median and root mean square), `None` where no
    /// vertex has a ring to read.
    pub detrended_height_noise: Option<(f64, f64)>,
    /// [`height_noise_and_tail`]'s tail ratio of the input (80th percentile of the umbrella
    /// offsets over their median).
    pub height_tail: f64,
    /// [`offset_kurtosis`] of the input ([`SPIKY_KURTOSIS`]).
    pub offset_kurtosis: f64,
    /// [`offset_coherence`] of the input: over [`CLEAN_COHERENCE`] it reads clean
    /// ([`Estimate::reads_clean`]).
    pub offset_coherence: f64,
    /// The share of the input's vertices that stand alone off the surface ([`spikes`] of its
    /// umbrella offsets).
    pub spike_share: f64,
    /// [`Estimate::spike_share`] over [`spiky_share`] (0.8%, 0.37% on a fine mesh), with at
    /// least [`SPIKY_MIN_COUNT`] spikes: single vertices stand off the surface, as impulsive
    /// noise leaves them. Or, on a smooth shape read neither so nor impulsive, an
    /// [`Estimate::offset_kurtosis`] over [`SPIKY_KURTOSIS`].
    pub spiky: bool,
    /// Whether [`Estimate::spiky`] was read by the kurtosis, the spike share not over its
    /// bound.
    pub spiky_by_kurtosis: bool,
    /// True when `mean_jump / median_jump` says the noise is impulsive (few large jumps).
    pub impulsive: bool,
    /// Mean length of the jump edges (normalised frame).
    pub mean_edge_length: f64,
    pub alpha: f64,
    pub r: f64,
}

impl Estimate {
    /// The [`ShapeClass`] the rule read (with `plainness` as estimated).
    pub fn shape(&self) -> ShapeClass {
        ShapeClass {
            mean_jump: self.mean_jump,
            impulsive: self.impulsive,
            flatness: self.flatness,
            plainness: self.plainness,
            height_noise: self.alpha_height_noise,
            normal_spread: self.normal_spread,
            mean_edge_length: self.mean_edge_length,
            curvature_jump: self.curvature_jump.unwrap_or(PLAIN_CURVATURE_REF),
        }
    }

    /// `mean_jump / median height noise`: how much more the noise tilts the normals than it
    /// moves the vertices off the surface (see [`TANGENTIAL_NOISE_RATIO`]); 0 without noise.
    pub fn tangential_ratio(&self) -> f64 {
        if self.height_noise.0 > 0.0 {
            self.mean_jump / self.height_noise.0
        } else {
            0.0
        }
    }

    /// Gaussian noise with a strong tangential part (isotropic noise of σ ≥ 0.2 mean edge
    /// lengths): the default runs [`TANGENTIAL_EXTRA_PASSES`] more refinement passes.
    pub fn tangential_noise(&self) -> bool {
        !self.impulsive && self.tangential_ratio() >= TANGENTIAL_NOISE_RATIO
    }

    /// Whether the input reads clean: neighbouring umbrella offsets agree as the surface's own
    /// shape makes them, not as noise does ([`Estimate::offset_coherence`] over
    /// [`CLEAN_COHERENCE`]).
    pub fn reads_clean(&self) -> bool {
        self.offset_coherence > CLEAN_COHERENCE
    }

    /// What the rule took the surface for, in words (the class with the larger weight).
    pub fn surface(&self) -> &'static str {
        if self.flatness >= 0.5 {
            "piecewise-flat (CAD-like)"
        } else if self.plainness >= 0.5 {
            "smooth, free of detail"
        } else {
            "smooth with detail (organic)"
        }
    }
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

/// Averaging passes behind [`normal_spread`], [`height_noise`] and the fold detector.
pub const FEATURE_PASSES: usize = 8;

/// `mean_jump / median_jump` above this means impulsive noise (Gaussian noise gave ≤ 1.37 on
/// all 18 Gaussian inputs of `../shared/data`, impulsive noise ≥ 2.15).
const IMPULSIVE_RATIO: f64 = 1.8;

/// Impulsive noise on a curved shape: the side's own turn per edge raises the median jump, so
/// `mean_jump / median_jump` falls short of [`IMPULSIVE_RATIO`] (a capped cylinder of 56
/// vertices around, 10% of its vertices moved: 1.75), but the heights tell it, the median
/// vertex being one that did not move: [`height_noise`]'s root mean square over its median
/// above this, with the jump ratio above [`IMPULSIVE_RATIO_WITH_HEIGHT`], is impulsive too.
/// Measured on the inputs of README "Parameters" and `../shared/data` (373): the 323 under
/// Gaussian noise (σ = 0.05 to 0.3, along the normals and isotropic) have a height ratio of
/// 1.29–3.20 (over 3 only at σ = 0.05, where the creases' few vertices make the root mean
/// square), the 50 impulsive ones 2.31–17.8 (45 of them over 3.8). Of the 373 only that
/// cylinder changes its reading (47 of the 50 are now read as impulsive; of the three left, two
/// have 30% of their vertices moved, which [`IMPULSIVE_TAIL_RATIO`] reads, and on an igea
/// sample the median vertex moved too: 2.63).
const IMPULSIVE_HEIGHT_RATIO: f64 = 3.8;
const IMPULSIVE_RATIO_WITH_HEIGHT: f64 = 1.5;

/// The quantile of [`height_noise`]'s offsets that [`IMPULSIVE_TAIL_RATIO`] reads.
pub const HEIGHT_TAIL_QUANTILE: f64 = 0.8;
/// Impulsive noise on many vertices (20–30% of them, the `noise` command's default): the
/// median vertex is one whose offset comes only from its moved neighbours, the top fifth are
/// moved ones, so the offsets' 80th percentile over their median is far above a Gaussian's,
/// while neither the jump ratio (1.31–1.53) nor the root mean square over the median (2.4–2.7)
/// tells it. Above this the noise is read as impulsive. Measured on 613 inputs (the tables of
/// README "Parameters", `../shared/data` and two sweeps of other levels): Gaussian noise
/// (σ = 0.05 to 0.5, along the normals and isotropic, smooth and CAD shapes) 1.33–2.22 (over
/// 2 only on CAD shapes at σ ≤ 0.07, where the creases' vertices make the tail); impulsive
/// noise on CAD shapes 2.60–13.6 with 10–30% of the vertices moved (2.67–3.39 at 30%). Read
/// on piecewise-flat shapes only (flatness ≥ 0.5): on smooth ones the bend lifts the median
/// (impulsive noise 1.55–8.6), and there the organic impulsive α, fitted at 10% moved,
/// smoothed too hard at 30% (bunny, σ = 0.3: 5.97° against 5.28° read as Gaussian, oracle
/// 5.17°).
pub const IMPULSIVE_TAIL_RATIO: f64 = 2.4;
/// Below this many vertices the tail test is not made: a coarse shape's creases and bends
/// alone fill the top fifth of the offsets (Gaussian noise on 61–526 vertices read 2.41–4.54,
/// and a 61-vertex lens under σ = 0.1 read as impulsive came out at 14.7° against 5.4°).
pub const IMPULSIVE_TAIL_MIN_VERTICES: usize = 1000;

/// Impulsive noise: above this [`Estimate::spike_share`] the input reads [`Estimate::spiky`] and its
/// unmoved vertices may be kept ([`spike_candidates`]; α and r are not changed). Measured on
/// generated shapes (spheres, tori, bumpy spheres, CAD shapes and their jittered
/// triangulations of 1.1k–9.6k vertices) and `../shared/data`: Gaussian noise (σ = 0.05 to
/// 0.3, along the normals and isotropic; 111 inputs) 0.0002–0.0033; impulsive noise on 5–30%
/// of the vertices 0.0136–0.048 (70 inputs), but on bumpy spheres whose bumps are at most
/// three edges wide 0.0026–0.021 (20).
pub const IMPULSIVE_SPIKE_SHARE: f64 = 0.008;
/// On a mesh of [`SPIKY_FINE_MIN_VERTICES`] vertices and more the input reads spiky above this
/// [`Estimate::spike_share`] (0.37%) instead: there no shape's own bends stand alone. Gaussian
/// noise gave at most 0.33% on 150 inputs of 1.0k–135k vertices (112 generated; the 18
/// Gaussian ones of `../shared/data` up to 0.11%; 20 outside, airplane, bone, cow and two
/// bunnies, up to 0.22%). Sparse impulsive noise on bumpy spheres whose bumps are under three
/// edges wide gave 0.26–0.57% (7 inputs of 3.5k–6.1k vertices, 5–30% moved), 6 of them over
/// 0.37%. 5 of those 6 came out worse than their input (10.0–18.2° from 3.4–9.0°); read spiky
/// they keep their unmoved vertices and come out at 2.4–8.9°, all better than it (the sixth,
/// 30% moved, keeps none: 18.2° → 18.1° from 18.9°). The threshold sits in the gap, near its
/// geometric middle.
pub const SPIKY_SHARE_FINE: f64 = 0.0037;
/// Inputs with fewer vertices are flagged coarse ([`crate::denoise::DenoiseReport::coarse`]):
/// the default's readings of the noise and the shape (the normal spread's histogram, the
/// height-noise medians, the spike share, the hold-out check's held-out vertices) rest on too
/// few vertices to be sure. Measured on the 384 inputs of `tvdenoise generate-set` (seed 11):
/// of the 248 under 1,000 vertices (14–866), 22 came out worse than their input (17 of the 96
/// under 100 vertices; 27 before the offsets' kurtosis read two of them spiky,
/// [`SPIKY_KURTOSIS`], and 24 before two read clean, [`CLEAN_COHERENCE_CREASED`]); of the 136 from 1,025 to 9,086 vertices none did, nor did any of the
/// 21 of `../shared/data` or the 40 made from the five meshes outside (1.9k–28k vertices).
/// Detail near the sampling limit is another matter, which no vertex count marks: bumpy
/// spheres with bumps under four edges wide, under low noise, came out worse than their input
/// at 1.5k–13.8k vertices too (README, "Detail near the sampling limit").
pub const COARSE_VERTICES: usize = 1000;

/// See [`SPIKY_SHARE_FINE`]: the vertex count from which it holds, the one from which the
/// tail test is made too ([`IMPULSIVE_TAIL_MIN_VERTICES`]). Coarse shapes read up to 3.9%
/// under Gaussian noise (a 26-vertex cube), their bends standing alone.
pub const SPIKY_FINE_MIN_VERTICES: usize = IMPULSIVE_TAIL_MIN_VERTICES;
/// Fewer spikes than this never read as spiky, whatever their share: on a coarse mesh one or
/// two spikes are chance (Gaussian noise gave one or two on 26–107 vertices, 0.9–3.8% of them,
/// and keeping the rest left a 26-vertex cube at its input's 11.8° instead of 3.1°; at most
/// two on all 136 Gaussian inputs of 26–600 vertices), while impulsive noise on 10% of 130–600
/// vertices gave 3–14 on 15 of 20.
pub const SPIKY_MIN_COUNT: usize = 3;

/// The [`Estimate::spike_share`] over which a mesh of `n_vertices` vertices reads spiky:
/// [`IMPULSIVE_SPIKE_SHARE`], or [`SPIKY_SHARE_FINE`] from [`SPIKY_FINE_MIN_VERTICES`].
pub fn spiky_share(n_vertices: usize) -> f64 {
    if n_vertices >= SPIKY_FINE_MIN_VERTICES {
        SPIKY_SHARE_FINE
    } else {
        IMPULSIVE_SPIKE_SHARE
    }
}

/// The check behind keeping a spiky input's unmoved vertices ([`spike_candidates`],
/// [`missed_spikes`]): the output's signed displacement from the input
/// ([`signed_normal_displacements`]) has spikes ([`spikes`]) where the output put single
/// vertices back. Among the vertices taken for unmoved, a share of spikes under this means the
/// candidates missed few: the rest are kept (less those spikes). Over it, the output found so
/// many moved vertices the candidates missed (20–30% of the vertices moved) that keeping the
/// rest where they were would keep the noise, unless [`MISSED_SPIKE_SHARE_MAX`] says
/// otherwise. Measured on 103 generated inputs under impulsive noise that read spiky (5–30%
/// of the vertices moved by σ = 0.3–1.0; spheres, tori, bumpy spheres, CAD shapes, 26–9.6k
/// vertices): the 67 kept are all better than the output left as it was; of the 36 left, 8
/// would have been better kept (shares 1.16–2.26%).
pub const MISSED_SPIKE_SHARE: f64 = 0.0105;
/// Between [`MISSED_SPIKE_SHARE`] and this, the unmoved vertices are still kept where the
/// output's change to them is not at the spikes it put back (under [`MISSED_CHANGE_MAX`] of
/// its squared displacement there): then the output mostly moved the vertices it should have
/// left (a surface's detail, or its smooth parts shrunk). Where it is at them, the output
/// mostly put back the vertices the candidates missed and left the rest (a cube's planes:
/// 28% of it at 1.1% missed, where keeping gave 0.36° against 0.15°). Measured where the share
/// was 1.05–2% (22 inputs): kept, a generated CAD part with 10% moved at 6.2% (1.54° → 1.00°,
/// its oracle 0.84°) and jittered spheres with 10% moved at 4.6% / 7.0% (2.05° / 1.44° →
/// 0.75° / 0.56°); where keeping was the worse, 8.2% and up (a bumpy sphere with 30% moved:
/// 12.56° left, 13.89° kept, input 18.9°).
pub const MISSED_SPIKE_SHARE_MAX: f64 = 0.02;
/// See [`MISSED_SPIKE_SHARE_MAX`].
pub const MISSED_CHANGE_MAX: f64 = 0.075;

/// Where the output put back from [`REREAD_SHARE`] to [`MISSED_SPIKE_SHARE_MAX`] of a spiky
/// input's vertices taken for unmoved alone ([`MissedSpikes::dense`]), more vertices were
/// moved than the candidates took: with 20–30% of the vertices moved, a moved vertex's
/// umbrella offset is read against neighbours of which a third are moved too, and the median
/// it is measured by grows with them. Once the moved ones the candidates found are fitted,
/// the kept vertices are read again, this many times, against the planes of their faces'
/// filtered normals ([`plane_misfit`], [`reread_moved`]), and those found moved are fitted
/// too. Measured with 30% of the vertices moved by σ = 0.5, where the candidates had left 704
/// of the cow's 871 moved vertices at their input positions and 1,124 of bunny10k's 1,515
/// (pymeshlab's meshes; README "Parameters"): 1 / 2 / 3 / 4 rounds gave the cow 14.77 / 14.67
/// / 15.35 / 15.91° and bunny10k 8.58 / 8.27 / 8.51 / 8.80° (18.51° and 13.48° without;
/// `tune`'s best α and r without, 15.72° and 9.60°; with the moved vertices known, 11.01° and
/// 5.88°). More rounds erode the detail: each fitted vertex leaves its kept neighbours
/// standing off the smoother planes.
pub const REREAD_ROUNDS: usize = 2;
/// From this share of the vertices taken for unmoved that the output put back alone
/// ([`MissedSpikes::share`]) up to [`MISSED_SPIKE_SHARE_MAX`], a spiky input's unmoved
/// vertices are kept and read again ([`REREAD_ROUNDS`]), where [`MissedSpikes::keep`] alone
/// would leave them between [`MISSED_SPIKE_SHARE`] and that bound. Under it, reading again
/// takes a detailed surface's own bends for impulses: with 5% of the vertices moved, the cow
/// went 3.82° → 6.59° and bunnyfull 1.08° → 2.44° (shares 0.34% and 0.06%); with 20% moved
/// by σ = 0.3, bone, the cow and the two bunnies read 0.51–0.65%. From 1.05% the cow with 30%
/// moved (1.10%) read again at the default's α and r and not at α or r ± 5% (0.93%, 1.03%):
/// 14.67° against 18.5°; from 0.8% all five read again (14.55–14.71°).
pub const REREAD_SHARE: f64 = 0.008;

/// In a re-reading ([`reread_moved`]), a kept vertex is taken for moved where its
/// [`plane_misfit`] is over this many times the kept vertices' median, and over the noise
/// level the input reads (its height-noise median in lengths). Measured (see
/// [`REREAD_ROUNDS`]): factors 2 / 3 / 4 / 5 in two rounds gave the cow with 30% moved 14.88 /
/// 14.67 / 15.07 / 16.15° and bunny10k 8.33 / 8.27 / 8.86 / 10.56°. The floor took a
/// generated 1.1k-vertex cone with 20% moved from 1.65° to 1.15° (1.56° not re-read), where
/// most kept vertices lie exactly on its planes and the median misfit is a tenth of the
/// noise's.
pub const REREAD_FACTOR: f64 = 3.0;

/// How far each vertex stands from the planes of its faces' filtered `normals`: the length of
/// one step of Sun et al.'s vertex update ([`crate::vertex_update::step`]) from `positions`,
/// `|Σ_f n_f (n_f · (c_f − v))| / |F_v|`. A vertex impulsive noise moved off a surface whose
/// other vertices were fitted stands off them by about a third of its move (it is one of its
/// faces' three corners); an unmoved one by the filtered normals' own error.
pub fn plane_misfit(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    positions: &[V3],
) -> Vec<f64> {
    let mut stepped = vec![[0.0; 3]; positions.len()];
    crate::vertex_update::step(topo, faces, normals, positions, &mut stepped);
    positions
        .iter()
        .zip(&stepped)
        .map(|(p, q)| norm(crate::operators::sub(*q, *p)))
        .collect()
}

/// One re-reading of the vertices taken for unmoved ([`REREAD_ROUNDS`]): those of `unmoved`
/// whose `misfit` ([`plane_misfit`]) is over [`REREAD_FACTOR`] times the median over
/// `unmoved` and over `floor` are taken for moved, except where `proven` says the input
/// proves them unmoved ([`exactly_unmoved`]). Returns how many.
pub fn reread_moved(
    misfit: &[f64],
    unmoved: &mut [bool],
    proven: Option<&[bool]>,
    floor: f64,
) -> usize {
    let mut kept: Vec<f64> = misfit
        .iter()
        .zip(unmoved.iter())
        .filter(|(m, &u)| u && m.is_finite())
        .map(|(m, _)| *m)
        .collect();
    if kept.is_empty() {
        return 0;
    }
    let threshold = (REREAD_FACTOR * median_and_rms(&mut kept).0).max(floor);
    let mut count = 0;
    for (v, (u, m)) in unmoved.iter_mut().zip(misfit).enumerate() {
        if *u && *m > threshold && !proven.is_some_and(|p| p[v]) {
            *u = false;
            count += 1;
        }
    }
    count
}

/// Dense impulses, once the kept vertices are read again ([`REREAD_ROUNDS`]): the normals are
/// filtered again from the input's, with the fidelity of each face whose three vertices are
/// kept multiplied by this ([`held_face_weights`],
/// [`crate::filter::NormalFilter::with_fidelity_weights`]). Those faces are where the input
/// is exact; the filter of the whole mesh smoothed them with the rest, and the moved vertices
/// were fitted to a field that had lost the detail they sit in. Held, the faces between keep
/// it, and the TV term fills the faces of the moved vertices from them. Measured on the 6
/// pymeshlab inputs that read dense (README "Parameters", "Dense impulses: filter again with
/// the kept faces held"): with held / free factors 100 / 0.1 all 6 better (bone with 30%
/// moved 5.16° → 3.48°, bunnyfull 4.91° → 3.18°, the airplane 4.28° → 3.21°); 100 / 0.01,
/// 4 better and 2 worse (the airplane with 20% moved 1.80° → 2.55°).
pub const HELD_FACE_WEIGHT: f64 = 100.0;
/// The fidelity factor of the other faces in that second filtering ([`HELD_FACE_WEIGHT`]):
/// their input normals are the noise's, and the TV term leads there.
pub const FREE_FACE_WEIGHT: f64 = 0.1;

/// The fidelity factors of the second filtering of dense impulses ([`HELD_FACE_WEIGHT`]):
/// [`HELD_FACE_WEIGHT`] for a face whose three vertices `unmoved` keeps, else
/// [`FREE_FACE_WEIGHT`].
pub fn held_face_weights(faces: &[[u32; 3]], unmoved: &[bool]) -> Vec<f64> {
    faces
        .iter()
        .map(|f| {
            if f.iter().all(|&v| unmoved[v as usize]) {
                HELD_FACE_WEIGHT
            } else {
                FREE_FACE_WEIGHT
            }
        })
        .collect()
}

/// Under this share of the vertices taken for unmoved that the output put back alone
/// ([`MissedSpikes::share`], [`MissedSpikes::sparse`]), the candidates missed few moved
/// vertices, and many of those they took are unmoved vertices at the surface's own bends and
/// tips, whose detrended offsets stand out like a spike's: with 5% of the vertices moved, 74
/// of the cow's 145 candidates (pymeshlab's meshes, README "Parameters"). Fitted, such a
/// vertex erodes its feature: with them known and kept, the cow came out at 2.33° against
/// 3.82°. Once the candidates are fitted, each is read again at its input position against
/// the filtered normals' planes, and put back where it stands off them no more than its kept
/// neighbours stand off theirs ([`put_back_unmoved`]). Measured on the 20 inputs of 5
/// pymeshlab meshes under impulsive noise (5–30% moved): the shares were 0.06–0.34% with 5%
/// moved, 0.16–0.45% with 10% and 0.17–0.65% with 20%. Put back wherever vertices are kept
/// (at 3 times the neighbours' median), the cow with 10% moved (0.45%) went 5.96° → 6.13°
/// and the four with 20% moved that are kept 0.6–3.8% worse; under 0.4%, the cow with 5%
/// moved went 3.82° → 3.36°, bunny10k 2.02° → 1.89°, the airplane 1.32° → 1.02°.
pub const PUT_BACK_SHARE: f64 = 0.004;
/// A candidate is put back ([`put_back_unmoved`]) where its misfit at its input position is
/// at most this many times its kept neighbours' median misfit. Measured at 2 / 2.5 / 3: over
/// the 20 impulsive pymeshlab inputs, geometric means 0.970 / 0.956 / 0.949 of the outputs
/// before; over 22 generated inputs of 1,000 vertices or more that it changed, 0.906 / 0.898
/// / 0.876, with 4 / 8 / 9 of them worse (a 1.4k-vertex torus with 5% moved 0.237° → 0.276°
/// / 0.309° / 0.310°). The larger factors put back more of the moved vertices whose move
/// was small against the surface's bend: 2, for the fewest worse.
pub const PUT_BACK_FACTOR: f64 = 2.0;
/// Candidates are put back ([`PUT_BACK_SHARE`]) on meshes of this many vertices or more:
/// under it the share is read on too few vertices. Of the 30 inputs under 1,000 vertices it
/// changed (21 generated, 4 pyvista, 5 UV spheres), 18 came out worse (a 360-vertex torus
/// with 30% moved 12.02° → 14.59°, at 3 times the neighbours' median).
pub const PUT_BACK_MIN_VERTICES: usize = COARSE_VERTICES;

/// The candidates of a spiky input put back at their input positions ([`PUT_BACK_SHARE`]):
/// those of `unmoved` not taken for unmoved whose misfit at their input position
/// (`input_misfit`: [`plane_misfit`] with every candidate at its input position and the
/// others where the fit left them) is at most [`PUT_BACK_FACTOR`] times the median of
/// `fitted_misfit` (the misfit of the fitted positions) over their neighbours taken for
/// unmoved. Read against the neighbours, not against all the kept vertices: the filtered
/// normals are least exact at a bend, and the kept vertices there stand off them too. A
/// candidate with no neighbour taken for unmoved stays a candidate. Returns how many were put
/// back; the decisions are all read on `unmoved` as it was given.
pub fn put_back_unmoved(
    topo: &Topology,
    faces: &[[u32; 3]],
    fitted_misfit: &[f64],
    input_misfit: &[f64],
    unmoved: &mut [bool],
) -> usize {
    use rayon::prelude::*;
    let back: Vec<usize> = (0..unmoved.len())
        .into_par_iter()
        .filter(|&v| !unmoved[v] && input_misfit[v].is_finite())
        .filter(|&v| {
            let mut around: Vec<f64> = ring(topo, faces, v)
                .into_iter()
                .map(|w| w as usize)
                .filter(|&w| unmoved[w] && fitted_misfit[w].is_finite())
                .map(|w| fitted_misfit[w])
                .collect();
            !around.is_empty() && input_misfit[v] <= PUT_BACK_FACTOR * median_and_rms(&mut around).0
        })
        .collect();
    for &v in &back {
        unmoved[v] = true;
    }
    back.len()
}

/// What [`missed_spikes`] read.
#[derive(Debug, Clone, PartialEq)]
pub struct MissedSpikes {
    /// The share of the vertices taken for unmoved at which the output's displacement stands
    /// alone ([`spikes`]).
    pub share: f64,
    /// The share of the output's squared displacement over the vertices taken for unmoved
    /// that is at those spikes.
    pub change: f64,
    /// The vertices to keep: those taken for unmoved less the spikes (the output put them
    /// back alone, so they were moved).
    pub unmoved: Vec<bool>,
}

impl MissedSpikes {
    /// Whether the vertices are to be kept ([`MISSED_SPIKE_SHARE`], [`MISSED_SPIKE_SHARE_MAX`],
    /// [`MISSED_CHANGE_MAX`]).
    pub fn keep(&self) -> bool {
        self.share < MISSED_SPIKE_SHARE
            || self.share < MISSED_SPIKE_SHARE_MAX && self.change < MISSED_CHANGE_MAX
    }

    /// Whether the output put back from [`REREAD_SHARE`] to [`MISSED_SPIKE_SHARE_MAX`] of
    /// the vertices taken for unmoved alone: more were moved than the candidates took, but
    /// not so many that the rest cannot be read. Then the vertices are kept (whatever
    /// [`MissedSpikes::keep`] says) and the kept ones read again ([`REREAD_ROUNDS`]).
    pub fn dense(&self) -> bool {
        self.share >= REREAD_SHARE && self.share < MISSED_SPIKE_SHARE_MAX
    }

    /// Whether the output put back under [`PUT_BACK_SHARE`] of the vertices taken for unmoved
    /// alone: the candidates missed few, and those that fit as their kept neighbours do are
    /// put back ([`put_back_unmoved`]).
    pub fn sparse(&self) -> bool {
        self.share < PUT_BACK_SHARE
    }
}

/// The check before a spiky input's unmoved vertices are kept: where the output's signed
/// displacement from the input (`displacement`, [`signed_normal_displacements`]) stands alone
/// at vertices the candidates (`moved`, [`spike_candidates`]) took for unmoved.
pub fn missed_spikes(
    topo: &Topology,
    faces: &[[u32; 3]],
    displacement: &[Option<f64>],
    moved: &[bool],
) -> MissedSpikes {
    let spikes = spikes(topo, faces, &detrended(topo, faces, displacement));
    let n = spikes.iter().flatten().count().max(1);
    let (mut count, mut at_spikes, mut all) = (0usize, 0.0, 0.0);
    let mut unmoved = Vec::with_capacity(moved.len());
    for ((&m, s), d) in moved.iter().zip(&spikes).zip(displacement) {
        let spike = *s == Some(true);
        if !m {
            let d2 = d.map_or(0.0, |d| d * d);
            all += d2;
            if spike {
                count += 1;
                at_spikes += d2;
            }
        }
        unmoved.push(!m && !spike);
    }
    MissedSpikes {
        share: count as f64 / n as f64,
        change: if all > 0.0 { at_spikes / all } else { 0.0 },
        unmoved,
    }
}

/// Where the unmoved vertices keep their input positions ([`impulse_candidates`],
/// [`spike_candidates`]), the moved ones are fitted to them by this many steps of Sun et al.'s
/// update with the filtered normals, the others held. Measured (0 / 5 / 20 steps): bunny with
/// 10% of its vertices moved by σ = 0.5 (shared) 2.870 / 2.257 / 2.257°, igea 2.181 / 1.562 /
/// 1.537°, generated spheres of 9k and 35k faces 0.680 / 0.434 / 0.421° and 0.528 / 0.325 /
/// 0.317° (0.488° with every vertex smoothed), a 12k-face bumpy sphere with 10% moved by a
/// whole edge 4.43 / 2.50 / 2.46°.
pub const REFIT_ITERATIONS: usize = 20;

/// The dense impulse restart's factor on α and r ([`crate::denoise::DenoiseReport::dense_impulse_restart`]):
/// with 30% of the vertices moved by σ = 0.5, bunny gave 6.92° at the default α and r,
/// 6.14° at half of both (oracle 6.11° at a sixth), igea 4.89° → 4.20° (a quarter: 4.46°);
/// α alone at a third made 6.9k–19k-face bumpy spheres 10–35% worse, both at half 2–5%
/// better.
pub const DENSE_IMPULSE_FACTOR: f64 = 0.5;

/// Under impulsive noise on a detailed smooth shape, a vertex whose umbrella offset is over
/// this many times the median is taken for a moved one; the others keep their input
/// positions in the output ([`impulse_candidates`]). Measured on bunny (5% and 10% of the
/// vertices moved, σ = 0.5) and bumpy spheres (5%): factors 3 / 4 / 5 / 6 / 8 gave bunny at
/// 10% 3.33 / 2.95 / 2.83 / 2.93 / 3.49° (5.15° with every vertex moved), at 5% 2.53 / 2.10 /
/// 1.86 / 1.73 / 1.83° (4.37°), a 27.6k-face bumpy sphere 2.12 / 1.74 / 1.56 / 1.60 / 1.86°
/// (3.97°).
pub const IMPULSE_CANDIDATE_FACTOR: f64 = 5.0;

/// The vertices impulsive noise moved, as far as the input tells: an umbrella offset over
/// [`IMPULSE_CANDIDATE_FACTOR`] times their median (or none read). The two-phase scheme of
/// impulse-noise removal in images (Chan, Ho and Nikolova 2005: detect, then restore only
/// what was detected): on a detailed surface the filtered normals and the vertex update move
/// every vertex a little and round the detail, while most vertices were never moved.
pub fn impulse_candidates(offsets: &[Option<f64>], median: f64) -> Vec<bool> {
    offsets
        .iter()
        .map(|o| o.is_none_or(|d| d.abs() > IMPULSE_CANDIDATE_FACTOR * median))
        .collect()
}

/// Two neighbouring faces whose input normals lie within this angle (radians) of each other
/// are two halves of one exact plane, untouched by the noise ([`exactly_unmoved`]). A vertex
/// moved off that plane by a thousandth of an edge tilts its faces by about 10⁻³. The
/// rounding of a file's coordinates tilts exact planes apart too: `../shared/data`'s fandisk
/// (coordinates to 10⁻⁷) proves 2,872 vertices at 10⁻⁵ and 2,522 at 10⁻⁶, of the 5,827 the
/// noise left. Files written with fewer digits read fewer exact planes, or none, and are
/// denoised as before where they read none.
pub const EXACT_PLANE_RAD: f64 = 1e-5;

/// A pair of coplanar neighbours proves its four vertices unmoved only where they stand in
/// general position: each end of the shared edge at least this share of the opposite vertices'
/// distance off the line through them ([`exactly_unmoved`]). Where an end `q` stands on that
/// line, the two faces are the plane through the line and the other end `p`, wherever `p` is:
/// on a regular grid a moved vertex and two neighbours on one grid line through a third make
/// two faces exactly coplanar. Near the line, `p`'s move tilts them apart only by about this
/// share of its tilt. On a generated 6×6 block with 5% of the vertices moved, the bare pair
/// test kept 8 of the 15 moved ones at their noisy positions (0.33° → 2.93°); at a share of
/// 0.01 a 6.9k-face bumpy sphere with 5% moved still proved two moved vertices, an end 0.017
/// off the line (their faces 6.6·10⁻⁶ apart); at 0.1 none on the inputs measured but one of
/// fandisk's, moved by 0.001 of an edge.
pub const EXACT_PLANE_SPAN: f64 = 0.1;

/// A vertex that stands in one exact pair only ([`exactly_unmoved`]) is proved only where the
/// vertices in one pair or more are at least this share of the mesh; in two pairs or more, it
/// is proved always. Two faces that share an edge are coplanar where their dihedral angle is
/// zero, one number, so noise that moves every vertex leaves a pair within
/// [`EXACT_PLANE_RAD`] at a rate of about that angle over the noise's per edge. In
/// `../shared/data` bunny under σ = 0.1 along the normals has 28 vertices in such pairs
/// (0.08%), igea under σ = 0.3 8 and bunny under isotropic σ = 0.2 4; a generated bumpy sphere
/// under σ = 0.1 has 4 (0.12%). Kept, bunny's 4 took it from 6.165° to 6.171°, since every
/// other vertex is then fitted to them. Two pairs at one vertex need two such chances, and
/// none of those inputs has one. Under impulsive noise single pairs are much of the proof:
/// a plane's edge (fandisk's creases) and planes of one quad (a torus of revolution). In two
/// pairs only, fandisk proved 2,390 vertices instead of 2,872 (0.614° → 0.653°) and a
/// 1,280-face torus with 5% moved came out at 0.376° instead of 0.314°. The generated
/// impulsive inputs whose single pairs count read 5–96% (fandisk 44%); those whose planes are
/// few read 0.7% (the CAD airplane) to about 2% (lenses), and keep their vertices in two pairs.
pub const EXACT_SINGLE_SHARE: f64 = 0.05;

/// The vertices the input proves unmoved: those of two neighbouring faces whose input normals
/// agree within [`EXACT_PLANE_RAD`] and whose four vertices stand in general position
/// ([`EXACT_PLANE_SPAN`]). Then any three of them fix the plane and the fourth lies on it,
/// which noise that moves it off the surface by a share σ of an edge leaves to a chance of
/// about 10⁻⁴ / σ. Noise that moves every vertex (Gaussian, isotropic) leaves such pairs
/// only by chance, and a vertex needs two of them unless pairs are common
/// ([`EXACT_SINGLE_SHARE`]); impulsive noise leaves most of a shape of planes exact. This is the
/// detection of the two-phase scheme ([`impulse_candidates`]) where the umbrella offsets
/// cannot tell: on a shape of planes the unmoved vertices' offsets are zero on the planes and
/// large on the creases, so their median says nothing, and on a coarse shape every vertex sits
/// on a crease. Inconsistently oriented neighbours compare as [`crate::operators::jump`] does
/// (one normal turned), and a face without area (zero normal) proves nothing.
pub fn exactly_unmoved(
    topo: &Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    normals: &[V3],
) -> Vec<bool> {
    use crate::operators::{cross, sub};
    // How many exact pairs each vertex stands in.
    let mut pairs = vec![0u8; topo.n_vertices];
    // How far `p` stands off the line through `s` and `t`, over |t − s|.
    let off_line = |p: V3, s: V3, t: V3| {
        let st = sub(t, s);
        norm(cross(sub(p, s), st)) / dot(st, st).max(f64::MIN_POSITIVE)
    };
    let unit = |n: V3| (dot(n, n) - 1.0).abs() < 1e-6;
    // One edge at a time, with no per-edge buffer: on a 4M-face mesh a buffer of the jumps
    // alone would hold 144 MB.
    for e in &topo.jump_edges {
        let [f, g] = e.faces.map(|f| f as usize);
        if e.nonmanifold || !unit(normals[f]) || !unit(normals[g]) {
            continue;
        }
        // The jump of [`crate::operators::jump`]: the second normal turned where the two
        // faces wind opposite ways.
        let jump: V3 = std::array::from_fn(|k| normals[f][k] - e.sign * normals[g][k]);
        if norm(jump) >= EXACT_PLANE_RAD {
            continue;
        }
        let [p, q] = topo.edges[e.edge as usize].map(|v| v as usize);
        let opposite =
            |face: &[u32; 3]| face.iter().map(|&v| v as usize).find(|&v| v != p && v != q);
        let (Some(s), Some(t)) = (opposite(&faces[f]), opposite(&faces[g])) else {
            continue;
        };
        let x = |v: usize| positions[v];
        if off_line(x(p), x(s), x(t)) >= EXACT_PLANE_SPAN
            && off_line(x(q), x(s), x(t)) >= EXACT_PLANE_SPAN
        {
            for v in [p, q, s, t] {
                pairs[v] = pairs[v].saturating_add(1);
            }
        }
    }
    // A vertex in one pair only is taken where such vertices are too many to be chance
    // ([`EXACT_SINGLE_SHARE`]); in two or more, always.
    let in_pairs = pairs.iter().filter(|&&k| k >= 1).count();
    let need = if in_pairs as f64 >= EXACT_SINGLE_SHARE * pairs.len() as f64 {
        1
    } else {
        2
    };
    pairs.into_iter().map(|k| k >= need).collect()
}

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

/// What the default rule reads from the input besides `x` (see [`Estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeClass {
    /// Length-weighted mean jump ν of the noisy normals.
    pub mean_jump: f64,
    /// Impulsive noise (few large jumps).
    pub impulsive: bool,
    /// 0 smooth, 1 piecewise-flat (CAD-like).
    pub flatness: f64,
    /// 0 detailed, 1 free of detail at the noise's scale (a sphere).
    pub plainness: f64,
    /// [`height_noise`]: median and root mean square.
    pub height_noise: (f64, f64),
    /// [`normal_spread`].
    pub normal_spread: f64,
    /// Mean length h̄ of the jump edges (normalised frame).
    pub mean_edge_length: f64,
    /// [`Estimate::curvature_jump`] ([`PLAIN_CURVATURE_REF`] where not measured: flat shapes).
    pub curvature_jump: f64,
}

fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// 0 at `x ≤ lo`, 1 at `x ≥ hi`, [`smoothstep`] between: the blend of every reading's two
/// thresholds.
fn ramp(x: f64, lo: f64, hi: f64) -> f64 {
    smoothstep((x - lo) / (hi - lo))
}

/// [`normal_spread`] below this is fully piecewise-flat, above [`SPREAD_SMOOTH`] fully smooth
/// (measured: fandisk 0.15–0.19, generated part 0.055–0.078, bunny and igea 0.69–0.74,
/// spheres 0.75–0.89).
const SPREAD_FLAT: f64 = 0.3;
const SPREAD_SMOOTH: f64 = 0.5;
/// [`erosion`] below this is fully plain, above [`EROSION_DETAIL`] fully detailed (measured:
/// spheres 0.26–0.55, bunny 1.05–1.58, igea 0.70–1.26, generated part 0.98–1.21).
pub const EROSION_PLAIN: f64 = 0.58;
pub const EROSION_DETAIL: f64 = 0.66;

/// Piecewise-flatness from [`normal_spread`].
pub fn flatness(spread: f64) -> f64 {
    1.0 - ramp(spread, SPREAD_FLAT, SPREAD_SMOOTH)
}

/// Plainness from [`erosion`].
pub fn plainness(erosion: f64) -> f64 {
    1.0 - ramp(erosion, EROSION_PLAIN, EROSION_DETAIL)
}

/// α for a surface free of detail: heavy smoothing. The oracle's error valley on spheres runs
/// along r/α (α 2.5–14 at the same error), so α is fixed and r carries the scale ([`plain_r`]).
pub const ALPHA_PLAIN: f64 = 10.0;
/// r/α of a plain surface whose [`Estimate::curvature_jump`] is [`PLAIN_CURVATURE_REF`], and the
/// exponent of its fall with that jump. On generated spheres the oracle's r/α was 0.0075–0.011
/// at 3.9k faces, 0.011–0.018 at 9k, 0.021 at 19k and 0.042–0.050 at 35k–38k faces (Gaussian
/// and impulsive noise, σ = 0.05 to 0.3): a finer mesh of the same plain surface is smoothed
/// over more rings, and on a sphere the jump between neighbouring normals is proportional to
/// the edge length (the fit is the same in either). What sets the limit is the curvature per
/// edge, not the edge length: a torus of 11k faces (tube radius 0.4, jump 0.105) turns into
/// facets above r/α ≈ 0.0095 (MSAE 0.44° below, 3.8–20° above), a sphere of the same
/// resolution is best at 0.015. (A fixed r = 0.3, fitted at 9k and 35k faces, gave a
/// 3.9k-face sphere 1.2–2.7× its oracle's error, the torus 15–22×.)
pub const PLAIN_R_PER_ALPHA: f64 = 0.045;
pub const PLAIN_CURVATURE_REF: f64 = 0.023;
pub const PLAIN_CURVATURE_EXPONENT: f64 = 1.46;

/// r for a plain surface of [`Estimate::curvature_jump`] `c`:
/// `ALPHA_PLAIN · PLAIN_R_PER_ALPHA · (c / PLAIN_CURVATURE_REF)^−PLAIN_CURVATURE_EXPONENT`, r/α
/// clamped to [0.002, 0.2] (measured up to 100k-face spheres, c = 0.015, r/α 0.086).
pub fn plain_r(curvature_jump: f64) -> f64 {
    let c = curvature_jump.max(1e-9) / PLAIN_CURVATURE_REF;
    ALPHA_PLAIN * (PLAIN_R_PER_ALPHA * c.powf(-PLAIN_CURVATURE_EXPONENT)).clamp(0.002, 0.2)
}

/// The CAD branch's α constants: `α = C · (spread / SPREAD_REF)^0.6 / (√h̄ · σ_h)`, σ_h the
/// [`height_noise`] (median for Gaussian noise, root mean square for impulsive noise). Fitted
/// with the default two passes on fandisk (7 inputs) and the generated part at 9k and 35k
/// faces (6 inputs): fandisk's oracle took 1.2× the α of the part's for the same `√h̄ σ_h`,
/// its normals spreading more (0.15–0.19 against 0.06–0.08). (With one pass the exponent was
/// 0.4 and the constants 3.4 and 4.0.)
pub const CAD_ALPHA_GAUSSIAN: f64 = 3.67;
pub const CAD_ALPHA_IMPULSIVE: f64 = 4.32;
pub const SPREAD_REF: f64 = 0.11;
pub const SPREAD_EXPONENT: f64 = 0.6;
/// The CAD branch's r: `CAD_R_SCALE / ν²` clamped to [`CAD_R_MIN`], [`CAD_R_MAX`]. With two
/// passes the oracle's r on the part was 0.85–1.43 (0.6, the one-pass floor, cost it up to
/// 12%), on fandisk 2.8–3.4 at σ = 0.1 and 0.25–1.2 above.
pub const CAD_R_SCALE: f64 = 0.12;
pub const CAD_R_MIN: f64 = 1.0;
pub const CAD_R_MAX: f64 = 2.0;
/// The CAD branch's r for impulsive noise (whose few large jumps make ν small, so the clamp
/// above would always give 1.0). At r = 1 fandisk's run stops by the ε test at iteration
/// 20–25, before the weights are held, and the result jumped by up to 6.6% with 5% changes
/// of α or r; at 0.7 it runs past iteration 40 and moves by under 2.5% (MSAE 1.56–1.60°
/// against 1.50–1.60°); the part's oracle r was 0.71–0.84.
pub const CAD_R_IMPULSIVE: f64 = 0.7;

/// The default rule (see README "Parameters" for the measurements behind each constant):
/// - organic shapes (flatness 0): α = max(eq. 16, 1.5 x) for Gaussian noise (the oracle's
///   α / x was 1.5–2.1 on bunny and igea; eq. 16 gives 0.8–1.2 x below x = 350), 0.7 x for
///   impulsive noise; r = 0.05 below x = 350, the x ≥ 350 branch of eq. (17) from x = 500, a
///   linear blend between (always 0.05 for impulsive noise): the oracle's r was 0.04–0.11 on
///   bunny;
/// - piecewise-flat shapes (flatness 1): α from the height noise and the mean edge length
///   ([`CAD_ALPHA_GAUSSIAN`]): x reads the normal jumps, which isotropic noise inflates by its
///   tangential part, so at the same σ it gave fandisk a 1.5× larger x than noise along the
///   normals, where the oracle's α was nearly the same; r = [`CAD_R_SCALE`] `/ ν²` in
///   [[`CAD_R_MIN`], [`CAD_R_MAX`]] for Gaussian noise, [`CAD_R_IMPULSIVE`] for impulsive noise. Large r keeps creases and makes staircases on smooth
///   surfaces (Sec. 5.1), which is why it must depend on the shape;
/// - in between, log α and r are blended by [`ShapeClass::flatness`];
/// - on smooth shapes free of detail ([`ShapeClass::plainness`]) α and r move (in log scale)
///   towards [`ALPHA_PLAIN`], [`plain_r`]: with nothing to keep, the oracle smooths hard.
pub fn default_parameters(x: f64, shape: ShapeClass) -> (f64, f64) {
    let x = if x.is_finite() { x } else { 1e6 };
    let flat = shape.flatness.clamp(0.0, 1.0);
    let nu = shape.mean_jump.max(1e-3);
    let geometry_factor = (shape.normal_spread.max(1e-3) / SPREAD_REF).powf(SPREAD_EXPONENT)
        / shape.mean_edge_length.max(1e-9).sqrt();
    let (median, rms) = shape.height_noise;
    let (organic, cad) = if shape.impulsive {
        (
            0.7 * x,
            CAD_ALPHA_IMPULSIVE * geometry_factor / rms.max(1e-6),
        )
    } else {
        (
            alpha_fitted(x).max(1.5 * x),
            CAD_ALPHA_GAUSSIAN * geometry_factor / median.max(1e-6),
        )
    };
    let alpha = (organic.ln() * (1.0 - flat) + cad.ln() * flat)
        .exp()
        .max(1.0);
    let r_cad = if shape.impulsive {
        CAD_R_IMPULSIVE
    } else {
        (CAD_R_SCALE / (nu * nu)).clamp(CAD_R_MIN, CAD_R_MAX)
    };
    let r_smooth = if shape.impulsive {
        R_SMOOTH_LOW
    } else {
        let w = ((x - X_FIT_MIN) / 150.0).clamp(0.0, 1.0);
        R_SMOOTH_LOW
            + (r_eq17_upper(x.clamp(X_FIT_MIN, X_FIT_MAX)).max(R_SMOOTH_LOW) - R_SMOOTH_LOW) * w
    };
    let r = r_smooth + (r_cad - r_smooth) * flat;
    // Plain shapes only where they are not piecewise-flat (a cube has no detail either, but
    // its creases must be kept).
    let p = shape.plainness.clamp(0.0, 1.0) * (1.0 - flat);
    let mix = |a: f64, b: f64| (a.ln() * (1.0 - p) + b.ln() * p).exp();
    (
        mix(alpha, ALPHA_PLAIN),
        mix(r, plain_r(shape.curvature_jump)),
    )
}

/// r on smooth shapes below the fitted range of eq. (17), and for impulsive noise.
const R_SMOOTH_LOW: f64 = 0.05;
/// The impulse restart's factor on r: where the unmoved vertices will be kept at their input
/// positions ([`impulse_candidates`]), the first pass is run again at this times its r. The
/// oracle's r was 0.04–0.11 on bunny with every vertex moved; with the unmoved ones kept, igea
/// (10% moved, σ = 0.5) gave 2.442 / 2.224 / 2.171 / 2.154° at r = 0.05 / 0.07 / 0.084 / 0.1
/// (oracle 2.137° at α 909, r 0.084) and bunny 2.846 / 2.834 / 2.857 / 2.902°. (Raising r
/// from the start instead cut a coarse torus, 1.3k faces with 5% of its vertices moved, into
/// facets: 2.61° → 4.69° against an input at 4.21°; the restart runs only where the first
/// output reads detailed.) That was 1.6; with the spikes' candidates and the moved vertices
/// fitted to the kept ones, factors 1.6 / 2 / 2.5 / 3 gave igea 1.217 / 1.150 / 1.122 /
/// 1.116° (its oracle 1.072° at α 643, r 0.067, where the default's α is 1081) and bunny
/// 1.709 / 1.713 / 1.734 / 1.779° (oracle 1.709° at the default's α and r at 1.6).
pub const IMPULSE_R_FACTOR: f64 = 2.5;

/// The noisy normals' statistics [`estimate`] reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputStatistics {
    pub n_vertices: usize,
    pub n_edges: usize,
    /// Vectorial TV of the noisy normals (eq. 6).
    pub tv_energy: f64,
    /// Σ of the jump edges' lengths.
    pub total_length: f64,
    /// Number of jump edges (interior edges with two faces).
    pub n_jump_edges: usize,
    /// [`normal_spread`] of the averaged normals.
    pub normal_spread: f64,
    /// [`facing`] of the input's faces.
    pub facing: f64,
    pub erosion: Option<f64>,
    pub geometric_erosion: Option<f64>,
    pub curvature_jump: Option<f64>,
    /// [`height_noise`] of the input: median and root mean square.
    pub height_noise: (f64, f64),
    /// [`height_noise_and_tail`]'s tail ratio of the input.
    pub height_tail: f64,
    /// [`offset_kurtosis`] of the input's umbrella offsets.
    pub offset_kurtosis: f64,
    /// [`offset_coherence`] of the input's umbrella offsets.
    pub offset_coherence: f64,
    /// [`spike_count_and_share`] of the input's umbrella offsets.
    pub spike_count: usize,
    pub spike_share: f64,
    /// [`fitted_height_noise`] of the input.
    pub fitted_height_noise: Option<(f64, f64)>,
    /// [`detrended_height_noise`] of the input.
    pub detrended_height_noise: Option<(f64, f64)>,
}

/// Estimates α and r from the noisy normals' statistics.
pub fn estimate(stats: InputStatistics, jump_magnitudes: &mut [f64]) -> Estimate {
    let (median_jump, tail_fraction) = jump_statistics(jump_magnitudes);
    let x = if stats.tv_energy > 0.0 {
        stats.n_edges as f64 / stats.tv_energy
    } else {
        f64::INFINITY
    };
    let mean_jump = if stats.total_length > 0.0 {
        stats.tv_energy / stats.total_length
    } else {
        0.0
    };
    let jump_ratio = if median_jump > 0.0 {
        mean_jump / median_jump
    } else if mean_jump > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    let height_noise = curvature_free_height_noise(stats.height_noise, stats.fitted_height_noise);
    let (height_median, height_rms) = height_noise;
    let height_ratio = if height_median > 0.0 {
        height_rms / height_median
    } else {
        0.0
    };
    let flatness = surface_flatness(stats.normal_spread, stats.facing);
    let impulsive = jump_ratio > IMPULSIVE_RATIO
        || height_ratio > IMPULSIVE_HEIGHT_RATIO && jump_ratio > IMPULSIVE_RATIO_WITH_HEIGHT
        || flatness >= 0.5
            && stats.n_vertices >= IMPULSIVE_TAIL_MIN_VERTICES
            && stats.height_tail > IMPULSIVE_TAIL_RATIO;
    let spiky_by_share =
        stats.spike_share > spiky_share(stats.n_vertices) && stats.spike_count >= SPIKY_MIN_COUNT;
    let spiky_by_kurtosis =
        !spiky_by_share && !impulsive && flatness < 0.5 && stats.offset_kurtosis > SPIKY_KURTOSIS;
    let spiky = spiky_by_share || spiky_by_kurtosis;
    // Under Gaussian noise α reads the detrended offsets too: where the surface turns faster
    // than a quadric over the two-ring follows, they still read the noise. (Not under impulsive
    // noise, whose median vertex did not move: there the ring median takes the bend and the
    // noise alike.)
    let alpha_height_noise = if impulsive || spiky {
        height_noise
    } else {
        curvature_free_height_noise(
            stats.height_noise,
            bend_free_reading(stats.fitted_height_noise, stats.detrended_height_noise),
        )
    };
    let shape = ShapeClass {
        mean_jump,
        impulsive,
        flatness,
        plainness: stats
            .erosion
            .map_or(0.0, plainness)
            .max(stats.geometric_erosion.map_or(0.0, geometric_plainness)),
        height_noise: alpha_height_noise,
        normal_spread: stats.normal_spread,
        mean_edge_length: if stats.n_jump_edges > 0 {
            stats.total_length / stats.n_jump_edges as f64
        } else {
            0.0
        },
        curvature_jump: stats.curvature_jump.unwrap_or(PLAIN_CURVATURE_REF),
    };
    let (alpha, r) = default_parameters(x, shape);
    Estimate {
        x,
        tv_energy: stats.tv_energy,
        n_edges: stats.n_edges,
        mean_jump,
        median_jump,
        tail_fraction,
        normal_spread: stats.normal_spread,
        facing: stats.facing,
        erosion: stats.erosion,
        geometric_erosion: stats.geometric_erosion,
        curvature_jump: stats.curvature_jump,
        flatness: shape.flatness,
        plainness: shape.plainness,
        height_noise,
        alpha_height_noise,
        umbrella_height_noise: stats.height_noise,
        fitted_height_noise: stats.fitted_height_noise,
        detrended_height_noise: stats.detrended_height_noise,
        height_tail: stats.height_tail,
        offset_kurtosis: stats.offset_kurtosis,
        offset_coherence: stats.offset_coherence,
        spike_share: stats.spike_share,
        spiky,
        spiky_by_kurtosis,
        impulsive,
        mean_edge_length: shape.mean_edge_length,
        alpha,
        r,
    }
}

/// A robust noise level from the vertex positions: the median over vertices of
/// `|(c̄_v − p_v) · n_v| / h̄_v`, with `c̄_v` the mean of the vertex's neighbours (over its
/// incident faces), `n_v` the area-weighted mean of the averaged face normals `smoothed` around
/// it and `h̄_v` its mean edge length. It reads only the displacement along the surface normal,
/// so tangential noise (which inflates the normal jumps ν without changing the surface much)
/// does not count, and the median ignores the few vertices on creases. On fandisk, Gaussian
/// noise along normals or isotropic, σ = 0.1 to 0.3, the oracle's α times `√h̄ ×` this level
/// was 4.05–4.35 (the same product with ν instead ranged over 10.4–17.4). Returns the median
/// and the root mean square (the latter for impulsive noise, where the median vertex did not
/// move).
pub fn height_noise(
    topo: &crate::topology::Topology,
    positions: &[V3],
    faces: &[[u32; 3]],
    areas: &[f64],
    smoothed: &[V3],
) -> (f64, f64) {
    height_noise_and_tail(&umbrella_offsets(topo, positions, faces, areas, smoothed)).0
}

/// Each vertex's signed umbrella offset `(c̄_v − p_v) · n_v / h̄_v` ([`height_noise`] reads
/// its magnitude; [`spikes`] its sign too), `None` where the vertex has no star to read
/// (no faces, a zero normal sum or zero-length edges).
pub fn umbrella_offsets(
    topo: &crate::topology::Topology,
    positions: &[V3],
    faces: &[[u32; 3]],
    areas: &[f64],
    smoothed: &[V3],
) -> Vec<Option<f64>> {
    use rayon::prelude::*;
    (0..topo.n_vertices)
        .into_par_iter()
        .map(|v| {
            let star = VertexStar::new(topo, positions, faces, areas, smoothed, v)?;
            let p = positions[v];
            let mut c = [0.0; 3];
            for &f in topo.faces_of_vertex(v) {
                for &w in &faces[f as usize] {
                    if w as usize != v {
                        let q = positions[w as usize];
                        for k in 0..3 {
                            c[k] += q[k];
                        }
                    }
                }
            }
            let count = star.neighbours as f64;
            let d = [
                c[0] / count - p[0],
                c[1] / count - p[1],
                c[2] / count - p[2],
            ];
            Some(crate::operators::dot(d, star.normal) / star.normal_length / star.edge())
        })
        .collect()
}

/// [`height_noise`] of offsets already read ([`umbrella_offsets`]) and, from the same
/// offsets, their [`HEIGHT_TAIL_QUANTILE`] over their median (the impulsive test's
/// [`IMPULSIVE_TAIL_RATIO`]; 0 where the median is 0).
pub fn height_noise_and_tail(offsets: &[Option<f64>]) -> ((f64, f64), f64) {
    let mut ratios: Vec<f64> = offsets.iter().flatten().map(|o| o.abs()).collect();
    // The root mean square first, summed in the offsets' own order.
    let (median, rms) = median_and_rms(&mut ratios);
    let tail = if ratios.is_empty() {
        0.0
    } else {
        let k = ((ratios.len() - 1) as f64 * HEIGHT_TAIL_QUANTILE).round() as usize;
        let (_, q, _) = ratios.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
        *q
    };
    let ratio = if median > 0.0 { tail / median } else { 0.0 };
    ((median, rms), ratio)
}

/// The kurtosis of the signed umbrella offsets ([`umbrella_offsets`]): their fourth central
/// moment over their variance squared (3 for Gaussian offsets; 0 where they do not vary).
/// A few impulses among many unmoved vertices make a heavy tail that the median and the root
/// mean square of [`height_noise`] hardly see where the surface's own detail is at the
/// impulses' scale ([`SPIKY_KURTOSIS`]).
pub fn offset_kurtosis(offsets: &[Option<f64>]) -> f64 {
    let (count, sum) = offsets
        .iter()
        .flatten()
        .fold((0usize, 0.0), |(c, s), v| (c + 1, s + v));
    if count < 2 {
        return 0.0;
    }
    let n = count as f64;
    let mean = sum / n;
    let (m2, m4) = offsets.iter().flatten().fold((0.0, 0.0), |(a, b), v| {
        let d = (v - mean) * (v - mean);
        (a + d, b + d * d)
    });
    let (m2, m4) = (m2 / n, m4 / n);
    if m2 > 0.0 {
        m4 / (m2 * m2)
    } else {
        0.0
    }
}

/// How alike the umbrella offsets ([`umbrella_offsets`]) of neighbouring vertices are: their
/// correlation over the mesh's `edges`, each edge read both ways (edges with an end that has
/// no offset are left out). Noise drawn at every vertex apart makes neighbours disagree: an
/// offset is the vertex's own noise less the mean of its neighbours', so two neighbours of
/// valence six share −1/6 of each one's noise and 1/36 of their two common neighbours', a
/// correlation of −0.24. The surface's own shape (its curvature, its detail, its creases)
/// changes little from one vertex to the next and makes them agree. A sphere under Gaussian
/// noise reads −0.23 to −0.24, every input under the issue's noise at most 0.28, the clean
/// meshes at hand 0.31–0.88 ([`CLEAN_COHERENCE`]). 0 where fewer than two edges are read or
/// the offsets do not vary.
pub fn offset_coherence(edges: &[[u32; 2]], offsets: &[Option<f64>]) -> f64 {
    let pairs = || {
        edges.iter().filter_map(|&[a, b]| {
            let oa = (*offsets.get(a as usize)?)?;
            let ob = (*offsets.get(b as usize)?)?;
            Some((oa, ob))
        })
    };
    let (count, sum) = pairs().fold((0usize, 0.0), |(c, s), (a, b)| (c + 1, s + a + b));
    if count < 2 {
        return 0.0;
    }
    let mean = sum / (2 * count) as f64;
    let (cross, squares) = pairs().fold((0.0, 0.0), |(c, q), (a, b)| {
        let (a, b) = (a - mean, b - mean);
        (c + a * b, q + 0.5 * (a * a + b * b))
    });
    if squares > 0.0 {
        cross / squares
    } else {
        0.0
    }
}

/// An input whose [`offset_coherence`] is over this reads clean: its offsets are the
/// surface's own shape, not noise, and the default leaves it as it is
/// ([`crate::denoise::DenoiseOptions::leave_clean`]). Measured on every input of the sets
/// (README, "Nearly clean inputs"): under the issue's noise (σ = 0.1–0.3 and impulsive noise,
/// 525 inputs) at most 0.28 (a coarse ant with 5% moved); the 12 clean meshes at hand 0.31–0.88.
pub const CLEAN_COHERENCE: f64 = 0.3;

/// An input with no planes to flatten, its faces all meeting at creases
/// ([`crate::denoise::has_planes_to_flatten`] false), reads clean from this
/// [`offset_coherence`] up, not [`CLEAN_COHERENCE`]: every edge of such a mesh is a jump, and
/// the filter there has nothing to flatten, only the shape to wear down. Measured on the 525
/// inputs under the issue's noise: 264 have no planes to flatten, nearly all under heavy
/// noise, whose crease bands cover every face (the generated shapes under 130 vertices, the
/// coarse ant). Of the 216 of them evaluated, 11 read over 0.05 and the filter made 8 of them
/// worse than their input (the 486-vertex ant with 5% moved 4.32° → 24.61°, a 28-vertex scan
/// with 5% moved 1.62° → 5.75°), the other 3 better by 5–10%. Under the bound they read 0.08
/// at most, and the rest under 0.04; over it 0.14 at least. A noisy coarse torus can read over
/// it too: there the filter's output agrees far more ([`CLEAN_AGREEMENT_GAIN`]), and stays.
pub const CLEAN_COHERENCE_CREASED: f64 = 0.1;

/// How much of an input's disagreement, `1 −` its [`offset_coherence`] `before`, an output
/// that reads `after` took away: `(after − before) / (1 − before)`, 0 where there was none.
pub fn agreement_gain(before: f64, after: f64) -> f64 {
    if before < 1.0 {
        (after - before) / (1.0 - before)
    } else {
        0.0
    }
}

/// An input that reads clean is left as it is only where the filter's output takes away under
/// this share of its disagreement ([`agreement_gain`], [`crate::denoise::run`]). Noise is what
/// makes neighbours disagree, so where the filter took it away, its output's offsets agree
/// far more than the input's; where it took the surface's own shape, about as much. Measured
/// on the 60 inputs of the sets that read clean (the clean meshes at hand, as they are and
/// under σ = 0.02 / 0.05, the few impulses, the coarse ant and scan and torus of the
/// generated set, 54 grid tori made by hand; README "Nearly clean inputs"): of the 52 under
/// 0.3 the filter made 39 worse (the 12 clean ones among them, the ant with 5% moved 4.3° →
/// 24.6° at 0.08) and 13 better by at most 24% (a 36-vertex torus under σ = 0.2, at 0.22); it
/// made all 8 over it better, by 12–69% (bunny with 1% moved at 0.34, 0.737° → 0.648°; a
/// 144-vertex torus under σ = 0.1 at 0.81, 14.8° → 4.8°).
pub const CLEAN_AGREEMENT_GAIN: f64 = 0.3;

/// Sparse impulsive noise on a smooth shape with detail at the impulses' scale: an input that
/// reads neither impulsive nor spiky by its spike share reads [`Estimate::spiky`] where its
/// [`offset_kurtosis`] is over this, on a smooth shape (flatness under ½), and its unmoved
/// vertices may be kept. Measured on the inputs made from smooth shapes (those of
/// `../shared/data` and the generated, bumpy, pyvista, UV and outside sets: 250): under
/// Gaussian noise (156, σ = 0.05 to 0.3, along the normals and isotropic) 2.9–4.43; under
/// impulsive noise with 5–10% moved 5.74 and up (49), with 20–30% moved 3.95 and up. The
/// threshold sits near the gap's geometric middle. Of the impulsive inputs only two read
/// neither impulsive nor spiky before, and read spiky now: a 457-vertex scan with 5% moved
/// (5.74; 11.24° → 2.29°, its input 3.40°) and an 866-vertex bumpy sphere with 5% moved
/// (7.96; 11.12° → 2.04°, from 3.86°): their detail at the edges' scale hid the impulses from
/// the spike share and the height readings. CAD shapes are left out: their creases make a
/// tail of their own (Gaussian noise on them read up to 8.3). Below σ = 0.05 the surface's own
/// detail makes the tail (σ = 0.02 on igea, the bunnies, bone and the cow: 5.38–9.89), and
/// those inputs read spiky too: the clean and σ = 0.02 cow and bunnies came out better, bone,
/// igea and a bunny under σ = 0.02 2–6% worse than their input (README, "Nearly clean inputs").
pub const SPIKY_KURTOSIS: f64 = 5.0;

/// A spike is a vertex whose detrended offset is over this many times every neighbour's
/// ([`spikes`]).
pub const SPIKE_ISOLATION: f64 = 3.0;

/// The distinct vertices that share a face with `v`.
pub(crate) fn ring(topo: &Topology, faces: &[[u32; 3]], v: usize) -> Vec<u32> {
    let mut r: Vec<u32> = topo
        .faces_of_vertex(v)
        .iter()
        .flat_map(|&f| faces[f as usize])
        .filter(|&w| w as usize != v)
        .collect();
    r.sort_unstable();
    r.dedup();
    r
}

/// A per-vertex field less the median of its ring's values, in magnitude (`None` where the
/// vertex has no value or no neighbour with one). On the signed umbrella offsets this takes
/// away the surface's own bend and any detail wider than a ring, and leaves what one vertex
/// does alone.
pub fn detrended(topo: &Topology, faces: &[[u32; 3]], values: &[Option<f64>]) -> Vec<Option<f64>> {
    use rayon::prelude::*;
    (0..values.len())
        .into_par_iter()
        .map(|v| {
            let o = values[v]?;
            let mut around: Vec<f64> = ring(topo, faces, v)
                .iter()
                .filter_map(|&w| values[w as usize])
                .collect();
            if around.is_empty() {
                return None;
            }
            let mid = around.len() / 2;
            let (_, m, _) = around.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
            Some((o - *m).abs())
        })
        .collect()
}

/// The median of the values read (0 where none are).
fn median_of(values: &[Option<f64>]) -> f64 {
    median_and_rms(&mut values.iter().flatten().copied().collect::<Vec<f64>>()).0
}

/// Where a field stands alone, read from its [`detrended`] values `residual`: over
/// [`SPIKE_ISOLATION`] times every neighbour's and times the median over all vertices
/// (`Some(true)`; `None` where the vertex has no detrended value).
///
/// On the input's signed umbrella offsets ([`umbrella_offsets`]) this tells impulsive noise:
/// it moves single vertices and leaves their neighbours, so the moved vertex stands out about
/// seven times its ring, while under Gaussian noise every vertex moves and the neighbours'
/// offsets share each other's. So Gaussian noise gives few spikes and impulsive noise many,
/// whatever the surface's shape (the distribution tests of `IMPULSIVE_HEIGHT_RATIO` and
/// [`IMPULSIVE_TAIL_RATIO`] read the shape's bend and detail with the noise); see
/// [`IMPULSIVE_SPIKE_SHARE`]. On an output's displacement from the input it tells the single
/// vertices the output put back (see [`MISSED_SPIKE_SHARE`]).
pub fn spikes(topo: &Topology, faces: &[[u32; 3]], residual: &[Option<f64>]) -> Vec<Option<bool>> {
    use rayon::prelude::*;
    let median = median_of(residual);
    (0..residual.len())
        .into_par_iter()
        .map(|v| {
            residual[v].map(|a| {
                a > SPIKE_ISOLATION * median
                    && ring(topo, faces, v)
                        .iter()
                        .all(|&w| residual[w as usize].is_none_or(|b| a > SPIKE_ISOLATION * b))
            })
        })
        .collect()
}

/// The number of [`spikes`] and their share of the vertices read.
pub fn spike_count_and_share(spikes: &[Option<bool>]) -> (usize, f64) {
    let n = spikes.iter().flatten().count();
    let count = spikes.iter().filter(|s| **s == Some(true)).count();
    (count, if n > 0 { count as f64 / n as f64 } else { 0.0 })
}

/// The vertices impulsive noise moved on a shape read as [`Estimate::spiky`]: a
/// [`detrended`] umbrella offset over [`IMPULSE_CANDIDATE_FACTOR`] times the median (or none
/// read). Detrended, the offsets of a bumpy surface's unmoved vertices no longer carry the
/// bumps, so fewer of them are taken for moved ones than by [`impulse_candidates`] (on
/// generated bumpy spheres with 20% of the vertices moved: 4.7–5.2° kept against 6.5–6.8°).
pub fn spike_candidates(residual: &[Option<f64>]) -> Vec<bool> {
    let median = median_of(residual);
    residual
        .iter()
        .map(|r| r.is_none_or(|d| d > IMPULSE_CANDIDATE_FACTOR * median))
        .collect()
}

/// What [`height_noise`] and [`fitted_height_noise`] read around one vertex: the area-weighted
/// sum of the averaged face normals over its faces, its length, and the summed lengths and
/// count of the edges to the faces' other vertices (two per face).
struct VertexStar {
    normal: V3,
    normal_length: f64,
    edge_sum: f64,
    neighbours: usize,
}

impl VertexStar {
    /// `None` for a vertex with no faces, a zero normal sum or zero-length edges.
    fn new(
        topo: &Topology,
        positions: &[V3],
        faces: &[[u32; 3]],
        areas: &[f64],
        smoothed: &[V3],
        v: usize,
    ) -> Option<Self> {
        let p = positions[v];
        let (mut normal, mut edge_sum, mut neighbours) = ([0.0; 3], 0.0, 0usize);
        for &f in topo.faces_of_vertex(v) {
            let f = f as usize;
            for k in 0..3 {
                normal[k] += areas[f] * smoothed[f][k];
            }
            for &w in &faces[f] {
                if w as usize != v {
                    edge_sum += norm(crate::operators::sub(positions[w as usize], p));
                    neighbours += 1;
                }
            }
        }
        let normal_length = norm(normal);
        let positive = |x: f64| x.partial_cmp(&0.0) == Some(std::cmp::Ordering::Greater);
        (neighbours > 0 && positive(normal_length) && positive(edge_sum)).then_some(Self {
            normal,
            normal_length,
            edge_sum,
            neighbours,
        })
    }

    /// The mean edge length `h̄_v`.
    fn edge(&self) -> f64 {
        self.edge_sum / self.neighbours as f64
    }
}

/// The median and the root mean square of `values`; zeros for none.
fn median_and_rms(values: &mut [f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let rms = (values.iter().map(|r| r * r).sum::<f64>() / values.len() as f64).sqrt();
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    (*m, rms)
}

/// Where the [`fitted_height_noise`]'s median is below this share of the umbrella's
/// ([`height_noise`]), the umbrella offset has read the surface's bend, and the rule moves
/// to the fitted reading, fully at [`BEND_SHARE_FULL`]. On the 21 inputs of
/// `../shared/data` and 121 generated ones of 3,840 faces or more the share was 0.90–1.58
/// (bunny at σ = 0.1, where its curvature adds 8%: 0.92; the fit reads creases as noise, so
/// it is above 1 on CAD parts); on spheres of 108–432 faces under Gaussian noise of σ = 0.1
/// it was 0.39–0.55, on cylinders of 64–360 faces 0.50–0.80.
pub const BEND_SHARE_NONE: f64 = 0.85;
pub const BEND_SHARE_FULL: f64 = 0.65;

/// The height noise the rule reads (median, root mean square): the umbrella offset's
/// ([`height_noise`]), moved towards the quadric fit's ([`fitted_height_noise`]) where the
/// latter's median is below [`BEND_SHARE_NONE`] of the former's (a coarse curved surface,
/// whose bend per edge the umbrella offset reads as noise). Both share its scale, so on fine
/// meshes, where they agree, nothing changes.
pub fn curvature_free_height_noise(umbrella: (f64, f64), fitted: Option<(f64, f64)>) -> (f64, f64) {
    let Some(fitted) = fitted else {
        return umbrella;
    };
    if umbrella.0.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return umbrella;
    }
    let w = 1.0 - ramp(fitted.0 / umbrella.0, BEND_SHARE_FULL, BEND_SHARE_NONE);
    (
        umbrella.0 * (1.0 - w) + fitted.0 * w,
        umbrella.1 * (1.0 - w) + fitted.1 * w,
    )
}

/// The [`detrended`] umbrella offsets' median and root mean square over those of the umbrella
/// offsets themselves under Gaussian noise on a fine surface, where the ring median takes away
/// nothing of the shape: the scales [`detrended_height_noise`] divides by, so that it reads
/// the umbrella offset's level where the two agree.
pub const DETRENDED_SCALE_MEDIAN: f64 = 1.3;
pub const DETRENDED_SCALE_RMS: f64 = 1.3;

/// A noise level from the [`detrended`] umbrella offsets `residual` (each vertex's offset less
/// its ring's median), scaled to the umbrella offset's ([`DETRENDED_SCALE_MEDIAN`],
/// [`DETRENDED_SCALE_RMS`]): median and root mean square, `None` where no vertex was read.
/// The ring median carries the bend, so this reads the noise where the surface turns by much
/// per edge and varies too fast for a quadric over the two-ring ([`fitted_height_noise`]):
/// a torus whose tube has six edges around.
pub fn detrended_height_noise(residual: &[Option<f64>]) -> Option<(f64, f64)> {
    let mut values: Vec<f64> = residual.iter().flatten().copied().collect();
    if values.is_empty() {
        return None;
    }
    let (median, rms) = median_and_rms(&mut values);
    Some((median / DETRENDED_SCALE_MEDIAN, rms / DETRENDED_SCALE_RMS))
}

/// The bend-free reading [`curvature_free_height_noise`] moves to: of the quadric fit's and the
/// detrended offsets' (either may be missing), the one with the smaller median.
pub fn bend_free_reading(
    fitted: Option<(f64, f64)>,
    detrended: Option<(f64, f64)>,
) -> Option<(f64, f64)> {
    match (fitted, detrended) {
        (Some(f), Some(d)) => Some(if d.0 < f.0 { d } else { f }),
        (f, d) => f.or(d),
    }
}

/// The vertices of `v`'s two-ring (its neighbours and theirs), without `v`, into `out`.
fn two_ring(topo: &Topology, faces: &[[u32; 3]], v: usize, out: &mut Vec<u32>) {
    out.clear();
    for &f in topo.faces_of_vertex(v) {
        out.extend(faces[f as usize].iter().copied());
    }
    out.sort_unstable();
    out.dedup();
    let ring = out.len();
    for i in 0..ring {
        let w = out[i] as usize;
        if w == v {
            continue;
        }
        for &f in topo.faces_of_vertex(w) {
            out.extend(faces[f as usize].iter().copied());
        }
    }
    out.sort_unstable();
    out.dedup();
    out.retain(|&w| w as usize != v);
}

/// The most vertices [`fitted_height_noise`] reads.
pub const FIT_SAMPLES: usize = 50_000;

/// Whether vertex `v` is in the sample of one in `stride` (a hash of the index, not every
/// `stride`-th vertex: a generated mesh's numbering has a pattern that a stride follows).
fn sampled_vertex(v: usize, stride: usize) -> bool {
    stride <= 1
        || ((v as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32).is_multiple_of(stride as u64)
}

/// The fewest two-ring vertices [`fitted_height_noise`] fits a quadric to (it has 6 unknowns).
const FIT_MIN_POINTS: usize = 9;

/// The height noise with the surface's curvature taken out: for each vertex, a quadric height
/// field `z = a + b x + c y + d x² + e x y + f y²` over the tangent plane of `n_v` (as in
/// [`height_noise`]) is fitted by least squares to its two-ring, without the vertex itself,
/// and the vertex's residual `|a| / h̄_v` is the noise's reading. [`height_noise`]'s umbrella
/// offset also reads the surface's own bend, `≈ h̄ / 4R` for a sphere of radius R: on a
/// 108-face sphere that is three times the offset of Gaussian noise of σ = 0.1 mean edges,
/// and the rule took the bend for noise and smoothed the sphere into facets. Each residual is
/// scaled by `√((1 + 1/k) / (1 + s))`, k the vertex's neighbours and `s σ²` the variance of
/// the fitted `a` under independent height noise of σ (the `(0, 0)` entry of `(XᵀX)⁻¹`), so
/// that under such noise it reads what the umbrella offset reads on a flat surface. Returns
/// the median and root mean square, or `None` where fewer than half of the vertices have a
/// two-ring of `FIT_MIN_POINTS` vertices. On meshes of more than [`FIT_SAMPLES`] vertices
/// it reads a hashed sample of about that many (a median of 50k readings is good to
/// about 1%; the fit of all 499k vertices of a 1M-face part took 0.5 s).
pub fn fitted_height_noise(
    topo: &Topology,
    positions: &[V3],
    faces: &[[u32; 3]],
    areas: &[f64],
    smoothed: &[V3],
) -> Option<(f64, f64)> {
    use rayon::prelude::*;
    let stride = topo.n_vertices.div_ceil(FIT_SAMPLES).max(1);
    let sampled = (0..topo.n_vertices)
        .filter(|&v| sampled_vertex(v, stride))
        .count();
    let mut ratios: Vec<f64> = (0..topo.n_vertices)
        .into_par_iter()
        .filter(|&v| sampled_vertex(v, stride))
        .map_init(
            || (Vec::new(), Vec::new()),
            |(ring, pts), v| {
                let p = positions[v];
                let star = VertexStar::new(topo, positions, faces, areas, smoothed, v)?;
                let l = star.normal_length;
                let n = star.normal.map(|c| c / l);
                two_ring(topo, faces, v, ring);
                if ring.len() < FIT_MIN_POINTS {
                    return None;
                }
                // Tangent frame.
                let a = if n[0].abs() < 0.9 {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 1.0, 0.0]
                };
                let t1 = crate::operators::cross(n, a);
                let t1l = norm(t1);
                let t1 = [t1[0] / t1l, t1[1] / t1l, t1[2] / t1l];
                let t2 = crate::operators::cross(n, t1);
                let mut h = 0.0;
                for &w in ring.iter() {
                    h += norm(crate::operators::sub(positions[w as usize], p));
                }
                h /= ring.len() as f64;
                if h.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return None;
                }
                let edge = star.edge();
                // The fit, coordinates in units of h.
                pts.clear();
                pts.extend(ring.iter().map(|&w| {
                    let d = crate::operators::sub(positions[w as usize], p);
                    let (x, y, z) = (dot(d, t1) / h, dot(d, t2) / h, dot(d, n) / h);
                    ([1.0, x, y, x * x, x * y, y * y], z)
                }));
                let (u, s) = fit_quadric(pts.iter())?;
                let a0 = u[0];
                // Neighbours counted once each: the umbrella's mean runs over the faces' other
                // vertices, two per face, which is each neighbour twice on a closed surface.
                let k = (star.neighbours / 2).max(1) as f64;
                Some(a0.abs() * h / edge * ((1.0 + 1.0 / k) / (1.0 + s)).sqrt())
            },
        )
        .flatten()
        .collect();
    if ratios.len() * 2 < sampled || ratios.is_empty() {
        return None;
    }
    Some(median_and_rms(&mut ratios))
}

/// The least-squares quadric through `points` (`(row, z)` pairs) and the `(0, 0)` entry of
/// `(XᵀX)⁻¹` (the variance factor of the fitted `u[0]`), by Cholesky on the normal equations;
/// `None` where they are singular or ill-conditioned.
fn fit_quadric<'a>(points: impl Iterator<Item = &'a ([f64; 6], f64)>) -> Option<([f64; 6], f64)> {
    let mut m = [[0.0f64; 6]; 6];
    let mut rhs = [0.0f64; 6];
    for (row, z) in points {
        for i in 0..6 {
            rhs[i] += row[i] * z;
            for j in 0..6 {
                m[i][j] += row[i] * row[j];
            }
        }
    }
    // Cholesky, m = L Lᵀ.
    let dot_n = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let scale = (0..6).map(|i| m[i][i]).fold(0.0f64, f64::max);
    let mut l = [[0.0f64; 6]; 6];
    for j in 0..6 {
        let d = m[j][j] - dot_n(&l[j][..j], &l[j][..j]);
        if d.partial_cmp(&(1e-9 * scale)) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..6 {
            l[i][j] = (m[i][j] - dot_n(&l[i][..j], &l[j][..j])) / d;
        }
    }
    // L y = b, then Lᵀ u = y, for b = rhs and b = e₀.
    let solve = |b: [f64; 6]| {
        let mut y = [0.0; 6];
        for i in 0..6 {
            y[i] = (b[i] - dot_n(&l[i][..i], &y[..i])) / l[i][i];
        }
        let mut u = [0.0; 6];
        for i in (0..6).rev() {
            let above: f64 = (i + 1..6).map(|k| l[k][i] * u[k]).sum();
            u[i] = (y[i] - above) / l[i][i];
        }
        u
    };
    Some((solve(rhs), solve([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])[0]))
}

/// Cube-map resolution of [`normal_spread`]'s histogram: 6 × 12 × 12 bins (≈ 7° each).
pub const SPREAD_BINS: usize = 12;

/// The bin of direction `v` on the cube map of 6 × [`SPREAD_BINS`]² bins (the face of its
/// largest coordinate, then a square grid on that face); `None` for a zero vector.
fn cube_map_bin(v: &V3) -> Option<usize> {
    let res = SPREAD_BINS;
    let ax = if v[0].abs() >= v[1].abs() && v[0].abs() >= v[2].abs() {
        0
    } else if v[1].abs() >= v[2].abs() {
        1
    } else {
        2
    };
    let m = v[ax].abs();
    if m == 0.0 {
        return None;
    }
    let cell = |c: f64| (((c / m + 1.0) * 0.5 * res as f64) as usize).min(res - 1);
    let side = ax * 2 + usize::from(v[ax] > 0.0);
    Some((side * res + cell(v[(ax + 1) % 3])) * res + cell(v[(ax + 2) % 3]))
}

/// How evenly the normals `n` cover the sphere of directions: the exponential of the
/// area-weighted entropy of their histogram over a cube map of 6 × [`SPREAD_BINS`]² bins,
/// divided by the number of bins. A shape made of a few planes fills a few bins (≈ 0.05–0.2
/// after averaging away the noise), a scanned organic shape ≈ 0.7, a sphere ≈ 0.8–0.9; unlike
/// the share of crease edges (which falls with the edge length) it does not depend on the
/// resolution.
pub fn normal_spread(areas: &[f64], n: &[V3]) -> f64 {
    let res = SPREAD_BINS;
    let mut bins = vec![0.0f64; 6 * res * res];
    let mut total = 0.0;
    for (&a, v) in areas.iter().zip(n) {
        if a.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        if let Some(b) = cube_map_bin(v) {
            bins[b] += a;
            total += a;
        }
    }
    if total <= 0.0 {
        return 0.0;
    }
    let entropy: f64 = bins
        .iter()
        .filter(|&&b| b > 0.0)
        .map(|&b| {
            let p = b / total;
            -p * p.ln()
        })
        .sum();
    entropy.exp() / bins.len() as f64
}

/// How much a surface faces one way: `‖Σ_f a_f n_f‖ / Σ_f a_f` over its faces (areas `areas`,
/// unit normals `n`). A closed surface's area vectors sum to zero, noisy or not, so it reads 0
/// (bunny's few holes 0.016); an open one's sum is its boundary's own (Stokes), which the
/// noise hardly moves (the face scan: 0.72 clean, 0.70 under σ = 0.1, the noise adding area).
/// A spherical cap of half-angle θ₀ reads (1 + cos θ₀) / 2, and the share of the sphere of
/// directions it covers is 1 minus that; a plane reads 1. Only for faces oriented alike: where
/// some are flipped the sum says nothing of the shape, and [`crate::denoise::Problem`] reads
/// such a mesh as closed (facing 0).
pub fn facing(areas: &[f64], n: &[V3]) -> f64 {
    let mut sum = [0.0f64; 3];
    let mut total = 0.0;
    for (&a, v) in areas.iter().zip(n) {
        if !(a.is_finite() && v.iter().all(|c| c.is_finite())) {
            continue;
        }
        for c in 0..3 {
            sum[c] += a * v[c];
        }
        total += a;
    }
    if total > 0.0 {
        (crate::operators::norm(sum) / total).min(1.0)
    } else {
        0.0
    }
}

/// [`facing`] up to which [`cap_spread`] leaves the spread as it is (a closed surface with a
/// few holes).
pub const FACING_MIN: f64 = 0.05;
/// The smallest cap (share of the sphere of directions, 0.1: a half-angle of 37°, 86 of the
/// histogram's 864 bins) [`cap_spread`] reads a spread against: below it the bins are too
/// few to tell a curved surface from a plane's noise.
pub const CAP_MIN: f64 = 0.1;

/// A [`normal_spread`] read against the directions the surface can cover: over the share
/// `1 − facing` of the sphere ([`facing`]; at least [`CAP_MIN`]) instead of the whole
/// sphere, at most 1; as it is up to [`FACING_MIN`]. A one-sided surface (a single-view scan)
/// fills at most its cap, so a smooth one read against the whole sphere looks like a few
/// planes: the face scan's spread is 0.216 (fully piecewise-flat, the CAD branch: 5.31° under
/// σ = 0.1, the smooth branch 3.88°), over its cap 0.72. Closed surfaces are not changed. Only
/// the flatness reads it: the CAD branch's α keeps the spread itself
/// ([`CAD_ALPHA_GAUSSIAN`]), fitted on closed shapes (a gently bent open sheet, facing 0.87,
/// came out at 0.96° with α from the spread over its cap against 0.53°).
pub fn cap_spread(spread: f64, facing: f64) -> f64 {
    if facing <= FACING_MIN {
        spread
    } else {
        (spread / (1.0 - facing).max(CAP_MIN)).min(1.0)
    }
}

/// The flatness the rule reads: [`flatness`] of the [`cap_spread`] of `normal_spread` for a
/// surface of [`facing`] `facing`.
pub fn surface_flatness(normal_spread: f64, facing: f64) -> f64 {
    flatness(cap_spread(normal_spread, facing))
}

/// Averaging passes at which [`erosion`] reads the residual (after the first
/// [`FEATURE_PASSES`]).
pub const EROSION_PASSES: [usize; 3] = [16, 32, 64];

/// Whether neighbour averaging erodes detail or only removes noise. With `R(k)` the
/// area-weighted mean of `‖S^k N − N‖²` (`S^k`: k rounds of [`smooth_normals`]), returns
/// `(R(64) − R(32)) / (R(32) − R(16))`. On pure noise the residual noise after k rounds
/// falls as 1/k, so `R` approaches its limit (the noise variance) and the ratio is 0.5;
/// where averaging also flattens the shape's own detail, `R` keeps growing and the ratio is
/// ≥ 0.7. `smoothed` is `n` after [`FEATURE_PASSES`] rounds.
pub fn erosion(
    topo: &crate::topology::Topology,
    geom: &crate::operators::Geometry,
    n: &[V3],
    smoothed: &[V3],
) -> f64 {
    let mut done = FEATURE_PASSES;
    let mut s = smoothed.to_vec();
    let mut r = [0.0; 3];
    for (slot, &k) in r.iter_mut().zip(&EROSION_PASSES) {
        s = smooth_normals(topo, &geom.areas, &s, k - done);
        done = k;
        *slot = crate::operators::dist2_v(geom, &s, n);
    }
    residual_ratio(r)
}

/// `(R(64) − R(32)) / (R(32) − R(16))` of the residuals `r`; 0.5 (pure noise) where they do
/// not grow at all.
fn residual_ratio(r: [f64; 3]) -> f64 {
    let (d1, d2) = (r[1] - r[0], r[2] - r[1]);
    if d1 > 0.0 {
        d2 / d1
    } else if d2 > 0.0 {
        f64::INFINITY
    } else {
        0.5
    }
}

/// [`geometric_erosion`] below this is fully plain, above [`GEOMETRIC_EROSION_DETAIL`] it
/// leaves the call to [`erosion`] (measured: spheres of 4k–38k faces, regular and jittered,
/// σ = 0.05 to 0.3 and impulsive noise, and tori, 0.28–0.34; every detailed input ≥ 0.39: a
/// 4k-face bumpy sphere under σ = 0.1, whose bumps are four edges wide, 0.393, igea under
/// isotropic σ = 0.3 0.44, bunny ≥ 0.62, the other bumpy spheres ≥ 0.50). A surface it misses
/// is left to the plain restart (`surface_detail`).
pub const GEOMETRIC_EROSION_PLAIN: f64 = 0.35;
pub const GEOMETRIC_EROSION_DETAIL: f64 = 0.38;

/// Plainness from [`geometric_erosion`] (1 plain, 0 undecided).
pub fn geometric_plainness(erosion: f64) -> f64 {
    1.0 - ramp(erosion, GEOMETRIC_EROSION_PLAIN, GEOMETRIC_EROSION_DETAIL)
}

/// The ratio of [`erosion`] with a finite-volume diffusion in place of [`smooth_normals`], all
/// [`EROSION_PASSES`] rounds from `n`, and (second) [`Estimate::curvature_jump`] of the last
/// round. Graph averaging weighs a neighbour by its area
/// whatever its distance, so on an uneven triangulation (a cube-sphere's corners, a coarse
/// or jittered mesh) it tilts even a sphere's normals, and at low noise that tilt reads as
/// detail (a 4k-face sphere under σ = 0.1: 1.70; 9k faces, σ = 0.05: 1.96). The
/// finite-volume diffusion keeps a sphere's normal field (an eigenfield of the
/// Laplace–Beltrami operator) to within 1e-5 of its tilt, so what it erodes is detail.
pub fn geometric_erosion(
    topo: &crate::topology::Topology,
    geom: &crate::operators::Geometry,
    positions: &[V3],
    faces: &[[u32; 3]],
    n: &[V3],
) -> (f64, f64) {
    let (r, s) = diffusion_residuals(topo, geom, positions, faces, n);
    (residual_ratio(r), jump_quantile(topo, &s, 0.9))
}

/// `R(k)`, the area-weighted mean of `‖D^k N − N‖²` after k = [`EROSION_PASSES`] rounds of the
/// finite-volume diffusion `D`, and `D^64 N`.
fn diffusion_residuals(
    topo: &crate::topology::Topology,
    geom: &crate::operators::Geometry,
    positions: &[V3],
    faces: &[[u32; 3]],
    n: &[V3],
) -> ([f64; 3], Vec<V3>) {
    let diffusion = Diffusion::new(topo, geom, positions, faces);
    let total: f64 = geom.areas.iter().sum();
    let mut done = 0;
    let mut s = n.to_vec();
    let mut r = [0.0; 3];
    for (slot, &k) in r.iter_mut().zip(&EROSION_PASSES) {
        s = diffusion.apply(topo, &geom.areas, &s, k - done);
        done = k;
        *slot = crate::operators::dist2_v(geom, &s, n) / total.max(f64::MIN_POSITIVE);
    }
    (r, s)
}

/// How much detail a denoised surface has, free of the noise that blurs [`erosion`]'s reading:
/// the growth of `R(64)` beyond what noise alone would give (`R(64) − R(32) − (R(32) − R(16))
/// / 2`, 0 for a residual falling as 1/k), with `R` of `diffusion_residuals` on `n`, over
/// `h̄⁴` (`h̄` the mean jump-edge length, normalised frame). Where the detail is wider than the
/// diffusion's reach the growth scales with `h̄⁴` (11.5k and 46k-face tori: 2.05e3 and 2.14e3),
/// so the ratio is the surface's and not its resolution's. Read on the first pass's output:
/// smooth surfaces without detail (ellipsoid, tori, clean or denoised) 1.7e3–4.4e3; detailed
/// ones 3.2e5 (a bumpy sphere) to 5e7 (igea).
pub fn surface_detail(
    topo: &crate::topology::Topology,
    geom: &crate::operators::Geometry,
    positions: &[V3],
    faces: &[[u32; 3]],
    n: &[V3],
) -> f64 {
    let (r, _) = diffusion_residuals(topo, geom, positions, faces, n);
    let excess = r[2] - r[1] - 0.5 * (r[1] - r[0]);
    let h = geom.jump_lengths.iter().sum::<f64>() / geom.jump_lengths.len().max(1) as f64;
    excess / h.max(1e-9).powi(4)
}

/// [`surface_detail`] of the first pass's output below this reads plain, above
/// [`DETAIL_DETAILED`] detailed, blended (log scale) between.
pub const DETAIL_PLAIN: f64 = 1e4;
pub const DETAIL_DETAILED: f64 = 4e4;

/// The median over vertices of `|(q_v − p_v) · n_v| / h̄`: how far an output `q` moved from
/// the input `p` across the surface (`n_v` the area-weighted vertex normal of `q`, `h̄` the
/// mean jump-edge length). Where the output is the clean surface this is the noise's own
/// displacement: `0.674 σ` for Gaussian noise of σ mean edge lengths.
pub fn normal_displacement(
    topo: &crate::topology::Topology,
    faces: &[[u32; 3]],
    input: &[V3],
    output: &[V3],
    mean_edge_length: f64,
) -> f64 {
    if mean_edge_length.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return 0.0;
    }
    let mut d: Vec<f64> = signed_normal_displacements(topo, faces, input, output, 1.0)
        .into_iter()
        .flatten()
        .map(f64::abs)
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1 / mean_edge_length
}

/// Rounds of averaging (each vertex ½ itself, ½ the mean of its neighbours) that take the
/// smooth part out of an output's displacement in [`detail_displacement`].
pub const DETAIL_SMOOTHING_ROUNDS: usize = 8;

/// Seed of the white noise behind [`white_noise_detail_share`].
const WHITE_NOISE_SEED: u64 = 0x5eed_de7a;

/// The median size of `values` less their average over the neighbourhood
/// ([`DETAIL_SMOOTHING_ROUNDS`] rounds, each vertex ½ itself and ½ the mean of its neighbours
/// with values); 0 where no vertex has a value.
fn high_pass_median(topo: &crate::topology::Topology, values: &[Option<f64>]) -> f64 {
    let n = values.len();
    let mut smooth: Vec<f64> = values.iter().map(|x| x.unwrap_or(0.0)).collect();
    let (mut sum, mut count) = (vec![0.0; n], vec![0u32; n]);
    for _ in 0..DETAIL_SMOOTHING_ROUNDS {
        sum.iter_mut().for_each(|x| *x = 0.0);
        count.iter_mut().for_each(|c| *c = 0);
        for &[a, b] in &topo.edges {
            let (a, b) = (a as usize, b as usize);
            if values[a].is_some() && values[b].is_some() {
                sum[a] += smooth[b];
                sum[b] += smooth[a];
                count[a] += 1;
                count[b] += 1;
            }
        }
        for ((x, &t), &c) in smooth.iter_mut().zip(&sum).zip(&count) {
            if c > 0 {
                *x = 0.5 * *x + 0.5 * t / f64::from(c);
            }
        }
    }
    let high: Vec<Option<f64>> = values
        .iter()
        .zip(&smooth)
        .map(|(x, m)| x.map(|x| (x - m).abs()))
        .collect();
    median_of(&high)
}

/// The part of an output's displacement from the input at the scale of a few edges: each
/// vertex's signed displacement along the normal ([`signed_normal_displacements`], over h̄)
/// less its average over the neighbourhood, the median of its size. What the detailed restart
/// reads (README, "Parameters"): detail lost to the smoothing (bumps a few edges wide) is in
/// this part, and so is the noise the output took away, which is white; a smooth wave of the
/// output against the input is not (the noise's own low-frequency part, which no denoiser
/// takes away). The whole displacement ([`normal_displacement`]) read that part as lost detail
/// on plain UV spheres, at 1.1–1.35× the noise's.
pub fn detail_displacement(
    topo: &crate::topology::Topology,
    faces: &[[u32; 3]],
    input: &[V3],
    output: &[V3],
    mean_edge_length: f64,
) -> f64 {
    if mean_edge_length.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return 0.0;
    }
    let s = signed_normal_displacements(topo, faces, input, output, mean_edge_length);
    high_pass_median(topo, &s)
}

/// The share of white noise that [`detail_displacement`]'s averaging leaves on this mesh's
/// connectivity: the high-passed median size of seeded standard normal values over their own
/// median size (0.94–0.96 on generated spheres and tori, a UV sphere and a 28k-vertex bunny).
/// The noise's own displacement at the scale of a few edges is this times the whole one.
pub fn white_noise_detail_share(topo: &crate::topology::Topology) -> f64 {
    let mut rng = crate::noise::Rng::new(WHITE_NOISE_SEED);
    let w: Vec<Option<f64>> = (0..topo.n_vertices).map(|_| Some(rng.gaussian())).collect();
    let whole: Vec<Option<f64>> = w.iter().map(|x| x.map(f64::abs)).collect();
    let median = median_of(&whole);
    if median > 0.0 {
        high_pass_median(topo, &w) / median
    } else {
        1.0
    }
}

/// Each vertex's `(q_v − p_v) · n_v / h̄` (see [`normal_displacement`]), `None` where the
/// output's faces around it have no normal.
pub fn signed_normal_displacements(
    topo: &crate::topology::Topology,
    faces: &[[u32; 3]],
    input: &[V3],
    output: &[V3],
    mean_edge_length: f64,
) -> Vec<Option<f64>> {
    use rayon::prelude::*;
    let normals: Vec<V3> = faces
        .par_iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| output[v as usize]);
            crate::operators::cross(crate::operators::sub(b, a), crate::operators::sub(c, a))
        })
        .collect();
    (0..topo.n_vertices)
        .into_par_iter()
        .map(|v| {
            let mut n = [0.0; 3];
            for &f in topo.faces_of_vertex(v) {
                for k in 0..3 {
                    n[k] += normals[f as usize][k];
                }
            }
            let l = crate::operators::norm(n);
            (l > 0.0).then(|| {
                let m = crate::operators::sub(output[v], input[v]);
                crate::operators::dot(m, n) / l / mean_edge_length
            })
        })
        .collect()
}

/// The [`normal_displacement`] a denoised output should have, per unit of the input's median
/// [`height_noise`]: `0.674 / 0.728` (the height noise reads the umbrella offset, whose
/// deviation is `σ √(1 + 1/6)`). The plain restart keeps the output whose displacement is the
/// nearer to it in ratio (Morozov's discrepancy principle): on the surfaces it was made for
/// (an ellipsoid, a coarse fat torus, a sphere with bumps smaller than the noise) the plain
/// output's was 0.77–1.04× this and the detailed one's 0.44–0.75×; on a coarse bumpy sphere
/// whose bumps, four edges wide, are lost to the plain output, 1.15× against 0.65×.
pub const DISCREPANCY_FACTOR: f64 = 0.926;
/// The plain restart's output may move the surface by at most this much more than the noise
/// did ([`DISCREPANCY_FACTOR`] × height noise): measured 0.82–1.04× where the plain output was
/// the better one, 1.15× on the coarse bumpy sphere whose bumps it lost.
pub const PLAIN_DISPLACEMENT_MAX: f64 = 1.1;

/// Plainness from [`surface_detail`] (1 plain, 0 detailed).
pub fn detail_plainness(detail: f64) -> f64 {
    if detail.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return 1.0;
    }
    1.0 - smoothstep((detail / DETAIL_PLAIN).ln() / (DETAIL_DETAILED / DETAIL_PLAIN).ln())
}

/// The `q` quantile of the jump magnitudes `‖[N]_e‖` of `n` (0 without jump edges).
fn jump_quantile(topo: &crate::topology::Topology, n: &[V3], q: f64) -> f64 {
    let mut j: Vec<f64> = crate::operators::jump(topo, n)
        .iter()
        .map(|v| crate::operators::norm(*v))
        .collect();
    if j.is_empty() {
        return 0.0;
    }
    let k = ((j.len() - 1) as f64 * q.clamp(0.0, 1.0)) as usize;
    *j.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1
}

/// A finite-volume heat step on face normals: the flux across a jump edge is
/// `τ l_e / d_e` times the difference of the two normals (`d_e` the distance of the face
/// centroids), a consistent discretisation of the Laplace–Beltrami operator where graph
/// averaging is not.
struct Diffusion {
    /// `l_e / d_e` per jump edge.
    conductance: Vec<f64>,
    /// One global time step: the median over faces of `s_τ / Σ_e l_e / d_e`, so a typical
    /// face keeps half of its own normal per round.
    tau: f64,
}

impl Diffusion {
    fn new(
        topo: &crate::topology::Topology,
        geom: &crate::operators::Geometry,
        positions: &[V3],
        faces: &[[u32; 3]],
    ) -> Self {
        use rayon::prelude::*;
        let c = crate::operators::centroids(positions, faces);
        let mean_length =
            geom.jump_lengths.iter().sum::<f64>() / geom.jump_lengths.len().max(1) as f64;
        let conductance: Vec<f64> = topo
            .jump_edges
            .par_iter()
            .zip(&geom.jump_lengths)
            .map(|(e, &l)| {
                let d = crate::operators::norm(crate::operators::sub(
                    c[e.faces[0] as usize],
                    c[e.faces[1] as usize],
                ));
                // Two centroids that coincide (degenerate faces) conduct like a typical edge.
                l / d.max(1e-3 * mean_length)
            })
            .collect();
        let mut ratios: Vec<f64> = (0..topo.n_faces)
            .into_par_iter()
            .filter_map(|f| {
                let sum: f64 = topo
                    .jumps_of_face(f)
                    .iter()
                    .map(|&j| conductance[j as usize])
                    .sum();
                (sum > 0.0).then(|| geom.areas[f] / sum)
            })
            .collect();
        let tau = if ratios.is_empty() {
            0.0
        } else {
            let mid = ratios.len() / 2;
            *ratios.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
        };
        Diffusion { conductance, tau }
    }

    /// `rounds` steps of the renormalised update `N_τ ← s_τ N_τ + τ Σ_e (l_e / d_e) σ_e N_τ'`.
    fn apply(
        &self,
        topo: &crate::topology::Topology,
        areas: &[f64],
        normals: &[V3],
        rounds: usize,
    ) -> Vec<V3> {
        weighted_rounds(topo, areas, normals, rounds, |j, _| {
            self.tau * self.conductance[j as usize]
        })
    }
}

/// `passes` rounds of replacing each face normal by the area-weighted, renormalised mean of
/// itself and its neighbours across jump edges (respecting `σ_e`). Removes most of the
/// noise; used by the shape statistics and to detect folded faces.
pub fn smooth_normals(
    topo: &crate::topology::Topology,
    areas: &[f64],
    normals: &[V3],
    passes: usize,
) -> Vec<V3> {
    weighted_rounds(topo, areas, normals, passes, |_, g| areas[g])
}

/// `rounds` rounds of `N_τ ← normalise(s_τ N_τ + Σ_e weight(e, τ') σ_e N_τ')` over the jump
/// edges `e` of each face `τ` (`τ'` the face across `e`); a zero sum gives a zero normal.
///
/// The neighbours and their signed weights are laid out once, face by face in the order of
/// [`crate::topology::Topology::jumps_of_face`] (the sums are the same, term for term), and
/// the rounds swap two buffers: on a 1M-face mesh (igea subdivided once) the 56 rounds of
/// [`erosion`] took 1.0–1.3 s instead of 1.6–2.5 s through the edge records (2 cores).
fn weighted_rounds(
    topo: &crate::topology::Topology,
    areas: &[f64],
    normals: &[V3],
    rounds: usize,
    weight: impl Fn(u32, usize) -> f64 + Sync,
) -> Vec<V3> {
    use rayon::prelude::*;
    let mut n = normals.to_vec();
    if rounds == 0 {
        return n;
    }
    let offsets = &topo.face_jump_offsets;
    // Kept as two arrays (12 bytes an entry, not a padded 16); rayon keeps the faces' order.
    let (across, weights): (Vec<u32>, Vec<f64>) = (0..topo.n_faces)
        .into_par_iter()
        .flat_map_iter(|f| {
            let weight = &weight;
            topo.jumps_of_face(f).iter().map(move |&j| {
                let e = &topo.jump_edges[j as usize];
                let g = if e.faces[0] as usize == f {
                    e.faces[1] as usize
                } else {
                    e.faces[0] as usize
                };
                (g as u32, e.sign * weight(j, g))
            })
        })
        .unzip();
    let mut next = vec![[0.0; 3]; n.len()];
    for _ in 0..rounds {
        next.par_iter_mut()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(f, out)| {
                let mut acc = [n[f][0] * areas[f], n[f][1] * areas[f], n[f][2] * areas[f]];
                let range = offsets[f] as usize..offsets[f + 1] as usize;
                for (&g, &w) in across[range.clone()].iter().zip(&weights[range]) {
                    let m = n[g as usize];
                    for c in 0..3 {
                        acc[c] += w * m[c];
                    }
                }
                let l = crate::operators::norm(acc);
                *out = if l > 0.0 {
                    [acc[0] / l, acc[1] / l, acc[2] / l]
                } else {
                    [0.0; 3]
                };
            });
        std::mem::swap(&mut n, &mut next);
    }
    n
}

/// [`curved_share_off_creases`] of a first pass's output above which a piecewise-flat shape is
/// mostly curved (blended up to [`CURVED_SHARE_HIGH`]): fandisk read 0.25–0.38 (29 inputs and
/// noise samples), the generated part 0.075–0.22, capped cylinders 0.51–0.64.
pub const CURVED_SHARE_LOW: f64 = 0.42;
pub const CURVED_SHARE_HIGH: f64 = 0.50;
/// On a mostly curved CAD shape (a capped cylinder, the side two thirds of its area) the
/// CAD α is too light: the oracle's α was 0.12–0.5× the default's on cylinders under σ = 0.1
/// to 0.3. α × 0.3 it is; r follows the curvature per edge ([`curved_r_per_alpha`]).
pub const CURVED_ALPHA_FACTOR: f64 = 0.3;
/// r/α of the curved restart at a mean jump of [`CURVED_JUMP_REF`] off the creases, and the
/// power of that jump it falls with: past an r/α that falls as the side's turn per edge grows,
/// the TV minimiser cuts the side into facets (as on the torus, see [`PLAIN_R_PER_ALPHA`]), and
/// the oracle sits just below that limit. Measured on six cylinders (64, 96 and 160 vertices
/// around, short and slender, 15 inputs under σ = 0.1–0.3; `tvdenoise tune`): the first fit,
/// α × 0.2 and r/α ≤ 0.005, gave 1.53× the oracle's error (geometric mean, up to 5.4×); at
/// α × 0.3 a fixed r/α of 0.008 1.26× (up to 1.7×), 0.012 1.53× (up to 4.3×: the slender ones
/// facet); this rule 1.16× (up to 1.55×).
pub const CURVED_R_PER_ALPHA: f64 = 0.014;
pub const CURVED_JUMP_REF: f64 = 0.025;
pub const CURVED_R_EXPONENT: f64 = 1.3;
/// The range [`curved_r_per_alpha`] is held to: measured between 0.005 and 0.016.
pub const CURVED_R_PER_ALPHA_MIN: f64 = 0.004;
pub const CURVED_R_PER_ALPHA_MAX: f64 = 0.02;

/// [`curved_share_off_creases`] of a first pass's output below which a shape the input read as
/// smooth has planes (fully below [`SMOOTH_PLANES_SHARE_LOW`]): a sphere cut flat. Measured:
/// the 82 smooth inputs of README "Parameters" (bunny, igea, spheres, tori, bumpy spheres, an
/// ellipsoid) 0.944 at the least (bunny, whose base is flat); spheres cut by two or four
/// planes that the input reads as smooth 0.65–0.83.
pub const SMOOTH_PLANES_SHARE_LOW: f64 = 0.85;
pub const SMOOTH_PLANES_SHARE_HIGH: f64 = 0.90;

/// How much of a shape read as smooth is on planes, from [`curved_share_off_creases`]: 1 at
/// [`SMOOTH_PLANES_SHARE_LOW`] and below, 0 from [`SMOOTH_PLANES_SHARE_HIGH`].
pub fn planes_on_smooth(curved_share: f64) -> f64 {
    1.0 - ramp(
        curved_share,
        SMOOTH_PLANES_SHARE_LOW,
        SMOOTH_PLANES_SHARE_HIGH,
    )
}

/// How mostly-curved a piecewise-flat shape is, from [`curved_share_off_creases`]: 0 to 1.
pub fn curvedness(curved_share: f64) -> f64 {
    ramp(curved_share, CURVED_SHARE_LOW, CURVED_SHARE_HIGH)
}

/// r/α for the curved restart from [`mean_jump_off_creases`] `m` of the first pass's output:
/// [`CURVED_R_PER_ALPHA`] · (m / [`CURVED_JUMP_REF`])^−[`CURVED_R_EXPONENT`], held between
/// [`CURVED_R_PER_ALPHA_MIN`] and [`CURVED_R_PER_ALPHA_MAX`]. The mean jump is the side's turn
/// per edge diluted by the flat area off the creases: a slender rod (64 vertices around) read
/// 0.043–0.049, cylinders of 96 around 0.023–0.032, 160 around 0.013–0.017, a short disc with
/// wide flat caps 0.010–0.014 (which takes the most smoothing).
pub fn curved_r_per_alpha(mean_jump: f64) -> f64 {
    let m = mean_jump.max(1e-6);
    (CURVED_R_PER_ALPHA * (m / CURVED_JUMP_REF).powf(-CURVED_R_EXPONENT))
        .clamp(CURVED_R_PER_ALPHA_MIN, CURVED_R_PER_ALPHA_MAX)
}

/// α and r for a mostly curved CAD shape at curvedness `t`, with `mean_jump` the first pass's
/// [`mean_jump_off_creases`]: α × [`CURVED_ALPHA_FACTOR`]^t, r moved (log scale) by `t`
/// towards `min(r, curved_r_per_alpha(mean_jump) × α')`.
pub fn curved_parameters(alpha: f64, r: f64, t: f64, mean_jump: f64) -> (f64, f64) {
    curved_parameters_scaled(alpha, r, t, mean_jump, 1.0)
}

/// [`curved_parameters`] with the restart's r (before the blend by `t`) times `r_factor`.
fn curved_parameters_scaled(
    alpha: f64,
    r: f64,
    t: f64,
    mean_jump: f64,
    r_factor: f64,
) -> (f64, f64) {
    let t = t.clamp(0.0, 1.0);
    let a = alpha * CURVED_ALPHA_FACTOR.powf(t);
    let r_c = r_factor * r.min(curved_r_per_alpha(mean_jump) * a);
    (a, (r.ln() * (1.0 - t) + r_c.ln() * t).exp())
}

/// The curved restart's r under impulsive noise, as a factor on the r of
/// [`curved_parameters`]: with most vertices unmoved the side stands a higher r before it
/// facets. On three capped cylinders (64, 96, 128 vertices around, 10% of the vertices moved
/// by σ = 0.5) the oracle's r/α was 0.018–0.021 against the rule's 0.0073–0.0078; at the
/// restart's α, r × 1 / 1.5 / 2 / 3 gave 0.608 / 0.524 / 0.447 / 1.945° (64 around; facets at 3), 0.497 / 0.478 / 0.412 /
/// 0.360° (96), 0.634 / 0.626 / 0.614 / 0.500° (128).
pub const CURVED_IMPULSIVE_R_FACTOR: f64 = 2.0;

/// [`curved_parameters`] under impulsive noise: its r (the lesser of the CAD branch's and the
/// rule's) times [`CURVED_IMPULSIVE_R_FACTOR`]. Without the CAD r as a bound (2 × the rule's
/// r/α alone) the 128-around cylinder, whose slow turn the rule's clamp holds at r/α 0.02,
/// got r/α 0.035 and 1.006° against 0.614°.
pub fn curved_parameters_impulsive(alpha: f64, r: f64, t: f64, mean_jump: f64) -> (f64, f64) {
    curved_parameters_scaled(alpha, r, t, mean_jump, CURVED_IMPULSIVE_R_FACTOR)
}

/// [`curved_share_off_creases`] of a first pass's output below this is a fully planar shape,
/// above [`PLANAR_SHARE_CURVED`] not planar, blended between. Measured on first-pass outputs:
/// cubes and blocks 0.0000–0.0170 (1.5k–27k faces, regular and irregular triangulations, all
/// noise modes; the most on an irregular 4.8k-face cube under isotropic σ = 0.3 and a 1.5k-face
/// block under isotropic σ = 0.2), the generated part (a 16% curved patch) 0.075–0.22 (4k–60k
/// faces, 30 noise samples), fandisk 0.25–0.33, bunny 0.95, bumpy spheres 0.99.
pub const PLANAR_SHARE_FLAT: f64 = 0.025;
pub const PLANAR_SHARE_CURVED: f64 = 0.05;

/// Faces with a neighbour more than this (20°) away are crease faces; they and their
/// neighbours are left out of [`curved_share_off_creases`].
pub const CREASE_BAND_DEG: f64 = 20.0;

/// [`curved_share`] over the faces away from creases: not within one face of a pair of
/// neighbours more than [`CREASE_BAND_DEG`] apart. A first pass leaves a band of tilted faces
/// along each crease (the vertex update rounds it over a face or two), and on a coarse or
/// very noisy cube that band alone held up to 3.3% of the area, as much as the part's curved
/// patch measured the same way: the two could not be told apart. Without the bands (the
/// crease faces and one ring around them) cubes and blocks read at most 1.7% and the part 7.5%
/// or more. A curved patch's faces meet their neighbours at a few degrees and stay in.
pub fn curved_share_off_creases(topo: &Topology, geometry: &Geometry) -> f64 {
    planes_off_creases(topo, geometry).curved_share
}

/// What [`planes_off_creases`] reads on a first pass's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneReading {
    /// [`curved_share_off_creases`].
    pub curved_share: f64,
    /// The root mean square angle (degrees, area-weighted) of the faces taken for planes about
    /// their plane's direction: 0.4° to 1.7° on shapes of planes, where the first pass has
    /// flattened them, 2.4° and more where the "planes" are bands of a gently curved surface
    /// whose normals sweep the whole 5° window ([`PLANE_ANGLE_DEG`]). 0 with no plane.
    pub plane_rms_deg: f64,
    /// The share of the area the reading stood on: off the crease bands (1 where no band was
    /// left out).
    pub read_share: f64,
}

/// [`curved_share_off_creases`] and the [`PlaneReading::plane_rms_deg`] of the same planes.
pub fn planes_off_creases(topo: &Topology, geometry: &Geometry) -> PlaneReading {
    let band = crease_band(topo, &crate::operators::jump(topo, &geometry.normals));
    let areas: Vec<f64> = geometry
        .areas
        .iter()
        .zip(&band)
        .map(|(&s, &c)| if c { 0.0 } else { s })
        .collect();
    let total: f64 = geometry.areas.iter().sum();
    PlaneReading {
        read_share: if total > 0.0 {
            areas.iter().sum::<f64>() / total
        } else {
            0.0
        },
        ..read_planes(Some(topo), &areas, &geometry.normals)
    }
}

/// The faces of the crease bands that [`curved_share_off_creases`] leaves out: those with a
/// neighbour more than [`CREASE_BAND_DEG`] away, and one ring around them (`jumps`: the
/// normals' jumps, edge by edge).
pub fn crease_band(topo: &Topology, jumps: &[V3]) -> Vec<bool> {
    let limit = 2.0 * (CREASE_BAND_DEG.to_radians() / 2.0).sin();
    let mut crease = vec![false; topo.n_faces];
    for (e, j) in topo.jump_edges.iter().zip(jumps) {
        let (a, b) = (e.faces[0] as usize, e.faces[1] as usize);
        if norm(*j) > limit {
            crease[a] = true;
            crease[b] = true;
        }
    }
    // One ring more: the band's outer faces lean by less than the limit.
    let mut band = crease.clone();
    for e in &topo.jump_edges {
        let (a, b) = (e.faces[0] as usize, e.faces[1] as usize);
        if crease[a] || crease[b] {
            band[a] = true;
            band[b] = true;
        }
    }
    band
}

/// r of the curved restart's second try, as a factor on the first's, where the first cut the
/// side into facets (its output had over [`CURVED_FACET_CREASE_FACTOR`] times the first pass's
/// edges over [`CREASE_BAND_DEG`]: [`crease_edges`]). The facet cliff of
/// [`CURVED_R_PER_ALPHA`] moves with the noise and the shape: on 36 inputs of capped cylinders and rods (48–160 vertices around, σ = 0.1–0.3) the
/// rule's r crossed it on three (σ = 0.3: 6.1–8.1° against oracles of 0.67–0.80°). Well below
/// it the side stays smooth: factors 0.2 / 0.3 / 0.4 / 0.5 gave a geometric mean of 1.255 /
/// 1.219 / 1.233 / 1.284 × the oracle's error over the 36.
pub const CURVED_RETRY_R_FACTOR: f64 = 0.3;

/// Runs of the curved restart's search for r, at most, where its first try moved the surface
/// further than the noise did (`denoise::search_curved_r`). Lowering r by
/// [`CURVED_RETRY_R_FACTOR`] a run, then bisecting: on pymeshlab's airplane (10.8k faces) under
/// σ = 0.1 / 0.2 / 0.3 along the normals and isotropic σ = 0.3 the search kept a run at the
/// 2nd / 5th / 5th / 3rd (README "Parameters").
pub const CURVED_SEARCH_RUNS: usize = 7;

/// Where the run the curved restart's search keeps reached the iteration cap without meeting
/// ε, its r is tried once more times this, and taken where that run is kept and meets ε. On the
/// airplane under σ = 0.3 the kept run (r 0.0240) ended at the cap at 6.99°, r × 1.05 met ε at
/// 5.43° (oracle 5.49°); the output at the cap jumps with r there (5.44–7.03° over r
/// 0.0230–0.0245 at that α, the converged ones 5.42–5.56°).
pub const CURVED_NUDGE: f64 = 1.05;

/// The share of the edge ends of the faces `on_plane` that lead to a counted face (positive
/// area) not on it: about 1/w for a region w faces wide.
fn strip_fraction(topo: &Topology, areas: &[f64], on_plane: &[bool]) -> f64 {
    let (mut out, mut inside) = (0usize, 0usize);
    for e in &topo.jump_edges {
        let (a, b) = (e.faces[0] as usize, e.faces[1] as usize);
        match (on_plane[a], on_plane[b]) {
            (true, true) => inside += 2,
            (true, false) if areas[b] > 0.0 => out += 1,
            (false, true) if areas[a] > 0.0 => out += 1,
            _ => {}
        }
    }
    out as f64 / (out + inside).max(1) as f64
}

/// A curved restart whose output has more than this many times the first output's
/// [`crease_edges`] has cut the side into facets. Measured on the 45 cylinder and rod inputs
/// of README "Parameters": the faceted outputs had 1.7–2.6× the first output's, smooth ones
/// under isotropic noise up to 1.17× (turned down at a factor of 1: c128x80 and c96x120
/// σ = 0.2 1.17× / 1.07× their oracle's error → 1.28× / 1.16×).
pub const CURVED_FACET_CREASE_FACTOR: f64 = 1.4;

/// The edges whose faces' normals are more than [`CREASE_BAND_DEG`] apart.
pub fn crease_edges(topo: &Topology, geometry: &Geometry) -> usize {
    let limit = 2.0 * (CREASE_BAND_DEG.to_radians() / 2.0).sin();
    crate::operators::jump(topo, &geometry.normals)
        .iter()
        .filter(|j| norm(**j) > limit)
        .count()
}

/// The mean ‖\[N\]_e‖ over the edges whose two faces are both off the crease bands (as in
/// [`curved_share_off_creases`]), read on a first pass's output: the turn per edge of its
/// smooth curved parts, diluted by its flat ones (which read 0). 0 where no such edge exists.
pub fn mean_jump_off_creases(topo: &Topology, geometry: &Geometry) -> f64 {
    let jumps = crate::operators::jump(topo, &geometry.normals);
    let band = crease_band(topo, &jumps);
    let (mut sum, mut count) = (0.0, 0usize);
    for (e, j) in topo.jump_edges.iter().zip(&jumps) {
        if !band[e.faces[0] as usize] && !band[e.faces[1] as usize] {
            sum += norm(*j);
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

/// α and r for a shape made of planes only: nothing smooth to keep from staircasing, so the
/// fidelity can be lower and r far higher (Sec. 5.1: large r keeps creases). α is this
/// factor times the rule's (so it still follows the noise level), r is fixed. Measured on
/// cubes of 3k–27k faces (σ = 0.1–0.3 along the normals and isotropic, impulsive): the
/// oracle's α was 0.1–2× the rule's, with r 11–48; at 0.4 and 24 the MSAE was 0.26–0.49°
/// against 0.62–1.04° with the CAD branch's parameters.
pub const PLANAR_ALPHA_FACTOR: f64 = 0.4;
pub const R_PLANAR: f64 = 24.0;

/// The planar restart's stopping threshold ε (Algorithm 1, step 5) as a factor on the
/// caller's ε. At r = 24 the ALM settles slowly: the change per iteration falls below the
/// paper's 1e-5 while the planes are still flattening, so the result hung on the iteration at
/// which it stopped (a cube of 9.6k faces, σ = 0.1: α 90.5 stopped at iteration 36, MSAE
/// 0.220°; α 95.1 at 34, 0.250°). A piecewise-planar shape is exactly what the TV model's
/// minimiser reproduces, so running closer to it only helps (unlike on curved shapes, where
/// the early stop is part of the regularisation). Measured on 7 cubes and an irregular one:
/// factors 1 / 0.1 / 0.01 gave cube40 σ = 0.1 0.220 / 0.134 / 0.088°, cube12k impulsive
/// 0.261 / 0.160 / 0.140°, the irregular cube σ = 0.2 0.285 / 0.217 / 0.166°, and a ±5%
/// change of α or r then moves the MSAE by under 3.2% on 6 of them (up to 13.7% at 1).
pub const PLANAR_EPS_FACTOR: f64 = 0.01;

/// [`Estimate::tangential_ratio`] from which Gaussian noise counts as largely tangential.
/// Noise along the normals moves the vertices off the surface as much as it tilts the
/// normals; isotropic noise adds a tangential part that tilts them more for the same height
/// noise. Measured on the 49 inputs of the default-vs-oracle tables: noise along the normals
/// 2.36–3.08 (higher at lower σ, where the features' own jumps count for more), isotropic
/// σ = 0.1 3.06–3.27, isotropic σ ≥ 0.2 3.32–4.14, impulsive noise 4.2–19 (told apart by
/// [`Estimate::impulsive`]).
pub const TANGENTIAL_NOISE_RATIO: f64 = 3.3;

/// Refinement passes added for [`Estimate::tangential_noise`]: the vertex update moves the
/// vertices along the normals only, so a tangential displacement that leaves triangles
/// skewed is still there after two passes, and a third (at 16 α) removes more of it.
/// Measured with three passes for every input: on the 13 inputs of the tables that are
/// isotropic σ ≥ 0.2 and not planes, all lower (0.06–2.6%: fandisk isotropic σ = 0.3 3.348° →
/// 3.261°, bunny 7.689° → 7.614°, igea 5.180° → 5.106°, the 38k-face sphere 0.876° → 0.853°),
/// on the 10 held-out inputs above the ratio all lower too (0.5–3.6%); on the others (noise
/// along the normals, isotropic σ = 0.1, impulsive) from −0.75% to +1.4% (the generated
/// part, impulsive; isotropic σ = 0.1: +0.7%), and on the 1M-face part (σ = 0.2 along the
/// normals) +4.4%.
pub const TANGENTIAL_EXTRA_PASSES: usize = 1;

/// Refinement passes added after a planar restart (planarity ≥ 0.5): the restarted pipeline
/// runs [`crate::denoise::DenoiseOptions::passes`] + this many passes, pass k at α · 4^(k−1).
/// For the same reason as [`PLANAR_EPS_FACTOR`] (the model's minimiser is the answer on a
/// shape of planes), a third pass only helps there: measured on the 20 shapes of planes of
/// README "Parameters", geometric mean MSAE 0.350° with two passes, 0.310° with three (cube48
/// isotropic σ = 0.2 0.220° → 0.158°, cube28 isotropic σ = 0.3 0.773° → 0.603°; the largest
/// rise +1.2%, cube12), 0.305° with four. Other shapes get a third pass only for tangential
/// noise ([`TANGENTIAL_EXTRA_PASSES`]): for every input it raised the generated part (the
/// 35k-face part, impulsive noise, +1.4%; the 1M-face part 0.272° → 0.284°).
pub const PLANAR_EXTRA_PASSES: usize = 1;

/// How planar a first pass's output is, from its [`curved_share_off_creases`]: 1 for planes only, 0 once
/// a curved patch holds [`PLANAR_SHARE_CURVED`] of the area.
pub fn planarity(curved_share: f64) -> f64 {
    1.0 - ramp(curved_share, PLANAR_SHARE_FLAT, PLANAR_SHARE_CURVED)
}

/// [`PlaneReading::plane_rms_deg`] up to which the planes of a first pass's output are flat
/// (fully so below [`PLANE_RMS_FLAT_DEG`], not at all from [`PLANE_RMS_CURVED_DEG`]).
/// Measured on the first outputs of the 33 inputs of README "Parameters" that take the planar
/// restart (cubes, blocks, boxes, irregular cubes, σ = 0.05–0.3, all noise modes; of 373):
/// 0.44–1.70° (the most on a coarse cube12 / cube14 at σ = 0.2 / 0.3), a flat sheet
/// 0.49–0.71°; open sheets bent by 30° and 60° about one axis: 2.43° and 2.80° (their planar
/// restart cut them into facets: 3.2× and 4.5× the oracle's error).
pub const PLANE_RMS_FLAT_DEG: f64 = 1.9;
pub const PLANE_RMS_CURVED_DEG: f64 = 2.3;

/// [`PlaneReading::read_share`] from which a first output's reading of planes counts (fully
/// from [`PLANE_READ_SHARE_FULL`]). On a very coarse mesh nearly every face meets a neighbour
/// more than [`CREASE_BAND_DEG`] away and the crease bands cover nearly all of it: tori of 320
/// and 500 faces left no area to read, a sphere of 108 faces 0–4%, a cube of 48 faces 0–1.5%.
/// The few faces left read as planes or, over no area, as all curved, and the restarts that
/// followed cut such shapes up: the 320-face torus under σ = 0.2 along the normals came out at
/// 28.5° from an input at 19.9° (16.9° without the restart). Measured on 205 coarse inputs
/// (48–1,200 faces: the generated shapes at their smallest `--n`, five noise kinds each): the
/// 28 reading under 4% changed, their MSAE by 0.56× (geometric mean), the outputs worse than
/// their input went from 39 to 27 of the 205; a ramp from 4% to 8% cost the 18 inputs
/// between by 7%. Every one of the 373 inputs of README "Parameters" and `../shared/data`
/// reads 57% or more.
pub const PLANE_READ_SHARE_NONE: f64 = 0.02;
pub const PLANE_READ_SHARE_FULL: f64 = 0.04;

/// How much a first output's [`PlaneReading`] can be trusted: 0 below
/// [`PLANE_READ_SHARE_NONE`] of its area off the crease bands, 1 from
/// [`PLANE_READ_SHARE_FULL`]. The planar, curved and smooth-with-planes restarts are scaled by it.
pub fn reading_support(reading: PlaneReading) -> f64 {
    ramp(
        reading.read_share,
        PLANE_READ_SHARE_NONE,
        PLANE_READ_SHARE_FULL,
    )
}

/// How planar a first pass's output is, from its [`PlaneReading`]: [`planarity`] of the
/// curved share, times how flat the planes are ([`PLANE_RMS_FLAT_DEG`]) and how much area
/// the reading stood on ([`reading_support`]).
pub fn planarity_of(reading: PlaneReading) -> f64 {
    reading_support(reading)
        * planarity(reading.curved_share)
        * (1.0
            - ramp(
                reading.plane_rms_deg,
                PLANE_RMS_FLAT_DEG,
                PLANE_RMS_CURVED_DEG,
            ))
}

/// α and r moved (log scale) towards [`PLANAR_ALPHA_FACTOR`] α, [`R_PLANAR`] by `planarity`.
pub fn planar_parameters(alpha: f64, r: f64, planarity: f64) -> (f64, f64) {
    let q = planarity.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a.ln() * (1.0 - q) + b.ln() * q).exp();
    (mix(alpha, PLANAR_ALPHA_FACTOR * alpha), mix(r, R_PLANAR))
}

/// ε moved (log scale) towards [`PLANAR_EPS_FACTOR`] ε by `planarity`.
pub fn planar_eps(eps: f64, planarity: f64) -> f64 {
    eps * PLANAR_EPS_FACTOR.powf(planarity.clamp(0.0, 1.0))
}

/// A face belongs to a plane when its normal is within this angle (5°) of the plane's.
pub const PLANE_ANGLE_DEG: f64 = 5.0;
/// Plane directions holding less than this share of the area (2%) are not looked for. A
/// smooth patch has, somewhere, a 5° cone of normals holding a percent of the area: at 0.5%
/// such cones were taken for planes, and the generated part's 16% curved patch read as
/// 0.97–6.0% off the planes (once below a noisy cube's 1.7%, which made the part look
/// planar); at 2% it reads 7.5–22%, while shapes of planes read the same (their planes hold a
/// sixth or more of the area each). A shape of many small planes reads as curved and keeps
/// the CAD branch, the safe side.
pub const PLANE_MIN_SHARE: f64 = 0.02;
/// A direction whose faces have more than this share (15%) of their edges on other counted
/// faces is a strip, not a plane ([`curved_share_off_creases`]). A cylinder's side is made of
/// flat columns one quad wide: at 64 vertices around two neighbouring columns, 5.6° apart,
/// fall within one 5° direction and hold 3% of a rod's area, so before this test a 13k-face
/// rod read 0.37–0.41 curved and kept the CAD branch (3.2× / 2.6× the oracle's error at
/// σ = 0.1 / 0.3). One column has a third of its edges on its neighbours, two a sixth.
/// Measured on first-pass outputs: those strips 0.11–0.34 (cylinders and rods, 48–160
/// around); the planes of fandisk 0–0.16, of the generated part 0–0.21, of cubes and blocks
/// 0–0.09. At 0.15 the rods read 0.85–0.93 curved; where a CAD plane reads as a strip the
/// share grows by up to 0.09 (fandisk 0.26–0.37, parts 0.11–0.26, cubes and blocks under
/// 0.023), and none of the 152 other inputs of README "Parameters" crosses a threshold.
pub const PLANE_STRIP_MAX: f64 = 0.15;
/// At most this many planes are looked for.
pub const PLANE_MAX_COUNT: usize = 32;

/// The share of the area not on a few dominant planes: directions are found greedily (the
/// heaviest bin of the [`normal_spread`] histogram of the faces not yet assigned, refined to
/// the mean normal of the faces within 2 · [`PLANE_ANGLE_DEG`] of it); the faces within
/// [`PLANE_ANGLE_DEG`] of a direction are assigned to it, until a direction collects less than
/// [`PLANE_MIN_SHARE`] of the area or [`PLANE_MAX_COUNT`] were found. Read on the normals of a
/// first pass's output, where the noise is gone and creases are sharp: a cube ≈ 0, a part with
/// a curved patch ≈ its curved share, an organic shape ≈ 1. Parallel planes count as one
/// direction, which is what the shrinkage sees too.
pub fn curved_share(areas: &[f64], n: &[V3]) -> f64 {
    read_planes(None, areas, n).curved_share
}

/// [`curved_share`] (with the planes' [`PlaneReading::plane_rms_deg`]), and with `topo` the
/// strips left out of the planes: a direction whose faces have more than [`PLANE_STRIP_MAX`]
/// of their edges on other counted faces (a zero area is not counted) is no plane but a strip
/// of a curved surface; its faces stay out of later directions and count as curved.
fn read_planes(topo: Option<&Topology>, areas: &[f64], n: &[V3]) -> PlaneReading {
    let total: f64 = areas.iter().filter(|a| **a > 0.0).sum();
    if total <= 0.0 {
        return PlaneReading {
            curved_share: 1.0,
            plane_rms_deg: 0.0,
            read_share: 1.0,
        };
    }
    let cos_in = PLANE_ANGLE_DEG.to_radians().cos();
    let cos_refine = (2.0 * PLANE_ANGLE_DEG).to_radians().cos();
    let mut free: Vec<bool> = areas
        .iter()
        .zip(n)
        .map(|(&a, v)| a > 0.0 && norm(*v) > 0.5)
        .collect();
    let mean_near = |free: &[bool], d: V3, cos_min: f64| -> V3 {
        let mut s = [0.0; 3];
        for ((&a, v), _) in areas.iter().zip(n).zip(free).filter(|(_, &f)| f) {
            if dot(*v, d) >= cos_min {
                for c in 0..3 {
                    s[c] += a * v[c];
                }
            }
        }
        let l = norm(s);
        if l > 0.0 {
            [s[0] / l, s[1] / l, s[2] / l]
        } else {
            d
        }
    };
    let mut planar = 0.0;
    // Σ area · angle² over the faces of the counted planes.
    let mut squared_angles = 0.0;
    for _ in 0..PLANE_MAX_COUNT {
        let mut bins = vec![0.0f64; 6 * SPREAD_BINS * SPREAD_BINS];
        for ((&a, v), _) in areas.iter().zip(n).zip(&free).filter(|(_, &f)| f) {
            if let Some(b) = cube_map_bin(v) {
                bins[b] += a;
            }
        }
        let Some((top, _)) = bins
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .filter(|(_, &w)| w > 0.0)
        else {
            break;
        };
        // Start from the mean normal of the top bin, then refine twice.
        let mut d = [0.0; 3];
        for ((&a, v), _) in areas.iter().zip(n).zip(&free).filter(|(_, &f)| f) {
            if cube_map_bin(v) == Some(top) {
                for c in 0..3 {
                    d[c] += a * v[c];
                }
            }
        }
        let l = norm(d);
        d = [d[0] / l, d[1] / l, d[2] / l];
        for _ in 0..2 {
            d = mean_near(&free, d, cos_refine);
        }
        let mut share = 0.0;
        let mut on_plane = vec![false; areas.len()];
        for (((&a, v), f), p) in areas.iter().zip(n).zip(free.iter_mut()).zip(&mut on_plane) {
            if *f && dot(*v, d) >= cos_in {
                *f = false;
                *p = true;
                share += a;
            }
        }
        if !topo.is_some_and(|t| strip_fraction(t, areas, &on_plane) > PLANE_STRIP_MAX) {
            planar += share;
            squared_angles += areas
                .iter()
                .zip(n)
                .zip(&on_plane)
                .filter(|(_, &p)| p)
                .map(|((&a, v), _)| a * dot(*v, d).clamp(-1.0, 1.0).acos().powi(2))
                .sum::<f64>();
        }
        if share < PLANE_MIN_SHARE * total {
            break;
        }
    }
    PlaneReading {
        curved_share: (1.0 - planar / total).clamp(0.0, 1.0),
        plane_rms_deg: if planar > 0.0 {
            (squared_angles / planar).sqrt().to_degrees()
        } else {
            0.0
        },
        read_share: 1.0,
    }
}
