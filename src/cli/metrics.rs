//! `tvdenoise metrics OUT CLEAN`: the paper's error metrics (Sec. 5, eqs. 18–20) of a
//! denoised mesh against the clean one.

use std::path::PathBuf;

use serde::Serialize;
use tvdenoise::mesh::io::read_mesh;
use tvdenoise::metrics::{compare, Metrics};
use tvdenoise::{Error, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Denoised (or noisy) mesh.
    pub denoised: PathBuf,
    /// Clean mesh with the same vertex count and faces.
    pub clean: PathBuf,
    /// Print JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Report<'a> {
    denoised: &'a str,
    clean: &'a str,
    #[serde(flatten)]
    metrics: Metrics,
}

pub fn run(args: Args) -> Result<()> {
    let denoised = read_mesh(&args.denoised)?;
    let clean = read_mesh(&args.clean)?;
    let m = compare(&denoised, &clean)?;
    if args.json {
        let d = args.denoised.display().to_string();
        let c = args.clean.display().to_string();
        let report = Report {
            denoised: &d,
            clean: &c,
            metrics: m,
        };
        let s = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::io("stdout", std::io::Error::other(e)))?;
        println!("{s}");
        return Ok(());
    }
    println!(
        "{} against {}",
        args.denoised.display(),
        args.clean.display()
    );
    println!(
        "  faces                                  {} ({} degenerate, left out of the angles)",
        m.n_faces, m.n_degenerate_faces
    );
    println!(
        "  MSAE, mean normal angle (eq. 18)       {:.4} deg",
        m.msae_deg
    );
    println!(
        "  mean squared normal angle              {:.6e} rad^2",
        m.msae_sq_rad2
    );
    println!(
        "  E_v2, area-weighted RMS dist (eq. 19)  {:.6e} (clean bbox diagonal = 1)",
        m.ev2
    );
    println!(
        "  E_vinf, max dist (eq. 20)              {:.6e} (clean bbox diagonal = 1)",
        m.evinf
    );
    Ok(())
}
