//! Command-line front end. Each subcommand lives in its own module with an `Args` struct and
//! a `run` function returning the library's [`tvdenoise::Error`].

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "tvdenoise", version, about = "Feature-preserving mesh denoising by vectorial total variation (Zhang et al. 2015)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    let result: tvdenoise::Result<()> = match cli.command {};
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
