//! Atomic file writing and the Ctrl-C cleanup of partial outputs.
//!
//! A result file is never seen half-written: the data go to a temporary file in the target's
//! directory (same file system, so the final rename is atomic), which is flushed and fsynced
//! and only then renamed onto the target. Any error removes the temporary file. A global
//! registry lists the temporary files in progress so that an interrupt handler can delete
//! them before the process exits.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, Once};

use crate::error::{Error, Result};

/// Temporary files being written. Creation happens with the lock held, so a file on disk is
/// always registered, and the interrupt handler keeps the lock while it exits, so no new
/// temporary file can appear after it cleaned up.
static TEMP_FILES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Makes temporary names unique within the process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

static INSTALL: Once = Once::new();
static INSTALLED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn registry() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic while holding the lock leaves a usable list; keep going.
    TEMP_FILES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Installs a Ctrl-C (SIGINT) handler that deletes every temporary output file in progress
/// and exits with status 130, so an interrupted run leaves neither a partial result nor a
/// stray temporary file. Calling it again is harmless.
///
/// Returns `false` if the handler could not be installed (another Ctrl-C handler was set by
/// other code through the `ctrlc` crate); such a handler should call
/// [`cleanup_temp_files`] itself.
pub fn install_interrupt_cleanup() -> bool {
    INSTALL.call_once(|| {
        let ok = ctrlc::set_handler(|| {
            let mut files = registry();
            let n = remove_all(&mut files);
            if n > 0 {
                eprintln!(
                    "tvdenoise: interrupted; removed {n} partial output file{}",
                    if n == 1 { "" } else { "s" }
                );
            } else {
                eprintln!("tvdenoise: interrupted");
            }
            // The lock is still held: no writer can create a new temporary file now.
            std::process::exit(130);
        })
        .is_ok();
        INSTALLED.store(ok, Ordering::SeqCst);
    });
    INSTALLED.load(Ordering::SeqCst)
}

/// Deletes every temporary output file in progress and returns how many were removed. For a
/// program with its own interrupt handling; [`install_interrupt_cleanup`] does this itself.
/// Writes in progress then fail with an I/O error.
pub fn cleanup_temp_files() -> usize {
    remove_all(&mut registry())
}

fn remove_all(files: &mut Vec<PathBuf>) -> usize {
    let mut n = 0;
    for p in files.drain(..) {
        if std::fs::remove_file(&p).is_ok() {
            n += 1;
        }
    }
    n
}

/// Removes the temporary file (and its registry entry) unless the write was committed; runs
/// on every early return and on unwinding.
struct TempGuard {
    path: PathBuf,
    committed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        let mut files = registry();
        if !self.committed {
            let _ = std::fs::remove_file(&self.path);
        }
        files.retain(|p| p != &self.path);
    }
}

/// Creates and registers a new temporary file next to `target`: `.NAME.tvdenoise-PID-N.tmp`.
fn create_temp(dir: &Path, name: &str) -> std::io::Result<(File, TempGuard)> {
    let mut files = registry();
    let mut last = None;
    for _ in 0..100 {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path = dir.join(format!(".{name}.tvdenoise-{}-{n}.tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(f) => {
                files.push(path.clone());
                return Ok((
                    f,
                    TempGuard {
                        path,
                        committed: false,
                    },
                ));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary file name")))
}

/// Checks that a file can be created in `dir` by creating and removing a probe file.
pub(super) fn probe_writable(dir: &Path) -> std::io::Result<()> {
    let (file, guard) = create_temp(dir, "probe")?;
    drop(file);
    drop(guard);
    Ok(())
}

fn io_err(path: &Path, what: String, e: &std::io::Error) -> Error {
    Error::io(path, std::io::Error::new(e.kind(), format!("{what}: {e}")))
}

/// Writes `path` atomically with `fill`, which gets a buffered writer. Without `force` an
/// existing `path` is refused and left untouched (also when it appears during the write:
/// the final step is a hard link, which does not replace an existing file).
pub(super) fn write_atomically(
    path: &Path,
    force: bool,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let refuse = |message: &str| Error::OutputRefused {
        path: path.to_path_buf(),
        message: message.into(),
    };
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return Err(refuse("does not name a file"));
    };
    let dir = super::parent_dir(path);
    let existing = std::fs::metadata(path).ok();
    if let Some(m) = &existing {
        if m.is_dir() {
            return Err(refuse("is a directory"));
        }
        if !force {
            return Err(refuse("exists; pass --force to overwrite"));
        }
    }

    let (file, mut guard) = create_temp(&dir, &name).map_err(|e| {
        io_err(
            path,
            format!("cannot create a temporary file in '{}'", dir.display()),
            &e,
        )
    })?;
    let write_err = |e: std::io::Error| {
        io_err(
            path,
            format!("writing '{}' failed", guard.path.display()),
            &e,
        )
    };
    let mut w = BufWriter::with_capacity(1 << 20, file);
    fill(&mut w).map_err(write_err)?;
    let file = w.into_inner().map_err(|e| write_err(e.into_error()))?;
    file.sync_all().map_err(write_err)?;
    if let Some(m) = &existing {
        // Keep the replaced file's permissions.
        let _ = std::fs::set_permissions(&guard.path, m.permissions());
    }
    drop(file);

    if force {
        std::fs::rename(&guard.path, path)
            .map_err(|e| io_err(path, "cannot move the finished file into place".into(), &e))?;
    } else {
        match std::fs::hard_link(&guard.path, path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                return Err(refuse("exists; pass --force to overwrite"));
            }
            // No hard links on this file system: check and rename (a small race window).
            Err(_) => {
                if path.exists() {
                    return Err(refuse("exists; pass --force to overwrite"));
                }
                std::fs::rename(&guard.path, path).map_err(|e| {
                    io_err(path, "cannot move the finished file into place".into(), &e)
                })?;
            }
        }
    }
    // The data are at `path` now; the guard removes the temporary name if it still exists
    // (the hard-link case), which must not count as a failure.
    let _ = std::fs::remove_file(&guard.path);
    guard.committed = true;
    drop(guard);
    // Make the rename durable; not all platforms can sync a directory.
    if let Ok(d) = File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}
