//! The parameter oracle: the best α and r for one noisy input against its ground truth.
//!
//! A coarse-to-fine search over log-spaced values of α and r around the input's default
//! estimate: a coarse grid (factor 2 between neighbours; 7 × 7 unless a smaller radius is
//! asked for), moved while its best lies on its edge, then two refinements (factors √2
//! and ⁴√2) around the best point so far. Candidates of a round run in parallel; each run
//! shares the prepared [`Problem`] (topology, geometry), so extra memory per concurrent
//! run is the ALM state only.

use crate::denoise::{run, DenoiseOptions, Denoised, Problem};
use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::metrics;
use crate::parts::Prepared;
use rayon::prelude::*;

/// What the search minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TuneMetric {
    /// Mean face-normal angle in degrees (eq. 18 as printed).
    #[default]
    Msae,
    /// E_v2 (eq. 19), bounding-box diagonal 1.
    Ev2,
}

impl std::str::FromStr for TuneMetric {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "msae" => Ok(TuneMetric::Msae),
            "ev2" => Ok(TuneMetric::Ev2),
            o => Err(Error::param(
                "metric",
                format!("'{o}' is not one of msae, ev2"),
            )),
        }
    }
}

/// One evaluated parameter pair.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Sample {
    pub alpha: f64,
    pub r: f64,
    /// The stopping threshold ε the output's passes ran with (see
    /// [`crate::denoise::DenoiseReport::eps`]).
    pub eps: f64,
    /// The passes that made the output ([`crate::denoise::DenoiseReport::output_passes`]).
    pub passes: usize,
    /// Mean face-normal angle (degrees).
    pub msae_deg: f64,
    /// E_v2 (only computed when the metric is ev2; NaN otherwise).
    pub ev2: f64,
}

impl Sample {
    fn score(&self, m: TuneMetric) -> f64 {
        match m {
            TuneMetric::Msae => self.msae_deg,
            TuneMetric::Ev2 => self.ev2,
        }
    }
}

/// The search's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TuneResult {
    pub best: Sample,
    /// The default parameters' own sample (what the rule gives without ground truth).
    pub default: Sample,
    /// Every sample evaluated, in order.
    pub samples: Vec<Sample>,
    /// The ALM stop every sample ran with, from the base options: an oracle is the oracle of
    /// one stop, and the best α and r of another lie elsewhere. The weights were recomputed
    /// for this many iterations ([`crate::filter::FilterParams::reweight_iterations`]) …
    pub reweight_iterations: usize,
    /// … and the ε stop read from this many on
    /// ([`crate::filter::FilterParams::min_iterations`]), soft over this factor
    /// ([`crate::filter::FilterParams::stop_ramp`]; 1: the paper's hard stop).
    pub min_iterations: usize,
    pub stop_ramp: f64,
}

/// Evaluates one (α, r) pair.
pub fn evaluate(
    problem: &Problem,
    noisy: &Mesh,
    clean: &Mesh,
    base: &DenoiseOptions,
    alpha: f64,
    r: f64,
    metric: TuneMetric,
) -> Result<Sample> {
    let opts = DenoiseOptions {
        alpha: Some(alpha),
        r: Some(r),
        ..base.clone()
    };
    evaluate_options(problem, noisy, clean, &opts, metric)
}

/// Evaluates one run of `opts`; the sample's α and r are the ones the run used (with both
/// left open, the default rule's, after its planar, plain and curved checks).
fn evaluate_options(
    problem: &Problem,
    noisy: &Mesh,
    clean: &Mesh,
    opts: &DenoiseOptions,
    metric: TuneMetric,
) -> Result<Sample> {
    let done = run(problem, opts, None, &mut |_| {})?;
    sample_of(done, noisy, clean, metric)
}

/// The sample of one finished run.
fn sample_of(done: Denoised, noisy: &Mesh, clean: &Mesh, metric: TuneMetric) -> Result<Sample> {
    let (alpha, r, eps, passes) = (
        done.report.alpha,
        done.report.r,
        done.report.eps,
        done.report.output_passes,
    );
    let out = done.into_mesh(noisy);
    // Faces degenerate in either mesh have no angle (NaN) and are left out, as `metrics` does.
    let msae_deg = metrics::mean_face_normal_angle(&out, clean)?;
    let ev2 = match metric {
        TuneMetric::Ev2 => metrics::compare(&out, clean)?.ev2,
        TuneMetric::Msae => f64::NAN,
    };
    Ok(Sample {
        alpha,
        r,
        eps,
        passes,
        msae_deg,
        ev2,
    })
}

/// Default of `tune`'s `radius`: a 7 × 7 coarse grid, factors 1/8 to 8 around the default.
pub const COARSE_RADIUS: i32 = 3;

/// Runs the coarse-to-fine search. `base` supplies everything but α and r; the coarse
/// grid spans `2^-radius ..= 2^radius` times the default in each of α and r
/// ([`COARSE_RADIUS`]; 1 is a local search, for large meshes); `log(line)` receives one
/// line per round.
pub fn tune(
    noisy: &Mesh,
    clean: &Mesh,
    base: &DenoiseOptions,
    metric: TuneMetric,
    radius: i32,
    log: &mut dyn FnMut(&str),
) -> Result<TuneResult> {
    if !(1..=6).contains(&radius) {
        return Err(Error::param(
            "radius",
            format!("must be 1 to 6, got {radius}"),
        ));
    }
    // The default is what `denoise` does with α and r left open (the rule, then its planar,
    // plain and curved checks); the search is centred on the α and r it used.
    let open = DenoiseOptions {
        alpha: None,
        r: None,
        ..base.clone()
    };
    // A mesh of several large parts gives each its own default (`crate::parts`); the search
    // is over one α and r for all of them, centred on the largest part's.
    let (problem, default) = match Prepared::new(noisy, "noisy", &open)? {
        Prepared::Whole(problem) => {
            let default = evaluate_options(&problem, noisy, clean, &open, metric)?;
            (*problem, default)
        }
        parts => {
            let default = sample_of(parts.run(&open, None, &mut |_| {})?, noisy, clean, metric)?;
            drop(parts);
            (Problem::new(noisy, "noisy")?, default)
        }
    };
    // The search runs the passes the default ended with: its ε (lower after a planar
    // restart) and its number of passes (one more for planes or tangential noise).
    let base = &DenoiseOptions {
        eps: default.eps,
        passes: default.passes,
        ..base.clone()
    };
    let mut samples = vec![default];
    let grid = |ca: f64,
                cr: f64,
                step: f64,
                ka: std::ops::RangeInclusive<i32>,
                kr: std::ops::RangeInclusive<i32>| {
        let mut v = Vec::new();
        for i in ka {
            for j in kr.clone() {
                v.push((ca * step.powi(i), cr * step.powi(j)));
            }
        }
        v
    };
    // Coarse grid (factor 2), moved while its best point lies on its edge (at most 4
    // times), then two refinements (factors √2 and ⁴√2) around the best point.
    let mut rounds: Vec<(f64, i32)> = vec![(2.0, radius)];
    let mut best = default;
    let mut round = 0;
    while round < rounds.len() {
        let (step, k) = rounds[round];
        let (ca, cr) = (best.alpha, best.r);
        let candidates: Vec<(f64, f64)> = grid(ca, cr, step, -k..=k, -k..=k)
            .into_iter()
            .filter(|(a, r)| {
                !samples
                    .iter()
                    .any(|s| (s.alpha / a - 1.0).abs() < 1e-9 && (s.r / r - 1.0).abs() < 1e-9)
            })
            .collect();
        let results: Vec<Result<Sample>> = candidates
            .par_iter()
            .map(|&(a, r)| evaluate(&problem, noisy, clean, base, a, r, metric))
            .collect();
        for s in results {
            samples.push(s?);
        }
        best = *samples
            .iter()
            .min_by(|x, y| x.score(metric).total_cmp(&y.score(metric)))
            .unwrap_or(&default);
        log(&format!(
            "round {}: {} runs, best alpha = {:.4}, r = {:.4}: MSAE {:.4} deg{}",
            round + 1,
            candidates.len(),
            best.alpha,
            best.r,
            best.msae_deg,
            if metric == TuneMetric::Ev2 {
                format!(", E_v2 {:.4e}", best.ev2)
            } else {
                String::new()
            }
        ));
        let edge = step.powi(k) * 0.99;
        let on_edge = best.alpha / ca > edge
            || ca / best.alpha > edge
            || best.r / cr > edge
            || cr / best.r > edge;
        if step == 2.0 && on_edge && round < 4 {
            rounds.insert(round + 1, (2.0, radius.min(2)));
        } else if step == 2.0 && rounds.len() == round + 1 {
            rounds.push((2f64.sqrt(), 1));
            rounds.push((2f64.powf(0.25), 1));
        }
        round += 1;
    }
    Ok(TuneResult {
        best,
        default,
        samples,
        reweight_iterations: base.reweight_iterations,
        min_iterations: base.min_iterations,
        stop_ramp: base.stop_ramp,
    })
}
