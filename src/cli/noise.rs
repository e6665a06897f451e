//! `tvdenoise noise IN -o OUT --sigma S`: the synthetic noise of the paper's Sec. 5, for
//! making test inputs.

use std::path::PathBuf;

use tvdenoise::mesh::io::{check_output, read_mesh, write_mesh, WriteOptions};
use tvdenoise::noise::{add_noise, mean_edge_length, NoiseMode, NoiseOptions};
use tvdenoise::{Error, Result};

/// Direction of the displacement.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Every vertex along its area-weighted vertex normal.
    Normal,
    /// Every vertex, independently on each axis.
    Isotropic,
    /// A random fraction of the vertices (--fraction), along their normals.
    Impulsive,
}

impl From<Mode> for NoiseMode {
    fn from(m: Mode) -> Self {
        match m {
            Mode::Normal => NoiseMode::Normal,
            Mode::Isotropic => NoiseMode::Isotropic,
            Mode::Impulsive => NoiseMode::Impulsive,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Clean input mesh (.obj, .off, .ply).
    pub input: PathBuf,
    /// Noisy output mesh (.obj, .off, .ply); written atomically.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Standard deviation of the Gaussian noise in units of the mean edge length (the paper
    /// uses 0.1 to 0.3).
    #[arg(long)]
    pub sigma: f64,
    /// Where the noise goes.
    #[arg(long, value_enum, default_value_t = Mode::Normal)]
    pub mode: Mode,
    /// Share of the vertices moved, in (0, 1]; only with --mode impulsive [default: 0.3].
    #[arg(long)]
    pub fraction: Option<f64>,
    /// Seed of the generator: the same seed gives the same output on every platform.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: Args) -> Result<()> {
    if args.fraction.is_some() && args.mode != Mode::Impulsive {
        return Err(Error::param("fraction", "only applies to --mode impulsive"));
    }
    check_output(Some(&args.input), &args.output, args.force)?;
    let opts = NoiseOptions {
        sigma: args.sigma,
        mode: args.mode.into(),
        fraction: args.fraction.unwrap_or(NoiseOptions::default().fraction),
        seed: args.seed,
    };
    let mesh = read_mesh(&args.input)?;
    let noisy = add_noise(&mesh, &opts)?;
    let l = mean_edge_length(&mesh)?;
    write_mesh(
        &args.output,
        &noisy,
        &WriteOptions {
            force: args.force,
            ..Default::default()
        },
    )?;
    let what = match args.mode {
        Mode::Impulsive => format!(
            "impulsive noise on {:.0}% of the vertices",
            100.0 * opts.fraction
        ),
        Mode::Normal => "noise along the vertex normals".to_string(),
        Mode::Isotropic => "isotropic noise".to_string(),
    };
    eprintln!(
        "{}: {what}, std {} x mean edge {l:.6} = {:.6}, seed {}",
        args.output.display(),
        opts.sigma,
        opts.sigma * l,
        opts.seed
    );
    Ok(())
}
