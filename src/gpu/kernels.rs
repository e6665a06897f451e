//! THE binding table: every compute kernel of the GPU path, its shader file, entry point,
//! dispatch grid and bindings (binding `i` of `@group(0)` is `bindings[i]`).
//!
//! Pipelines and bind-group layouts are built from this table only (`filter.rs`), and
//! `tests/shaders_validate.rs` checks it against the WGSL declarations with naga, so a
//! kernel and its host-side layout cannot drift apart silently.

/// How a kernel accesses a binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`.
    Read,
    /// `var<storage, read_write>`.
    ReadWrite,
}

/// One binding of a kernel: its WGSL variable name and access.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub name: &'static str,
    pub access: Access,
}

/// What one invocation of a kernel works on, which sets the dispatch size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grid {
    /// One invocation per face, `WG` per workgroup, 2D grid when needed.
    Faces,
    /// One invocation per jump edge (row of `D`).
    Jumps,
    /// One invocation per vertex.
    Vertices,
    /// A single workgroup (`reduce_final`, the 1-invocation CG scalar kernels).
    Single,
}

/// The kernels, in table order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    Jumps,
    Weights,
    Shrink,
    Multiplier,
    Rhs,
    Normalize,
    Spmv,
    Jacobi,
    CgResidual,
    ReducePartial,
    ReduceFinal,
    CgStart,
    CgStep,
    CgUpdate,
    CgBeta,
    CgDirection,
    ChangePartial,
    Centroids,
    VertexUpdate,
}

/// One row of the table.
#[derive(Debug, Clone, Copy)]
pub struct KernelSpec {
    pub kernel: Kernel,
    /// Short name used in messages and statistics.
    pub name: &'static str,
    /// File under `shaders/`.
    pub file: &'static str,
    /// The file's text (without `common.wgsl`; see [`compose`]).
    pub source: &'static str,
    pub entry: &'static str,
    pub grid: Grid,
    pub bindings: &'static [Binding],
}

const fn u(name: &'static str) -> Binding {
    Binding {
        name,
        access: Access::Uniform,
    }
}
const fn r(name: &'static str) -> Binding {
    Binding {
        name,
        access: Access::Read,
    }
}
const fn rw(name: &'static str) -> Binding {
    Binding {
        name,
        access: Access::ReadWrite,
    }
}

/// `shaders/common.wgsl`: the shared structs, constants and helpers.
pub const COMMON: &str = include_str!("../../shaders/common.wgsl");

macro_rules! kernel {
    ($k:ident, $name:literal, $grid:ident, [$($b:expr),* $(,)?]) => {
        KernelSpec {
            kernel: Kernel::$k,
            name: $name,
            file: concat!($name, ".wgsl"),
            source: include_str!(concat!("../../shaders/", $name, ".wgsl")),
            entry: concat!($name, "_main"),
            grid: Grid::$grid,
            bindings: &[$($b),*],
        }
    };
}

/// Every compute kernel, indexed by `Kernel as usize`.
pub const KERNELS: &[KernelSpec] = &[
    kernel!(
        Jumps,
        "jumps",
        Jumps,
        [
            u("params"),
            r("normals"),
            r("jump_faces"),
            r("jump_sign_len"),
            rw("jumps")
        ]
    ),
    kernel!(
        Weights,
        "weights",
        Jumps,
        [u("params"), r("jumps"), rw("weights")]
    ),
    kernel!(
        Shrink,
        "shrink",
        Jumps,
        [u("params"), r("jumps"), r("lambda"), r("weights"), rw("p")]
    ),
    kernel!(
        Multiplier,
        "multiplier",
        Jumps,
        [u("params"), r("jumps"), r("p"), rw("lambda")]
    ),
    kernel!(
        Rhs,
        "rhs",
        Faces,
        [
            u("params"),
            r("normals_in"),
            r("areas"),
            r("face_jump_offsets"),
            r("face_jumps"),
            r("face_jump_coef"),
            r("lambda"),
            r("p"),
            rw("b"),
        ]
    ),
    kernel!(Normalize, "normalize", Faces, [u("params"), rw("normals")]),
    kernel!(
        Spmv,
        "spmv",
        Faces,
        [
            u("params"),
            r("row_offsets"),
            r("cols"),
            r("vals"),
            r("x"),
            rw("y")
        ]
    ),
    kernel!(
        Jacobi,
        "jacobi",
        Faces,
        [u("params"), r("inv_diag"), r("r"), rw("z")]
    ),
    kernel!(
        CgResidual,
        "cg_residual",
        Faces,
        [u("params"), r("b"), r("q"), rw("r")]
    ),
    kernel!(
        ReducePartial,
        "reduce_partial",
        Faces,
        [
            u("params"),
            u("reduce"),
            r("a"),
            r("b"),
            r("c"),
            r("d"),
            rw("partials"),
        ]
    ),
    kernel!(
        ReduceFinal,
        "reduce_final",
        Single,
        [u("params"), u("reduce"), r("partials"), rw("steer")]
    ),
    kernel!(CgStart, "cg_start", Single, [u("params"), rw("steer")]),
    kernel!(CgStep, "cg_step", Single, [u("params"), rw("steer")]),
    kernel!(
        CgUpdate,
        "cg_update",
        Faces,
        [u("params"), r("steer"), r("p"), r("q"), rw("x"), rw("r")]
    ),
    kernel!(CgBeta, "cg_beta", Single, [u("params"), rw("steer")]),
    kernel!(
        CgDirection,
        "cg_direction",
        Faces,
        [u("params"), r("steer"), r("z"), rw("p")]
    ),
    kernel!(
        ChangePartial,
        "change_partial",
        Faces,
        [
            u("params"),
            r("areas"),
            r("normals"),
            r("normals_prev"),
            rw("partials"),
        ]
    ),
    kernel!(
        Centroids,
        "centroids",
        Faces,
        [u("params"), r("faces"), r("positions"), rw("centroids")]
    ),
    kernel!(
        VertexUpdate,
        "vertex_update",
        Vertices,
        [
            u("params"),
            r("vertex_face_offsets"),
            r("vertex_faces"),
            r("normals"),
            r("centroids"),
            r("positions"),
            rw("positions_out"),
        ]
    ),
];

/// The table row of `k`.
pub fn spec(k: Kernel) -> &'static KernelSpec {
    &KERNELS[k as usize]
}

/// The WGSL that is compiled for a kernel file: `common.wgsl` followed by the file.
pub fn compose(source: &str) -> String {
    let mut s = String::with_capacity(COMMON.len() + source.len() + 1);
    s.push_str(COMMON);
    s.push('\n');
    s.push_str(source);
    s
}
