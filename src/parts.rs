//! Meshes of several parts (not in the paper): each large part denoised with parameters of
//! its own.
//!
//! A file can hold several separate objects: a scene, an assembly, a scan with a stand. The
//! method couples faces only through shared edges (the TV term, eq. 6) and vertices (the
//! vertex update), so separate parts never interact, but the default parameters are read
//! from the whole input: a smooth sphere beside a cube gave the pair the organic r (0.05)
//! and cut the cube's creases. With α and r both left to the rule, every part of at least
//! [`MIN_PART_FACES`] faces is prepared and denoised as a mesh of its own (normalised to its
//! own bounding box, read by the rule on its own); smaller parts go with the largest one,
//! whose statistics they hardly change and whose own would be too few to read. A part run
//! alone gives the output the same part gives as a file of its own, bit for bit.
//!
//! With α or r given the whole mesh is one problem, as in the paper (the given α is for the
//! whole mesh normalised to bounding-box diagonal 1).

use crate::denoise::{check_mesh, run, DenoiseOptions, DenoiseReport, Denoised, Problem};
use crate::error::Result;
use crate::mesh::Mesh;
use crate::operators::{cross, norm, sub, V3};
use crate::topology::vertex_parts;

/// Parts with at least this many faces of nonzero area are denoised apart when α and r are
/// both estimated. The rule reads creases, planes and noise from statistics over the faces;
/// the coarsest meshes it was measured on had about 1,500 faces.
pub const MIN_PART_FACES: usize = 1000;

/// One part of a mesh prepared alone: its problem and where its vertices and faces are in the
/// whole mesh (both ascending).
#[derive(Debug)]
pub struct Part {
    pub problem: Problem,
    pub vertices: Vec<u32>,
    pub faces: Vec<u32>,
}

/// A mesh prepared for denoising: one problem for the whole mesh, or one per part.
#[derive(Debug)]
pub enum Prepared {
    Whole(Box<Problem>),
    Parts {
        parts: Vec<Part>,
        n_vertices: usize,
        n_faces: usize,
        /// Vertices in no face, with their input positions (the output keeps them).
        loose: Vec<(u32, V3)>,
    },
}

/// What the summary says of one part denoised apart.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct PartSummary {
    pub n_vertices: usize,
    pub n_faces: usize,
    /// [`crate::params::Estimate::surface`] of the part's input.
    pub surface: String,
    pub impulsive: bool,
    /// The α and r of the part's first pass (after its restarts).
    pub alpha: f64,
    pub r: f64,
    pub planar_restart: bool,
    pub curved_restart: bool,
    pub plain_restart: bool,
    pub detail_restart: bool,
    pub impulse_restart: bool,
    /// [`crate::denoise::DenoiseReport::impulse_kept`] of the part.
    pub impulse_kept: Option<usize>,
    pub output_passes: usize,
    pub iterations: usize,
    pub converged: bool,
    /// [`crate::denoise::DenoiseReport::coarse`] of the part.
    pub coarse: bool,
    /// [`crate::denoise::DenoiseReport::reads_clean`] of the part: left as it is.
    pub reads_clean: Option<f64>,
}

impl Prepared {
    /// Checks and prepares `mesh` for a run with `opts`: split into parts where α and r are
    /// both estimated and at least two parts have [`MIN_PART_FACES`] faces of nonzero area.
    /// `context` (usually the file name) prefixes errors.
    pub fn new(mesh: &Mesh, context: &str, opts: &DenoiseOptions) -> Result<Self> {
        let whole = || {
            Problem::with_fold_orientation(mesh, context, opts.repair_folds)
                .map(|p| Prepared::Whole(Box::new(p)))
        };
        if opts.alpha.is_some() || opts.r.is_some() {
            return whole();
        }
        check_mesh(mesh, context)?;
        let nv = mesh.positions.len();
        let (label, n_parts) = vertex_parts(nv, &mesh.faces);
        if n_parts < 2 {
            return whole();
        }
        let mut sizes = vec![0usize; n_parts];
        for (f, &p) in mesh.faces.iter().zip(&label) {
            let [a, b, c] = f.map(|v| mesh.positions[v as usize]);
            if norm(cross(sub(b, a), sub(c, a))) > 0.0 {
                sizes[p as usize] += 1;
            }
        }
        let largest = (0..n_parts)
            .max_by_key(|&p| (sizes[p], usize::MAX - p))
            .unwrap_or(0);
        // Each part's group: its own for the large ones, the largest's for the rest.
        let mut group = vec![usize::MAX; n_parts];
        let mut n_groups = 0;
        for p in 0..n_parts {
            if p == largest || sizes[p] >= MIN_PART_FACES {
                group[p] = n_groups;
                n_groups += 1;
            }
        }
        if n_groups < 2 {
            return whole();
        }
        let largest_group = group[largest];
        for g in group.iter_mut().filter(|g| **g == usize::MAX) {
            *g = largest_group;
        }
        let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); n_groups];
        for (f, &p) in label.iter().enumerate() {
            faces_of[group[p as usize]].push(f as u32);
        }
        let mut used = vec![false; nv];
        let mut parts = Vec::with_capacity(n_groups);
        for (k, faces) in faces_of.into_iter().enumerate() {
            let (sub_mesh, vertices) = mesh.sub_mesh(&faces);
            for &v in &vertices {
                used[v as usize] = true;
            }
            let part_context = format!("{context} (part {} of {n_groups})", k + 1);
            let problem =
                Problem::with_fold_orientation(&sub_mesh, &part_context, opts.repair_folds)?;
            parts.push(Part {
                problem,
                vertices,
                faces,
            });
        }
        Ok(Prepared::Parts {
            parts,
            n_vertices: nv,
            n_faces: mesh.faces.len(),
            loose: (0..nv)
                .filter(|&v| !used[v])
                .map(|v| (v as u32, mesh.positions[v]))
                .collect(),
        })
    }

    /// Number of problems: 1 for the whole mesh.
    pub fn n_parts(&self) -> usize {
        match self {
            Prepared::Whole(_) => 1,
            Prepared::Parts { parts, .. } => parts.len(),
        }
    }

    /// Runs the method ([`crate::denoise::run`]) on the whole mesh or on each part, and puts
    /// the parts' results together: positions and filtered normals in the whole mesh's order
    /// (vertices in no face keep their input positions); the report's mesh counts, iteration
    /// counts and times are over all parts, its estimate, α, r and restarts the largest part's,
    /// and [`DenoiseReport::parts`] lists every part.
    pub fn run(
        &self,
        opts: &DenoiseOptions,
        gpu: Option<&crate::gpu::GpuContext>,
        progress: &mut dyn FnMut(usize),
    ) -> Result<Denoised> {
        let (parts, n_vertices, n_faces, loose) = match self {
            Prepared::Whole(problem) => return run(problem, opts, gpu, progress),
            Prepared::Parts {
                parts,
                n_vertices,
                n_faces,
                loose,
            } => (parts, *n_vertices, *n_faces, loose),
        };
        // One device for all parts.
        let owned = match (gpu, opts.backend) {
            (None, crate::denoise::Backend::Gpu) => Some(crate::gpu::GpuContext::new()?),
            (None, crate::denoise::Backend::Auto) => crate::gpu::GpuContext::new().ok(),
            _ => None,
        };
        let gpu = gpu.or(owned.as_ref());
        let mut positions: Vec<V3> = vec![[0.0; 3]; n_vertices];
        for &(v, p) in loose {
            positions[v as usize] = p;
        }
        let mut normals: Vec<V3> = vec![[0.0; 3]; n_faces];
        let mut reports = Vec::with_capacity(parts.len());
        for part in parts {
            let done = run(&part.problem, opts, gpu, progress)?;
            for (&v, p) in part.vertices.iter().zip(done.positions) {
                positions[v as usize] = p;
            }
            for (&f, n) in part.faces.iter().zip(done.normals) {
                normals[f as usize] = n;
            }
            reports.push(done.report);
        }
        let report = merge_reports(&reports, parts, n_vertices, n_faces, loose.len());
        Ok(Denoised {
            positions,
            normals,
            report,
        })
    }
}

/// The whole mesh's report from its parts' (see [`Prepared::run`]).
fn merge_reports(
    reports: &[DenoiseReport],
    parts: &[Part],
    n_vertices: usize,
    n_faces: usize,
    n_unreferenced_vertices: usize,
) -> DenoiseReport {
    let largest = (0..parts.len())
        .max_by_key(|&k| (parts[k].faces.len(), usize::MAX - k))
        .unwrap_or(0);
    let mut out = reports[largest].clone();
    out.n_vertices = n_vertices;
    out.n_faces = n_faces;
    out.n_unreferenced_vertices = n_unreferenced_vertices;
    out.n_edges = reports.iter().map(|r| r.n_edges).sum();
    out.n_boundary_edges = reports.iter().map(|r| r.n_boundary_edges).sum();
    out.n_nonmanifold_edges = reports.iter().map(|r| r.n_nonmanifold_edges).sum();
    out.n_inconsistent_edges = reports.iter().map(|r| r.n_inconsistent_edges).sum();
    out.n_degenerate_faces = reports.iter().map(|r| r.n_degenerate_faces).sum();
    out.n_components = reports.iter().map(|r| r.n_components).sum();
    out.n_folded_input = reports.iter().map(|r| r.n_folded_input).sum();
    out.iterations = reports.iter().map(|r| r.iterations).sum();
    out.cg_iterations = reports.iter().map(|r| r.cg_iterations).sum();
    out.cg_max_residual = reports
        .iter()
        .map(|r| r.cg_max_residual)
        .fold(0.0, f64::max);
    out.converged = reports.iter().all(|r| r.converged);
    out.setup_seconds = reports.iter().map(|r| r.setup_seconds).sum();
    out.filter_seconds = reports.iter().map(|r| r.filter_seconds).sum();
    out.vertex_seconds = reports.iter().map(|r| r.vertex_seconds).sum();
    out.fold_repair = reports.iter().filter_map(|r| r.fold_repair).reduce(|a, b| {
        crate::vertex_update::FoldRepair {
            folded_before: a.folded_before + b.folded_before,
            folded_after: a.folded_after + b.folded_after,
            rounds: a.rounds.max(b.rounds),
        }
    });
    out.gpu_stats = reports
        .iter()
        .filter_map(|r| r.gpu_stats)
        .reduce(|mut a, b| {
            a.add(&b);
            a
        });
    out.parts = reports
        .iter()
        .zip(parts)
        .map(|(r, p)| PartSummary {
            n_vertices: p.vertices.len(),
            n_faces: p.faces.len(),
            surface: r.estimate.map_or("", |e| e.surface()).to_string(),
            impulsive: r.estimate.is_some_and(|e| e.impulsive),
            alpha: r.alpha,
            r: r.r,
            planar_restart: r.planar_restart,
            curved_restart: r.curved_restart,
            plain_restart: r.plain_restart,
            detail_restart: r.detail_restart,
            impulse_restart: r.impulse_restart,
            impulse_kept: r.impulse_kept,
            output_passes: r.output_passes,
            iterations: r.iterations,
            converged: r.converged,
            coarse: r.coarse,
            reads_clean: r.reads_clean,
        })
        .collect();
    out.coarse = reports.iter().any(|r| r.coarse);
    out
}
