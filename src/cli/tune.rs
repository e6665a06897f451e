//! `tvdenoise tune NOISY --clean CLEAN`: the best α and r for one input (the oracle).

use std::path::PathBuf;
use tvdenoise::mesh::io::read_mesh;
use tvdenoise::tune::{tune, TuneMetric};
use tvdenoise::{Error, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Noisy input mesh.
    pub noisy: PathBuf,
    /// Ground-truth mesh with the same faces.
    #[arg(long)]
    pub clean: PathBuf,
    /// What to minimise: msae (mean face-normal angle) or ev2 (eq. 19).
    #[arg(long, default_value = "msae")]
    pub metric: TuneMetric,
    /// Vertex-update iterations of each run.
    #[arg(long = "vertex-iters", default_value_t = 35)]
    pub vertex_iters: usize,
    /// The ALM stop of every run (as `denoise`'s): the oracle of another stop than the
    /// default's.
    #[command(flatten)]
    pub stop: super::denoise::StopArgs,
    /// Half-width of the coarse grid in factors of 2 (3: 1/8 to 8 times the default α and
    /// r; 1: a local search, 1/2 to 2, for large meshes).
    #[arg(long, default_value_t = tvdenoise::tune::COARSE_RADIUS)]
    pub radius: i32,
    /// Print the result (best, default, every sample) as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let noisy = read_mesh(&args.noisy)?;
    let clean = read_mesh(&args.clean)?;
    let base = args.stop.apply(tvdenoise::DenoiseOptions {
        vertex_iterations: args.vertex_iters,
        ..Default::default()
    });
    let quiet = args.json;
    let res = tune(&noisy, &clean, &base, args.metric, args.radius, &mut |l| {
        if !quiet {
            eprintln!("{l}");
        }
    })?;
    if args.json {
        let s = serde_json::to_string_pretty(&res).map_err(|e| Error::solver(e.to_string()))?;
        println!("{s}");
        return Ok(());
    }
    println!("{}", args.noisy.display());
    if res.min_iterations != tvdenoise::filter::MIN_ITERATIONS
        || res.reweight_iterations != tvdenoise::filter::REWEIGHT_ITERATIONS
        || res.stop_ramp != tvdenoise::filter::STOP_RAMP
    {
        println!(
            "stop: weights recomputed for {} iterations, the eps stop read from iteration {}{}",
            res.reweight_iterations,
            res.min_iterations.max(1),
            if res.stop_ramp > 1.0 {
                format!(", soft over a factor {}", res.stop_ramp)
            } else {
                String::new()
            }
        );
    }
    println!(
        "default: alpha = {:.4}, r = {:.4}: MSAE {:.4} deg",
        res.default.alpha, res.default.r, res.default.msae_deg
    );
    println!(
        "best:    alpha = {:.4}, r = {:.4}: MSAE {:.4} deg (default / best = {:.3})",
        res.best.alpha,
        res.best.r,
        res.best.msae_deg,
        res.default.msae_deg / res.best.msae_deg
    );
    println!(
        "searched surface (alpha, r, MSAE deg{}):",
        if args.metric == TuneMetric::Ev2 {
            ", E_v2"
        } else {
            ""
        }
    );
    let mut s = res.samples.clone();
    s.sort_by(|a, b| a.alpha.total_cmp(&b.alpha).then(a.r.total_cmp(&b.r)));
    for x in s {
        if args.metric == TuneMetric::Ev2 {
            println!(
                "  {:10.4} {:8.4} {:8.4} {:.4e}",
                x.alpha, x.r, x.msae_deg, x.ev2
            );
        } else {
            println!("  {:10.4} {:8.4} {:8.4}", x.alpha, x.r, x.msae_deg);
        }
    }
    Ok(())
}
