//! `tvdenoise generate-set --out DIR`: a data folder of the project's own shapes under every
//! noise of the tables, laid out like `../shared/data` (`clean/`, `noisy/`,
//! `noisy/manifest.json`), for `tvdenoise eval --data DIR`.

use clap::ValueEnum;
use std::path::PathBuf;
use tvdenoise::mesh::io::{write_mesh, write_text, WriteOptions};
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::report::{manifest_path, ManifestEntry};
use tvdenoise::{Error, Result};

use super::generate::{shape_mesh, Shape, BUMPS, BUMP_HEIGHT, TUBE};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The data folder to write (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// The sizes of every shape, as `generate --n` (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = [3, 6, 12, 24])]
    pub n: Vec<usize>,
    /// Seed of every input's noise.
    #[arg(long, default_value_t = 11)]
    pub seed: u64,
    /// Replace a data folder written before (its manifest and the meshes it names); without
    /// it an existing manifest or mesh is an error and nothing is replaced.
    #[arg(long)]
    pub force: bool,
}

/// The noises of each shape: σ (mean edge lengths), mode, share of moved vertices. Those of
/// the README's tables: along the normals at σ = 0.1 / 0.2 / 0.3, isotropic at 0.3, and
/// impulsive with 5 / 10 / 30% moved by σ = 0.5 and 20% by 0.3.
const NOISES: [(f64, NoiseMode, Option<f64>); 8] = [
    (0.1, NoiseMode::Normal, None),
    (0.2, NoiseMode::Normal, None),
    (0.3, NoiseMode::Normal, None),
    (0.3, NoiseMode::Isotropic, None),
    (0.5, NoiseMode::Impulsive, Some(0.05)),
    (0.5, NoiseMode::Impulsive, Some(0.1)),
    (0.3, NoiseMode::Impulsive, Some(0.2)),
    (0.5, NoiseMode::Impulsive, Some(0.3)),
];

/// The manifest's name of a mode and a noisy input's id (`cube_6_impulsive_p0.1_s0.5`, as
/// `../shared/data` names its inputs).
fn noise_id(
    mesh: &str,
    sigma: f64,
    mode: NoiseMode,
    fraction: Option<f64>,
) -> (&'static str, String) {
    match (mode, fraction) {
        (NoiseMode::Impulsive, Some(f)) => ("impulsive", format!("{mesh}_impulsive_p{f}_s{sigma}")),
        (NoiseMode::Isotropic, _) => ("iso", format!("{mesh}_iso_s{sigma}")),
        _ => ("normal", format!("{mesh}_normal_s{sigma}")),
    }
}

pub fn run(args: Args) -> Result<()> {
    if args.n.is_empty() || args.n.contains(&0) {
        return Err(Error::param(
            "n",
            "give sizes of at least 1, e.g. --n 3,6,12",
        ));
    }
    let manifest = manifest_path(&args.out);
    if manifest.exists() && !args.force {
        return Err(Error::io(
            &manifest,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "a data folder is already there (--force replaces it)",
            ),
        ));
    }
    for dir in ["clean", "noisy"] {
        let d = args.out.join(dir);
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
    }
    // Without --force no file is replaced: the meshes refuse existing files too.
    let write = WriteOptions {
        force: args.force,
        ..Default::default()
    };
    let mut entries = Vec::new();
    for &shape in Shape::value_variants() {
        let name = shape
            .to_possible_value()
            .map_or_else(|| format!("{shape:?}"), |v| v.get_name().to_string());
        for &n in &args.n {
            let clean = shape_mesh(shape, n, BUMP_HEIGHT, BUMPS, TUBE)?;
            let mesh = format!("{name}_{n}");
            let clean_rel = format!("clean/{mesh}.obj");
            write_mesh(&args.out.join(&clean_rel), &clean, &write)?;
            for (sigma, mode, fraction) in NOISES {
                let (mode_name, id) = noise_id(&mesh, sigma, mode, fraction);
                let noise = NoiseOptions {
                    sigma,
                    mode,
                    fraction: fraction.unwrap_or(1.0),
                    seed: args.seed,
                };
                let noisy = add_noise(&clean, &noise)?;
                let noisy_rel = format!("noisy/{id}.obj");
                write_mesh(&args.out.join(&noisy_rel), &noisy, &write)?;
                entries.push(ManifestEntry {
                    id,
                    mesh: mesh.clone(),
                    clean: clean_rel.clone(),
                    noisy: noisy_rel,
                    mode: mode_name.to_string(),
                    sigma,
                    fraction,
                    seed: Some(args.seed),
                });
            }
        }
    }
    let json = serde_json::to_string_pretty(&entries)
        .map_err(|e| Error::io(&manifest, std::io::Error::other(e)))?;
    // The manifest last, atomically: a folder without one was not finished.
    write_text(&manifest, &json, args.force)?;
    println!(
        "{}: {} noisy inputs of {} shapes at --n {:?} (seed {}); score them with `tvdenoise eval --data {} --no-images`",
        args.out.display(),
        entries.len(),
        Shape::value_variants().len(),
        args.n,
        args.seed,
        args.out.display()
    );
    Ok(())
}
