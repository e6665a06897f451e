//! The GPU path: Algorithm 1 (the ALM iteration with a Jacobi-PCG N-subproblem solver) and
//! the Sun et al. vertex update in f32 WGSL compute kernels (`shaders/`), through wgpu.
//!
//! * [`kernels`]: THE binding table — every kernel, its file, entry point, grid, bindings.
//! * [`layout`]: the `#[repr(C)]` twins of the structs in `shaders/common.wgsl`.
//! * [`filter`]: [`GpuFilter`], buffers and pipelines made once per mesh, and the loop.
//! * [`context`]: getting a device.
//!
//! The kernels mirror the CPU reference function by function (`operators::jump`,
//! `filter::{weights, shrink, update_multiplier, rhs, normalize}`,
//! `solver::{SystemMatrix::mul, CgSolver}`, `operators::dist2_v`, `vertex_update::step`);
//! `tests/gpu_kernels.rs` compares each with its twin and `tvdenoise parity` does the same
//! stage by stage on any input.
pub mod context;
pub mod filter;
pub mod kernels;
pub mod layout;

pub use context::GpuContext;
pub use filter::{EdgeField, FaceField, GpuFilter, GpuOptions, GpuStats, Stage};

use crate::denoise::Problem;
use crate::error::Result;
use crate::filter::{FilterParams, FilterReport};
use crate::operators::V3;
use std::time::Instant;

/// What a GPU run returns: filtered normals and updated positions (normalised frame).
pub struct GpuRun {
    pub normals: Vec<V3>,
    pub positions: Vec<V3>,
    pub filter: FilterReport,
    pub vertex_seconds: f64,
    /// Dispatches, readbacks and CG iterations of the run.
    pub stats: GpuStats,
}

/// Filters `problem`'s input normals on the GPU (Algorithm 1, as [`GpuFilter::run`]) with the
/// fidelity term of eq. (8) weighed face by face, `α Σ_τ c_τ s_τ ‖N_τ − N_in,τ‖²` for
/// `weights[τ] = c_τ` (so eq. (14) is solved with `α C S + r Dᵀ L D`): the GPU twin of
/// [`crate::filter::NormalFilter::with_fidelity_weights`] followed by its `run`, with the
/// default [`GpuOptions`]. `progress(k)` is called after each ALM iteration. Returns the
/// filtered normals (normalised frame), the report and the GPU counters; bad `weights` (not
/// `n_faces` finite numbers > 0) are an [`crate::Error::InvalidParameter`], as on the CPU.
pub fn filter_weighted(
    ctx: &GpuContext,
    problem: &Problem,
    params: &FilterParams,
    weights: &[f64],
    progress: &mut dyn FnMut(usize),
) -> Result<(Vec<V3>, FilterReport, GpuStats)> {
    let filter = GpuFilter::with_fidelity_weights(
        ctx,
        problem,
        params,
        GpuOptions::default(),
        Some(weights),
    )?;
    let (normals, report) = filter.run(&mut *progress)?;
    Ok((normals, report, filter.stats()))
}

/// Runs Algorithm 1 and `vertex_iterations` vertex-update steps on the GPU (weighted where
/// `trust_faces`, [`crate::vertex_update::trust_floors`]): the GPU backend of
/// [`crate::denoise::run`].
pub fn run_problem(
    ctx: &GpuContext,
    problem: &Problem,
    params: &FilterParams,
    vertex_iterations: usize,
    trust_faces: bool,
    progress: &mut dyn FnMut(usize),
) -> Result<GpuRun> {
    let filter = GpuFilter::new(ctx, problem, params)?;
    let (normals, report) = filter.run(&mut *progress)?;
    let t = Instant::now();
    // The face floors from the filtered normals, as the CPU path reads them.
    let floors = crate::denoise::vertex_trust(problem, &normals, trust_faces);
    let positions = filter.update_vertices(None, floors.as_deref(), vertex_iterations)?;
    let vertex_seconds = t.elapsed().as_secs_f64();
    Ok(GpuRun {
        normals,
        positions,
        filter: report,
        vertex_seconds,
        stats: filter.stats(),
    })
}
