//! [`GpuFilter`]: Algorithm 1 and the vertex update on one mesh, in f32 WGSL compute kernels.
//!
//! Everything per mesh is made once in [`GpuFilter::new`] (or
//! [`GpuFilter::with_fidelity_weights`]): the buffers (mesh data, the CSR of
//! `A = α C S + r Dᵀ L D`, `C` the per-face fidelity factors of eq. (8) or the identity, the
//! ALM and CG state), one pipeline per row of the binding table
//! ([`super::kernels::KERNELS`]) and one bind group per [`Stage`]. The iteration then only
//! records dispatches; all map/poll/readback goes through one function,
//! `GpuFilter::execute`.
//!
//! # What is read back inside the loop
//! Only the [`Steer`] buffer (240 bytes): the CG step lengths α_c, β_c and the per-channel
//! stopping test are computed on the GPU (`cg_step.wgsl`, `cg_beta.wgsl`), so the host reads
//! it only to learn whether the solve has stopped (`go`) and, once per ALM iteration, the
//! change `‖N^k − N^{k−1}‖²_V`. CG iterations are recorded in batches: the first batch of a
//! solve is as long as the previous solve was (warm starts make them similar), later ones
//! [`GpuOptions::cg_check_every`] long; iterations recorded past convergence are no-ops.
//! The tail of ALM iteration k (normalise, jumps, weights, shrink, multiplier, change) is
//! submitted together with the start of iteration k + 1, whose first step copies N into
//! N_prev: if iteration k turns out to have converged, N^k is in N_prev. So a typical ALM
//! iteration costs one readback.
//!
//! # Limits
//! A buffer larger than the device's `max_storage_buffer_binding_size` is bound as several
//! windows of `chunk_bytes` (the largest power of two within that limit, a multiple of
//! `min_storage_buffer_offset_alignment`): the kernel's binding is split into that many
//! bindings (`x_0`, `x_1`, … in the WGSL that [`super::kernels::compose`] generates from the
//! binding table) and the kernel reaches it through `x_at(i)` / `x_put(i, v)`, which pick the
//! window from the index. Only the addressing changes, so split and unsplit runs compute the
//! same values. Buffers themselves are whole (copies, clears, uploads and read-backs do not
//! see the split). Dispatches larger than `max_compute_workgroups_per_dimension` spill into
//! a 2D grid (the kernels compute their element index from `workgroup_id` and
//! `num_workgroups`). What still does not fit — a buffer over `max_buffer_size`, a kernel
//! whose split bindings exceed `max_storage_buffers_per_shader_stage`, a grid over the 2D
//! limit — is refused with an [`Error::Gpu`] naming the buffer and the limit, before
//! anything is dispatched, instead of a device-lost crash.

use super::context::GpuContext;
use super::kernels::{slots, spec, Access, Grid, Kernel, KernelSpec, Ty, KERNELS};
use super::layout::{Params, Reduce, Steer, SLOT_BB, SLOT_CHANGE, SLOT_PQ, SLOT_RZ, WG};
use crate::denoise::Problem;
use crate::error::{Error, Result};
use crate::filter::{FilterParams, FilterReport};
use crate::operators::V3;
use crate::solver::{SolveStats, SystemMatrix};
use std::cell::Cell;
use std::collections::HashMap;
use std::time::Instant;
use wgpu::util::DeviceExt;

/// Knobs of the GPU path that are not parameters of the method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpuOptions {
    /// Overrides (lowers) the device's workgroups-per-dimension limit, so that tests can
    /// exercise the 2D dispatch path on small meshes.
    pub max_workgroups_per_dim: Option<u32>,
    /// Overrides (lowers) the device's storage-binding size limit in bytes, so that tests can
    /// exercise the split bindings on small meshes.
    pub max_storage_binding_size: Option<u64>,
    /// Overrides (lowers) the device's buffer size limit in bytes, so that tests can exercise
    /// the refusal of meshes that do not fit even with split bindings.
    pub max_buffer_size: Option<u64>,
    /// Overrides (lowers) the device's storage buffers per shader stage, so that tests can
    /// exercise the refusal of kernels with too many split bindings.
    pub max_storage_buffers_per_stage: Option<u32>,
    /// CG iterations recorded per submission after a solve's first batch: the host reads
    /// the stopping flag every this many iterations.
    pub cg_check_every: usize,
    /// Length of the very first CG batch (later solves use the previous solve's count).
    pub cg_first_batch: usize,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            max_workgroups_per_dim: None,
            max_storage_binding_size: None,
            max_buffer_size: None,
            max_storage_buffers_per_stage: None,
            cg_check_every: 4,
            cg_first_batch: 8,
        }
    }
}

/// Face fields (one `vec4<f32>` per face on the GPU, xyz used).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FaceField {
    /// The current normals N (also the CG unknown x).
    Normals,
    /// The noisy input normals N_in.
    NormalsIn,
    /// N of the previous ALM iteration (for the stopping test).
    NormalsPrev,
    /// The N-subproblem right-hand side b.
    Rhs,
    /// CG residual r.
    CgR,
    /// CG preconditioned residual z.
    CgZ,
    /// CG direction p.
    CgP,
    /// CG product q = A p (or A x).
    CgQ,
    /// Face centroids of the vertex update.
    Centroids,
}

/// Jump-edge fields (one `vec4<f32>` per row of `D`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EdgeField {
    /// The jumps `[N]_e`.
    Jumps,
    /// The multiplier λ.
    Lambda,
    /// The auxiliary variable p of eq. (15).
    P,
}

/// A kernel with its bound buffers: what one dispatch runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// `jumps ← D N`.
    Jumps,
    /// `weights ← exp(−‖jumps‖⁴)`.
    Weights,
    /// `P ← shrink(jumps, λ, weights)`.
    Shrink,
    /// `λ ← λ + r (P − jumps)`.
    Multiplier,
    /// `b ← α C S N_in + Dᵀ L (λ + r P)` (`C = I` without fidelity factors).
    Rhs,
    /// Normalise N.
    Normalize,
    /// `q ← A N`.
    SpmvNormals,
    /// `q ← A p` (CG direction).
    SpmvDirection,
    /// `z ← M⁻¹ r`.
    Jacobi,
    /// `r ← b − q`.
    CgResidual,
    /// Partial sums of b·b.
    PartialBb,
    /// Partial sums of p·q.
    PartialPq,
    /// Partial sums of r·z and r·r.
    PartialRzRr,
    /// Final sums into `Steer.sums[SLOT_BB]`.
    FinalBb,
    /// Final sums into `Steer.sums[SLOT_PQ]`.
    FinalPq,
    /// Final sums into `Steer.sums[SLOT_RZ]`, `[SLOT_RR]`.
    FinalRzRr,
    /// Start a solve.
    CgStart,
    /// Per-channel step lengths.
    CgStep,
    /// `x += α p; r −= α q`.
    CgUpdate,
    /// Per-channel β, iteration count and stopping test.
    CgBeta,
    /// `p ← z + β p`.
    CgDirection,
    /// Partial sums of `s ‖N − N_prev‖²`.
    ChangePartial,
    /// Final sum into `Steer.sums[SLOT_CHANGE]`.
    FinalChange,
    /// Centroids at positions buffer `i` (0 or 1).
    Centroids(u8),
    /// Vertex update reading positions buffer `i`, writing `1 − i`.
    VertexUpdate(u8),
}

/// Counters of GPU work, for the report.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct GpuStats {
    /// ALM iterations run.
    pub alm_iterations: usize,
    /// Kernel dispatches during the ALM loop.
    pub alm_dispatches: u64,
    /// Readbacks (map + wait) during the ALM loop.
    pub alm_readbacks: u64,
    /// Queue submissions during the ALM loop.
    pub alm_submits: u64,
    /// CG iterations that did work, over all solves.
    pub cg_iterations: usize,
    /// CG iterations recorded (including the no-ops past convergence in a batch).
    pub cg_recorded: usize,
    /// Dispatches and readbacks of the vertex update.
    pub vertex_dispatches: u64,
    pub vertex_readbacks: u64,
}

impl GpuStats {
    /// Adds the counts of another run (a later pass) to these.
    pub fn add(&mut self, o: &GpuStats) {
        self.alm_iterations += o.alm_iterations;
        self.alm_dispatches += o.alm_dispatches;
        self.alm_readbacks += o.alm_readbacks;
        self.alm_submits += o.alm_submits;
        self.cg_iterations += o.cg_iterations;
        self.cg_recorded += o.cg_recorded;
        self.vertex_dispatches += o.vertex_dispatches;
        self.vertex_readbacks += o.vertex_readbacks;
    }
    /// Dispatches per ALM iteration.
    pub fn dispatches_per_iteration(&self) -> f64 {
        self.alm_dispatches as f64 / self.alm_iterations.max(1) as f64
    }
    /// Readbacks per ALM iteration.
    pub fn readbacks_per_iteration(&self) -> f64 {
        self.alm_readbacks as f64 / self.alm_iterations.max(1) as f64
    }
}

/// One recorded command.
#[derive(Clone, Copy)]
enum Op<'b> {
    Dispatch(Stage),
    Copy(&'b wgpu::Buffer, &'b wgpu::Buffer),
    Clear(&'b wgpu::Buffer),
}

/// The dispatch grid of one element count: `x · y` workgroups of `WG`.
#[derive(Debug, Clone, Copy)]
struct Dims {
    x: u32,
    y: u32,
}

/// The buffers of one mesh.
struct Buffers {
    params: wgpu::Buffer,
    reduce_bb: wgpu::Buffer,
    reduce_pq: wgpu::Buffer,
    reduce_rzrr: wgpu::Buffer,
    reduce_change: wgpu::Buffer,
    steer: wgpu::Buffer,
    partials: wgpu::Buffer,
    normals_in: wgpu::Buffer,
    /// The face areas s_τ, the weights of `‖·‖²_V` in the stop (`change_partial.wgsl`).
    areas: wgpu::Buffer,
    /// `c_τ s_τ` (f64 product rounded to f32), the factor of the fidelity term of eq. (8) in
    /// the right-hand side of eq. (14) (`rhs.wgsl`); `None` without fidelity factors, where
    /// the rhs binds `areas` instead, so that the unweighted run is unchanged bit for bit.
    fidelity_areas: Option<wgpu::Buffer>,
    jump_faces: wgpu::Buffer,
    jump_sign_len: wgpu::Buffer,
    face_jump_offsets: wgpu::Buffer,
    face_jumps: wgpu::Buffer,
    face_jump_coef: wgpu::Buffer,
    row_offsets: wgpu::Buffer,
    cols: wgpu::Buffer,
    vals: wgpu::Buffer,
    inv_diag: wgpu::Buffer,
    faces: wgpu::Buffer,
    vertex_face_offsets: wgpu::Buffer,
    vertex_faces: wgpu::Buffer,
    normals: wgpu::Buffer,
    normals_prev: wgpu::Buffer,
    /// The normals of the run's most settled iterate ([`crate::filter::Settled`]), copied
    /// from `normals_prev` where an iteration's change is the least so far.
    normals_settled: wgpu::Buffer,
    b: wgpu::Buffer,
    cg_r: wgpu::Buffer,
    cg_z: wgpu::Buffer,
    cg_p: wgpu::Buffer,
    cg_q: wgpu::Buffer,
    jumps: wgpu::Buffer,
    weights: wgpu::Buffer,
    lambda: wgpu::Buffer,
    p: wgpu::Buffer,
    centroids: wgpu::Buffer,
    /// Each face's floor of the vertex update's weight (1: trusted).
    face_floors: wgpu::Buffer,
    positions: [wgpu::Buffer; 2],
}

/// Algorithm 1 and the Sun et al. vertex update of one prepared mesh on the GPU.
///
/// Besides [`run`](Self::run) (the whole filter) it exposes the single steps — upload a
/// field, run a [`Stage`], read a field back — so that tests and `tvdenoise parity` can
/// compare each kernel with the CPU function it mirrors.
pub struct GpuFilter<'a> {
    ctx: &'a GpuContext,
    params: FilterParams,
    opts: GpuOptions,
    n_faces: usize,
    n_jumps: usize,
    n_vertices: usize,
    buffers: Buffers,
    split: Split,
    /// Binding windows per binding of each kernel (see [`Self::binding_chunks`]).
    chunks: Vec<Vec<u32>>,
    pipelines: Vec<wgpu::ComputePipeline>,
    stages: HashMap<Stage, (Kernel, wgpu::BindGroup, Dims)>,
    normals_in: Vec<V3>,
    positions_in: Vec<V3>,
    setup_seconds: f64,
    last_cg_iterations: Cell<usize>,
    dispatches: Cell<u64>,
    readbacks: Cell<u64>,
    submits: Cell<u64>,
    stats: Cell<GpuStats>,
}

const FIELD_USAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC);

fn vec4s(v: &[V3]) -> Vec<[f32; 4]> {
    v.iter()
        .map(|a| [a[0] as f32, a[1] as f32, a[2] as f32, 0.0])
        .collect()
}

fn bytes_to_v3(bytes: &[u8]) -> Vec<V3> {
    bytes
        .chunks_exact(16)
        .map(|c| {
            let v: [f32; 4] = bytemuck::pod_read_unaligned(c);
            [v[0] as f64, v[1] as f64, v[2] as f64]
        })
        .collect()
}

fn to_u32(n: usize, what: &str) -> Result<u32> {
    u32::try_from(n).map_err(|_| {
        Error::gpu(format!(
            "the mesh has {n} {what}, more than the GPU path's 32-bit indices can address"
        ))
    })
}

async fn pop_scope(scope: wgpu::ErrorScopeGuard) -> Option<wgpu::Error> {
    scope.pop().await
}

/// Pops an out-of-memory and a validation scope (pushed in that order) and turns what they
/// caught into an [`Error::Gpu`] naming `what`.
fn check_scopes(
    oom: wgpu::ErrorScopeGuard,
    validation: wgpu::ErrorScopeGuard,
    what: &str,
) -> Result<()> {
    let v = pollster::block_on(pop_scope(validation));
    let o = pollster::block_on(pop_scope(oom));
    match (o, v) {
        (Some(e), _) => Err(Error::gpu(format!("{what}: out of GPU memory: {e}"))),
        (None, Some(e)) => Err(Error::gpu(format!("{what}: {e}"))),
        (None, None) => Ok(()),
    }
}

/// Buffers are made through this, so that each is checked against the device limits first.
struct Maker<'c> {
    device: &'c wgpu::Device,
    limit: u64,
    limit_name: String,
}

/// How buffers larger than the storage-binding limit are split into binding windows.
#[derive(Debug, Clone)]
struct Split {
    /// The storage-binding limit (bytes) and its name for messages.
    binding_limit: u64,
    binding_limit_name: String,
    /// Bytes per window of a split buffer: the largest power of two ≤ `binding_limit`.
    chunk_bytes: u64,
    /// The device's `min_storage_buffer_offset_alignment`.
    align: u64,
    /// Storage buffers a kernel may bind, and the name of that limit.
    max_storage: u32,
    max_storage_name: String,
    /// The device's `max_bindings_per_bind_group`.
    max_bindings: u32,
}

impl Split {
    fn new(limits: &wgpu::Limits, opts: &GpuOptions) -> Self {
        let mut binding_limit = limits.max_storage_buffer_binding_size;
        let mut binding_limit_name = "max_storage_buffer_binding_size".to_string();
        if let Some(o) = opts.max_storage_binding_size {
            if o < binding_limit {
                binding_limit = o;
                binding_limit_name = "storage-binding limit (overridden)".into();
            }
        }
        let binding_limit = binding_limit.max(1);
        let mut max_storage = limits.max_storage_buffers_per_shader_stage;
        let mut max_storage_name = "max_storage_buffers_per_shader_stage".to_string();
        if let Some(o) = opts.max_storage_buffers_per_stage {
            if o < max_storage {
                max_storage = o;
                max_storage_name = "storage buffers per shader stage (overridden)".into();
            }
        }
        Split {
            binding_limit,
            binding_limit_name,
            chunk_bytes: 1u64 << (63 - binding_limit.leading_zeros()),
            align: u64::from(limits.min_storage_buffer_offset_alignment.max(1)),
            max_storage,
            max_storage_name,
            max_bindings: limits.max_bindings_per_bind_group,
        }
    }

    /// The number of binding windows of a `size`-byte array buffer (1 when it fits one
    /// binding), or an error naming `name` when it cannot be split.
    fn windows(&self, name: &str, size: u64) -> Result<u32> {
        if size <= self.binding_limit {
            return Ok(1);
        }
        if self.chunk_bytes < self.align.max(16) {
            return Err(Error::gpu(format!(
                "this mesh needs a {size}-byte '{name}' buffer, more than the device's {} of {} \
                 bytes, and that limit is too small to split the buffer into windows aligned to \
                 {} bytes (min_storage_buffer_offset_alignment); use the CPU backend \
                 (--backend cpu)",
                self.binding_limit_name,
                self.binding_limit,
                self.align.max(16)
            )));
        }
        u32::try_from(size.div_ceil(self.chunk_bytes))
            .map_err(|_| Error::gpu(format!("the '{name}' buffer has too many binding windows")))
    }

    /// The binding range of window `chunk` of `chunks` of `buf`.
    fn window<'b>(
        &self,
        buf: &'b wgpu::Buffer,
        chunk: u32,
        chunks: u32,
    ) -> wgpu::BindingResource<'b> {
        if chunks <= 1 {
            return buf.as_entire_binding();
        }
        let offset = u64::from(chunk) * self.chunk_bytes;
        let size = self.chunk_bytes.min(buf.size().saturating_sub(offset));
        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: buf,
            offset,
            size: wgpu::BufferSize::new(size),
        })
    }
}

impl Maker<'_> {
    fn check(&self, name: &str, size: u64) -> Result<()> {
        if size > self.limit {
            return Err(Error::gpu(format!(
                "this mesh needs a {size}-byte ({:.1} MiB) '{name}' buffer, more than the device's \
                 {} of {} bytes ({:.1} MiB); use the CPU backend (--backend cpu) or a device with \
                 larger limits",
                size as f64 / 1048576.0,
                self.limit_name,
                self.limit,
                self.limit as f64 / 1048576.0
            )));
        }
        Ok(())
    }

    /// A storage buffer holding `data` (padded to 16 bytes so that nothing binds empty).
    fn init<T: bytemuck::Pod>(&self, name: &str, data: &[T]) -> Result<wgpu::Buffer> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        self.check(name, bytes.len() as u64)?;
        if bytes.len() < 16 {
            let mut padded = [0u8; 16];
            padded[..bytes.len()].copy_from_slice(bytes);
            return Ok(self.init_bytes(name, &padded, FIELD_USAGE));
        }
        Ok(self.init_bytes(name, bytes, FIELD_USAGE))
    }

    fn init_bytes(&self, name: &str, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(name),
                contents: bytes,
                usage,
            })
    }

    /// A zeroed storage buffer of `size` bytes (at least 16).
    fn zeroed(&self, name: &str, size: u64) -> Result<wgpu::Buffer> {
        self.check(name, size)?;
        Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(name),
            size: size.max(16),
            usage: FIELD_USAGE,
            mapped_at_creation: false,
        }))
    }

    fn uniform<T: bytemuck::Pod>(&self, name: &str, value: &T) -> wgpu::Buffer {
        self.init_bytes(
            name,
            bytemuck::bytes_of(value),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )
    }
}

impl<'a> GpuFilter<'a> {
    /// Prepares the GPU filter for `problem` with the default [`GpuOptions`].
    pub fn new(ctx: &'a GpuContext, problem: &Problem, params: &FilterParams) -> Result<Self> {
        Self::with_options(ctx, problem, params, GpuOptions::default())
    }

    /// Assembles `A = α S + r Dᵀ L D` (as the CPU does, then rounded to f32), uploads the
    /// mesh and the initial state (N = N_in, λ = p = 0), and builds every pipeline and bind
    /// group. Buffers over the storage-binding limit are bound as several windows; meshes that
    /// do not fit even so (see the module docs, "Limits") are refused.
    pub fn with_options(
        ctx: &'a GpuContext,
        problem: &Problem,
        params: &FilterParams,
        opts: GpuOptions,
    ) -> Result<Self> {
        Self::with_fidelity_weights(ctx, problem, params, opts, None)
    }

    /// As [`GpuFilter::with_options`], with the fidelity term of eq. (8) weighed face by face
    /// (not in the paper): `α Σ_τ c_τ s_τ ‖N_τ − N_in,τ‖²` for `weights[τ] = c_τ`, the GPU
    /// twin of [`crate::filter::NormalFilter::with_fidelity_weights`]. The N-subproblem of
    /// eq. (14) becomes `(α C S + r Dᵀ L D) N = α C S N_in + Dᵀ L (λ + r p)`: the matrix is
    /// assembled by [`SystemMatrix::assemble_weighted`] as on the CPU, and the right-hand
    /// side kernel reads `c_τ s_τ` in place of `s_τ`. The stop still weighs the change
    /// `‖N^k − N^{k−1}‖²_V` by the face areas alone, as the CPU's does.
    ///
    /// `weights` are checked as on the CPU (`n_faces` finite numbers > 0, else
    /// [`Error::InvalidParameter`]) before anything is made on the device. `None` is
    /// [`GpuFilter::with_options`], bit for bit (no extra buffer is made).
    pub fn with_fidelity_weights(
        ctx: &'a GpuContext,
        problem: &Problem,
        params: &FilterParams,
        opts: GpuOptions,
        weights: Option<&[f64]>,
    ) -> Result<Self> {
        params.validate()?;
        crate::filter::validate_fidelity_weights(weights, problem.topology.n_faces)?;
        if opts.cg_check_every == 0 || opts.cg_first_batch == 0 {
            return Err(Error::param("cg-check-every", "must be at least 1"));
        }
        let t0 = Instant::now();
        let topo = &problem.topology;
        let geom = &problem.geometry;
        let limits = &ctx.limits;
        check_kernel_limits(limits)?;
        let n_faces = topo.n_faces;
        let n_jumps = topo.jump_edges.len();
        let n_vertices = topo.n_vertices;
        let max_dim = opts
            .max_workgroups_per_dim
            .unwrap_or(u32::MAX)
            .min(limits.max_compute_workgroups_per_dimension)
            .max(1);
        let dims = |n: usize, what: &str| -> Result<Dims> {
            let groups = n.div_ceil(WG as usize).max(1);
            let x = groups.min(max_dim as usize);
            let y = groups.div_ceil(x);
            if y > max_dim as usize {
                return Err(Error::gpu(format!(
                    "{n} {what} need {groups} workgroups, more than the device's 2D grid of \
                     {max_dim} × {max_dim}"
                )));
            }
            Ok(Dims {
                x: x as u32,
                y: y as u32,
            })
        };
        let face_dims = dims(n_faces, "faces")?;
        let jump_dims = dims(n_jumps, "jump edges")?;
        let vertex_dims = dims(n_vertices, "vertices")?;
        let face_groups = face_dims.x * face_dims.y;

        let split = Split::new(limits, &opts);
        let (limit, limit_name) = match opts.max_buffer_size {
            Some(o) if o < limits.max_buffer_size => (o, "buffer size limit (overridden)".into()),
            _ => (limits.max_buffer_size, "max_buffer_size".to_string()),
        };
        let device = &ctx.device;
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let made = (|| -> Result<Buffers> {
            let mk = Maker {
                device,
                limit,
                limit_name,
            };
            // Size checks of the big arrays first, before any allocation (buffers over the
            // binding limit are split into windows; only max_buffer_size is final).
            let face4 = n_faces as u64 * 16;
            let jump4 = n_jumps as u64 * 16;
            mk.check("face field (vec4<f32> per face)", face4)?;
            mk.check("jump-edge field (vec4<f32> per jump edge)", jump4)?;
            mk.check("positions", n_vertices as u64 * 16)?;
            let nnz = n_faces as u64 + 2 * n_jumps as u64;
            mk.check("matrix values/columns", nnz * 4)?;
            for (name, size) in [
                ("face field (vec4<f32> per face)", face4),
                ("jump-edge field (vec4<f32> per jump edge)", jump4),
                ("positions", n_vertices as u64 * 16),
                ("matrix values/columns", nnz * 4),
            ] {
                split.windows(name, size)?;
            }

            let a = SystemMatrix::assemble_weighted(topo, geom, params.alpha, params.r, weights);
            to_u32(a.csr.nnz(), "matrix entries")?;
            let row_offsets: Vec<u32> = a.csr.row_offsets().iter().map(|&o| o as u32).collect();
            let cols: Vec<u32> = a.csr.col_indices().iter().map(|&c| c as u32).collect();
            let vals: Vec<f32> = a.csr.values().iter().map(|&v| v as f32).collect();
            // Mirrors solver::CgSolver::new.
            let inv_diag: Vec<f32> = a
                .diagonal
                .iter()
                .map(|&d| if d > 0.0 { (1.0 / d) as f32 } else { 1.0 })
                .collect();
            drop(a);
            let jump_faces: Vec<[u32; 2]> = topo.jump_edges.iter().map(|e| e.faces).collect();
            let jump_sign_len: Vec<[f32; 2]> = topo
                .jump_edges
                .iter()
                .zip(&geom.jump_lengths)
                .map(|(e, &l)| [e.sign as f32, l as f32])
                .collect();
            // d_{e,τ} l_e per face→jump CSR entry.
            let face_jump_coef: Vec<f32> =
                crate::operators::face_jump_coefficients(topo, &geom.jump_lengths)
                    .into_iter()
                    .map(|c| c as f32)
                    .collect();
            let faces_flat: Vec<u32> = problem.faces.iter().flatten().copied().collect();
            let areas: Vec<f32> = geom.areas.iter().map(|&s| s as f32).collect();
            // c_τ s_τ, the product taken in f64 and rounded once to f32.
            let fidelity_areas: Option<Vec<f32>> = weights.map(|w| {
                geom.areas
                    .iter()
                    .zip(w)
                    .map(|(&s, &c)| (s * c) as f32)
                    .collect()
            });
            let normals_in = vec4s(&problem.normals_in);
            let positions = vec4s(&problem.positions);

            let p = Params {
                n_faces: to_u32(n_faces, "faces")?,
                n_jumps: to_u32(n_jumps, "jump edges")?,
                n_vertices: to_u32(n_vertices, "vertices")?,
                face_groups,
                alpha: params.alpha as f32,
                r: params.r as f32,
                cg_tol2: (params.cg_tolerance * params.cg_tolerance) as f32,
                cg_max_iterations: params.cg_max_iterations.min(u32::MAX as usize) as u32,
            };
            let reduce = |slot, pairs| Reduce {
                slot,
                pairs,
                ..Default::default()
            };
            let buffers = Buffers {
                params: mk.uniform("params", &p),
                reduce_bb: mk.uniform("reduce b·b", &reduce(SLOT_BB, 1)),
                reduce_pq: mk.uniform("reduce p·q", &reduce(SLOT_PQ, 1)),
                reduce_rzrr: mk.uniform("reduce r·z, r·r", &reduce(SLOT_RZ, 2)),
                reduce_change: mk.uniform("reduce change", &reduce(SLOT_CHANGE, 1)),
                steer: mk.init("steer", &[Steer::default()])?,
                partials: mk.zeroed("partial sums", 2 * face_groups as u64 * 16)?,
                normals_in: mk.init("normals_in", &normals_in)?,
                areas: mk.init("areas", &areas)?,
                fidelity_areas: fidelity_areas
                    .map(|f| mk.init("fidelity_areas", &f))
                    .transpose()?,
                jump_faces: mk.init("jump_faces", &jump_faces)?,
                jump_sign_len: mk.init("jump_sign_len", &jump_sign_len)?,
                face_jump_offsets: mk.init("face_jump_offsets", &topo.face_jump_offsets)?,
                face_jumps: mk.init("face_jumps", &topo.face_jumps)?,
                face_jump_coef: mk.init("face_jump_coef", &face_jump_coef)?,
                row_offsets: mk.init("matrix row offsets", &row_offsets)?,
                cols: mk.init("matrix columns", &cols)?,
                vals: mk.init("matrix values", &vals)?,
                inv_diag: mk.init("inverse diagonal", &inv_diag)?,
                faces: mk.init("faces", &faces_flat)?,
                vertex_face_offsets: mk.init("vertex_face_offsets", &topo.vertex_face_offsets)?,
                vertex_faces: mk.init("vertex_faces", &topo.vertex_faces)?,
                normals: mk.init("normals", &normals_in)?,
                normals_prev: mk.zeroed("normals_prev", face4)?,
                normals_settled: mk.zeroed("normals_settled", face4)?,
                b: mk.zeroed("rhs", face4)?,
                cg_r: mk.zeroed("cg r", face4)?,
                cg_z: mk.zeroed("cg z", face4)?,
                cg_p: mk.zeroed("cg p", face4)?,
                cg_q: mk.zeroed("cg q", face4)?,
                jumps: mk.zeroed("jumps", jump4)?,
                weights: mk.zeroed("weights", n_jumps as u64 * 4)?,
                lambda: mk.zeroed("lambda", jump4)?,
                p: mk.zeroed("p", jump4)?,
                centroids: mk.zeroed("centroids", face4)?,
                face_floors: mk.init("face floors", &vec![1.0f32; n_faces])?,
                positions: [
                    mk.init("positions 0", &positions)?,
                    mk.init("positions 1", &positions)?,
                ],
            };
            Ok(buffers)
        })();
        let scopes = check_scopes(oom, validation, "setting up the GPU filter");
        let buffers = made?;
        scopes?;

        let mut filter = GpuFilter {
            ctx,
            params: *params,
            opts,
            n_faces,
            n_jumps,
            n_vertices,
            buffers,
            split,
            chunks: Vec::new(),
            pipelines: Vec::new(),
            stages: HashMap::new(),
            normals_in: problem.normals_in.clone(),
            positions_in: problem.positions.clone(),
            setup_seconds: 0.0,
            last_cg_iterations: Cell::new(opts.cg_first_batch),
            dispatches: Cell::new(0),
            readbacks: Cell::new(0),
            submits: Cell::new(0),
            stats: Cell::new(GpuStats::default()),
        };
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let built = filter.build_stages(face_dims, jump_dims, vertex_dims);
        let scopes = check_scopes(
            oom,
            validation,
            "building the GPU pipelines and bind groups",
        );
        built?;
        scopes?;
        filter.setup_seconds = t0.elapsed().as_secs_f64();
        Ok(filter)
    }

    /// One pipeline per kernel (its array bindings split into as many windows as the bound
    /// buffers need) and one bind group per stage: which buffers each kernel reads and
    /// writes there. Refuses kernels whose split bindings exceed the per-stage limit.
    fn build_stages(&mut self, face: Dims, jump: Dims, vertex: Dims) -> Result<()> {
        let b = &self.buffers;
        let table: Vec<(Stage, Kernel, Vec<&wgpu::Buffer>)> = vec![
            (
                Stage::Jumps,
                Kernel::Jumps,
                vec![
                    &b.params,
                    &b.normals,
                    &b.jump_faces,
                    &b.jump_sign_len,
                    &b.jumps,
                ],
            ),
            (
                Stage::Weights,
                Kernel::Weights,
                vec![&b.params, &b.jumps, &b.weights],
            ),
            (
                Stage::Shrink,
                Kernel::Shrink,
                vec![&b.params, &b.jumps, &b.lambda, &b.weights, &b.p],
            ),
            (
                Stage::Multiplier,
                Kernel::Multiplier,
                vec![&b.params, &b.jumps, &b.p, &b.lambda],
            ),
            (
                Stage::Rhs,
                Kernel::Rhs,
                vec![
                    &b.params,
                    &b.normals_in,
                    b.fidelity_areas.as_ref().unwrap_or(&b.areas),
                    &b.face_jump_offsets,
                    &b.face_jumps,
                    &b.face_jump_coef,
                    &b.lambda,
                    &b.p,
                    &b.b,
                ],
            ),
            (
                Stage::Normalize,
                Kernel::Normalize,
                vec![&b.params, &b.normals],
            ),
            (
                Stage::SpmvNormals,
                Kernel::Spmv,
                vec![
                    &b.params,
                    &b.row_offsets,
                    &b.cols,
                    &b.vals,
                    &b.normals,
                    &b.cg_q,
                ],
            ),
            (
                Stage::SpmvDirection,
                Kernel::Spmv,
                vec![
                    &b.params,
                    &b.row_offsets,
                    &b.cols,
                    &b.vals,
                    &b.cg_p,
                    &b.cg_q,
                ],
            ),
            (
                Stage::Jacobi,
                Kernel::Jacobi,
                vec![&b.params, &b.inv_diag, &b.cg_r, &b.cg_z],
            ),
            (
                Stage::CgResidual,
                Kernel::CgResidual,
                vec![&b.params, &b.b, &b.cg_q, &b.cg_r],
            ),
            (
                Stage::PartialBb,
                Kernel::ReducePartial,
                vec![&b.params, &b.reduce_bb, &b.b, &b.b, &b.b, &b.b, &b.partials],
            ),
            (
                Stage::PartialPq,
                Kernel::ReducePartial,
                vec![
                    &b.params,
                    &b.reduce_pq,
                    &b.cg_p,
                    &b.cg_q,
                    &b.cg_p,
                    &b.cg_q,
                    &b.partials,
                ],
            ),
            (
                Stage::PartialRzRr,
                Kernel::ReducePartial,
                vec![
                    &b.params,
                    &b.reduce_rzrr,
                    &b.cg_r,
                    &b.cg_z,
                    &b.cg_r,
                    &b.cg_r,
                    &b.partials,
                ],
            ),
            (
                Stage::FinalBb,
                Kernel::ReduceFinal,
                vec![&b.params, &b.reduce_bb, &b.partials, &b.steer],
            ),
            (
                Stage::FinalPq,
                Kernel::ReduceFinal,
                vec![&b.params, &b.reduce_pq, &b.partials, &b.steer],
            ),
            (
                Stage::FinalRzRr,
                Kernel::ReduceFinal,
                vec![&b.params, &b.reduce_rzrr, &b.partials, &b.steer],
            ),
            (
                Stage::FinalChange,
                Kernel::ReduceFinal,
                vec![&b.params, &b.reduce_change, &b.partials, &b.steer],
            ),
            (Stage::CgStart, Kernel::CgStart, vec![&b.params, &b.steer]),
            (Stage::CgStep, Kernel::CgStep, vec![&b.params, &b.steer]),
            (
                Stage::CgUpdate,
                Kernel::CgUpdate,
                vec![&b.params, &b.steer, &b.cg_p, &b.cg_q, &b.normals, &b.cg_r],
            ),
            (Stage::CgBeta, Kernel::CgBeta, vec![&b.params, &b.steer]),
            (
                Stage::CgDirection,
                Kernel::CgDirection,
                vec![&b.params, &b.steer, &b.cg_z, &b.cg_p],
            ),
            (
                Stage::ChangePartial,
                Kernel::ChangePartial,
                vec![
                    &b.params,
                    &b.areas,
                    &b.normals,
                    &b.normals_prev,
                    &b.partials,
                ],
            ),
            (
                Stage::Centroids(0),
                Kernel::Centroids,
                vec![
                    &b.params,
                    &b.faces,
                    &b.positions[0],
                    &b.normals,
                    &b.face_floors,
                    &b.centroids,
                ],
            ),
            (
                Stage::Centroids(1),
                Kernel::Centroids,
                vec![
                    &b.params,
                    &b.faces,
                    &b.positions[1],
                    &b.normals,
                    &b.face_floors,
                    &b.centroids,
                ],
            ),
            (
                Stage::VertexUpdate(0),
                Kernel::VertexUpdate,
                vec![
                    &b.params,
                    &b.vertex_face_offsets,
                    &b.vertex_faces,
                    &b.normals,
                    &b.centroids,
                    &b.positions[0],
                    &b.positions[1],
                ],
            ),
            (
                Stage::VertexUpdate(1),
                Kernel::VertexUpdate,
                vec![
                    &b.params,
                    &b.vertex_face_offsets,
                    &b.vertex_faces,
                    &b.normals,
                    &b.centroids,
                    &b.positions[1],
                    &b.positions[0],
                ],
            ),
        ];
        // Windows per binding of every kernel, from the buffers its stages bind.
        let split = &self.split;
        let mut chunks: Vec<Option<Vec<u32>>> = vec![None; KERNELS.len()];
        for (_, kernel, bufs) in &table {
            let k = spec(*kernel);
            if bufs.len() != k.bindings.len() {
                return Err(Error::gpu(format!(
                    "internal: a stage of '{}' binds {} buffers, the table has {}",
                    k.name,
                    bufs.len(),
                    k.bindings.len()
                )));
            }
            let mut w = Vec::with_capacity(bufs.len());
            for (b, buf) in k.bindings.iter().zip(bufs) {
                w.push(match b.ty {
                    Ty::Array(_) => split.windows(b.name, buf.size())?,
                    Ty::Struct(_) => 1,
                });
            }
            match &chunks[*kernel as usize] {
                Some(prev) if *prev != w => {
                    return Err(Error::gpu(format!(
                        "internal: the stages of '{}' bind buffers of different sizes",
                        k.name
                    )))
                }
                Some(_) => {}
                None => {
                    check_split_bindings(split, k, &w, bufs)?;
                    chunks[*kernel as usize] = Some(w);
                }
            }
        }
        let chunks: Vec<Vec<u32>> = chunks
            .into_iter()
            .zip(KERNELS)
            .map(|(c, k)| c.unwrap_or_else(|| vec![1; k.bindings.len()]))
            .collect();
        let device = &self.ctx.device;
        let pipelines: Vec<wgpu::ComputePipeline> = KERNELS
            .iter()
            .zip(&chunks)
            .map(|(k, c)| build_pipeline(device, k, c, split.chunk_bytes))
            .collect();
        let mut stages = HashMap::with_capacity(table.len());
        for (stage, kernel, bufs) in table {
            let k = spec(kernel);
            let pipeline = &pipelines[kernel as usize];
            let entries: Vec<wgpu::BindGroupEntry> = slots(k, &chunks[kernel as usize])
                .iter()
                .enumerate()
                .map(|(i, d)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: split.window(bufs[d.binding], d.chunk, d.chunks),
                })
                .collect();
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(k.name),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &entries,
            });
            let dims = match k.grid {
                Grid::Faces => face,
                Grid::Jumps => jump,
                Grid::Vertices => vertex,
                Grid::Single => Dims { x: 1, y: 1 },
            };
            stages.insert(stage, (kernel, group, dims));
        }
        self.stages = stages;
        self.pipelines = pipelines;
        self.chunks = chunks;
        Ok(())
    }

    /// Binding windows per binding of `kernel` (table order; 1 = unsplit), for tests and
    /// reports of the split-binding path.
    pub fn binding_chunks(&self, kernel: Kernel) -> &[u32] {
        self.chunks
            .get(kernel as usize)
            .map_or(&[], |c| c.as_slice())
    }

    /// The device this filter runs on.
    pub fn context(&self) -> &GpuContext {
        self.ctx
    }

    /// Seconds spent in [`with_options`](Self::with_options) (assembly, upload, pipelines).
    pub fn setup_seconds(&self) -> f64 {
        self.setup_seconds
    }

    /// Counters of the last [`run`](Self::run) and [`update_vertices`](Self::update_vertices).
    pub fn stats(&self) -> GpuStats {
        self.stats.get()
    }

    /// The dispatch grid (x, y workgroups) of a stage, for tests of the 2D path.
    pub fn dispatch_dims(&self, stage: Stage) -> Option<(u32, u32)> {
        self.stages.get(&stage).map(|s| (s.2.x, s.2.y))
    }

    fn face_buffer(&self, f: FaceField) -> &wgpu::Buffer {
        let b = &self.buffers;
        match f {
            FaceField::Normals => &b.normals,
            FaceField::NormalsIn => &b.normals_in,
            FaceField::NormalsPrev => &b.normals_prev,
            FaceField::Rhs => &b.b,
            FaceField::CgR => &b.cg_r,
            FaceField::CgZ => &b.cg_z,
            FaceField::CgP => &b.cg_p,
            FaceField::CgQ => &b.cg_q,
            FaceField::Centroids => &b.centroids,
        }
    }

    fn edge_buffer(&self, f: EdgeField) -> &wgpu::Buffer {
        let b = &self.buffers;
        match f {
            EdgeField::Jumps => &b.jumps,
            EdgeField::Lambda => &b.lambda,
            EdgeField::P => &b.p,
        }
    }

    fn check_len(&self, got: usize, want: usize, what: &str) -> Result<()> {
        if got != want {
            return Err(Error::param(
                what,
                format!("expected {want} entries, got {got}"),
            ));
        }
        Ok(())
    }

    /// Overwrites a face field (rounded to f32).
    pub fn upload_face(&self, field: FaceField, data: &[V3]) -> Result<()> {
        self.check_len(data.len(), self.n_faces, "face field")?;
        let v = vec4s(data);
        self.ctx
            .queue
            .write_buffer(self.face_buffer(field), 0, bytemuck::cast_slice(&v));
        Ok(())
    }

    /// Overwrites a jump-edge field (rounded to f32).
    pub fn upload_edge(&self, field: EdgeField, data: &[V3]) -> Result<()> {
        self.check_len(data.len(), self.n_jumps, "edge field")?;
        if data.is_empty() {
            return Ok(());
        }
        let v = vec4s(data);
        self.ctx
            .queue
            .write_buffer(self.edge_buffer(field), 0, bytemuck::cast_slice(&v));
        Ok(())
    }

    /// Overwrites the weights w_e.
    pub fn upload_weights(&self, w: &[f64]) -> Result<()> {
        self.check_len(w.len(), self.n_jumps, "weights")?;
        if w.is_empty() {
            return Ok(());
        }
        let v: Vec<f32> = w.iter().map(|&x| x as f32).collect();
        self.ctx
            .queue
            .write_buffer(&self.buffers.weights, 0, bytemuck::cast_slice(&v));
        Ok(())
    }

    /// Overwrites positions buffer `which` (0 or 1; the vertex update starts from 0).
    pub fn upload_positions(&self, which: u8, data: &[V3]) -> Result<()> {
        self.check_len(data.len(), self.n_vertices, "positions")?;
        if data.is_empty() {
            return Ok(());
        }
        let v = vec4s(data);
        let buf = &self.buffers.positions[(which & 1) as usize];
        self.ctx
            .queue
            .write_buffer(buf, 0, bytemuck::cast_slice(&v));
        Ok(())
    }

    /// Reads a face field back (f32 widened to f64).
    pub fn read_face(&self, field: FaceField) -> Result<Vec<V3>> {
        let bytes = self.execute(
            &[],
            Some((self.face_buffer(field), self.n_faces as u64 * 16)),
        )?;
        Ok(bytes_to_v3(&bytes))
    }

    /// Reads a jump-edge field back.
    pub fn read_edge(&self, field: EdgeField) -> Result<Vec<V3>> {
        if self.n_jumps == 0 {
            return Ok(Vec::new());
        }
        let bytes = self.execute(
            &[],
            Some((self.edge_buffer(field), self.n_jumps as u64 * 16)),
        )?;
        Ok(bytes_to_v3(&bytes))
    }

    /// Reads the weights w_e back.
    pub fn read_weights(&self) -> Result<Vec<f64>> {
        if self.n_jumps == 0 {
            return Ok(Vec::new());
        }
        let bytes = self.execute(&[], Some((&self.buffers.weights, self.n_jumps as u64 * 4)))?;
        Ok(bytes
            .chunks_exact(4)
            .map(|c| bytemuck::pod_read_unaligned::<f32>(c) as f64)
            .collect())
    }

    /// Reads positions buffer `which` back.
    pub fn read_positions(&self, which: u8) -> Result<Vec<V3>> {
        if self.n_vertices == 0 {
            return Ok(Vec::new());
        }
        let buf = &self.buffers.positions[(which & 1) as usize];
        let bytes = self.execute(&[], Some((buf, self.n_vertices as u64 * 16)))?;
        Ok(bytes_to_v3(&bytes))
    }

    /// Reads the steering scalars back.
    pub fn read_steer(&self) -> Result<Steer> {
        self.execute_steer(&[])
    }

    /// Runs the given stages in order and waits for them.
    pub fn run_stages(&self, stages: &[Stage]) -> Result<()> {
        let ops: Vec<Op> = stages.iter().map(|&s| Op::Dispatch(s)).collect();
        self.execute(&ops, None).map(|_| ())
    }

    /// Resets the state to the start of Algorithm 1: N = N_in, λ = 0, p = 0.
    pub fn reset(&self) -> Result<()> {
        self.upload_face(FaceField::Normals, &self.normals_in)?;
        let b = &self.buffers;
        self.execute(
            &[
                Op::Clear(&b.lambda),
                Op::Clear(&b.p),
                Op::Clear(&b.normals_prev),
            ],
            None,
        )
        .map(|_| ())
    }

    /// THE one place that submits work and maps, polls and reads buffers back: records
    /// `ops` (consecutive dispatches share a compute pass), optionally copies `read`
    /// (buffer, byte count) into a staging buffer, submits, waits, and returns the bytes.
    /// GPU validation and out-of-memory errors of the submission come back as
    /// [`Error::Gpu`]. Counts dispatches, submissions and readbacks.
    fn execute(&self, ops: &[Op], read: Option<(&wgpu::Buffer, u64)>) -> Result<Vec<u8>> {
        let device = &self.ctx.device;
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("tvdenoise gpu"),
        });
        let mut i = 0;
        while i < ops.len() {
            match ops[i] {
                Op::Dispatch(_) => {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: None,
                        timestamp_writes: None,
                    });
                    while let Some(Op::Dispatch(stage)) = ops.get(i) {
                        if let Some((kernel, group, dims)) = self.stages.get(stage) {
                            pass.set_pipeline(&self.pipelines[*kernel as usize]);
                            pass.set_bind_group(0, group, &[]);
                            pass.dispatch_workgroups(dims.x, dims.y, 1);
                            self.dispatches.set(self.dispatches.get() + 1);
                        }
                        i += 1;
                    }
                }
                Op::Copy(src, dst) => {
                    encoder.copy_buffer_to_buffer(src, 0, dst, 0, None);
                    i += 1;
                }
                Op::Clear(buf) => {
                    encoder.clear_buffer(buf, 0, None);
                    i += 1;
                }
            }
        }
        let staging = read.map(|(src, size)| {
            let size = size.max(4).next_multiple_of(4);
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("tvdenoise read-back"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            encoder.copy_buffer_to_buffer(src, 0, &staging, 0, size);
            (staging, size)
        });
        self.ctx.queue.submit([encoder.finish()]);
        self.submits.set(self.submits.get() + 1);
        let mut out = Vec::new();
        let mapped = if let Some((staging, _)) = &staging {
            let (tx, rx) = std::sync::mpsc::channel();
            staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
            Some((staging, rx))
        } else {
            None
        };
        let polled = device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::gpu(format!("waiting for the GPU: {e}")));
        check_scopes(oom, validation, "running the GPU filter")?;
        polled?;
        if let Some((staging, rx)) = mapped {
            self.readbacks.set(self.readbacks.get() + 1);
            rx.recv()
                .map_err(|_| Error::gpu("the read-back callback never ran"))?
                .map_err(|e| Error::gpu(format!("mapping the read-back buffer: {e}")))?;
            {
                let view = staging
                    .slice(..)
                    .get_mapped_range()
                    .map_err(|e| Error::gpu(format!("reading the read-back buffer: {e}")))?;
                out.extend_from_slice(&view);
            }
            staging.unmap();
            if let Some((_, size)) = read {
                out.truncate(size as usize);
            }
        }
        Ok(out)
    }

    fn execute_steer(&self, ops: &[Op]) -> Result<Steer> {
        let bytes = self.execute(
            ops,
            Some((&self.buffers.steer, std::mem::size_of::<Steer>() as u64)),
        )?;
        if bytes.len() < std::mem::size_of::<Steer>() {
            return Err(Error::gpu("short read-back of the steering buffer"));
        }
        Ok(bytemuck::pod_read_unaligned(
            &bytes[..std::mem::size_of::<Steer>()],
        ))
    }

    /// Start of a CG solve on b with the warm start in N: r = b − A N, z = M⁻¹ r, p = z,
    /// b·b, r·z, r·r, stopping test.
    fn record_solve_start<'b>(&'b self, ops: &mut Vec<Op<'b>>) {
        let b = &self.buffers;
        ops.extend([
            Op::Dispatch(Stage::SpmvNormals),
            Op::Dispatch(Stage::CgResidual),
            Op::Dispatch(Stage::Jacobi),
            Op::Copy(&b.cg_z, &b.cg_p),
            Op::Dispatch(Stage::PartialBb),
            Op::Dispatch(Stage::FinalBb),
            Op::Dispatch(Stage::PartialRzRr),
            Op::Dispatch(Stage::FinalRzRr),
            Op::Dispatch(Stage::CgStart),
        ]);
    }

    /// `n` CG iterations (no-ops once the solve has stopped).
    fn record_cg(&self, ops: &mut Vec<Op>, n: usize) {
        for _ in 0..n {
            ops.extend(
                [
                    Stage::SpmvDirection,
                    Stage::PartialPq,
                    Stage::FinalPq,
                    Stage::CgStep,
                    Stage::CgUpdate,
                    Stage::Jacobi,
                    Stage::PartialRzRr,
                    Stage::FinalRzRr,
                    Stage::CgBeta,
                    Stage::CgDirection,
                ]
                .map(Op::Dispatch),
            );
        }
    }

    /// Start of an ALM iteration: N_prev ← N (or 0 on the first, as N^{-1} = 0), b.
    fn record_alm_start<'b>(&'b self, ops: &mut Vec<Op<'b>>, first: bool) {
        let b = &self.buffers;
        ops.push(if first {
            Op::Clear(&b.normals_prev)
        } else {
            Op::Copy(&b.normals, &b.normals_prev)
        });
        ops.push(Op::Dispatch(Stage::Rhs));
    }

    /// End of ALM iteration `k`, after the solve: steps 1 (normalise) to 5 (change). The
    /// weights are recomputed while `k < reweight_iterations` and kept after (as
    /// filter::NormalFilter::step).
    fn record_alm_tail(&self, ops: &mut Vec<Op>, k: usize) {
        let reweight = k < self.params.reweight_iterations;
        ops.extend(
            [
                Some(Stage::Normalize),
                Some(Stage::Jumps),
                reweight.then_some(Stage::Weights),
                Some(Stage::Shrink),
                Some(Stage::Multiplier),
                Some(Stage::ChangePartial),
                Some(Stage::FinalChange),
            ]
            .into_iter()
            .flatten()
            .map(Op::Dispatch),
        );
    }

    /// Runs CG batches until the solve that `steer` reports has stopped.
    fn finish_solve(&self, mut steer: Steer, recorded: &mut usize) -> Result<Steer> {
        while steer.go != 0 {
            let mut ops = Vec::new();
            self.record_cg(&mut ops, self.opts.cg_check_every);
            *recorded += self.opts.cg_check_every;
            steer = self.execute_steer(&ops)?;
        }
        let residual = steer.relative_residual();
        if !residual.is_finite() {
            return Err(Error::solver("GPU CG produced a non-finite residual"));
        }
        self.last_cg_iterations.set(steer.iterations as usize);
        Ok(steer)
    }

    fn first_batch(&self) -> usize {
        self.last_cg_iterations.get().clamp(1, 64)
    }

    /// One CG solve of `A x = b` (b in [`FaceField::Rhs`], warm start and result in
    /// [`FaceField::Normals`]), as solver::CgSolver::solve.
    pub fn solve(&self) -> Result<SolveStats> {
        let mut ops = Vec::new();
        self.record_solve_start(&mut ops);
        let n = self.first_batch();
        self.record_cg(&mut ops, n);
        let mut recorded = n;
        let steer = self.execute_steer(&ops)?;
        let steer = self.finish_solve(steer, &mut recorded)?;
        Ok(SolveStats {
            iterations: steer.iterations as usize,
            relative_residual: steer.relative_residual(),
        })
    }

    /// ALM iteration `k` (from 0) in place, unpipelined (as filter::NormalFilter::step):
    /// returns `‖N^k − N^{k−1}‖²_V` and the solve's stats.
    pub fn step(&self, k: usize) -> Result<(f64, SolveStats)> {
        let mut ops = Vec::new();
        self.record_alm_start(&mut ops, k == 0);
        self.execute(&ops, None)?;
        let stats = self.solve()?;
        let mut ops = Vec::new();
        self.record_alm_tail(&mut ops, k);
        let steer = self.execute_steer(&ops)?;
        Ok((steer.total(SLOT_CHANGE), stats))
    }

    /// Runs Algorithm 1 from the current state (call [`reset`](Self::reset) first to start
    /// over); `progress(k)` is called after each iteration. Returns the filtered normals,
    /// normalised again in f64 on the host, and the report.
    pub fn run(&self, mut progress: impl FnMut(usize)) -> Result<(Vec<V3>, FilterReport)> {
        let t0 = Instant::now();
        let (d0, r0, s0) = (
            self.dispatches.get(),
            self.readbacks.get(),
            self.submits.get(),
        );
        let mut report = FilterReport {
            setup_seconds: self.setup_seconds,
            ..Default::default()
        };
        let mut recorded = 0usize;
        let max = self.params.max_iterations;
        let mut ops = Vec::new();
        self.record_alm_start(&mut ops, true);
        self.record_solve_start(&mut ops);
        let n = self.first_batch();
        self.record_cg(&mut ops, n);
        recorded += n;
        let mut steer = self.execute_steer(&ops)?;
        let mut result_in_prev = false;
        let mut stop = crate::filter::SoftStop::default();
        let mut settled = crate::filter::Settled::default();
        let track = self.params.drift_factor.is_finite();
        // Iteration k − 1 had the least change so far: N^{k−1} is still in N_prev (iteration
        // k's start copies N into it only after this copy, in the same submission).
        let mut keep_prev = false;
        for k in 0..max {
            steer = self.finish_solve(steer, &mut recorded)?;
            report.cg_iterations += steer.iterations as usize;
            report.cg_max_residual = report.cg_max_residual.max(steer.relative_residual());
            let last = k + 1 == max;
            let mut ops = Vec::new();
            if std::mem::take(&mut keep_prev) {
                ops.push(Op::Copy(
                    &self.buffers.normals_prev,
                    &self.buffers.normals_settled,
                ));
            }
            self.record_alm_tail(&mut ops, k);
            if !last {
                // Speculative start of iteration k + 1; it first copies N^k into N_prev.
                self.record_alm_start(&mut ops, false);
                self.record_solve_start(&mut ops);
                let n = self.first_batch();
                self.record_cg(&mut ops, n);
                recorded += n;
            }
            steer = self.execute_steer(&ops)?;
            let change = steer.total(SLOT_CHANGE);
            report.iterations = k + 1;
            report.final_change = change;
            progress(k + 1);
            if !change.is_finite() {
                return Err(Error::solver(
                    "the GPU normal filter diverged (non-finite normals)",
                ));
            }
            let t = self.params.stop_weight(k, change);
            // An iteration inside the soft stop's ramp gives its normals a weight: N^k is in
            // N_prev after the speculative start, in N at the cap.
            let snapshot = if crate::filter::SoftStop::needs_normals(t) {
                let b = &self.buffers;
                let src = if last { &b.normals } else { &b.normals_prev };
                let mut n = bytes_to_v3(&self.execute(&[], Some((src, self.n_faces as u64 * 16)))?);
                crate::filter::normalize(&mut n);
                Some(n)
            } else {
                None
            };
            if stop.add(t, snapshot.as_deref()) {
                report.converged = true;
                result_in_prev = !last;
                break;
            }
            // N^k is in N_prev after the speculative start (at the cap there is none, and
            // the last iterate is never taken for the settled one).
            keep_prev = track && settled.observe(k, change) && !last;
        }
        settled.conclude(&mut report, &stop, self.params.drift_factor);
        let b = &self.buffers;
        let ops = if result_in_prev {
            // Undo the speculative start: N^k is in N_prev.
            vec![Op::Copy(&b.normals_prev, &b.normals)]
        } else if report.settled_at.is_some() {
            vec![Op::Copy(&b.normals_settled, &b.normals)]
        } else {
            Vec::new()
        };
        let bytes = self.execute(&ops, Some((&b.normals, self.n_faces as u64 * 16)))?;
        let mut normals = bytes_to_v3(&bytes);
        crate::filter::normalize(&mut normals);
        let normals = if report.settled_at.is_some() {
            normals
        } else {
            stop.finish(normals)
        };
        report.iterate_seconds = t0.elapsed().as_secs_f64();
        let mut stats = self.stats.get();
        stats.alm_iterations = report.iterations;
        stats.alm_dispatches = self.dispatches.get() - d0;
        stats.alm_readbacks = self.readbacks.get() - r0;
        stats.alm_submits = self.submits.get() - s0;
        stats.cg_iterations = report.cg_iterations;
        stats.cg_recorded = recorded;
        self.stats.set(stats);
        Ok((normals, report))
    }

    /// `iterations` vertex-update steps (Sec. 4.1.2) from `positions` (the problem's when
    /// `None`) with the normals in [`FaceField::Normals`]: Sun et al.'s with `floors` `None`,
    /// the weighted one otherwise ([`crate::vertex_update::step_weighted`]); one submission,
    /// one readback.
    pub fn update_vertices(
        &self,
        positions: Option<&[V3]>,
        floors: Option<&[f64]>,
        iterations: usize,
    ) -> Result<Vec<V3>> {
        let (d0, r0) = (self.dispatches.get(), self.readbacks.get());
        self.upload_positions(0, positions.unwrap_or(&self.positions_in))?;
        let floors: Vec<f32> = match floors {
            Some(f) => {
                self.check_len(f.len(), self.n_faces, "face floors")?;
                f.iter().map(|&x| x as f32).collect()
            }
            None => vec![1.0; self.n_faces],
        };
        if !floors.is_empty() {
            self.ctx.queue.write_buffer(
                &self.buffers.face_floors,
                0,
                bytemuck::cast_slice(&floors),
            );
        }
        if self.n_vertices == 0 {
            return Ok(Vec::new());
        }
        let mut ops = Vec::with_capacity(2 * iterations);
        for it in 0..iterations {
            let i = (it % 2) as u8;
            ops.push(Op::Dispatch(Stage::Centroids(i)));
            ops.push(Op::Dispatch(Stage::VertexUpdate(i)));
        }
        let out = &self.buffers.positions[iterations % 2];
        let bytes = self.execute(&ops, Some((out, self.n_vertices as u64 * 16)))?;
        let mut stats = self.stats.get();
        stats.vertex_dispatches = self.dispatches.get() - d0;
        stats.vertex_readbacks = self.readbacks.get() - r0;
        self.stats.set(stats);
        Ok(bytes_to_v3(&bytes))
    }
}

/// Checks the per-kernel limits that the binding table and the workgroup sizes need.
fn check_kernel_limits(limits: &wgpu::Limits) -> Result<()> {
    let storage = KERNELS
        .iter()
        .map(|k| {
            k.bindings
                .iter()
                .filter(|b| b.access != Access::Uniform)
                .count()
        })
        .max()
        .unwrap_or(0) as u32;
    let uniform = KERNELS
        .iter()
        .map(|k| {
            k.bindings
                .iter()
                .filter(|b| b.access == Access::Uniform)
                .count()
        })
        .max()
        .unwrap_or(0) as u32;
    let needs = [
        (
            "max_storage_buffers_per_shader_stage",
            limits.max_storage_buffers_per_shader_stage,
            storage,
        ),
        (
            "max_uniform_buffers_per_shader_stage",
            limits.max_uniform_buffers_per_shader_stage,
            uniform,
        ),
        (
            "max_compute_invocations_per_workgroup",
            limits.max_compute_invocations_per_workgroup,
            256,
        ),
        (
            "max_compute_workgroup_size_x",
            limits.max_compute_workgroup_size_x,
            256,
        ),
        (
            "max_compute_workgroup_storage_size",
            limits.max_compute_workgroup_storage_size,
            8192,
        ),
    ];
    for (name, have, need) in needs {
        if have < need {
            return Err(Error::gpu(format!(
                "the device's {name} is {have}, the GPU filter needs {need}"
            )));
        }
    }
    Ok(())
}

/// Refuses a kernel whose bindings, once the buffers over the binding limit are split into
/// `chunks` windows, exceed the per-stage storage-buffer or per-group binding limits.
fn check_split_bindings(
    split: &Split,
    k: &KernelSpec,
    chunks: &[u32],
    bufs: &[&wgpu::Buffer],
) -> Result<()> {
    let storage: u64 = k
        .bindings
        .iter()
        .zip(chunks)
        .filter(|(b, _)| b.access != Access::Uniform)
        .map(|(_, &c)| u64::from(c))
        .sum();
    let total: u64 = chunks.iter().map(|&c| u64::from(c)).sum();
    let over = if storage > u64::from(split.max_storage) {
        Some((storage, split.max_storage_name.as_str(), split.max_storage))
    } else if total > u64::from(split.max_bindings) {
        Some((total, "max_bindings_per_bind_group", split.max_bindings))
    } else {
        None
    };
    let Some((need, name, have)) = over else {
        return Ok(());
    };
    let big: Vec<String> = k
        .bindings
        .iter()
        .zip(chunks)
        .zip(bufs)
        .filter(|((_, &c), _)| c > 1)
        .map(|((b, c), buf)| format!("'{}': {} bytes in {c} windows", b.name, buf.size()))
        .collect();
    Err(Error::gpu(format!(
        "this mesh is too large for the device: kernel '{}' would need {need} bindings once its \
         buffers over the {} of {} bytes ({:.1} MiB) are split ({}), more than the device's \
         {name} of {have}; use the CPU backend (--backend cpu) or a device with larger limits",
        k.name,
        split.binding_limit_name,
        split.binding_limit,
        split.binding_limit as f64 / 1048576.0,
        big.join(", ")
    )))
}

/// A pipeline (with its explicit bind-group layout) from one row of the binding table, its
/// array binding `i` split into `chunks[i]` windows of `chunk_bytes`.
fn build_pipeline(
    device: &wgpu::Device,
    k: &KernelSpec,
    chunks: &[u32],
    chunk_bytes: u64,
) -> wgpu::ComputePipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(k.file),
        source: wgpu::ShaderSource::Wgsl(super::kernels::compose(k, chunks, chunk_bytes).into()),
    });
    let entries: Vec<wgpu::BindGroupLayoutEntry> = slots(k, chunks)
        .iter()
        .enumerate()
        .map(|(i, d)| wgpu::BindGroupLayoutEntry {
            binding: i as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match k.bindings[d.binding].access {
                    Access::Uniform => wgpu::BufferBindingType::Uniform,
                    Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
                    Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(k.name),
        entries: &entries,
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(k.name),
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(k.name),
        layout: Some(&layout),
        module: &module,
        entry_point: Some(k.entry),
        compilation_options: Default::default(),
        cache: None,
    })
}
