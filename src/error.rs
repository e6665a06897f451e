//! The crate's one error type.
//!
//! Every fallible public function returns [`Result`]. Messages are written for a person at a
//! terminal: they name the file, the line or element where known, and the problem, so that the
//! command line can print `error: {err}` and exit non-zero.

use std::fmt;
use std::path::{Path, PathBuf};

/// Everything that can go wrong in tvdenoise.
#[derive(Debug)]
pub enum Error {
    /// Reading or writing a file failed at the operating-system level.
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A mesh file is malformed. `location` is e.g. "line 12" or "face 7" when known.
    Parse {
        path: PathBuf,
        location: Option<String>,
        message: String,
    },
    /// The file's extension names no supported format.
    UnsupportedFormat { path: PathBuf, message: String },
    /// The mesh parsed but cannot be denoised (no faces, only degenerate faces, ...).
    InvalidMesh { context: String, message: String },
    /// Two meshes that must match (e.g. denoised and clean for metrics) do not.
    Mismatch { message: String },
    /// A parameter is out of its domain (alpha <= 0, non-finite, zero iterations, ...).
    InvalidParameter { name: String, message: String },
    /// Output refused before any work: would clobber an existing file or the input.
    OutputRefused { path: PathBuf, message: String },
    /// No GPU adapter, or the GPU failed (device lost, out of memory, limit exceeded).
    Gpu { message: String },
    /// A linear solver failed (matrix not positive definite, no convergence).
    Solver { message: String },
    /// A resource limit was hit (memory, buffer size).
    Resource { message: String },
}

/// Shorthand used across the crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// A parse error in `path`, optionally at `location` ("line 3", "vertex 10").
    pub fn parse(
        path: impl AsRef<Path>,
        location: Option<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Parse {
            path: path.as_ref().to_path_buf(),
            location,
            message: message.into(),
        }
    }

    /// A parameter error.
    pub fn param(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            message: message.into(),
        }
    }

    /// A mesh that cannot be processed; `context` is usually the file name.
    pub fn invalid_mesh(context: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidMesh {
            context: context.into(),
            message: message.into(),
        }
    }

    /// A GPU error.
    pub fn gpu(message: impl Into<String>) -> Self {
        Error::Gpu {
            message: message.into(),
        }
    }

    /// A solver error.
    pub fn solver(message: impl Into<String>) -> Self {
        Error::Solver {
            message: message.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io { path, source } => write!(f, "{}: {}", path.display(), source),
            Error::Parse {
                path,
                location: Some(loc),
                message,
            } => write!(f, "{}: {}: {}", path.display(), loc, message),
            Error::Parse {
                path,
                location: None,
                message,
            } => write!(f, "{}: {}", path.display(), message),
            Error::UnsupportedFormat { path, message } => {
                write!(f, "{}: {}", path.display(), message)
            }
            Error::InvalidMesh { context, message } => write!(f, "{context}: {message}"),
            Error::Mismatch { message } => write!(f, "{message}"),
            Error::InvalidParameter { name, message } => write!(f, "invalid {name}: {message}"),
            Error::OutputRefused { path, message } => {
                write!(f, "{}: {}", path.display(), message)
            }
            Error::Gpu { message } => write!(f, "GPU: {message}"),
            Error::Solver { message } => write!(f, "solver: {message}"),
            Error::Resource { message } => write!(f, "resources: {message}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
