//! THE binding table: every compute kernel of the GPU path, its shader file, entry point,
//! dispatch grid and bindings (unsplit, binding `i` of `@group(0)` is `bindings[i]`).
//!
//! The kernel files declare no bindings: [`compose`] generates the declarations (and the
//! `x_at` / `x_put` accessors of every array binding) from this table, and the host builds
//! pipelines, bind-group layouts and bind groups from the same [`slots`] list (`filter.rs`).
//! An array binding whose buffer exceeds the device's storage-binding limit is split into
//! several bindings (windows of one buffer) there, without touching the kernel file.
//! `tests/shaders_validate.rs` validates every kernel with naga, unsplit and split, and
//! checks the generated declarations against [`slots`], so a kernel and its host-side
//! layout cannot drift apart silently.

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

/// The element type of an array binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elem {
    F32,
    U32,
    Vec2U32,
    Vec2F32,
    Vec4F32,
}

impl Elem {
    /// The WGSL type.
    pub fn wgsl(self) -> &'static str {
        match self {
            Elem::F32 => "f32",
            Elem::U32 => "u32",
            Elem::Vec2U32 => "vec2<u32>",
            Elem::Vec2F32 => "vec2<f32>",
            Elem::Vec4F32 => "vec4<f32>",
        }
    }

    /// Bytes per element (the array stride; all are powers of two).
    pub fn size(self) -> u64 {
        match self {
            Elem::F32 | Elem::U32 => 4,
            Elem::Vec2U32 | Elem::Vec2F32 => 8,
            Elem::Vec4F32 => 16,
        }
    }
}

/// The WGSL type of a binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    /// A struct of `common.wgsl` (`Params`, `Reduce`, `Steer`); never split.
    Struct(&'static str),
    /// `array<elem>`, indexed by element; may be split into several bindings (chunks).
    Array(Elem),
}

/// One binding of a kernel: its WGSL name, access and type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub name: &'static str,
    pub access: Access,
    pub ty: Ty,
}

impl Binding {
    /// The element type when the binding is an array.
    pub fn elem(&self) -> Option<Elem> {
        match self.ty {
            Ty::Array(e) => Some(e),
            Ty::Struct(_) => None,
        }
    }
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

const fn u(name: &'static str, ty: &'static str) -> Binding {
    Binding {
        name,
        access: Access::Uniform,
        ty: Ty::Struct(ty),
    }
}
const fn r(name: &'static str, ty: Ty) -> Binding {
    Binding {
        name,
        access: Access::Read,
        ty,
    }
}
const fn rw(name: &'static str, ty: Ty) -> Binding {
    Binding {
        name,
        access: Access::ReadWrite,
        ty,
    }
}

const F32: Ty = Ty::Array(Elem::F32);
const U32: Ty = Ty::Array(Elem::U32);
const V2U: Ty = Ty::Array(Elem::Vec2U32);
const V2F: Ty = Ty::Array(Elem::Vec2F32);
const V4: Ty = Ty::Array(Elem::Vec4F32);
const STEER: Ty = Ty::Struct("Steer");
const PARAMS: Binding = u("params", "Params");
const REDUCE: Binding = u("reduce", "Reduce");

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
            PARAMS,
            r("normals", V4),
            r("jump_faces", V2U),
            r("jump_sign_len", V2F),
            rw("jumps", V4)
        ]
    ),
    kernel!(
        Weights,
        "weights",
        Jumps,
        [PARAMS, r("jumps", V4), rw("weights", F32)]
    ),
    kernel!(
        Shrink,
        "shrink",
        Jumps,
        [
            PARAMS,
            r("jumps", V4),
            r("lambda", V4),
            r("weights", F32),
            rw("p", V4)
        ]
    ),
    kernel!(
        Multiplier,
        "multiplier",
        Jumps,
        [PARAMS, r("jumps", V4), r("p", V4), rw("lambda", V4)]
    ),
    kernel!(
        Rhs,
        "rhs",
        Faces,
        [
            PARAMS,
            r("normals_in", V4),
            // c_τ s_τ: the face areas times the fidelity factors of eq. (8) (the areas
            // themselves without factors); the change measure keeps the plain `areas`.
            r("fidelity_areas", F32),
            r("face_jump_offsets", U32),
            r("face_jumps", U32),
            r("face_jump_coef", F32),
            r("lambda", V4),
            r("p", V4),
            rw("b", V4),
        ]
    ),
    kernel!(Normalize, "normalize", Faces, [PARAMS, rw("normals", V4)]),
    kernel!(
        Spmv,
        "spmv",
        Faces,
        [
            PARAMS,
            r("row_offsets", U32),
            r("cols", U32),
            r("vals", F32),
            r("x", V4),
            rw("y", V4)
        ]
    ),
    kernel!(
        Jacobi,
        "jacobi",
        Faces,
        [PARAMS, r("inv_diag", F32), r("r", V4), rw("z", V4)]
    ),
    kernel!(
        CgResidual,
        "cg_residual",
        Faces,
        [PARAMS, r("b", V4), r("q", V4), rw("r", V4)]
    ),
    kernel!(
        ReducePartial,
        "reduce_partial",
        Faces,
        [
            PARAMS,
            REDUCE,
            r("a", V4),
            r("b", V4),
            r("c", V4),
            r("d", V4),
            rw("partials", V4),
        ]
    ),
    kernel!(
        ReduceFinal,
        "reduce_final",
        Single,
        [PARAMS, REDUCE, r("partials", V4), rw("steer", STEER)]
    ),
    kernel!(CgStart, "cg_start", Single, [PARAMS, rw("steer", STEER)]),
    kernel!(CgStep, "cg_step", Single, [PARAMS, rw("steer", STEER)]),
    kernel!(
        CgUpdate,
        "cg_update",
        Faces,
        [
            PARAMS,
            r("steer", STEER),
            r("p", V4),
            r("q", V4),
            rw("x", V4),
            rw("r", V4)
        ]
    ),
    kernel!(CgBeta, "cg_beta", Single, [PARAMS, rw("steer", STEER)]),
    kernel!(
        CgDirection,
        "cg_direction",
        Faces,
        [PARAMS, r("steer", STEER), r("z", V4), rw("p", V4)]
    ),
    kernel!(
        ChangePartial,
        "change_partial",
        Faces,
        [
            PARAMS,
            r("areas", F32),
            r("normals", V4),
            r("normals_prev", V4),
            rw("partials", V4),
        ]
    ),
    kernel!(
        Centroids,
        "centroids",
        Faces,
        [
            PARAMS,
            r("faces", U32),
            r("positions", V4),
            r("normals", V4),
            r("face_floors", F32),
            rw("centroids", V4)
        ]
    ),
    kernel!(
        VertexUpdate,
        "vertex_update",
        Vertices,
        [
            PARAMS,
            r("vertex_face_offsets", U32),
            r("vertex_faces", U32),
            r("normals", V4),
            r("centroids", V4),
            r("positions", V4),
            rw("positions_out", V4),
        ]
    ),
];

/// The table row of `k`.
pub fn spec(k: Kernel) -> &'static KernelSpec {
    &KERNELS[k as usize]
}

/// One binding slot of a kernel as compiled: binding `binding` of the table, window `chunk`
/// of `chunks` of its buffer, declared as `name`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Slot {
    pub binding: usize,
    pub chunk: u32,
    pub chunks: u32,
    pub name: String,
}

/// The `@binding` slots of a kernel whose array binding `i` is split into `chunks[i]`
/// windows (1 = unsplit; a missing entry counts as 1; structs are never split): the slots
/// are numbered in table order, window by window. The host's bind-group layouts and bind
/// groups (`filter.rs`) and the WGSL of [`compose`] both come from this list.
pub fn slots(k: &KernelSpec, chunks: &[u32]) -> Vec<Slot> {
    let mut out = Vec::new();
    for (i, b) in k.bindings.iter().enumerate() {
        let n = match b.ty {
            Ty::Array(_) => chunks.get(i).copied().unwrap_or(1).max(1),
            Ty::Struct(_) => 1,
        };
        for c in 0..n {
            let name = if n == 1 {
                b.name.to_string()
            } else {
                format!("{}_{c}", b.name)
            };
            out.push(Slot {
                binding: i,
                chunk: c,
                chunks: n,
                name,
            });
        }
    }
    out
}

/// The declarations of a kernel's bindings, generated from the table: struct bindings are
/// declared under their own name; an array binding `x` is reached only through the
/// accessors `x_at(i)` (and `x_put(i, v)` when read_write), which pick the window
/// `i >> log2(chunk_bytes / stride)` of a split binding (declared as `x_0`, `x_1`, …).
fn declarations(k: &KernelSpec, chunks: &[u32], chunk_bytes: u64) -> String {
    use std::fmt::Write;
    let slots = slots(k, chunks);
    let mut s = String::from("// ---- bindings, generated from src/gpu/kernels.rs::KERNELS ----\n");
    for (slot, d) in slots.iter().enumerate() {
        let b = &k.bindings[d.binding];
        let space = match b.access {
            Access::Uniform => "uniform",
            Access::Read => "storage, read",
            Access::ReadWrite => "storage, read_write",
        };
        let ty = match b.ty {
            Ty::Struct(t) => t.to_string(),
            Ty::Array(e) => format!("array<{}>", e.wgsl()),
        };
        let _ = writeln!(
            s,
            "@group(0) @binding({slot}) var<{space}> {}: {ty};",
            d.name
        );
    }
    for (i, b) in k.bindings.iter().enumerate() {
        let Ty::Array(e) = b.ty else { continue };
        let t = e.wgsl();
        let windows: Vec<&Slot> = slots.iter().filter(|d| d.binding == i).collect();
        let name = b.name;
        let (get, put) = if windows.len() == 1 {
            (
                format!("    return {name}[i];\n"),
                format!("    {name}[i] = v;\n"),
            )
        } else {
            let per = (chunk_bytes / e.size()).max(1);
            let shift = per.trailing_zeros();
            let head = format!(
                "    let c = i >> {shift}u;\n    let k = i & {}u;\n",
                per - 1
            );
            let (mut get, mut put) = (head.clone(), head);
            let last = windows.len() - 1;
            for (c, w) in windows.iter().enumerate() {
                if c < last {
                    let _ = writeln!(get, "    if (c == {c}u) {{ return {}[k]; }}", w.name);
                    let _ = writeln!(put, "    if (c == {c}u) {{ {}[k] = v; return; }}", w.name);
                } else {
                    let _ = writeln!(get, "    return {}[k];", w.name);
                    let _ = writeln!(put, "    {}[k] = v;", w.name);
                }
            }
            (get, put)
        };
        let _ = write!(s, "fn {name}_at(i: u32) -> {t} {{\n{get}}}\n");
        if b.access == Access::ReadWrite {
            let _ = write!(s, "fn {name}_put(i: u32, v: {t}) {{\n{put}}}\n");
        }
    }
    s.push_str("// ---- end of generated bindings ----\n");
    s
}

/// The WGSL that is compiled for a kernel: `common.wgsl`, the binding declarations and
/// accessors generated from the table (array binding `i` split into `chunks[i]` windows of
/// `chunk_bytes` bytes; see [`slots`]), then the kernel file. `chunk_bytes` must be a power
/// of two at least the largest stride (16); it only matters for split bindings.
pub fn compose(k: &KernelSpec, chunks: &[u32], chunk_bytes: u64) -> String {
    let decl = declarations(k, chunks, chunk_bytes);
    let mut s = String::with_capacity(COMMON.len() + decl.len() + k.source.len() + 2);
    s.push_str(COMMON);
    s.push('\n');
    s.push_str(&decl);
    s.push('\n');
    s.push_str(k.source);
    s
}
