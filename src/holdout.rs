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
//! [`IMPULSE_HOLDOUT_MAX_FLATNESS`]) most vertices were never moved,
//! and the check asks instead how well each candidate puts back vertices it is shown moved:
//! one vertex in [`IMPULSE_HOLDOUT_SHARE`] of those that read unmoved (a detrended umbrella
//! offset under [`crate::params::IMPULSE_CANDIDATE_FACTOR`] times the median, and no
//! neighbour over it) is moved along its normal by a fresh impulse of the size the moved ones
//! read ([`hold_out_impulses`]), and each candidate of [`IMPULSE_GRID`] scores the mean squared
//! distance of those vertices' outputs from their input positions, which is their clean
//! surface (bone, 3k faces, 5% of the vertices moved: 2.46° at the rule's α, 0.84° at the
//! quarter the check took, oracle 0.60°).
//!
//! The score tracks the mean angle only roughly (scores within 2% of each other were up to
//! 29% apart in MSAE on bunny), so the rule's candidate stays unless another scores under
//! `1 −` [`HOLDOUT_MARGIN`] of it and below it by [`HOLDOUT_T`] standard errors of the
//! held-out vertices' paired differences. The check runs on meshes of
//! [`HOLDOUT_MIN_VERTICES`] ([`IMPULSE_HOLDOUT_MIN_VERTICES`] under impulsive noise) to
//! [`HOLDOUT_MAX_FACES`] faces: it costs one run per candidate.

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
/// somewhere.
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
pub const HOLDOUT_MIN_VERTICES: usize = 800;

/// Under impulsive noise one vertex in this many of those read unmoved gets a fresh impulse
/// (few, so that the input's share of moved vertices hardly changes).
pub const IMPULSE_HOLDOUT_SHARE: usize = 32;

/// Under impulsive noise meshes with fewer vertices are not checked (50 impulses at least).
pub const IMPULSE_HOLDOUT_MIN_VERTICES: usize = 1600;

/// Under impulsive noise only smooth shapes are checked (flatness under this). On a shape of
/// planes the vertices that read unmoved lie on the planes, away from the creases, and
/// putting impulses back there tells nothing of what a candidate does to the creases. On the
/// generated CAD shapes with 10–30% moved (2.2k–9k faces), with the moved vertices read on the
/// plain offsets, the check took another candidate on 8 and 6 of them were worse, up to 3.8×
/// (a lens with 10% moved by a whole edge, 1.25° → 4.74°, at 4× α and t = −5.6); read on the
/// detrended ones, 4 of 8 were worse (a bullet with 10% moved by an edge, 0.46° → 4.05°). It
/// mended the CAD airplane (3.11° → 1.65° with 5% moved, oracle 1.53°).
pub const IMPULSE_HOLDOUT_MAX_FLATNESS: f64 = 0.5;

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

/// Whether the hold-out check runs on a problem, and in which mode: α and r both
/// estimated, and a size in [[`HOLDOUT_MIN_VERTICES`] vertices, [`HOLDOUT_MAX_FACES`]
/// faces] ([`IMPULSE_HOLDOUT_MIN_VERTICES`] under impulsive noise: inputs read impulsive or
/// spiky).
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
        (n >= IMPULSE_HOLDOUT_MIN_VERTICES && e.flatness < IMPULSE_HOLDOUT_MAX_FLATNESS)
            .then_some(Mode::Impulsive)
    } else {
        (n >= HOLDOUT_MIN_VERTICES && noise_level(e) > 0.0).then_some(Mode::Gaussian)
    }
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
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        order.swap(i, j);
    }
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

/// Holds out vertices of `positions` (a mesh of `topology` and `faces`), for Gaussian noise:
/// in a seeded random order, each vertex with neighbours and none held out yet goes, up to
/// one in [`HOLDOUT_SHARE`]; it moves to the mean of its neighbours plus `sigma` times its
/// mean edge length times a standard normal deviate, along its area-weighted normal.
pub fn hold_out(
    topology: &crate::topology::Topology,
    faces: &[[u32; 3]],
    positions: &[V3],
    sigma: f64,
    seed: u64,
) -> HeldOut {
    let n = positions.len();
    take_vertices(
        topology,
        faces,
        positions,
        vec![false; n],
        n / HOLDOUT_SHARE,
        seed,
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

/// Holds out vertices of `positions` for impulsive noise: the vertices whose detrended
/// umbrella offset ([`crate::params::umbrella_offsets`] over the `areas` and the
/// neighbour-averaged `normals`, less its ring's median: [`crate::params::detrended`], which
/// takes away the bend and the bumps) is over [`crate::params::IMPULSE_CANDIDATE_FACTOR`]
/// times the median read as moved; up to one in [`IMPULSE_HOLDOUT_SHARE`] of the others, none
/// of them neighbours nor beside a moved one, is moved along its normal, up or down at random,
/// by its mean edge length times the moved ones' root mean square offset. Returns that level
/// too; `None` where no vertex reads moved.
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
) -> Option<(HeldOut, f64)> {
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
    let held = take_vertices(
        topology,
        faces,
        positions,
        blocked,
        n / IMPULSE_HOLDOUT_SHARE,
        seed,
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
}

/// What the hold-out check did, for the report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Selection {
    pub mode: Mode,
    /// The level of the fresh noise (Gaussian: [`noise_level`]; impulsive: the moved
    /// vertices' root mean square offset), in units of the local mean edge length.
    pub sigma: f64,
    /// Vertices held out.
    pub held_out: usize,
    /// The mode's grid at the rule's α and r, with their scores; the first is the rule's.
    pub candidates: Vec<Candidate>,
    /// The candidate the scores chose (0: the rule's).
    pub chosen: usize,
    /// Whether the chosen candidate's run on the input was refused, and the rule's output
    /// kept: it did not keep the unmoved vertices the rule's output kept (its output put back
    /// too many single vertices, [`crate::params::MissedSpikes::keep`]), so it was not the
    /// run the hold-out scored; or it failed. (With the moved vertices read on the plain
    /// umbrella offsets, a bumpy sphere of 12k faces with 10% moved: 4.91° kept, 10.15° at the
    /// quarter r chosen, from an input at 7.03°.)
    pub refused: bool,
    /// Seconds the candidates' runs took.
    pub seconds: f64,
}

impl Selection {
    /// The candidate the scores choose: the best of those under `1 −` [`HOLDOUT_MARGIN`]
    /// of the rule's score and [`HOLDOUT_T`] standard errors below it; the rule's where none is.
    pub fn choose(candidates: &[Candidate]) -> usize {
        let Some(rule) = candidates.first() else {
            return 0;
        };
        candidates
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, c)| {
                c.score.is_finite()
                    && (!rule.score.is_finite()
                        || c.score < rule.score * (1.0 - HOLDOUT_MARGIN) && c.t < -HOLDOUT_T)
            })
            .min_by(|a, b| a.1.score.total_cmp(&b.1.score))
            .map_or(0, |(i, _)| i)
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

/// Runs the check in `mode`: holds out vertices of `problem`'s input, denoises the result
/// at every candidate of the mode's grid around `alpha` and `r` (the rule's, after its
/// restarts), each with `opts` but those, and scores them. `run` denoises a problem with given
/// options (the caller's device goes with it). A candidate whose run fails scores infinity.
/// `None` where nothing can be held out (no vertex reads moved under impulsive noise).
pub fn select(
    problem: &Problem,
    opts: &DenoiseOptions,
    alpha: f64,
    r: f64,
    mode: Mode,
    run: &(dyn Fn(&Problem, &DenoiseOptions) -> Result<Vec<V3>> + Sync),
) -> Result<Option<Selection>> {
    let start = std::time::Instant::now();
    let (held, sigma, grid): (HeldOut, f64, &[(f64, f64)]) = match mode {
        Mode::Gaussian => {
            let sigma = noise_level(&problem.estimate);
            let held = hold_out(
                &problem.topology,
                &problem.faces,
                &problem.positions,
                sigma,
                HOLDOUT_SEED,
            );
            (held, sigma, &HOLDOUT_GRID)
        }
        Mode::Impulsive => {
            let Some((held, sigma)) = hold_out_impulses(
                &problem.topology,
                &problem.faces,
                &problem.positions,
                &problem.geometry.areas,
                &problem.geometry.normals,
                HOLDOUT_SEED,
            ) else {
                return Ok(None);
            };
            (held, sigma, &IMPULSE_GRID)
        }
    };
    if held.vertices.is_empty() {
        return Ok(None);
    }
    let mesh = Mesh::new(held.positions, problem.faces.as_ref().clone());
    // The check never fails a run the rule could make: where the held-out mesh cannot be
    // prepared, there is no check.
    let Ok(held_problem) = Problem::with_fold_orientation(&mesh, "hold-out check", true) else {
        return Ok(None);
    };
    drop(mesh);
    let evaluate = |&(fa, fr): &(f64, f64)| -> Option<Vec<f64>> {
        let o = DenoiseOptions {
            alpha: Some(alpha * fa),
            r: Some(r * fr),
            ..opts.clone()
        };
        run(&held_problem, &o)
            .ok()
            .map(|out| errors(&held.vertices, &out, &problem.positions))
    };
    let runs: Vec<Option<Vec<f64>>> = if opts.backend == crate::denoise::Backend::Cpu {
        use rayon::prelude::*;
        grid.par_iter().map(evaluate).collect()
    } else {
        grid.iter().map(evaluate).collect()
    };
    let rule = runs[0].clone().unwrap_or_default();
    let candidates: Vec<Candidate> = grid
        .iter()
        .zip(&runs)
        .map(|(&(fa, fr), e)| {
            let (score, t) = match e {
                Some(e) if !e.is_empty() => {
                    (e.iter().sum::<f64>() / e.len() as f64, paired_t(e, &rule))
                }
                _ => (f64::INFINITY, 0.0),
            };
            Candidate {
                alpha: alpha * fa,
                r: r * fr,
                score,
                t,
            }
        })
        .collect();
    let chosen = Selection::choose(&candidates);
    Ok(Some(Selection {
        mode,
        sigma,
        held_out: held.vertices.len(),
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
        let held = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 1);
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
        let again = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 1);
        assert_eq!(again.vertices, held.vertices);
        let other = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 2);
        assert_ne!(other.vertices, held.vertices);
    }

    #[test]
    fn the_fresh_noise_has_the_level_asked_for() {
        let mesh = crate::generate::sphere(40);
        let topo = crate::topology::Topology::new(mesh.positions.len(), &mesh.faces);
        let quiet = hold_out(&topo, &mesh.faces, &mesh.positions, 0.0, 3);
        let noisy = hold_out(&topo, &mesh.faces, &mesh.positions, 0.2, 3);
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
        )
        .unwrap();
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
        };
        let rule = c(1.0, 0.0);
        // Under the margin and significant: taken; the best of several such.
        assert_eq!(Selection::choose(&[rule, c(0.97, -5.0), c(0.99, -5.0)]), 0);
        assert_eq!(Selection::choose(&[rule, c(0.97, -5.0), c(0.94, -5.0)]), 2);
        assert_eq!(Selection::choose(&[rule, c(0.90, -3.0), c(0.80, -4.0)]), 2);
        // Better by far, but within the noise of its held-out vertices: the rule stays.
        assert_eq!(Selection::choose(&[rule, c(0.90, -0.5)]), 0);
        assert_eq!(
            Selection::choose(&[rule, c(f64::INFINITY, 0.0), c(0.5, -9.0)]),
            2
        );
        // The rule's own run failed: any candidate that ran.
        assert_eq!(Selection::choose(&[c(f64::INFINITY, 0.0), c(1.0, 0.0)]), 1);
        assert_eq!(Selection::choose(&[rule]), 0);
        assert_eq!(Selection::choose(&[]), 0);
    }
}
