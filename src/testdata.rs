//! The third-party test meshes beside the checkout (`../shared/data`), for tests and
//! benchmarks. They are never copied into the project; a fresh clone has no such folder, so
//! callers skip loudly, and under `CI=true` (where the folder must exist) they fail.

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
