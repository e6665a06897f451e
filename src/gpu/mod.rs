//! The GPU path: the ALM iteration and a PCG solver in WGSL compute shaders (see `shaders/`).
pub mod context;

pub use context::GpuContext;

use crate::denoise::Problem;
use crate::error::{Error, Result};
use crate::filter::{FilterParams, FilterReport};
use crate::operators::V3;

/// What a GPU run returns: filtered normals and updated positions (normalised frame).
pub struct GpuRun {
    pub normals: Vec<V3>,
    pub positions: Vec<V3>,
    pub filter: FilterReport,
    pub vertex_seconds: f64,
}

/// Runs Algorithm 1 and the vertex update on the GPU.
pub fn run_problem(
    _ctx: &GpuContext,
    _problem: &Problem,
    _params: &FilterParams,
    _vertex_iterations: usize,
    _progress: &mut dyn FnMut(usize),
) -> Result<GpuRun> {
    Err(Error::gpu("the GPU backend is not available in this build yet"))
}
