//! How far the output moves under a small relative change of α or r: the robustness the
//! paper's Theorem 1 speaks of (the minimiser of eq. 8 depends continuously on its data),
//! measured on one input.
//!
//! The default's run is repeated with its α, r, ε and passes given explicitly (the base),
//! then with α and r each multiplied by `1 ± step` (the perturbed runs), exactly as
//! `denoise --alpha A --r R --eps E --passes P` runs them. Each perturbed output is compared
//! with the base's by the mean angle between their face normals, which needs no ground
//! truth; with the clean mesh at hand, also by its MSAE (eq. 18) against the base's.
//!
//! The ALM of Algorithm 1 stops at the first iteration whose change `‖N^k − N^{k−1}‖²_V` is
//! under ε. Where that change hovers near ε while the weights of eq. (9) still move, a small
//! change of α or r can end the run at another iteration, and the output jumps: that is the
//! cliff this check finds (README, "Parameters").

use crate::denoise::{run, DenoiseOptions, DenoiseReport, Denoised, Problem};
use crate::error::Result;
use crate::mesh::Mesh;
use crate::metrics;
use crate::parts::Prepared;
use rayon::prelude::*;

/// Default relative step: the issue's and Theorem 1's 5%.
pub const STEP: f64 = 0.05;

/// The relative change of the MSAE (against the base's) that counts as stable: under 5%.
pub const STABLE_MSAE_CHANGE: f64 = 0.05;

/// One run of the check.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StabilityRun {
    /// Which parameter was changed ("alpha", "r"), or "none" for the default and the base.
    pub parameter: &'static str,
    /// The factor it was multiplied by (1 for the default and the base).
    pub factor: f64,
    pub alpha: f64,
    pub r: f64,
    /// Mean angle in degrees between this output's face normals and the base's (for the
    /// default: the base's against the default's; 0 for the base). Faces degenerate in either
    /// are left out.
    pub angle_to_base_deg: f64,
    /// MSAE against the clean mesh (degrees), where one was given.
    pub msae_deg: Option<f64>,
    /// `msae / base msae − 1`, where the clean mesh was given.
    pub msae_change: Option<f64>,
    /// ALM iterations over all passes, and whether every pass met ε before the cap.
    pub iterations: usize,
    pub converged: bool,
}

/// The check's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Stability {
    /// The relative step of α and r.
    pub step: f64,
    /// The stopping threshold ε and the passes of the default's output, which the base and
    /// the perturbed runs are given.
    pub eps: f64,
    pub passes: usize,
    /// Whether the default estimated α and r (false where the options gave them).
    pub estimated: bool,
    /// The default's run (α and r as the options leave them: estimated, or given).
    pub default: StabilityRun,
    /// The base: the default's α, r, ε and passes given explicitly. Where the default ran its
    /// rule's restarts or was denoised part by part with each part's own α and r, the base
    /// can differ from it ([`StabilityRun::angle_to_base_deg`] of the default says by how
    /// much).
    pub base: StabilityRun,
    /// α × (1 − step), α × (1 + step), r × (1 − step), r × (1 + step).
    pub perturbed: Vec<StabilityRun>,
    /// The noisy input's MSAE against the clean mesh, where one was given.
    pub input_msae_deg: Option<f64>,
    /// Whether the default left the input as it is, read clean
    /// ([`crate::denoise::DenoiseOptions::leave_clean`]): its output uses no α or r, so there
    /// is nothing to perturb (no perturbed runs, and it is stable).
    pub left_clean: bool,
}

impl Stability {
    /// The perturbed run whose output moved most: by the MSAE's relative change where the
    /// clean mesh was given, by the angle to the base's otherwise.
    pub fn worst(&self) -> Option<&StabilityRun> {
        self.perturbed.iter().max_by(|a, b| {
            let key = |s: &StabilityRun| s.msae_change.map_or(s.angle_to_base_deg, f64::abs);
            key(a).total_cmp(&key(b))
        })
    }

    /// Whether every perturbed run changed the MSAE by under [`STABLE_MSAE_CHANGE`]; `None`
    /// without the clean mesh.
    pub fn stable(&self) -> Option<bool> {
        self.perturbed
            .iter()
            .map(|s| s.msae_change.map(|c| c.abs() < STABLE_MSAE_CHANGE))
            .collect::<Option<Vec<bool>>>()
            .map(|v| v.iter().all(|&b| b))
    }

    /// Whether the default's output is better (lower MSAE) than the noisy input; `None`
    /// without the clean mesh.
    pub fn better_than_input(&self) -> Option<bool> {
        Some(self.default.msae_deg? < self.input_msae_deg?)
    }
}

/// Runs the check on `noisy` with `opts` (α and r estimated where they are `None`), each
/// perturbed run with `opts` but α, r, ε and the passes. `clean`, where given, must have
/// `noisy`'s faces; `step` must lie in (0, 0.5). `context` (usually the file name) prefixes
/// the errors of a mesh that cannot be denoised.
pub fn stability(
    noisy: &Mesh,
    clean: Option<&Mesh>,
    opts: &DenoiseOptions,
    step: f64,
    context: &str,
) -> Result<Stability> {
    if !(step.is_finite() && step > 0.0 && step < 0.5) {
        return Err(crate::error::Error::param(
            "step",
            format!("must be in (0, 0.5), got {step}"),
        ));
    }
    let input_msae_deg = match clean {
        Some(c) => Some(metrics::mean_face_normal_angle(noisy, c)?),
        None => None,
    };
    // The explicit runs need the whole mesh prepared; where the default ran on it whole (no
    // parts), that is the problem it ran on, not prepared again.
    let prepared = Prepared::new(noisy, context, opts)?;
    let default_run: Denoised = prepared.run(opts, None, &mut |_| {})?;
    let estimated = default_run.report.alpha_estimated && default_run.report.r_estimated;
    let (eps, passes) = (default_run.report.eps, default_run.report.output_passes);
    if default_run.report.reads_clean.is_some() && default_run.report.parts.is_empty() {
        let mesh = Mesh::new(default_run.positions, noisy.faces.clone());
        let msae_deg = match clean {
            Some(c) => Some(metrics::mean_face_normal_angle(&mesh, c)?),
            None => None,
        };
        let run = StabilityRun {
            parameter: "none",
            factor: 1.0,
            alpha: default_run.report.alpha,
            r: default_run.report.r,
            angle_to_base_deg: 0.0,
            msae_deg,
            msae_change: msae_deg.map(|_| 0.0),
            iterations: 0,
            converged: true,
        };
        return Ok(Stability {
            step,
            eps,
            passes,
            estimated,
            default: run,
            base: run,
            perturbed: Vec::new(),
            input_msae_deg,
            left_clean: true,
        });
    }
    let (alpha, r) = (default_run.report.alpha, default_run.report.r);
    let explicit = DenoiseOptions {
        alpha: Some(alpha),
        r: Some(r),
        eps: default_run.report.eps,
        passes: default_run.report.output_passes,
        ..opts.clone()
    };
    let problem = match prepared {
        Prepared::Whole(problem) => *problem,
        parts => {
            drop(parts);
            Problem::with_fold_orientation(noisy, context, explicit.repair_folds)?
        }
    };
    let settings: Vec<(&'static str, f64)> = vec![
        ("none", 1.0),
        ("alpha", 1.0 - step),
        ("alpha", 1.0 + step),
        ("r", 1.0 - step),
        ("r", 1.0 + step),
    ];
    let one = |&(parameter, factor): &(&'static str, f64)| {
        let o = DenoiseOptions {
            alpha: Some(if parameter == "alpha" {
                alpha * factor
            } else {
                alpha
            }),
            r: Some(if parameter == "r" { r * factor } else { r }),
            ..explicit.clone()
        };
        let done = run(&problem, &o, None, &mut |_| {})?;
        let mesh = Mesh::new(done.positions, noisy.faces.clone());
        Ok((mesh, parameter, factor, done.report))
    };
    // The runs are independent: in parallel on the CPU, one at a time on a device.
    let outputs: Vec<Result<(Mesh, &'static str, f64, DenoiseReport)>> =
        if opts.backend == crate::denoise::Backend::Cpu {
            settings.par_iter().map(one).collect()
        } else {
            settings.iter().map(one).collect()
        };
    let mut outputs = outputs.into_iter().collect::<Result<Vec<_>>>()?;
    let msae_of = |m: &Mesh| -> Result<Option<f64>> {
        match clean {
            Some(c) => Ok(Some(metrics::mean_face_normal_angle(m, c)?)),
            None => Ok(None),
        }
    };
    let (base_mesh, _, _, base_done) = outputs.remove(0);
    let base_msae = msae_of(&base_mesh)?;
    let run_of = |mesh: &Mesh,
                  report: &DenoiseReport,
                  parameter: &'static str,
                  factor: f64|
     -> Result<StabilityRun> {
        let msae_deg = msae_of(mesh)?;
        Ok(StabilityRun {
            parameter,
            factor,
            alpha: report.alpha,
            r: report.r,
            angle_to_base_deg: metrics::mean_face_normal_angle(mesh, &base_mesh)?,
            msae_deg,
            msae_change: match (msae_deg, base_msae) {
                (Some(m), Some(b)) if b > 0.0 => Some(m / b - 1.0),
                _ => None,
            },
            iterations: report.iterations,
            converged: report.converged,
        })
    };
    let perturbed = outputs
        .iter()
        .map(|(m, p, f, d)| run_of(m, d, p, *f))
        .collect::<Result<Vec<_>>>()?;
    let base = run_of(&base_mesh, &base_done, "none", 1.0)?;
    let default_mesh = Mesh::new(default_run.positions, noisy.faces.clone());
    let default = run_of(&default_mesh, &default_run.report, "none", 1.0)?;
    Ok(Stability {
        step,
        eps,
        passes,
        estimated,
        default,
        base,
        perturbed,
        input_msae_deg,
        left_clean: false,
    })
}
