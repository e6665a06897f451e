//! Command-line front end. Each subcommand lives in its own module with an `Args` struct and
//! a `run` function returning the library's [`tvdenoise::Error`].

use clap::{Parser, Subcommand};

pub mod denoise;
pub mod eval;
pub mod generate;
pub mod generate_set;
pub mod jitter;
pub mod metrics;
pub mod noise;
pub mod parity;
pub mod render;
pub mod stability;
pub mod tune;

#[derive(Parser)]
#[command(
    name = "tvdenoise",
    version,
    about = "Feature-preserving mesh denoising by vectorial total variation (Zhang et al. 2015)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Denoise a mesh (normal filtering by TV + vertex update).
    Denoise(denoise::Args),
    /// Write one of the project's generated test shapes.
    Generate(generate::Args),
    /// Write a data folder of the generated shapes (or of the clean meshes given, --from) under
    /// every noise of the tables (clean/, noisy/, noisy/manifest.json), for `eval --data`.
    GenerateSet(generate_set::Args),
    /// Move a mesh's vertices along its surface: irregular triangles, same planes and creases.
    Jitter(jitter::Args),
    /// Add the synthetic Gaussian noise of the paper's Sec. 5 to a mesh.
    Noise(noise::Args),
    /// Error metrics of a denoised mesh against the clean one (MSAE, E_v2, E_vinf; eqs. 18-20).
    Metrics(metrics::Args),
    /// Render a mesh, or 2-3 side by side, to PNG (flat shading, on the GPU).
    Render(render::Args),
    /// Compare the GPU backend with the CPU stage by stage on one input.
    Parity(parity::Args),
    /// Search the best alpha and r for one input against its ground truth (the oracle).
    Tune(tune::Args),
    /// Run the default again with alpha and r each 5% lower and higher, and say how far the
    /// output moves (with --clean: its MSAE).
    Stability(stability::Args),
    /// Denoise every input of a data folder (clean/, noisy/manifest.json) and write a report.
    Eval(eval::Args),
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    let result: tvdenoise::Result<()> = match cli.command {
        Command::Denoise(a) => denoise::run(a),
        Command::Generate(a) => generate::run(a),
        Command::GenerateSet(a) => generate_set::run(a),
        Command::Noise(a) => noise::run(a),
        Command::Jitter(a) => jitter::run(a),
        Command::Metrics(a) => metrics::run(a),
        Command::Parity(a) => parity::run(a),
        Command::Render(a) => render::run(a),
        Command::Tune(a) => tune::run(a),
        Command::Stability(a) => stability::run(a),
        Command::Eval(a) => eval::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
