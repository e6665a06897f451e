//! `tvdenoise stability NOISY [--clean CLEAN]`: how far the output moves when α or r moves
//! by a small step (Theorem 1's robustness, on one input).

use std::path::PathBuf;
use tvdenoise::mesh::io::read_mesh;
use tvdenoise::stability::{stability, Stability, StabilityRun, STABLE_MSAE_CHANGE, STEP};
use tvdenoise::{Error, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Noisy input mesh.
    pub noisy: PathBuf,
    /// Ground-truth mesh with the same faces: the MSAE of every run and its change.
    #[arg(long)]
    pub clean: Option<PathBuf>,
    /// Relative step of α and r (0.05: ± 5%).
    #[arg(long, default_value_t = STEP)]
    pub step: f64,
    #[command(flatten)]
    pub method: super::denoise::MethodArgs,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let noisy = read_mesh(&args.noisy)?;
    let clean = match &args.clean {
        Some(p) => Some(read_mesh(p)?),
        None => None,
    };
    let res = stability(
        &noisy,
        clean.as_ref(),
        &args.method.options(),
        args.step,
        &args.noisy.display().to_string(),
    )?;
    if args.json {
        let s = serde_json::to_string_pretty(&res).map_err(|e| Error::solver(e.to_string()))?;
        println!("{s}");
        return Ok(());
    }
    print!("{}", text(&args.noisy.display().to_string(), &res));
    Ok(())
}

/// The text summary: one line per run, then the verdict.
fn text(name: &str, res: &Stability) -> String {
    let mut s = format!(
        "{name}\nalpha = {:.4}, r = {:.4} ({}), eps = {:.3e}, passes = {}; step {:.1}%\n",
        res.default.alpha,
        res.default.r,
        if res.estimated { "estimated" } else { "given" },
        res.eps,
        res.passes,
        100.0 * res.step
    );
    if let Some(m) = res.input_msae_deg {
        s += &format!("input:   MSAE {m:.4} deg\n");
    }
    let line = |label: &str, run: &StabilityRun| {
        let mut l = format!(
            "{label:<11}alpha = {:<10.4} r = {:<9.4} {:>3} iterations{}, {:.4} deg from the base",
            run.alpha,
            run.r,
            run.iterations,
            if run.converged { "" } else { " (cap)" },
            run.angle_to_base_deg
        );
        if let Some(m) = run.msae_deg {
            l += &format!(", MSAE {m:.4} deg");
        }
        if let Some(c) = run.msae_change {
            l += &format!(" ({:+.1}%)", 100.0 * c);
        }
        l + "\n"
    };
    s += &line("default:", &res.default);
    if res.left_clean {
        return s
            + "the input reads clean and the default left it as it is: its output uses no alpha or r, so there is nothing to perturb (stable), and it is its input (not worse)\n";
    }
    s += &line("base:", &res.base);
    for p in &res.perturbed {
        let label = format!("{} {:+.0}%:", p.parameter, 100.0 * (p.factor - 1.0));
        s += &line(&label, p);
    }
    if let Some(w) = res.worst() {
        s += &match (res.stable(), w.msae_change) {
            (Some(true), _) => format!(
                "stable: every MSAE within {:.0}% of the base's\n",
                100.0 * STABLE_MSAE_CHANGE
            ),
            (_, Some(c)) => format!(
                "not stable: {} x {:.3} moves the MSAE by {:+.1}%\n",
                w.parameter,
                w.factor,
                100.0 * c
            ),
            _ => format!(
                "largest move: {} x {:.3}, {:.4} deg from the base (give --clean for the MSAE)\n",
                w.parameter, w.factor, w.angle_to_base_deg
            ),
        };
    }
    if let Some(b) = res.better_than_input() {
        s += if b {
            "the default's output is better than its input\n"
        } else {
            "the default's output is WORSE than its input\n"
        };
    }
    s
}
