//! The third-party test meshes beside the checkout (`../shared/data`), for tests and
//! benchmarks. They are never copied into the project; a fresh clone has no such folder, so
//! callers skip loudly, and under `CI=true` (where the folder must exist) they fail.
//! Also the generated inputs that more than one test folder runs.

use crate::mesh::Mesh;
use crate::noise::{add_noise, NoiseMode, NoiseOptions};
use std::path::{Path, PathBuf};

/// `../shared/data` relative to the crate root.
pub fn shared_data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data")
}

/// `../shared/data/REL` if it exists. Otherwise prints `SKIPPED {test}: ...` and returns
/// `None`, or panics when the environment variable `CI` is `true`.
pub fn shared_data(test: &str, rel: &str) -> Option<PathBuf> {
    let p = shared_data_dir().join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{test}: {} is missing and CI=true", p.display());
    }
    eprintln!("SKIPPED {test}: {} not found", p.display());
    None
}

/// A 360-vertex torus (`generate torus --n 12`) and its copy with 5% of the vertices moved
/// by 0.5 mean edges (impulsive, seed 3). Filtered at α 10 and r 0.05, its ALM's change falls
/// to 5.7·10⁻⁵ at iteration 17 and grows to over 1 by the cap K = 70: the filtered normals
/// are 7.6° from the clean ones at iteration 17 and 61° at the cap; denoised (`denoise
/// --alpha 10 --r 0.05 --passes 1 --no-holdout`), 0.59° against 5.77°, input 3.67°
/// ([`crate::filter::FilterParams::drift_factor`]).
pub fn drifting_torus() -> (Mesh, Mesh) {
    let clean = crate::generate::torus(30, 12, 0.4);
    let opts = NoiseOptions {
        sigma: 0.5,
        mode: NoiseMode::Impulsive,
        fraction: 0.05,
        seed: 3,
    };
    let noisy = add_noise(&clean, &opts).expect("valid noise options");
    (clean, noisy)
}
