//! `tvdenoise generate-set --out DIR [--from MESH...]`: a data folder of the project's own
//! shapes (or of the clean meshes given) under every noise of the tables, laid out like
//! `../shared/data` (`clean/`, `noisy/`, `noisy/manifest.json`), for `tvdenoise eval --data
//! DIR`: the defaults judged on meshes of one's own, with `tune` as their oracle.

use clap::ValueEnum;
use std::path::{Path, PathBuf};
use tvdenoise::mesh::io::{read_mesh, write_mesh, write_text, WriteOptions};
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::report::{manifest_path, ManifestEntry};
use tvdenoise::{Error, Mesh, Result};

use super::generate::{shape_mesh, Shape, BUMPS, BUMP_HEIGHT, TUBE};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The data folder to write (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// The sizes of every shape, as `generate --n` (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = [3, 6, 12, 24], conflicts_with = "from")]
    pub n: Vec<usize>,
    /// Clean meshes (.obj, .off, .ply) to use instead of the generated shapes, each named by
    /// its file stem (`clean/STEM.obj`, `noisy/STEM_normal_s0.1.obj`, …).
    #[arg(long, num_args = 1..)]
    pub from: Vec<PathBuf>,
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

/// The clean meshes of the set, each with its name: the files given (read, and their names
/// checked, before anything is written), or every generated shape at every size.
fn clean_meshes(args: &Args) -> Result<Vec<(String, Mesh)>> {
    if !args.from.is_empty() {
        let mut out: Vec<(String, Mesh)> = Vec::with_capacity(args.from.len());
        for path in &args.from {
            let name = mesh_name(path)?;
            if out.iter().any(|(n, _)| *n == name) {
                return Err(Error::param(
                    "from",
                    format!("two meshes are named {name:?} (by their file stems): rename one"),
                ));
            }
            out.push((name, read_mesh(path)?));
        }
        return Ok(out);
    }
    if args.n.is_empty() || args.n.contains(&0) {
        return Err(Error::param(
            "n",
            "give sizes of at least 1, e.g. --n 3,6,12",
        ));
    }
    let mut out = Vec::new();
    for shape in generate_set_shapes() {
        let name = shape
            .to_possible_value()
            .map_or_else(|| format!("{shape:?}"), |v| v.get_name().to_string());
        for &n in &args.n {
            out.push((
                format!("{name}_{n}"),
                shape_mesh(shape, n, BUMP_HEIGHT, BUMPS, TUBE)?,
            ));
        }
    }
    Ok(out)
}

/// A mesh's name in the set: its file stem, of letters, digits, `-` and `_` only (it becomes
/// part of every file name and id of the set).
fn mesh_name(path: &Path) -> Result<String> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let ok = !stem.is_empty()
        && stem
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(stem.to_string())
    } else {
        Err(Error::invalid_mesh(
            path.display().to_string(),
            "its file name must be letters, digits, '-' and '_' before the extension (it names the set's files)",
        ))
    }
}

pub fn run(args: Args) -> Result<()> {
    let meshes = clean_meshes(&args)?;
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
    for (mesh, clean) in &meshes {
        let clean_rel = format!("clean/{mesh}.obj");
        write_mesh(&args.out.join(&clean_rel), clean, &write)?;
        for (sigma, mode, fraction) in NOISES {
            let (mode_name, id) = noise_id(mesh, sigma, mode, fraction);
            let noise = NoiseOptions {
                sigma,
                mode,
                fraction: fraction.unwrap_or(1.0),
                seed: args.seed,
            };
            let noisy = add_noise(clean, &noise)?;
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
    let json = serde_json::to_string_pretty(&entries)
        .map_err(|e| Error::io(&manifest, std::io::Error::other(e)))?;
    // The manifest last, atomically: a folder without one was not finished.
    write_text(&manifest, &json, args.force)?;
    let made_of = if args.from.is_empty() {
        format!("{} shapes at --n {:?}", generate_set_shapes().len(), args.n)
    } else {
        format!("{} meshes given", meshes.len())
    };
    println!(
        "{}: {} noisy inputs of {made_of} (seed {}); score them with `tvdenoise eval --data {} --no-images`",
        args.out.display(),
        entries.len(),
        args.seed,
        args.out.display()
    );
    Ok(())
}

/// The shapes of the set: every shape of `generate` but the UV sphere, which came after the
/// set's figures were measured (README); `--from` takes it.
fn generate_set_shapes() -> Vec<Shape> {
    Shape::value_variants()
        .iter()
        .copied()
        .filter(|&s| s != Shape::UvSphere)
        .collect()
}
