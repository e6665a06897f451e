//! `tvdenoise jitter IN -o OUT --amount J`: the same mesh with irregular triangles (a new
//! clean test shape; see [`tvdenoise::generate::jitter`]).

use std::path::PathBuf;

use tvdenoise::mesh::io::{check_output, read_mesh, write_mesh, WriteOptions};
use tvdenoise::{Error, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input mesh (.obj, .off, .ply).
    pub input: PathBuf,
    /// Output mesh (.obj, .off, .ply); written atomically.
    #[arg(short, long)]
    pub output: PathBuf,
    /// How far the vertices move along the surface, in mean edge lengths (0 to 1).
    #[arg(long, default_value_t = 0.35)]
    pub amount: f64,
    /// Seed of the generator: the same seed gives the same output on every platform.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: Args) -> Result<()> {
    if !(args.amount.is_finite() && (0.0..=1.0).contains(&args.amount)) {
        return Err(Error::param(
            "amount",
            format!("must be 0 to 1 (mean edge lengths), got {}", args.amount),
        ));
    }
    check_output(Some(&args.input), &args.output, args.force)?;
    let mesh = read_mesh(&args.input)?;
    let out = tvdenoise::generate::jitter(&mesh, args.amount, args.seed);
    let moved = mesh
        .positions
        .iter()
        .zip(&out.positions)
        .filter(|(a, b)| a != b)
        .count();
    write_mesh(
        &args.output,
        &out,
        &WriteOptions {
            force: args.force,
            ..Default::default()
        },
    )?;
    println!(
        "{}: {} of {} vertices moved along the surface (Gaussian, {} mean edge lengths, seed {})",
        args.output.display(),
        moved,
        mesh.n_vertices(),
        args.amount,
        args.seed
    );
    Ok(())
}
