//! The hold-out check of the estimated α and r (not in the paper): a self-supervised test of
//! the rule against its neighbours, on the input alone.
//!
//! The rule that replaces eqs. (16) and (17) ([`crate::params::default_parameters`] and the
//! restarts of [`crate::denoise::run`]) was fitted on fandisk, bunny, igea and generated
//! shapes. On meshes unlike them it can be far from the oracle: a 5.8k-face cow under
//! Gaussian noise of σ = 0.1 along the normals came out at 17.2° from an input at 16.1°
//! (oracle 10.5°, at a twelfth of the rule's r), a 3k-face bone at 5.8° (oracle 3.1°, at a
//! quarter of its α).
//!
//! The check asks each candidate (α, r) to predict vertices it never saw. One vertex in
//! [`HOLDOUT_SHARE`], no two of them neighbours, is moved to the mean of its neighbours plus
//! fresh Gaussian noise along the vertex normal, of the level the input reads
//! ([`noise_level`]); the mesh so made is denoised at each candidate of [`HOLDOUT_GRID`]
//! around the rule's α and r, and each candidate scores the mean squared distance of those
//! vertices' outputs from their *noisy input* positions. Their outputs do not depend on
//! their own input noise, which is independent of everything else, so the score is the
//! squared error against the clean surface plus a constant (the noise's variance): the
//! principle of Noise2Self (Batson and Royer 2019) and of cross-validation. The fresh noise
//! keeps the held-out vertices as noisy as the others: held out at the bare mean of their
//! neighbours they were smoother than the rest, and the check then preferred candidates that
//! smooth too little (bunny, σ = 0.2: twice the α scored 0.3% better and gave 8.65° against
//! 5.53°).
//!
//! Under impulsive noise (inputs read as impulsive or spiky, on smooth shapes:
//! [`IMPULSE_HOLDOUT_MAX_FLATNESS`]; on CAD shapes without flat planes over r only:
//! [`IMPULSE_CAD_GRID`]) most vertices were never moved,
//! and the check asks instead how well each candidate puts back vertices it is shown moved:
//! one vertex in [`IMPULSE_HOLDOUT_SHARE`] of those that read unmoved (a detrended umbrella
//! offset under [`crate::params::IMPULSE_CANDIDATE_FACTOR`] times the median, and no
//! neighbour over it) is moved along its normal by a fresh impulse of the size the moved ones
//! read ([`hold_out_impulses`]), and each candidate of [`IMPULSE_GRID`] scores the mean squared
//! distance of those vertices' outputs from their input positions, which is their clean
//! surface (bone, 3k faces, 5% of the vertices moved: 2.46° at the rule's α, 0.84° at the
//! quarter the check took, oracle 0.60°). Each also scores the faces around those vertices:
//! their vertices were all unmoved, so their input normals are the clean ones, and the mean
//! squared distance of their output normals from those is the normal error itself. That
//! score is the patches' (below), with a margin of its own ([`IMPULSE_PATCH_MARGIN`]): bone
//! with 10% moved, 1.27° on the vertices' score, 1.09° on the faces' (oracle 0.92°).
//!
//! The score tracks the mean angle only roughly (scores within 2% of each other were up to
//! 29% apart in MSAE on bunny), so the rule's candidate stays unless another scores under
//! `1 −` [`HOLDOUT_MARGIN`] of it and below it by [`HOLDOUT_T`] standard errors of the
//! held-out vertices' paired differences. The check runs on meshes of
//! [`HOLDOUT_MIN_VERTICES`] ([`IMPULSE_HOLDOUT_MIN_VERTICES`] under impulsive noise) to
//! [`HOLDOUT_MAX_FACES`] faces: it costs one run per candidate and held-out mesh. Meshes
//! under [`HOLDOUT_FOLD_VERTICES`] vertices ([`IMPULSE_HOLDOUT_FOLD_VERTICES`]) hold out in
//! several disjoint folds ([`folds`]), so that a 300-face sphere holds out nearly all its
//! vertices once (σ = 0.2 along the normals: 12.16° at the rule's α, 5.57° at the half the
//! check took).
//!
//! **Patches.** A vertex's position says little of its faces' normals, which the mean angle
//! measures: on 16 Gaussian inputs made from smooth meshes outside `../shared/data`, the
//! vertices' scores ranked the candidates with a mean Spearman correlation of 0.87 to their
//! MSAE (bunny's six in `../shared/data`: 0.71). On smooth shapes ([`PATCH_MAX_FLATNESS`])
//! under Gaussian noise the check also holds out patches — a vertex and its neighbours, filled
//! from the vertices around them plus fresh noise ([`hold_out_patches`]) — and scores the
//! squared distance of the centre's faces' output normals from their input normals
//! ([`normal_errors`]): those normals never saw any noise the input normals carry, so that is
//! the error against the clean normals plus a constant, as above, but of normals (correlation
//! 0.97 on both). A candidate the patches put [`PATCH_T`] standard errors below the rule, and
//! the vertices [`PATCH_AGREE_T`] below too, is taken first (bone, σ = 0.3: 6.13° → 4.72°, the
//! oracle's 4.72°). Where the patches' filling took little but noise from the input
//! ([`patch_detail`] under [`PATCH_DETAIL_RATIO`]) the vertices need not agree (the 56k-face
//! bunny under σ = 0.2: 4.97° → 4.53°, oracle 4.45°). On a piecewise-flat shape whose first
//! output read mostly curved the patches only rank the candidates the vertices would take
//! ([`PatchUse::Rank`]: the CAD airplane under σ = 0.2, 5.65° → 4.63°, oracle 4.59°).
//!
//! **Rounds.** Under Gaussian noise, where the grid takes another candidate, the grid is run
//! again around it and scored against it, up to [`HOLDOUT_ROUNDS`] rounds: on coarse shapes
//! the oracle lay past the grid's corner (a 320-face torus under σ = 0.2: 14.39° after one
//! round, 7.11° after three).

use crate::denoise::{DenoiseOptions, Problem};
use crate::error::Result;
use crate::mesh::Mesh;
use crate::operators::V3;

/// One vertex in this many is held out (at most; the held-out ones are no two neighbours).
pub const HOLDOUT_SHARE: usize = 8;

/// The candidates, as factors on the rule's α and r; the first is the rule's own. Measured on
/// 20 inputs from five meshes outside `../shared/data` (airplane, bone, cow and two bunnies
/// of 3k–56k faces, σ = 0.1–0.3 along normals and isotropic): the oracle's α was 0.003–1.4×
/// the rule's, its r from under 0.001× to 2×, and the check took 6 of the 8 other candidates
/// somewhere. Where a restart of [`crate::denoise::run`] replaced the rule's α and r (a
/// reading of the first pass's output), the first round scores the rule's own as one more
/// candidate ([`select`]): a 1.1k-vertex cone under σ = 0.3, 2.98° → 2.13°. Not under
/// impulsive noise, where the rule's larger α won on the faces' score and two lenses came
/// out worse (README, "The rule's own α and r as a candidate").
pub const HOLDOUT_GRID: [(f64, f64); 9] = [
    (1.0, 1.0),
    (0.5, 1.0),
    (0.25, 1.0),
    (1.0, 0.25),
    (0.5, 0.25),
    (0.25, 0.25),
    (1.0, 0.0625),
    (0.5, 0.0625),
    (0.25, 0.0625),
];

/// Another candidate replaces the rule's only where its score is under `1 −` this times the
/// rule's. On the 12 inputs of fandisk and bunny under Gaussian noise in `../shared/data`,
/// where the rule is within 5% of the oracle, the best other candidate scored 0.973–1.033×
/// the rule's (at 0.973, bunny isotropic σ = 0.3; in a prototype with other draws, one at
/// 0.999 was 29% worse in MSAE); on the 20 Gaussian inputs outside, the 13 candidates taken
/// scored 0.855–0.943×.
pub const HOLDOUT_MARGIN: f64 = 0.05;

/// Meshes with fewer vertices are not checked: too few held out to tell the candidates apart.
pub const HOLDOUT_MIN_VERTICES: usize = 32;

/// Meshes with fewer vertices hold out in several folds, disjoint, until the folds hold out
/// one in [`HOLDOUT_SHARE`] of this many vertices (100) or [`HOLDOUT_MAX_FOLDS`] are made;
/// each candidate runs on every fold and scores all the folds' held-out vertices together.
pub const HOLDOUT_FOLD_VERTICES: usize = 800;

/// At most this many folds (with [`HOLDOUT_SHARE`] = 8, nearly every vertex of a small mesh
/// is held out once).
pub const HOLDOUT_MAX_FOLDS: usize = 8;

/// Under impulsive noise one vertex in this many of those read unmoved gets a fresh impulse
/// (few, so that the input's share of moved vertices hardly changes).
pub const IMPULSE_HOLDOUT_SHARE: usize = 32;

/// Under impulsive noise meshes with fewer vertices are not checked. It was 400, from before
/// the folds, the faces' scores and the CAD shapes without flat planes; at 32, of the 170
/// coarse impulsive inputs (26–602 vertices, 5–30% moved) 14 changed, 12 better: a lens of
/// 107 vertices with 5% / 10% / 20% moved, 10.59° / 10.46° / 11.25° → 3.10° / 3.36° / 3.25°
/// (its inputs 3.23° / 5.75° / 6.79°); worse, a 296-vertex sphere with 5% moved, 2.10° →
/// 3.97° (input 3.36°), at α / 16 and r / 4.
pub const IMPULSE_HOLDOUT_MIN_VERTICES: usize = 32;

/// Under impulsive noise meshes with fewer vertices hold out in several folds (at most
/// [`HOLDOUT_MAX_FOLDS`]), until the folds give about 200 impulses. At 1,600 (about 50) the
/// 3k-face bone with 20% moved held out 58, too few for its best candidate to stand out
/// (t = −1.5, 3.70° kept; held out in 4 folds, 2.54°, oracle 2.37°). Measured on the impulsive
/// inputs outside and the bumpy and other generated shapes: 8 outputs better, 3 worse (bone
/// with 10% moved, 1.09° → 1.27°).
pub const IMPULSE_HOLDOUT_FOLD_VERTICES: usize = 6400;

/// How many folds a mesh of `n` vertices holds out in, where one fold suffices from
/// `fold_vertices` up.
pub fn folds(n: usize, fold_vertices: usize) -> usize {
    fold_vertices.div_ceil(n.max(1)).clamp(1, HOLDOUT_MAX_FOLDS)
}

/// Under impulsive noise shapes of this flatness and up (CAD shapes) are checked only where
/// the rule's first output reads no flat planes ([`without_flat_planes`]), and over r only
/// ([`IMPULSE_CAD_GRID`]). On a shape of planes the vertices that read unmoved lie on the
/// planes, away from the creases, and putting impulses back there tells nothing of what a
/// candidate does to the creases. On the generated CAD shapes with 10–30% moved (2.2k–9k
/// faces), with the moved vertices read on the plain offsets, the check over
/// [`IMPULSE_GRID`] took another candidate on 8 and 6 of them were worse, up to 3.8× (a lens
/// with 10% moved by a whole edge, 1.25° → 4.74°, at 4× α and t = −5.6); read on the
/// detrended ones, 4 of 8 were worse (a bullet with 10% moved by an edge, 0.46° → 4.05°). It
/// mended the CAD airplane (3.11° → 1.65° with 5% moved, oracle then 1.53°). Scored on the
/// held-out vertices' faces too ([`IMPULSE_PATCH_MARGIN`]), the airplane gained on 3 of its 4
/// (with 10% moved 3.02° → 2.01°), but of the 19 generated CAD inputs it changed 14 were
/// worse (a bullet with 10% moved by a whole edge 0.46° → 4.40°, a cube with 5% moved 0.05°
/// → 0.74°).
pub const IMPULSE_HOLDOUT_MAX_FLATNESS: f64 = 0.5;

/// The candidates under impulsive noise on a CAD shape without flat planes
/// ([`without_flat_planes`]), as factors on the rule's α and r: r only. There the impulses
/// held out lie on curved surface, as on a smooth shape, and r sets how that surface stands
/// the filter (the curved restart's r, [`crate::params::CURVED_IMPULSIVE_R_FACTOR`]: past it
/// the sides are cut into facets); α sets what a crease stands, of which they say nothing.
/// On the CAD airplane (10.8k faces; 5% / 10% / 20% moved) the check takes r / 16: 3.11° /
/// 3.02° / 3.35° → 1.33° / 1.30° / 2.03° (oracle 1.30° / 1.30° / 2.03°). Over
/// [`IMPULSE_GRID`] it made 5 of 12 generated lenses worse (one with 10% moved by a whole
/// edge, 0.60° → 3.69°, at a quarter of α); over r only it changed 13 of the 35 lenses of
/// 2k–33k faces (5–30% moved), all better (a 2k-face lens with 10% moved 2.06° → 0.89°).
/// Finer, r × 2^−k to r / 32, it took r / 32 on the airplane: 1.57° / 2.35° with 10% / 20%
/// moved. The airplane's r / 16 with 10% moved lies 5% below where the ALM stops converging
/// (r × 1.05 there: 2.29°, unconverged after 300 iterations); the rule's r was flat about it
/// (3.02°, within 3% at α or r ± 5%).
pub const IMPULSE_CAD_GRID: [(f64, f64); 3] = [(1.0, 1.0), (1.0, 0.25), (1.0, 0.0625)];

/// Whether the rule's first output, on a CAD shape under impulsive noise, reads no flat
/// planes ([`crate::params::planes_off_creases`]): none at all (every face off the crease
/// bands curved), or "planes" whose normals sweep past [`crate::params::PLANE_RMS_CURVED_DEG`]
/// (bands of a gently curved surface, as on the airplane: 3.1–3.4°), on enough of the area
/// to trust the reading ([`crate::params::PLANE_READ_SHARE_FULL`]). The generated shapes of
/// planes and curved sides (a part, a cube, a capped cylinder, a bullet, a stepped shaft)
/// read 0.6–1.8° under impulsive noise, and a lens (two caps meeting at a rim) reads none.
pub fn without_flat_planes(report: &crate::denoise::DenoiseReport) -> bool {
    match (
        report.curved_share,
        report.plane_rms_deg,
        report.plane_read_share,
    ) {
        (Some(curved), Some(rms), Some(read)) => {
            read >= crate::params::PLANE_READ_SHARE_FULL
                && (curved >= 1.0 || rms >= crate::params::PLANE_RMS_CURVED_DEG)
        }
        _ => false,
    }
}

/// The candidates under impulsive noise, as factors on the rule's α and r; the first is the
/// rule's own. On the 18 impulsive inputs made from the five meshes outside and tuned (5–30%
/// of the vertices moved), the oracle's α was 0.002–2.8× the rule's and its r from under
/// 0.001× to 1.1×: the grid reaches up in α too (a plain sphere with 10% moved by a whole
/// edge: 4× α, 1.88° → 0.79°).
pub const IMPULSE_GRID: [(f64, f64); 8] = [
    (1.0, 1.0),
    (4.0, 1.0),
    (0.25, 1.0),
    (0.0625, 1.0),
    (1.0, 0.25),
    (4.0, 0.25),
    (0.25, 0.25),
    (0.0625, 0.25),
];

/// A candidate replaces the rule's only where the held-out vertices' paired differences put
/// it below the rule's by this many standard errors too (the impulses' scores are heavy-tailed:
/// in a prototype on a 5.8k-face cow with 5% moved a candidate scored 0.90× the rule's at
/// 0.46 standard errors, and was 12% worse in MSAE). The candidates taken on the inputs
/// outside stood 2.4–7.2 standard errors below under Gaussian noise, 4.6–32.6 under
/// impulsive noise.
pub const HOLDOUT_T: f64 = 2.0;

/// Where fewer vertices than this are held out (in all the folds), a candidate needs
/// [`HOLDOUT_T_FEW`] standard errors rather than [`HOLDOUT_T`].
pub const HOLDOUT_FEW: usize = 100;

/// Measured on the 170 coarse shapes (40–1,200 faces, σ = 0.1–0.3 and 10% moved), replaying
/// the choice on every candidate's MSAE: at 2 standard errors the folds changed 64 outputs,
/// 45 better, and left 9 worse than their input (a cylinder of 8 sides with 10% moved, 7.65° →
/// 12.80° from an input at 7.95°, at t = −2.2 on 32 vertices); at 3, 48 changed, 36 better,
/// 8 worse than their input, the geometric mean of output over input 0.3884× against
/// 0.3835×.
pub const HOLDOUT_T_FEW: f64 = 3.0;

/// Rounds of the grid at most, under Gaussian noise: where a round takes another candidate
/// than its base, the next round runs the grid around that one, scored against it (the
/// candidates scored already are not run again). The oracle's α and r lay past the grid's
/// corner on coarse shapes: on the 170 coarse shapes 11 outputs changed with 3 rounds, 9
/// better (a torus of 320 faces under σ = 0.2 along the normals, 14.39° → 7.11°; input
/// 19.88°); 2 rounds left 4 of those short of where 3 took them. Under impulsive noise a
/// second round made 5 of the 6 generated outputs it changed worse (a bumpy sphere with 10%
/// moved by a whole edge, 2.77° → 3.43°), so there is one.
pub const HOLDOUT_ROUNDS: usize = 3;

/// Meshes with more faces are not checked: the candidates' runs cost nine times the
/// denoising. The rule was fitted on meshes of 13k–269k faces, where it is within 6% of the
/// oracle on `../shared/data`; it strayed most on coarse meshes, where the check is cheap.
pub const HOLDOUT_MAX_FACES: usize = 150_000;

/// The median of `|N(0, 1)|` times `√(7/6)`: an umbrella offset ([`crate::params::height_noise`])
/// of Gaussian noise σ along the normals reads σ times this (the vertex's own noise less the
/// mean of its six neighbours'). Measured at σ = 0.2 on the 12 inputs of fandisk, bunny,
/// igea, airplane, bone and bunny10k: 0.71–0.79 times σ.
pub const UMBRELLA_READING: f64 = 0.728_5;

/// Fixed seed of the held-out vertices and their noise: the check is deterministic.
pub const HOLDOUT_SEED: u64 = 0x5EED_0DD5;

/// The noise level σ (in units of the local mean edge length) the input reads: the lowest of
/// its umbrella, fitted and detrended height-noise medians over [`UMBRELLA_READING`].
pub fn noise_level(estimate: &crate::params::Estimate) -> f64 {
    let mut reading = estimate.umbrella_height_noise.0;
    for r in [
        estimate.fitted_height_noise,
        estimate.detrended_height_noise,
    ]
    .into_iter()
    .flatten()
    {
        if r.0 > 0.0 {
            reading = reading.min(r.0);
        }
    }
    reading / UMBRELLA_READING
}

/// Which noise the check models: Gaussian noise on every vertex, or impulses on a few.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Mode {
    Gaussian,
    Impulsive,
}

/// Whether the hold-out check may run on a problem, and in which mode: α and r both
/// estimated, and a size in [[`HOLDOUT_MIN_VERTICES`] vertices, [`HOLDOUT_MAX_FACES`]
/// faces] ([`IMPULSE_HOLDOUT_MIN_VERTICES`] under impulsive noise: inputs read impulsive or
/// spiky). Whether it runs is [`checks`], on the rule's output.
pub fn applies(problem: &Problem, opts: &DenoiseOptions) -> Option<Mode> {
    let e = &problem.estimate;
    let n = problem.topology.n_vertices;
    if !opts.holdout
        || opts.alpha.is_some()
        || opts.r.is_some()
        || problem.topology.n_faces > HOLDOUT_MAX_FACES
    {
        return None;
    }
    if e.impulsive || e.spiky {
        (n >= IMPULSE_HOLDOUT_MIN_VERTICES).then_some(Mode::Impulsive)
    } else {
        (n >= HOLDOUT_MIN_VERTICES && noise_level(e) > 0.0).then_some(Mode::Gaussian)
    }
}

/// Whether the check that [`applies`] in `mode` runs, given the rule's output: always, but
/// under impulsive noise on a CAD shape ([`IMPULSE_HOLDOUT_MAX_FLATNESS`]), which is checked
/// only [`without_flat_planes`].
pub fn checks(problem: &Problem, mode: Mode, rule: &crate::denoise::DenoiseReport) -> bool {
    mode == Mode::Gaussian
        || problem.estimate.flatness < IMPULSE_HOLDOUT_MAX_FLATNESS
        || without_flat_planes(rule)
}

/// A mesh with vertices held out: `positions` (the normalised frame of the problem it was
/// made from) and the held-out vertices.
#[derive(Debug, Clone)]
pub struct HeldOut {
    pub positions: Vec<V3>,
    pub vertices: Vec<u32>,
}

/// A vertex's neighbours, their mean, its mean edge length and its area-weighted unit normal
/// (zero where its faces have no area); `None` for a vertex without neighbours.
struct Star {
    ring: Vec<u32>,
    mean: V3,
    edge: f64,
    normal: V3,
}

fn star(
    topology: &crate::topology::Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    v: usize,
) -> Option<Star> {
    use crate::operators::{cross, norm, sub};
    let ring = crate::params::ring(topology, faces, v);
    if ring.is_empty() {
        return None;
    }
    let p = positions[v];
    let (mut mean, mut edge) = ([0.0; 3], 0.0);
    for &w in &ring {
        let q = positions[w as usize];
        for k in 0..3 {
            mean[k] += q[k];
        }
        edge += norm(sub(q, p));
    }
    let k = ring.len() as f64;
    let mut normal = [0.0; 3];
    for &f in topology.faces_of_vertex(v) {
        let [a, b, c] = faces[f as usize].map(|u| positions[u as usize]);
        let n = cross(sub(b, a), sub(c, a));
        for k in 0..3 {
            normal[k] += n[k];
        }
    }
    let len = norm(normal);
    Some(Star {
        ring,
        mean: mean.map(|c| c / k),
        edge: edge / k,
        normal: if len > 0.0 {
            normal.map(|c| c / len)
        } else {
            [0.0; 3]
        },
    })
}

/// `0..n` in a random order drawn from `rng` (Fisher-Yates).
fn shuffled(n: usize, rng: &mut crate::noise::Rng) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        order.swap(i, j);
    }
    order
}

/// Takes vertices in a seeded random order, each one not `blocked` with neighbours, up to
/// `max`; blocks its neighbours; `place` says where it goes. Returns the positions and the
/// vertices taken (ascending).
fn take_vertices(
    topology: &crate::topology::Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    mut blocked: Vec<bool>,
    max: usize,
    seed: u64,
    place: &mut dyn FnMut(&mut crate::noise::Rng, V3, &Star) -> V3,
) -> HeldOut {
    let n = positions.len();
    let mut rng = crate::noise::Rng::new(seed);
    let order = shuffled(n, &mut rng);
    let mut vertices = Vec::with_capacity(max + 1);
    let mut out = positions.to_vec();
    for v in order {
        if vertices.len() >= max {
            break;
        }
        if blocked[v] {
            continue;
        }
        let Some(st) = star(topology, faces, positions, v) else {
            continue;
        };
        out[v] = place(&mut rng, positions[v], &st);
        blocked[v] = true;
        for &w in &st.ring {
            blocked[w as usize] = true;
        }
        vertices.push(v as u32);
    }
    vertices.sort_unstable();
    HeldOut {
        positions: out,
        vertices,
    }
}

/// Holds out vertices of `positions` (a mesh of `topology` and `faces`), for Gaussian noise,
/// in `folds` disjoint folds: in each, in a seeded random order, each vertex with neighbours,
/// none held out yet in that fold and not held out in an earlier one goes, up to one in
/// [`HOLDOUT_SHARE`]; it moves to the mean of its neighbours plus `sigma` times its mean edge
/// length times a standard normal deviate, along its area-weighted normal. The first fold is
/// the same whatever `folds` is.
pub fn hold_out(
    topology: &crate::topology::Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    sigma: f64,
    seed: u64,
    folds: usize,
) -> Vec<HeldOut> {
    let n = positions.len();
    take_folds(
        topology,
        faces,
        positions,
        &vec![false; n],
        n / HOLDOUT_SHARE,
        seed,
        folds,
        &mut |rng, _, st| {
            let d = sigma * st.edge * rng.gaussian();
            if d.is_finite() {
                std::array::from_fn(|k| st.mean[k] + d * st.normal[k])
            } else {
                st.mean
            }
        },
    )
}

/// [`take_vertices`] in `folds` disjoint folds (seeds `seed`, `seed + 1`, …): a fold takes
/// no vertex `blocked` nor taken by an earlier fold. Empty folds are left out.
#[allow(clippy::too_many_arguments)]
fn take_folds(
    topology: &crate::topology::Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    blocked: &[bool],
    max: usize,
    seed: u64,
    folds: usize,
    place: &mut dyn FnMut(&mut crate::noise::Rng, V3, &Star) -> V3,
) -> Vec<HeldOut> {
    let mut taken = blocked.to_vec();
    let mut out = Vec::with_capacity(folds);
    for fold in 0..folds {
        let held = take_vertices(
            topology,
            faces,
            positions,
            taken.clone(),
            max,
            seed.wrapping_add(fold as u64),
            place,
        );
        if held.vertices.is_empty() {
            break;
        }
        for &v in &held.vertices {
            taken[v as usize] = true;
        }
        out.push(held);
    }
    out
}

/// Holds out vertices of `positions` for impulsive noise: the vertices whose detrended
/// umbrella offset ([`crate::params::umbrella_offsets`] over the `areas` and the
/// neighbour-averaged `normals`, less its ring's median: [`crate::params::detrended`], which
/// takes away the bend and the bumps) is over [`crate::params::IMPULSE_CANDIDATE_FACTOR`]
/// times the median read as moved; up to one in [`IMPULSE_HOLDOUT_SHARE`] of the others, none
/// of them neighbours nor beside a moved one, is moved along its normal, up or down at random,
/// by its mean edge length times the moved ones' root mean square offset, in `folds`
/// disjoint folds (as [`hold_out`]). Returns that level too; `None` where no vertex reads
/// moved.
///
/// The impulses are all of one size: drawn from a Gaussian, most were too small to tell the
/// candidates apart, and the scores' paired differences stood 1.8–2.3 standard errors off
/// where one size put them 2.0–4.9 off (airplane, bunny10k). Read on the detrended offsets,
/// a bumpy surface's vertices on bumps are not taken for moved ones, and more of them get
/// impulses (bone with 10% moved: 1.27° → 1.09°; a jittered sphere with 10% moved kept the
/// rule's 0.56° where the plain offsets took a candidate at 0.67°).
pub fn hold_out_impulses(
    topology: &crate::topology::Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    areas: &[f64],
    normals: &[V3],
    seed: u64,
    folds: usize,
) -> Option<(Vec<HeldOut>, f64)> {
    let smooth =
        crate::params::smooth_normals(topology, areas, normals, crate::params::FEATURE_PASSES);
    let umbrella = crate::params::umbrella_offsets(topology, positions, faces, areas, &smooth);
    drop(smooth);
    let offsets = crate::params::detrended(topology, faces, &umbrella);
    drop(umbrella);
    let mut magnitudes: Vec<f64> = offsets.iter().flatten().map(|o| o.abs()).collect();
    if magnitudes.is_empty() {
        return None;
    }
    let k = magnitudes.len() / 2;
    let (_, median, _) = magnitudes.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    let threshold = crate::params::IMPULSE_CANDIDATE_FACTOR * *median;
    let n = positions.len();
    let mut blocked = vec![false; n];
    let (mut count, mut sum) = (0usize, 0.0);
    for (v, o) in offsets.iter().enumerate() {
        match o {
            Some(o) if o.abs() > threshold => {
                count += 1;
                sum += o * o;
                blocked[v] = true;
                if let Some(st) = star(topology, faces, positions, v) {
                    for &w in &st.ring {
                        blocked[w as usize] = true;
                    }
                }
            }
            Some(_) => {}
            None => blocked[v] = true,
        }
    }
    if count == 0 {
        return None;
    }
    let sigma = (sum / count as f64).sqrt();
    let held = take_folds(
        topology,
        faces,
        positions,
        &blocked,
        n / IMPULSE_HOLDOUT_SHARE,
        seed,
        folds,
        &mut |rng, p, st| {
            let sign = if rng.below(2) == 0 { -1.0 } else { 1.0 };
            let d = sign * sigma * st.edge;
            if d.is_finite() {
                std::array::from_fn(|k| p[k] + d * st.normal[k])
            } else {
                p
            }
        },
    );
    Some((held, sigma))
}

/// A mesh with patches held out: `positions` (the normalised frame of the problem it was
/// made from) and, for each patch, the faces whose three vertices it holds out.
#[derive(Debug, Clone)]
pub struct HeldOutPatches {
    pub positions: Vec<V3>,
    pub patches: Vec<Vec<u32>>,
    /// Σ over the patches' vertices of the squared offset of their input position from the
    /// filling (before its fresh noise), along the vertex normal, in units of the local mean
    /// edge length; and how many vertices that sums ([`patch_detail`] reads it).
    pub fill_offsets: (f64, usize),
}

/// Holds out patches of `positions` for Gaussian noise, in folds (seeds `seed`, `seed + 1`,
/// …) until `target` patches are or `max_folds` folds: a patch is a vertex and its
/// neighbours; in a fold, in a seeded random order, each vertex with neighbours, none of
/// whose neighbourhood to [`PATCH_SEPARATION`] edges holds a patch centre yet and not a
/// centre in an earlier fold, is a centre. The patch's vertices are filled from the vertices
/// around it (Jacobi sweeps of the mean of the neighbours, [`PATCH_FILL_SWEEPS`]) plus
/// `sigma` times their mean edge length times a standard normal deviate along their normal;
/// the faces scored are those with all three vertices in the patch (the centre's). Their
/// output normals then never saw the patch's input noise, nor does anything else in the
/// held-out mesh.
pub fn hold_out_patches(
    topology: &crate::topology::Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    sigma: f64,
    seed: u64,
    target: usize,
    max_folds: usize,
) -> Vec<HeldOutPatches> {
    let n = positions.len();
    let mut centre_taken = vec![false; n];
    let mut out: Vec<HeldOutPatches> = Vec::new();
    let mut total = 0;
    for fold in 0..max_folds {
        if total >= target {
            break;
        }
        let mut rng = crate::noise::Rng::new(seed.wrapping_add(fold as u64));
        let order = shuffled(n, &mut rng);
        let mut blocked = vec![false; n];
        let (mut seen, mut stamp) = (vec![0u32; n], 0u32);
        let mut pos = positions.to_vec();
        let mut patches = Vec::new();
        let mut in_patch = vec![false; n];
        let mut members_all: Vec<Vec<u32>> = Vec::new();
        for v in order {
            if blocked[v] || centre_taken[v] {
                continue;
            }
            let ring = crate::params::ring(topology, faces, v);
            if ring.is_empty() {
                continue;
            }
            // Block everything within PATCH_SEPARATION edges (a search of its own: a vertex
            // another patch blocked still leads on).
            stamp += 1;
            seen[v] = stamp;
            blocked[v] = true;
            let mut frontier = vec![v as u32];
            for _ in 0..PATCH_SEPARATION {
                let mut next = Vec::new();
                for &u in &frontier {
                    for w in crate::params::ring(topology, faces, u as usize) {
                        if seen[w as usize] != stamp {
                            seen[w as usize] = stamp;
                            blocked[w as usize] = true;
                            next.push(w);
                        }
                    }
                }
                frontier = next;
            }
            centre_taken[v] = true;
            let mut members = ring.clone();
            members.push(v as u32);
            for &u in &members {
                in_patch[u as usize] = true;
            }
            let scored: Vec<u32> = topology
                .faces_of_vertex(v)
                .iter()
                .copied()
                .filter(|&f| faces[f as usize].iter().all(|&u| in_patch[u as usize]))
                .collect();
            patches.push(scored);
            members_all.push(members);
        }
        if patches.is_empty() {
            break;
        }
        // Fill: start each patch vertex at its neighbours' mean of the input, then sweep.
        let members: Vec<u32> = members_all.iter().flatten().copied().collect();
        let rings: Vec<Vec<u32>> = members
            .iter()
            .map(|&u| crate::params::ring(topology, faces, u as usize))
            .collect();
        for _ in 0..PATCH_FILL_SWEEPS {
            let next: Vec<V3> = rings
                .iter()
                .map(|ring| {
                    let mut m = [0.0; 3];
                    for &w in ring {
                        for k in 0..3 {
                            m[k] += pos[w as usize][k];
                        }
                    }
                    m.map(|c| c / ring.len().max(1) as f64)
                })
                .collect();
            for (&u, p) in members.iter().zip(next) {
                pos[u as usize] = p;
            }
        }
        let filled = pos.clone();
        let mut fill_offsets = (0.0, 0usize);
        for &u in &members {
            if let Some(st) = star(topology, faces, &filled, u as usize) {
                let off = crate::operators::sub(positions[u as usize], filled[u as usize]);
                let h = crate::operators::dot(off, st.normal) / st.edge;
                if h.is_finite() {
                    fill_offsets.0 += h * h;
                    fill_offsets.1 += 1;
                }
                let d = sigma * st.edge * rng.gaussian();
                if d.is_finite() {
                    pos[u as usize] =
                        std::array::from_fn(|k| filled[u as usize][k] + d * st.normal[k]);
                }
            }
        }
        total += patches.len();
        out.push(HeldOutPatches {
            positions: pos,
            patches,
            fill_offsets,
        });
    }
    out
}

/// Patch centres are more than this many edges apart: a patch's filling reads its vertices'
/// neighbours, two edges from its centre at most, and no other patch's vertex is there.
pub const PATCH_SEPARATION: usize = 3;

/// Jacobi sweeps of the patches' filling.
pub const PATCH_FILL_SWEEPS: usize = 20;

/// Patches are held out only on smooth shapes (flatness under this) and under Gaussian
/// noise. The filling rounds whatever lies inside a patch, and on a shape of planes that is
/// a crease: fandisk under σ = 0.1 along the normals, the patches took half the α, 2.44°
/// against the rule's 1.11°.
pub const PATCH_MAX_FLATNESS: f64 = 0.5;

/// What the held-out patches' score does in the choice, under Gaussian noise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum PatchUse {
    /// No patches are held out (shapes of planes).
    None,
    /// A candidate the patches put clearly below the rule comes first
    /// ([`Selection::choose_with`]; smooth shapes).
    Choose,
    /// The vertices' score alone says whether the rule's α and r are replaced; of the
    /// candidates it would take, the patches' score picks the one (a piecewise-flat shape
    /// whose first output is mostly curved: [`patch_use`]).
    Rank,
}

/// What the check under Gaussian noise does with patches ([`hold_out_patches`]): on smooth
/// shapes ([`PATCH_MAX_FLATNESS`]) they choose ([`PatchUse::Choose`]); on a piecewise-flat
/// shape whose first output read mostly curved, so that the curved restart was taken
/// ([`crate::denoise::DenoiseReport::curved_restart`]), they only rank
/// ([`PatchUse::Rank`]): its surface is curved sides between few creases, as a smooth
/// shape's is, and there the vertices' score reads positions, alike where the normals are
/// not; the patches' filling rounds the creases, so they do not decide alone. Shapes of
/// planes hold out none. The airplane of pymeshlab (10.8k faces, flatness 1.00, 79% of its
/// first output curved) under σ = 0.2 along the normals: the vertices' three best scored
/// 0.808–0.818 of the rule's, their E_v2 within 1% of each other, their MSAE 5.65°, 5.63°
/// and 4.63°; the vertices alone took the first, the patches rank the third first (oracle
/// 4.59°).
pub fn patch_use(problem: &Problem, mode: Mode, rule: &crate::denoise::DenoiseReport) -> PatchUse {
    if mode != Mode::Gaussian {
        PatchUse::None
    } else if problem.estimate.flatness < PATCH_MAX_FLATNESS {
        PatchUse::Choose
    } else if rule.curved_restart {
        PatchUse::Rank
    } else {
        PatchUse::None
    }
}

/// Patches are held out in folds (at most [`HOLDOUT_MAX_FOLDS`]) until this many are.
pub const PATCH_TARGET: usize = 1000;

/// A candidate is taken on the patches' score where that is this many standard errors of
/// the patches' paired differences below the rule's …
pub const PATCH_T: f64 = 2.0;

/// Under impulsive noise a candidate is taken on the patches' score (the held-out impulses'
/// faces) only where that is under `1 −` this times the rule's. Without it, plain and
/// jittered spheres of 6.9k faces with 30% moved took 4× α at 0.95× the rule's face score
/// (1.63° → 2.62°, 1.85° → 2.89°); the candidates the faces took elsewhere scored 0.08–0.71×.
pub const IMPULSE_PATCH_MARGIN: f64 = 0.1;

/// … and its vertex score is this many below the rule's too. The patches' filling rounds
/// detail as small as a patch, and the patches alone then prefer smoothing it away: on the
/// 28 bumpy spheres under Gaussian noise that moved 14 outputs the wrong way (bumps three
/// edges wide under σ = 0.05: 4.84° → 6.36°); with the vertices agreeing, 4. A vertex score
/// under the rule's agrees too, however few standard errors: bone under σ = 0.2 along the
/// normals, where the patches put half the α 7.2 standard errors below the rule and the
/// vertices 0.6 (at 0.984 of its score), went 5.24° → 4.32° (oracle 4.03°).
pub const PATCH_AGREE_T: f64 = 1.0;

/// … unless the patches read no detail of their own size ([`patch_detail`] under this):
/// then the vertices need not agree. Where the input stands off the patches' filling by
/// little more than the noise the check adds, the filling took nothing from it but noise and
/// the patches' score is the one to trust; the vertices' score reads positions, which say
/// little of the normals, and on a fine organic mesh it prefers the rule while the normals
/// prefer less smoothing. Measured (`eval`, the default against a build without the
/// agreement): of the 20 Gaussian inputs outside, 4 changed, all better: the 56k-face bunny
/// under σ = 0.1 / 0.2 / 0.3, 3.627 / 4.973 / 5.646° → 3.509 / 4.534 / 5.205° (oracle 3.365
/// / 4.454 / 5.136°), read 2.76 / 1.64 / 1.46, and bone under σ = 0.2, 4.319° → 4.226°,
/// read 2.84. Of the 136 Gaussian inputs generated (`generate-set`), 4 changed: better a
/// 559-vertex bullet under σ = 0.1 (2.44° → 2.03°, read 7.9) and a 360-vertex torus under
/// σ = 0.3 (6.56° → 6.09°, 3.4); worse a bumpy sphere of 3.5k vertices under σ = 0.1
/// (6.70° → 8.02°, read 3.52: bumps a few edges wide) and a 1.8k-vertex scanned surface under
/// isotropic σ = 0.3 (11.65° → 12.06°, 2.09). The plain spheres read 1.5–4.5, the more the
/// coarser the sphere and the lower the noise (the filling cuts across the curvature), so the
/// threshold stays low.
pub const PATCH_DETAIL_RATIO: f64 = 3.0;

/// The detail the patches' filling took from the input, against the noise the check adds:
/// the mean over the patches' vertices of their squared input offset from the filling along
/// the normal ([`HeldOutPatches::fill_offsets`]) over `sigma²` (both in units of the local
/// mean edge length). Gaussian noise of σ along the normals reads a little over 1 (the
/// vertex's own noise, and the share of its neighbours' that the filling keeps: 1.29 on a
/// fine sphere); detail at the patches' scale, or curvature the filling cuts across, adds to
/// it. `None` where there are no
/// patches or `sigma` is not positive.
pub fn patch_detail(patches: &[HeldOutPatches], sigma: f64) -> Option<f64> {
    let (sum, count) = patches.iter().fold((0.0, 0usize), |(s, c), p| {
        (s + p.fill_offsets.0, c + p.fill_offsets.1)
    });
    (count > 0 && sigma > 0.0).then(|| sum / count as f64 / (sigma * sigma))
}

/// Whether a candidate taken on the patches' score needs the vertices' score to agree
/// ([`PATCH_AGREE_T`]): unless the patches read under [`PATCH_DETAIL_RATIO`]
/// ([`patch_detail`]; `None`, no patches, keeps the agreement).
pub fn vertices_must_agree(patch_detail: Option<f64>) -> bool {
    patch_detail.is_none_or(|d| d >= PATCH_DETAIL_RATIO)
}

/// Each patch's mean squared distance of its scored faces' output unit normals from their
/// input unit normals.
pub fn normal_errors(
    patches: &[Vec<u32>],
    faces: &[[u32; 3]],
    output: &[V3],
    input_normals: &[V3],
) -> Vec<f64> {
    use crate::operators::{cross, norm, sub};
    patches
        .iter()
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut e = 0.0;
            for &f in p {
                let [a, b, c] = faces[f as usize].map(|u| output[u as usize]);
                let x = cross(sub(b, a), sub(c, a));
                let l = norm(x);
                let nrm = if l > 0.0 { x.map(|c| c / l) } else { [0.0; 3] };
                let d = sub(nrm, input_normals[f as usize]);
                e += crate::operators::dot(d, d);
            }
            e / p.len() as f64
        })
        .collect()
}

/// Each held-out vertex's squared distance from its output position to its input position
/// (both in the normalised frame); the score is their mean.
pub fn errors(held_out: &[u32], output: &[V3], noisy: &[V3]) -> Vec<f64> {
    held_out
        .iter()
        .map(|&v| {
            let d = crate::operators::sub(output[v as usize], noisy[v as usize]);
            crate::operators::dot(d, d)
        })
        .collect()
}

/// One candidate of the check: its α, r, score (mean squared error at the held-out
/// vertices) and how many standard errors of the paired differences it is below the rule's
/// (`t`, negative where it scores better; 0 for the rule's own).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Candidate {
    pub alpha: f64,
    pub r: f64,
    pub score: f64,
    pub t: f64,
    /// The patches' score (mean squared distance of the held-out patches' output face
    /// normals from their input normals, [`normal_errors`]) and its paired t against the
    /// rule's; `None` where no patches were held out ([`PATCH_MAX_FLATNESS`]). Under
    /// impulsive noise, of the held-out vertices' faces.
    pub patch_score: Option<f64>,
    pub patch_t: Option<f64>,
    /// The round it was scored in ([`HOLDOUT_ROUNDS`]); its `t` and `patch_t` are against
    /// that round's base (the rule's candidate, then the one the round before chose).
    pub round: usize,
    /// Whether its outputs kept the unmoved vertices (`impulse_kept`) on at least half of
    /// the held-out meshes its vertices were scored on: the run the check scored.
    pub kept: bool,
}

/// What the hold-out check did, for the report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Selection {
    pub mode: Mode,
    /// The level of the fresh noise (Gaussian: [`noise_level`]; impulsive: the moved
    /// vertices' root mean square offset), in units of the local mean edge length.
    pub sigma: f64,
    /// Vertices held out, in all the folds.
    pub held_out: usize,
    /// Patches held out ([`hold_out_patches`]; 0 where none were). Under impulsive noise, the
    /// held-out vertices, whose faces are scored on their normals as a patch's.
    pub patches: usize,
    /// What the patches' score did in the choice under Gaussian noise ([`patch_use`]).
    pub patch_use: PatchUse,
    /// [`patch_detail`] of the patches held out (`None` where none were): under
    /// [`PATCH_DETAIL_RATIO`] a candidate is taken on the patches' score without the
    /// vertices' agreeing.
    pub patch_detail: Option<f64>,
    /// Folds held out ([`folds`]): 1 from [`HOLDOUT_FOLD_VERTICES`] vertices up
    /// ([`IMPULSE_HOLDOUT_FOLD_VERTICES`] under impulsive noise).
    pub folds: usize,
    /// The mode's grid at the rule's α and r, with their scores; the first is the rule's.
    /// Then each later round's ([`HOLDOUT_ROUNDS`]): the grid around the candidate the round
    /// before chose, that one left out (it is listed in its own round).
    pub candidates: Vec<Candidate>,
    /// The candidate the scores chose (0: the rule's).
    pub chosen: usize,
    /// Whether the chosen candidate's run on the input was refused, and the rule's output
    /// kept: it failed, or it kept no unmoved vertex where its runs on the held-out meshes
    /// kept them ([`Candidate::kept`]), so it was not the run the check scored; or the
    /// rule's output kept them, put candidates back and filtered again with the kept faces
    /// held ([`crate::denoise::DenoiseReport::held_faces`]) where the chosen candidate's
    /// held-out runs kept none, so the check scored none of that. (Under
    /// Gaussian noise the held-out meshes of a coarse shape with a few vertices moved can read
    /// spiky where the input does not: a 56-vertex sphere with 5% moved, 8.64° taken, 5.83°
    /// refused; input 4.12°.)
    pub refused: bool,
    /// Seconds the candidates' runs took.
    pub seconds: f64,
}

impl Selection {
    /// The candidate the scores choose: the best of those under `1 −` [`HOLDOUT_MARGIN`]
    /// of the rule's score and [`HOLDOUT_T`] standard errors below it ([`HOLDOUT_T_FEW`]
    /// where under [`HOLDOUT_FEW`] vertices were `held_out`); the rule's where none is.
    ///
    /// Where patches were held out, a candidate whose patch score is under the rule's by
    /// [`PATCH_T`] standard errors, and whose vertex score is under it by [`PATCH_AGREE_T`]
    /// or at all, comes first: the best patch score of those.
    pub fn choose(candidates: &[Candidate], held_out: usize) -> usize {
        Self::choose_with(candidates, held_out, 0.0, true)
    }

    /// [`Selection::choose`], where a candidate taken on the patches' score must score under
    /// `1 − patch_margin` of the rule's patch score too ([`IMPULSE_PATCH_MARGIN`] under
    /// impulsive noise), and needs its vertex score to agree only where `vertices_agree`
    /// (the patches read detail: [`PATCH_DETAIL_RATIO`]).
    pub fn choose_with(
        candidates: &[Candidate],
        held_out: usize,
        patch_margin: f64,
        vertices_agree: bool,
    ) -> usize {
        let Some(rule) = candidates.first() else {
            return 0;
        };
        if let Some(rule_patch) = rule.patch_score.filter(|s| s.is_finite()) {
            let by_patches = candidates
                .iter()
                .enumerate()
                .skip(1)
                .filter_map(|(i, c)| match (c.patch_score, c.patch_t) {
                    (Some(s), Some(t))
                        if s.is_finite()
                            && s < rule_patch * (1.0 - patch_margin)
                            && t < -PATCH_T
                            && (!vertices_agree
                                || c.t < -PATCH_AGREE_T
                                || c.score < rule.score) =>
                    {
                        Some((i, s))
                    }
                    _ => None,
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, _)) = by_patches {
                return i;
            }
        }
        Self::by_vertices(candidates, held_out)
            .min_by(|a, b| a.1.score.total_cmp(&b.1.score))
            .map_or(0, |(i, _)| i)
    }

    /// The candidates other than the rule's that the vertices' score takes over it: under
    /// `1 −` [`HOLDOUT_MARGIN`] of the rule's score and [`HOLDOUT_T`] standard errors below it
    /// ([`HOLDOUT_T_FEW`] where under [`HOLDOUT_FEW`] vertices were `held_out`).
    fn by_vertices(
        candidates: &[Candidate],
        held_out: usize,
    ) -> impl Iterator<Item = (usize, &Candidate)> {
        let t_needed = if held_out < HOLDOUT_FEW {
            HOLDOUT_T_FEW
        } else {
            HOLDOUT_T
        };
        let rule = candidates.first().map_or(f64::INFINITY, |c| c.score);
        candidates.iter().enumerate().skip(1).filter(move |(_, c)| {
            c.score.is_finite()
                && (!rule.is_finite() || c.score < rule * (1.0 - HOLDOUT_MARGIN) && c.t < -t_needed)
        })
    }

    /// The choice where the patches only rank ([`PatchUse::Rank`]): of the candidates the
    /// vertices' score takes over the rule's, the vertices' best, unless another of them has
    /// the best patch score and stands [`PATCH_T`] standard errors below the vertices' best on
    /// the patches' paired differences (`patch_t(i, j)`, of candidate `i` against `j`); the
    /// rule's where the vertices take none.
    pub fn choose_ranked(
        candidates: &[Candidate],
        held_out: usize,
        patch_t: impl Fn(usize, usize) -> f64,
    ) -> usize {
        let taken: Vec<(usize, &Candidate)> = Self::by_vertices(candidates, held_out).collect();
        let Some(&(best, _)) = taken.iter().min_by(|a, b| a.1.score.total_cmp(&b.1.score)) else {
            return 0;
        };
        let by_patches = taken
            .iter()
            .filter_map(|&(i, c)| c.patch_score.filter(|s| s.is_finite()).map(|s| (i, s)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match by_patches {
            Some((i, _)) if i != best && patch_t(i, best) < -PATCH_T => i,
            _ => best,
        }
    }
}

/// The paired t statistic of `errors` against `rule` (same vertices): their differences'
/// mean over its standard error; 0 where they do not differ.
fn paired_t(errors: &[f64], rule: &[f64]) -> f64 {
    let n = errors.len().min(rule.len());
    if n < 2 {
        return 0.0;
    }
    let d: Vec<f64> = errors.iter().zip(rule).map(|(a, b)| a - b).collect();
    let mean = d.iter().sum::<f64>() / n as f64;
    let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    let se = (var / n as f64).sqrt();
    if se > 0.0 {
        mean / se
    } else if mean < 0.0 {
        f64::NEG_INFINITY
    } else if mean > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// How the check runs a candidate on a held-out mesh: its output positions, and whether the
/// output kept the unmoved vertices ([`crate::denoise::DenoiseReport::impulse_kept`]).
pub type CandidateRun = dyn Fn(&Problem, &DenoiseOptions) -> Result<(Vec<V3>, bool)> + Sync;

/// Runs the check in `mode`: holds out vertices of `problem`'s input (in [`folds`] on small
/// meshes), and under Gaussian noise where `patch_use` says patches too ([`hold_out_patches`]),
/// denoises every held-out mesh at every candidate of the mode's grid around `alpha` and `r`
/// (the rule's, after its restarts), each with `opts` but those, and scores them; under
/// Gaussian noise, where a candidate is taken, the grid around it is run too, up to
/// [`HOLDOUT_ROUNDS`] rounds. `run`
/// denoises a problem with given options ([`crate::denoise::run`] runs the candidates on the
/// CPU, in parallel, whatever its backend). A candidate whose run fails scores infinity. `None`
/// where nothing can be held out (no vertex reads moved under impulsive noise) or a held-out
/// mesh cannot be prepared.
pub fn select(
    problem: &Problem,
    opts: &DenoiseOptions,
    alpha: f64,
    r: f64,
    mode: Mode,
    patch_use: PatchUse,
    run: &CandidateRun,
) -> Result<Option<Selection>> {
    let start = std::time::Instant::now();
    let n = problem.topology.n_vertices;
    let (folds, sigma, grid): (Vec<HeldOut>, f64, &[(f64, f64)]) = match mode {
        Mode::Gaussian => {
            let sigma = noise_level(&problem.estimate);
            let folds = hold_out(
                &problem.topology,
                &problem.faces,
                &problem.positions,
                sigma,
                HOLDOUT_SEED,
                folds(n, HOLDOUT_FOLD_VERTICES),
            );
            (folds, sigma, &HOLDOUT_GRID)
        }
        Mode::Impulsive => {
            let Some((folds, sigma)) = hold_out_impulses(
                &problem.topology,
                &problem.faces,
                &problem.positions,
                &problem.geometry.areas,
                &problem.geometry.normals,
                HOLDOUT_SEED,
                folds(n, IMPULSE_HOLDOUT_FOLD_VERTICES),
            ) else {
                return Ok(None);
            };
            let grid: &[(f64, f64)] = if problem.estimate.flatness < IMPULSE_HOLDOUT_MAX_FLATNESS {
                &IMPULSE_GRID
            } else {
                &IMPULSE_CAD_GRID
            };
            (folds, sigma, grid)
        }
    };
    let folds: Vec<HeldOut> = folds
        .into_iter()
        .filter(|h| !h.vertices.is_empty())
        .collect();
    if folds.is_empty() {
        return Ok(None);
    }
    let patch_folds = if mode == Mode::Gaussian && patch_use != PatchUse::None {
        hold_out_patches(
            &problem.topology,
            &problem.faces,
            &problem.positions,
            sigma,
            HOLDOUT_SEED,
            PATCH_TARGET,
            HOLDOUT_MAX_FOLDS,
        )
    } else {
        Vec::new()
    };
    let detail = patch_detail(&patch_folds, sigma);
    let vertices_agree = vertices_must_agree(detail);
    // Every held-out mesh: the vertices' folds, then the patches'. The check never fails a
    // run the rule could make: where a held-out mesh cannot be prepared, there is no check.
    // A held-out mesh's vertices, and the patches whose normals are scored: under impulsive
    // noise, each held-out vertex's faces (its neighbours unmoved, their input normals clean).
    enum Scored {
        Vertices(Vec<u32>, Vec<Vec<u32>>),
        Patches(Vec<Vec<u32>>),
    }
    let impulse_faces = mode == Mode::Impulsive;
    let faces_of = |vertices: &[u32]| -> Vec<Vec<u32>> {
        if !impulse_faces {
            return Vec::new();
        }
        vertices
            .iter()
            .map(|&v| {
                problem
                    .topology
                    .faces_of_vertex(v as usize)
                    .iter()
                    .copied()
                    .filter(|&f| problem.geometry.areas[f as usize] > 0.0)
                    .collect()
            })
            .collect()
    };
    let mut meshes: Vec<(Problem, Scored)> = Vec::with_capacity(folds.len() + patch_folds.len());
    let held_out: usize = folds.iter().map(|h| h.vertices.len()).sum();
    let patches: usize = patch_folds.iter().map(|p| p.patches.len()).sum::<usize>()
        + if impulse_faces { held_out } else { 0 };
    let prepared = folds
        .into_iter()
        .map(|h| {
            let f = faces_of(&h.vertices);
            (h.positions, Scored::Vertices(h.vertices, f))
        })
        .chain(
            patch_folds
                .into_iter()
                .map(|p| (p.positions, Scored::Patches(p.patches))),
        );
    for (positions, scored) in prepared {
        let mesh = Mesh::new(positions, problem.faces.as_ref().clone());
        let Ok(p) = Problem::with_fold_orientation(&mesh, "hold-out check", true) else {
            return Ok(None);
        };
        meshes.push((p, scored));
    }
    let n_folds = meshes
        .iter()
        .filter(|(_, s)| matches!(s, Scored::Vertices(..)))
        .count();
    // Runs candidates, given as factors on `alpha` and `r`, on every held-out mesh: for each,
    // its errors on each held-out mesh in order (the vertices', the patches' normals', and on
    // a vertices' mesh whether the output kept the unmoved vertices), `None` where that run
    // failed.
    type Errors = Option<(Vec<f64>, Vec<f64>, Option<bool>)>;
    // Runs them on the held-out meshes in `on` only (the vertices' meshes come first, the
    // patches' after: `0..n_folds`, `n_folds..meshes.len()`).
    let evaluate = |factors: &[(f64, f64)], on: std::ops::Range<usize>| -> Vec<Vec<Errors>> {
        let per = on.len();
        let pairs: Vec<(usize, usize)> = (0..factors.len())
            .flat_map(|c| on.clone().map(move |m| (c, m)))
            .collect();
        let one = |&(c, m): &(usize, usize)| -> Errors {
            let (fa, fr) = factors[c];
            let o = DenoiseOptions {
                alpha: Some(alpha * fa),
                r: Some(r * fr),
                ..opts.clone()
            };
            let (held, scored) = &meshes[m];
            let normals = &problem.geometry.normals;
            run(held, &o).ok().map(|(out, kept)| match scored {
                Scored::Vertices(v, f) => (
                    errors(v, &out, &problem.positions),
                    normal_errors(f, &problem.faces, &out, normals),
                    Some(kept),
                ),
                Scored::Patches(p) => (
                    Vec::new(),
                    normal_errors(p, &problem.faces, &out, normals),
                    None,
                ),
            })
        };
        let flat: Vec<Errors> = if opts.backend == crate::denoise::Backend::Cpu {
            use rayon::prelude::*;
            pairs.par_iter().map(one).collect()
        } else {
            pairs.iter().map(one).collect()
        };
        let mut rows = Vec::with_capacity(factors.len());
        let mut it = flat.into_iter();
        for _ in 0..factors.len() {
            rows.push(it.by_ref().take(per).collect());
        }
        rows
    };
    // A candidate's errors of one kind (the vertices' or the patches'), over all its held-out
    // meshes in order; `None` where one of those runs failed.
    let gather = |row: &[Errors], patch: bool| -> Option<Vec<f64>> {
        row.iter().try_fold(Vec::new(), |mut all, e| {
            let (v, p, _) = e.as_ref()?;
            all.extend_from_slice(if patch { p } else { v });
            Some(all)
        })
    };
    let score = |e: &Option<Vec<f64>>, base: &[f64]| match e {
        Some(e) if !e.is_empty() => (e.iter().sum::<f64>() / e.len() as f64, paired_t(e, base)),
        _ => (f64::INFINITY, 0.0),
    };
    // Whether a candidate's outputs kept the unmoved vertices on at least half of the
    // vertices' held-out meshes.
    let kept_on = |row: &[Errors]| {
        let k: Vec<bool> = row.iter().flatten().filter_map(|e| e.2).collect();
        !k.is_empty() && 2 * k.iter().filter(|&&b| b).count() >= k.len()
    };
    // Every candidate scored, with its factors and errors (vertices', patches'; the patches'
    // `None` too where they were not run, [`PatchUse::Rank`]).
    struct CandidateErrors {
        factors: (f64, f64),
        vertices: Option<Vec<f64>>,
        patches: Option<Vec<f64>>,
        patches_run: bool,
        kept: bool,
    }
    // Where the patches only rank, they run only on the candidates the vertices take (and
    // on the base), after the vertices' meshes.
    let lazy = patch_use == PatchUse::Rank;
    let first_pass = if lazy { 0..n_folds } else { 0..meshes.len() };
    let mut scored: Vec<CandidateErrors> = Vec::new();
    let mut candidates: Vec<Candidate> = Vec::new();
    // The round's base: the rule's candidate, then the one the last round chose.
    let mut base = 0usize;
    let mut chosen = 0usize;
    let rounds = match mode {
        Mode::Gaussian => HOLDOUT_ROUNDS,
        Mode::Impulsive => 1,
    };
    for round in 0..rounds {
        let (ba, br) = scored.get(base).map_or((1.0, 1.0), |s| s.factors);
        // The grid around the base; the candidates scored already are scored again against
        // the new base, not run again.
        let same = |a: (f64, f64), b: (f64, f64)| {
            ((a.0 / b.0).ln().abs() < 1e-9) && ((a.1 / b.1).ln().abs() < 1e-9)
        };
        let mut around: Vec<(f64, f64)> = grid.iter().map(|&(fa, fr)| (ba * fa, br * fr)).collect();
        if round == 0 && mode == Mode::Gaussian {
            // Where a restart replaced the rule's α and r (the report's `planar_restart`,
            // `curved_restart`, …: decisions read on the first pass's output), the rule's own
            // α and r are scored too (README, "The rule's own α and r as a candidate").
            let own = (problem.estimate.alpha / alpha, problem.estimate.r / r);
            if own.0.is_finite() && own.1.is_finite() && !around.iter().any(|&f| same(f, own)) {
                around.push(own);
            }
        }
        let fresh: Vec<(f64, f64)> = around
            .iter()
            .copied()
            .filter(|&f| !scored.iter().any(|s| same(s.factors, f)))
            .collect();
        for (f, row) in fresh.iter().zip(evaluate(&fresh, first_pass.clone())) {
            scored.push(CandidateErrors {
                factors: *f,
                vertices: gather(&row, false),
                patches: gather(&row, true),
                patches_run: !lazy,
                kept: kept_on(&row),
            });
        }
        let index: Vec<usize> = around
            .iter()
            .filter_map(|&f| scored.iter().position(|s| same(s.factors, f)))
            .collect();
        // The round's candidates, scored against its base.
        let round_of = |scored: &[CandidateErrors]| -> Vec<Candidate> {
            let base_v = scored[index[0]].vertices.clone().unwrap_or_default();
            let base_p = scored[index[0]].patches.clone().unwrap_or_default();
            index
                .iter()
                .map(|&i| {
                    let s = &scored[i];
                    let (score_v, t) = score(&s.vertices, &base_v);
                    let (patch_score, patch_t) = if patches > 0 && s.patches_run {
                        let (ps, pt) = score(&s.patches, &base_p);
                        (Some(ps), Some(pt))
                    } else {
                        (None, None)
                    };
                    Candidate {
                        alpha: alpha * s.factors.0,
                        r: r * s.factors.1,
                        score: score_v,
                        t,
                        patch_score,
                        patch_t,
                        round,
                        kept: s.kept,
                    }
                })
                .collect()
        };
        let mut round_candidates = round_of(&scored);
        if lazy {
            // The patches of the vertices' choices, and of the base, where not run yet.
            let needed: Vec<usize> = std::iter::once(index[0])
                .chain(Selection::by_vertices(&round_candidates, held_out).map(|(k, _)| index[k]))
                .filter(|&i| !scored[i].patches_run)
                .collect();
            if needed.iter().any(|&i| i != index[0]) {
                let factors: Vec<(f64, f64)> = needed.iter().map(|&i| scored[i].factors).collect();
                for (&i, row) in needed.iter().zip(evaluate(&factors, n_folds..meshes.len())) {
                    scored[i].patches = gather(&row, true);
                    scored[i].patches_run = true;
                }
                round_candidates = round_of(&scored);
            }
        }
        let patch_margin = match mode {
            Mode::Gaussian => 0.0,
            Mode::Impulsive => IMPULSE_PATCH_MARGIN,
        };
        let local = if patch_use == PatchUse::Rank {
            Selection::choose_ranked(&round_candidates, held_out, |i, j| {
                match (&scored[index[i]].patches, &scored[index[j]].patches) {
                    (Some(a), Some(b)) => paired_t(a, b),
                    _ => 0.0,
                }
            })
        } else {
            Selection::choose_with(&round_candidates, held_out, patch_margin, vertices_agree)
        };
        // The report lists every round's candidates but its base (the one the round before
        // chose, listed there).
        let offset = candidates.len();
        let skip = if round == 0 { 0 } else { 1 };
        candidates.extend(round_candidates.iter().skip(skip).copied());
        if local == 0 {
            break;
        }
        chosen = offset + local - skip;
        base = index[local];
    }
    drop(meshes);
    Ok(Some(Selection {
        mode,
        sigma,
        held_out,
        patch_detail: detail,
        folds: n_folds,
        patches,
        patch_use,
        candidates,
        chosen,
        refused: false,
        seconds: start.elapsed().as_secs_f64(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_held_out_vertices_are_no_two_neighbours_and_one_in_eight_at_most() {
        let mesh = crate::generate::sphere(16);
        let topo = crate::topology::Topology::new(mesh.positions.len(), &mesh.faces);
        let held = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 1, 1).remove(0);
        let n = mesh.positions.len();
        assert!(held.vertices.len() <= n / HOLDOUT_SHARE);
        // A greedy independent set of a triangulated sphere takes far more than a tenth.
        assert!(held.vertices.len() * 10 > n / HOLDOUT_SHARE * 9);
        let mut is_held = vec![false; n];
        for &v in &held.vertices {
            is_held[v as usize] = true;
        }
        for f in &mesh.faces {
            let count = f.iter().filter(|&&v| is_held[v as usize]).count();
            assert!(count <= 1, "face {f:?} has two held-out vertices");
        }
        // The vertices not held out stay where they were.
        for (v, held_here) in is_held.iter().enumerate() {
            if !held_here {
                assert_eq!(held.positions[v], mesh.positions[v], "vertex {v}");
            }
        }
        // The same seed holds out the same vertices; another seed others.
        let again = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 1, 1).remove(0);
        assert_eq!(again.vertices, held.vertices);
        let other = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 2, 1).remove(0);
        assert_ne!(other.vertices, held.vertices);
    }

    #[test]
    fn small_meshes_hold_out_in_disjoint_folds_and_the_first_fold_is_the_single_one() {
        assert_eq!(folds(100_000, HOLDOUT_FOLD_VERTICES), 1);
        assert_eq!(folds(HOLDOUT_FOLD_VERTICES, HOLDOUT_FOLD_VERTICES), 1);
        assert_eq!(folds(HOLDOUT_FOLD_VERTICES - 1, HOLDOUT_FOLD_VERTICES), 2);
        assert_eq!(folds(300, HOLDOUT_FOLD_VERTICES), 3);
        assert_eq!(folds(40, HOLDOUT_FOLD_VERTICES), HOLDOUT_MAX_FOLDS);
        let mesh = crate::generate::sphere(6);
        let n = mesh.positions.len();
        let topo = crate::topology::Topology::new(n, &mesh.faces);
        let k = folds(n, HOLDOUT_FOLD_VERTICES);
        let all = hold_out(&topo, &mesh.faces, &mesh.positions, 0.1, 7, k);
        assert!(
            all.len() > 1 && all.len() <= k,
            "{} folds of {k}",
            all.len()
        );
        let single = hold_out(&topo, &mesh.faces, &mesh.positions, 0.1, 7, 1);
        assert_eq!(single.len(), 1);
        assert_eq!(all[0].vertices, single[0].vertices);
        assert_eq!(all[0].positions, single[0].positions);
        let mut seen = vec![false; n];
        let mut total = 0;
        for fold in &all {
            assert!(fold.vertices.len() <= n / HOLDOUT_SHARE);
            for &v in &fold.vertices {
                assert!(!seen[v as usize], "vertex {v} held out twice");
                seen[v as usize] = true;
                total += 1;
            }
        }
        // Together the folds hold out far more than one fold does.
        assert!(total >= 3 * single[0].vertices.len(), "{total} held out");
    }

    #[test]
    fn the_fresh_noise_has_the_level_asked_for() {
        let mesh = crate::generate::sphere(40);
        let topo = crate::topology::Topology::new(mesh.positions.len(), &mesh.faces);
        let quiet = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 3, 1).remove(0);
        let noisy = hold_out(&topo, &mesh.faces, &mesh.positions, 0.2, 3, 1).remove(0);
        assert_eq!(quiet.vertices, noisy.vertices);
        let h = crate::noise::mean_edge_length(&mesh).unwrap();
        let n = noisy.vertices.len() as f64;
        let var: f64 = noisy
            .vertices
            .iter()
            .map(|&v| {
                let d =
                    crate::operators::sub(noisy.positions[v as usize], quiet.positions[v as usize]);
                crate::operators::dot(d, d)
            })
            .sum::<f64>()
            / n;
        let sigma = var.sqrt() / h;
        assert!((sigma - 0.2).abs() < 0.03, "fresh noise read {sigma}");
    }

    #[test]
    fn the_paired_t_reads_the_differences_over_their_standard_error() {
        assert_eq!(paired_t(&[1.0, 2.0], &[1.0, 2.0]), 0.0);
        assert_eq!(paired_t(&[0.0, 1.0], &[1.0, 2.0]), f64::NEG_INFINITY);
        // Differences -1, -3: mean -2, sd sqrt(2), se 1.
        assert!((paired_t(&[0.0, 0.0], &[1.0, 3.0]) + 2.0).abs() < 1e-12);
        assert_eq!(paired_t(&[0.0], &[1.0]), 0.0);
    }

    #[test]
    fn impulses_go_only_to_vertices_that_read_unmoved() {
        let mesh = crate::generate::sphere(24);
        let mut noisy = mesh.clone();
        // Lift every 40th vertex by two edge lengths: those read moved.
        let h = crate::noise::mean_edge_length(&mesh).unwrap();
        let moved: Vec<usize> = (0..mesh.positions.len()).step_by(40).collect();
        for &v in &moved {
            noisy.positions[v] = noisy.positions[v].map(|c| c * (1.0 + 2.0 * h));
        }
        let topo = crate::topology::Topology::new(noisy.positions.len(), &noisy.faces);
        let geometry = crate::operators::Geometry::new(&topo, &noisy.positions, &noisy.faces);
        let (held, sigma) = hold_out_impulses(
            &topo,
            &noisy.faces,
            &noisy.positions,
            &geometry.areas,
            &geometry.normals,
            5,
            1,
        )
        .unwrap();
        let held = &held[0];
        // The moved vertices' offsets (two edges) and their neighbours' (a sixth of that),
        // which stand out as far from a clean sphere's median.
        assert!(
            (0.3..2.0).contains(&sigma),
            "the moved vertices read {sigma} edge lengths"
        );
        assert!(held.vertices.len() <= noisy.positions.len() / IMPULSE_HOLDOUT_SHARE);
        assert!(held.vertices.len() > noisy.positions.len() / IMPULSE_HOLDOUT_SHARE / 2);
        for &v in &held.vertices {
            let v = v as usize;
            assert!(!moved.contains(&v), "vertex {v} was moved and held out");
            let st = star(&topo, &noisy.faces, &noisy.positions, v).unwrap();
            assert!(st.ring.iter().all(|w| !moved.contains(&(*w as usize))));
            assert_ne!(held.positions[v], noisy.positions[v]);
        }
        // A clean sphere has nothing moved by as much: under five times the median offset
        // everywhere, nothing to model the impulses on.
        let topo = crate::topology::Topology::new(mesh.positions.len(), &mesh.faces);
        let geometry = crate::operators::Geometry::new(&topo, &mesh.positions, &mesh.faces);
        let clean = hold_out_impulses(
            &topo,
            &mesh.faces,
            &mesh.positions,
            &geometry.areas,
            &geometry.normals,
            5,
            1,
        );
        assert!(clean.is_none());
    }

    #[test]
    fn the_rule_stays_unless_another_candidate_beats_it_by_the_margin() {
        let c = |score: f64, t: f64| Candidate {
            alpha: 1.0,
            r: 1.0,
            score,
            t,
            patch_score: None,
            patch_t: None,
            round: 0,
            kept: false,
        };
        let rule = c(1.0, 0.0);
        // Under the margin and significant: taken; the best of several such.
        assert_eq!(
            Selection::choose(&[rule, c(0.97, -5.0), c(0.99, -5.0)], 1000),
            0
        );
        assert_eq!(
            Selection::choose(&[rule, c(0.97, -5.0), c(0.94, -5.0)], 1000),
            2
        );
        assert_eq!(
            Selection::choose(&[rule, c(0.90, -3.0), c(0.80, -4.0)], 1000),
            2
        );
        // Better by far, but within the noise of its held-out vertices: the rule stays.
        assert_eq!(Selection::choose(&[rule, c(0.90, -0.5)], 1000), 0);
        assert_eq!(
            Selection::choose(&[rule, c(f64::INFINITY, 0.0), c(0.5, -9.0)], 1000),
            2
        );
        // The rule's own run failed: any candidate that ran.
        assert_eq!(
            Selection::choose(&[c(f64::INFINITY, 0.0), c(1.0, 0.0)], 1000),
            1
        );
        assert_eq!(Selection::choose(&[rule], 1000), 0);
        assert_eq!(Selection::choose(&[], 1000), 0);
        // With patches: a candidate the patches put well below the rule, and the vertices
        // below it too, is taken even inside the vertices' margin; the best patch score of
        // such; where the vertices do not agree, the vertices' choice.
        let p = |score: f64, t: f64, ps: f64, pt: f64| Candidate {
            patch_score: Some(ps),
            patch_t: Some(pt),
            ..c(score, t)
        };
        let rule = p(1.0, 0.0, 1.0, 0.0);
        assert_eq!(
            Selection::choose(&[rule, p(0.98, -1.5, 0.9, -3.0)], 1000),
            1
        );
        assert_eq!(
            Selection::choose(
                &[rule, p(0.98, -1.5, 0.9, -3.0), p(0.99, -1.2, 0.8, -2.5)],
                1000
            ),
            2
        );
        // With a patch margin (impulsive noise): a patch score inside it is not enough, and
        // the vertices' rule decides.
        let inside = p(0.98, -1.5, 0.95, -5.0);
        assert_eq!(Selection::choose(&[rule, inside], 1000), 1);
        assert_eq!(
            Selection::choose_with(&[rule, inside], 1000, IMPULSE_PATCH_MARGIN, true),
            0
        );
        assert_eq!(
            Selection::choose_with(&[rule, inside, p(0.99, -1.2, 0.5, -4.0)], 1000, 0.1, true),
            2
        );
        // The vertices' score under the rule's agrees, however few standard errors.
        assert_eq!(
            Selection::choose(&[rule, p(0.99, -0.5, 0.9, -3.0)], 1000),
            1
        );
        // Patches not significant, or the vertices against: the vertices' rule.
        assert_eq!(
            Selection::choose(&[rule, p(0.98, -1.5, 0.9, -1.5)], 1000),
            0
        );
        assert_eq!(Selection::choose(&[rule, p(1.02, 0.5, 0.8, -9.0)], 1000), 0);
        // Where the patches read no detail of their own (PATCH_DETAIL_RATIO), the vertices
        // against do not stop the patches' choice; a patch score not significant still does.
        assert_eq!(
            Selection::choose_with(&[rule, p(1.02, 0.5, 0.8, -9.0)], 1000, 0.0, false),
            1
        );
        assert_eq!(
            Selection::choose_with(&[rule, p(1.02, 0.5, 0.9, -1.5)], 1000, 0.0, false),
            0
        );
        assert_eq!(
            Selection::choose(
                &[rule, p(1.02, 0.5, 0.8, -9.0), p(0.9, -4.0, 1.1, 3.0)],
                1000
            ),
            2
        );
        // The rule's patch run failed: the vertices' rule.
        // Few held out: a candidate needs three standard errors.
        let rule = c(1.0, 0.0);
        assert_eq!(Selection::choose(&[rule, c(0.8, -2.5)], 1000), 1);
        assert_eq!(Selection::choose(&[rule, c(0.8, -2.5)], HOLDOUT_FEW - 1), 0);
        assert_eq!(Selection::choose(&[rule, c(0.8, -3.5)], HOLDOUT_FEW - 1), 1);
        let failed = p(1.0, 0.0, f64::INFINITY, 0.0);
        assert_eq!(
            Selection::choose(&[failed, p(0.98, -1.5, 0.9, -3.0)], 1000),
            0
        );
    }

    #[test]
    fn where_the_patches_only_rank_the_vertices_say_whether_and_the_patches_which() {
        let c = |score: f64, t: f64, patch: Option<f64>| Candidate {
            alpha: 1.0,
            r: 1.0,
            score,
            t,
            patch_score: patch,
            patch_t: patch.map(|_| -3.0),
            round: 0,
            kept: false,
        };
        let rule = c(1.0, 0.0, Some(1.0));
        // The patches prefer a candidate the vertices do not take: the rule stays.
        assert_eq!(
            Selection::choose_ranked(&[rule, c(0.99, -1.0, Some(0.5))], 1000, |_, _| -9.0),
            0
        );
        let apart = |_: usize, _: usize| -5.0;
        let close = |_: usize, _: usize| -1.0;
        // Of two the vertices take, the patches' better one where it stands clearly below
        // the vertices' best on the patches; else the vertices' best.
        let two = [rule, c(0.80, -9.0, Some(0.95)), c(0.90, -4.0, Some(0.85))];
        assert_eq!(Selection::choose_ranked(&two, 1000, apart), 2);
        assert_eq!(Selection::choose_ranked(&two, 1000, close), 1);
        // Without patch scores (not run, or failed), the vertices' best.
        assert_eq!(
            Selection::choose_ranked(
                &[rule, c(0.80, -9.0, None), c(0.90, -4.0, None)],
                1000,
                apart
            ),
            1
        );
        // Few held out: the vertices need more standard errors, as in `choose`.
        assert_eq!(
            Selection::choose_ranked(&[rule, c(0.80, -2.5, Some(0.5))], 50, apart),
            0
        );
        assert_eq!(Selection::choose_ranked(&[rule], 1000, apart), 0);
        assert_eq!(Selection::choose_ranked(&[], 1000, apart), 0);
    }

    #[test]
    fn patch_detail_reads_the_noise_near_one_and_bumps_above_the_ratio() {
        let detail = |mesh: &Mesh, noise: f64, sigma: f64| {
            let noisy = if noise > 0.0 {
                let opts = crate::noise::NoiseOptions {
                    sigma: noise,
                    seed: 5,
                    ..Default::default()
                };
                crate::noise::add_noise(mesh, &opts).unwrap()
            } else {
                mesh.clone()
            };
            let topo = crate::topology::Topology::new(noisy.positions.len(), &noisy.faces);
            let folds = hold_out_patches(&topo, &noisy.faces, &noisy.positions, sigma, 9, 400, 2);
            patch_detail(&folds, sigma).unwrap()
        };
        // A sphere fine enough that the filling hardly cuts across its curvature: the noise
        // alone reads near 1, the clean sphere near 0.
        let sphere = crate::generate::sphere(32);
        let plain = detail(&sphere, 0.2, 0.2);
        assert!((0.7..1.6).contains(&plain), "plain sphere: {plain}");
        let clean = detail(&sphere, 0.0, 0.2);
        assert!(clean < 0.5, "clean sphere: {clean}");
        // Bumps a few edges wide (generate's defaults) are detail the filling takes away.
        let bumpy = detail(&crate::generate::bumpy_sphere(32, 0.03, 12.0), 0.1, 0.1);
        assert!(bumpy > PATCH_DETAIL_RATIO, "bumpy sphere: {bumpy}");
        assert_eq!(patch_detail(&[], 0.2), None);
    }

    #[test]
    fn patches_are_apart_filled_from_around_and_score_their_centres_faces() {
        let mesh = crate::generate::sphere(16);
        let n = mesh.positions.len();
        let topo = crate::topology::Topology::new(n, &mesh.faces);
        let one = hold_out_patches(&topo, &mesh.faces, &mesh.positions, 0.0, 9, 1, 1);
        assert_eq!(one.len(), 1);
        let held = &one[0];
        assert!(
            held.patches.len() > n / 60,
            "{} patches",
            held.patches.len()
        );
        // A patch's members: the centre (the vertex all its scored faces share) and its ring.
        let mut owner = vec![usize::MAX; n];
        for (k, faces) in held.patches.iter().enumerate() {
            assert!(!faces.is_empty());
            let centre = (0..n)
                .find(|&v| {
                    faces
                        .iter()
                        .all(|&f| mesh.faces[f as usize].contains(&(v as u32)))
                })
                .expect("a centre");
            assert_eq!(faces.len(), topo.faces_of_vertex(centre).len());
            let mut members = crate::params::ring(&topo, &mesh.faces, centre);
            members.push(centre as u32);
            for &u in &members {
                assert_eq!(owner[u as usize], usize::MAX, "vertex {u} in two patches");
                owner[u as usize] = k;
            }
        }
        // No member of one patch beside a member of another (the fillings read only their
        // own members and the vertices around them), and the vertices outside stay.
        for v in 0..n {
            if owner[v] == usize::MAX {
                assert_eq!(held.positions[v], mesh.positions[v]);
                continue;
            }
            for w in crate::params::ring(&topo, &mesh.faces, v) {
                let o = owner[w as usize];
                assert!(
                    o == usize::MAX || o == owner[v],
                    "patches {} and {o} touch",
                    owner[v]
                );
            }
        }
        // Filled without noise, a patch of a sphere lies just inside it (the mean of its
        // neighbours, their neighbours in turn: a sag of about the square of two edges over
        // twice the radius), within half an edge.
        let h = crate::noise::mean_edge_length(&mesh).unwrap();
        for v in (0..n).filter(|&v| owner[v] != usize::MAX) {
            let r = crate::operators::norm(held.positions[v]);
            let r0 = crate::operators::norm(mesh.positions[v]);
            assert!(r < r0 && r0 - r < 0.5 * h, "vertex {v}: {r} against {r0}");
        }
        // More folds until the target: disjoint centres, the first fold the same.
        let target = 3 * held.patches.len();
        let more = hold_out_patches(&topo, &mesh.faces, &mesh.positions, 0.0, 9, target, 8);
        assert!(more.len() >= 3 && more.len() <= 8, "{} folds", more.len());
        assert_eq!(more[0].patches, held.patches);
        // Scored against the input's own normals, an output equal to the input scores 0.
        let geometry = crate::operators::Geometry::new(&topo, &mesh.positions, &mesh.faces);
        let e = normal_errors(
            &held.patches,
            &mesh.faces,
            &mesh.positions,
            &geometry.normals,
        );
        assert_eq!(e.len(), held.patches.len());
        assert!(e.iter().all(|&x| x < 1e-20));
        let e = normal_errors(
            &held.patches,
            &mesh.faces,
            &held.positions,
            &geometry.normals,
        );
        assert!(e.iter().all(|&x| x > 0.0));
    }

    #[test]
    fn only_a_first_output_without_flat_planes_is_checked_on_a_cad_shape() {
        let reading = |curved: f64, rms: f64, read: f64| crate::denoise::DenoiseReport {
            curved_share: Some(curved),
            plane_rms_deg: Some(rms),
            plane_read_share: Some(read),
            ..Default::default()
        };
        // No plane at all (a lens), or planes that are bands of a curved surface (the airplane).
        assert!(without_flat_planes(&reading(1.0, 0.0, 0.9)));
        assert!(without_flat_planes(&reading(0.89, 3.3, 0.72)));
        assert!(without_flat_planes(&reading(
            0.5,
            crate::params::PLANE_RMS_CURVED_DEG,
            0.8
        )));
        // Flat planes (the part, a capped cylinder), or too little area read to trust it.
        assert!(!without_flat_planes(&reading(0.17, 0.78, 0.85)));
        assert!(!without_flat_planes(&reading(0.7, 1.8, 0.79)));
        assert!(!without_flat_planes(&reading(1.0, 0.0, 0.01)));
        // No reading (a single pass, or α or r given).
        assert!(!without_flat_planes(
            &crate::denoise::DenoiseReport::default()
        ));
    }
}
