//! The N-subproblem of Algorithm 1 (eq. 14) as a linear system.
//!
//! Setting the gradient of (14) to zero gives, for the three channels at once,
//!
//! ```text
//! (α S + r Dᵀ L D) N = α S N_in + Dᵀ L (λ + r p)
//! ```
//!
//! The matrix depends on α, r and the geometry only, so it is assembled once per run
//! ([`SystemMatrix`]) and either factored once ([`CholeskySolver`], the paper's choice: a sparse
//! LLᵀ with an approximate-minimum-degree ordering from `faer`) or solved by a warm-started
//! Jacobi-preconditioned conjugate gradient ([`CgSolver`]) that mirrors the GPU kernels
//! step for step.
//!
//! Why faer for the factorisation: nalgebra-sparse's `CscCholesky` has no fill-reducing
//! ordering (measured at 100k faces: 4.1 s and 645 MB to factor), faer's AMD-ordered LLᵀ
//! took 0.15 s and 99 MB. nalgebra-sparse still holds the assembled matrix (CSR), which is
//! what the CG and the GPU upload use.

use crate::error::{Error, Result};
use crate::operators::{Geometry, V3};
use crate::topology::Topology;
use nalgebra_sparse::{CooMatrix, CsrMatrix};
use rayon::prelude::*;

/// `A = α S + r Dᵀ L D`, symmetric positive definite, in CSR form with sorted columns.
#[derive(Debug, Clone)]
pub struct SystemMatrix {
    pub csr: CsrMatrix<f64>,
    /// The diagonal of `A` (the Jacobi preconditioner is its inverse).
    pub diagonal: Vec<f64>,
}

impl SystemMatrix {
    /// Assembles `α S + r Dᵀ L D` for the given topology and geometry.
    pub fn assemble(topo: &Topology, geom: &Geometry, alpha: f64, r: f64) -> Self {
        Self::assemble_weighted(topo, geom, alpha, r, None)
    }

    /// Assembles `α C S + r Dᵀ L D`, `C` the diagonal of per-face fidelity weights (the
    /// identity for `None`; [`crate::filter::NormalFilter::with_fidelity_weights`]).
    pub fn assemble_weighted(
        topo: &Topology,
        geom: &Geometry,
        alpha: f64,
        r: f64,
        weights: Option<&[f64]>,
    ) -> Self {
        let n = topo.n_faces;
        let mut coo = CooMatrix::new(n, n);
        for (f, &s) in geom.areas.iter().enumerate() {
            coo.push(f, f, alpha * s * weights.map_or(1.0, |c| c[f]));
        }
        for (e, &l) in topo.jump_edges.iter().zip(&geom.jump_lengths) {
            let (a, b) = (e.faces[0] as usize, e.faces[1] as usize);
            let w = r * l;
            coo.push(a, a, w);
            coo.push(b, b, w);
            coo.push(a, b, -e.sign * w);
            coo.push(b, a, -e.sign * w);
        }
        let csr = CsrMatrix::from(&coo);
        let mut diagonal = vec![0.0; n];
        for (row, d) in diagonal.iter_mut().enumerate() {
            let lane = csr.row(row);
            if let Ok(k) = lane.col_indices().binary_search(&row) {
                *d = lane.values()[k];
            }
        }
        SystemMatrix { csr, diagonal }
    }

    /// Number of rows (faces).
    pub fn n(&self) -> usize {
        self.csr.nrows()
    }

    /// `y = A x` for three channels at once, rows in parallel.
    pub fn mul(&self, x: &[V3], y: &mut [V3]) {
        let offsets = self.csr.row_offsets();
        let cols = self.csr.col_indices();
        let vals = self.csr.values();
        y.par_iter_mut()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(i, yi)| {
                let mut acc = [0.0; 3];
                for k in offsets[i]..offsets[i + 1] {
                    let (v, xj) = (vals[k], x[cols[k]]);
                    acc[0] += v * xj[0];
                    acc[1] += v * xj[1];
                    acc[2] += v * xj[2];
                }
                *yi = acc;
            });
    }
}

/// What one solve did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveStats {
    /// CG iterations (0 for a direct solve).
    pub iterations: usize,
    /// Largest relative residual `‖b − A x‖ / ‖b‖` over the three channels, when measured.
    pub relative_residual: f64,
}

/// A solver for the fixed N-subproblem matrix with three right-hand sides.
pub trait NSolver: Send {
    /// Solves `A x = b`; `x` holds the warm start on entry (ignored by direct solvers).
    fn solve(&mut self, b: &[V3], x: &mut [V3]) -> Result<SolveStats>;
}

/// Which N-subproblem solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// Sparse LLᵀ with AMD ordering, factored once (exact; the paper's choice).
    Cholesky,
    /// Warm-started Jacobi-preconditioned CG (mirrors the GPU path).
    Cg,
    /// Per pass: [`Cholesky`](Self::Cholesky) where the system is so weakly diagonally
    /// dominant that the Jacobi CG would crawl ([`diagonal_margin`] below
    /// [`AUTO_CHOLESKY_MARGIN`], up to [`AUTO_CHOLESKY_MAX_FACES`] faces), [`Cg`](Self::Cg)
    /// otherwise.
    #[default]
    Auto,
}

/// [`SolverKind::Auto`] factors the matrix below this [`diagonal_margin`]. The Jacobi CG's
/// iterations per ALM step grow like `1 / √margin` (measured, warm started, relative
/// residual 1e-6: fandisk at 0.47 needs 10, the generated part of 1M faces at 0.077 needs 24,
/// a planar cube of 173k faces at r = 24 and 0.002 needs 100), while a factored solve costs
/// about as much as 5–10 CG iterations. At 0.077 the factor already won by 11% (1M faces,
/// 40.9 s against 45.8 s) but took 1.6 × the memory; at 0.002 it won 3.4 × (4.6 s against
/// 15.5 s). So the switch sits below every margin measured on non-planar inputs (0.05 and up).
pub const AUTO_CHOLESKY_MARGIN: f64 = 0.03;

/// [`SolverKind::Auto`] stays with the CG above this many faces: the factor's memory
/// (about 1.4 kB per face at 1M faces, against 0.8 kB for the CG path) is then gigabytes.
pub const AUTO_CHOLESKY_MAX_FACES: usize = 2_000_000;

/// How far `α S + r Dᵀ L D` is from a pure graph Laplacian: `α Σ_τ s_τ / (r Σ_τ Σ_{e ∋ τ} l_e)`,
/// the diagonal's share beyond the off-diagonal sums (0 is singular; a row is strictly
/// dominant by `1 +` its own ratio). The Jacobi CG's convergence follows it.
pub fn diagonal_margin(topo: &Topology, geom: &Geometry, alpha: f64, r: f64) -> f64 {
    let area: f64 = geom.areas.iter().sum();
    let edges: f64 = 2.0 * geom.jump_lengths.iter().sum::<f64>();
    if edges > 0.0 && r > 0.0 && topo.n_faces > 0 {
        alpha * area / (r * edges)
    } else {
        f64::INFINITY
    }
}

impl SolverKind {
    /// The solver [`Auto`](Self::Auto) stands for on this system; the others stand for
    /// themselves.
    pub fn resolve(self, topo: &Topology, geom: &Geometry, alpha: f64, r: f64) -> SolverKind {
        match self {
            SolverKind::Auto
                if topo.n_faces <= AUTO_CHOLESKY_MAX_FACES
                    && diagonal_margin(topo, geom, alpha, r) < AUTO_CHOLESKY_MARGIN =>
            {
                SolverKind::Cholesky
            }
            SolverKind::Auto => SolverKind::Cg,
            other => other,
        }
    }

    /// Whether a run on `n_faces` faces may factor the matrix (for memory estimates).
    pub fn may_factor(self, n_faces: usize) -> bool {
        match self {
            SolverKind::Cholesky => true,
            SolverKind::Cg => false,
            SolverKind::Auto => n_faces <= AUTO_CHOLESKY_MAX_FACES,
        }
    }

    /// How reports name it.
    pub fn describe(self) -> &'static str {
        match self {
            SolverKind::Cholesky => "cholesky (faer, AMD)",
            SolverKind::Cg => "cg (Jacobi, f64)",
            SolverKind::Auto => "auto",
        }
    }
}

impl std::str::FromStr for SolverKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "cholesky" => Ok(SolverKind::Cholesky),
            "cg" => Ok(SolverKind::Cg),
            "auto" => Ok(SolverKind::Auto),
            other => Err(Error::param(
                "solver",
                format!("'{other}' is not one of auto, cholesky, cg"),
            )),
        }
    }
}

/// The exact reference: `A = L Lᵀ` factored once with an approximate-minimum-degree ordering.
pub struct CholeskySolver {
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
    n: usize,
}

impl CholeskySolver {
    /// Factors `a` (its lower triangle is read).
    ///
    /// faer's work is set to run sequentially: its parallel triangular solves with three
    /// right-hand sides were 4× slower than sequential ones on bunny (70k faces, 2 cores:
    /// 10.8 s against 2.5 s for 70 solves), and the factorisation is a small part of the run.
    pub fn new(a: &SystemMatrix) -> Result<Self> {
        use faer::sparse::{SparseColMat, Triplet};
        faer::set_global_parallelism(faer::Par::Seq);
        let n = a.n();
        let mut triplets = Vec::with_capacity(a.csr.nnz() / 2 + n);
        for (row, col, &v) in a.csr.triplet_iter() {
            // CSR of a symmetric matrix read as CSC: entry (row, col) with col <= row is in
            // the lower triangle.
            if col <= row {
                triplets.push(Triplet::new(row, col, v));
            }
        }
        let mat = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
            .map_err(|e| Error::solver(format!("could not build the sparse matrix: {e:?}")))?;
        drop(triplets);
        let llt = mat.sp_cholesky(faer::Side::Lower).map_err(|e| {
            Error::solver(format!(
                "Cholesky factorisation failed ({e:?}): the N-subproblem matrix is not positive definite"
            ))
        })?;
        Ok(CholeskySolver { llt, n })
    }
}

impl NSolver for CholeskySolver {
    fn solve(&mut self, b: &[V3], x: &mut [V3]) -> Result<SolveStats> {
        use faer::linalg::solvers::Solve;
        let mut rhs = faer::Mat::<f64>::from_fn(self.n, 3, |i, c| b[i][c]);
        self.llt.solve_in_place(rhs.as_mut());
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = [rhs[(i, 0)], rhs[(i, 1)], rhs[(i, 2)]];
        }
        Ok(SolveStats::default())
    }
}

/// Warm-started Jacobi-preconditioned CG over the three channels at once.
///
/// Each channel has its own step lengths and stops on its own, when
/// `‖b_c − A x_c‖ ≤ tol · ‖b_c‖`; the loop ends when every channel has. This is the
/// algorithm the GPU runs (`shaders/cg_*.wgsl`), kept in f64 here as the reference.
pub struct CgSolver {
    a: SystemMatrix,
    inv_diag: Vec<f64>,
    /// Relative residual target per channel.
    pub tolerance: f64,
    /// Iteration cap per solve.
    pub max_iterations: usize,
    r: Vec<V3>,
    z: Vec<V3>,
    p: Vec<V3>,
    q: Vec<V3>,
}

impl CgSolver {
    /// A solver over `a` with relative tolerance `tolerance`.
    pub fn new(a: SystemMatrix, tolerance: f64, max_iterations: usize) -> Self {
        let n = a.n();
        let inv_diag = a
            .diagonal
            .iter()
            .map(|&d| if d > 0.0 { 1.0 / d } else { 1.0 })
            .collect();
        CgSolver {
            a,
            inv_diag,
            tolerance,
            max_iterations,
            r: vec![[0.0; 3]; n],
            z: vec![[0.0; 3]; n],
            p: vec![[0.0; 3]; n],
            q: vec![[0.0; 3]; n],
        }
    }
}

/// Per-channel dot products `Σ_i a_i[c] b_i[c]`, the same on any number of threads
/// ([`crate::operators::par_sum`]).
fn dot3(a: &[V3], b: &[V3]) -> V3 {
    crate::operators::par_sum(
        a.len().min(b.len()),
        [0.0; 3],
        |i| {
            let (x, y) = (a[i], b[i]);
            [x[0] * y[0], x[1] * y[1], x[2] * y[2]]
        },
        |s, t| [s[0] + t[0], s[1] + t[1], s[2] + t[2]],
    )
}

impl NSolver for CgSolver {
    fn solve(&mut self, b: &[V3], x: &mut [V3]) -> Result<SolveStats> {
        let tol2 = self.tolerance * self.tolerance;
        let bb = dot3(b, b);
        // r = b − A x
        self.a.mul(x, &mut self.q);
        self.r
            .par_iter_mut()
            .zip(b)
            .zip(&self.q)
            .for_each(|((r, b), q)| *r = [b[0] - q[0], b[1] - q[1], b[2] - q[2]]);
        let inv = &self.inv_diag;
        self.z
            .par_iter_mut()
            .zip(&self.r)
            .zip(inv)
            .for_each(|((z, r), d)| *z = [r[0] * d, r[1] * d, r[2] * d]);
        self.p.copy_from_slice(&self.z);
        let mut rz = dot3(&self.r, &self.z);
        let mut rr = dot3(&self.r, &self.r);
        let mut active = [true; 3];
        let mut iterations = 0;
        loop {
            for c in 0..3 {
                if rr[c] <= tol2 * bb[c] || bb[c] == 0.0 {
                    active[c] = false;
                }
            }
            if !active.iter().any(|&a| a) || iterations >= self.max_iterations {
                break;
            }
            self.a.mul(&self.p, &mut self.q);
            let pq = dot3(&self.p, &self.q);
            let mut step = [0.0; 3];
            for c in 0..3 {
                if active[c] && pq[c] > 0.0 {
                    step[c] = rz[c] / pq[c];
                }
            }
            // One pass: x += a p, r −= a q, z = D⁻¹ r, and the sums r·z, r·r (partial sums
            // over the fixed chunks of `par_sum`, added in order: the same on any number of
            // threads).
            let chunk = crate::operators::SUM_CHUNK;
            let partials: Vec<([f64; 3], [f64; 3])> = x
                .par_chunks_mut(chunk)
                .zip(self.r.par_chunks_mut(chunk))
                .zip(self.z.par_chunks_mut(chunk))
                .zip(self.p.par_chunks(chunk))
                .zip(self.q.par_chunks(chunk))
                .zip(inv.par_chunks(chunk))
                .map(|(((((x, r), z), p), q), d)| {
                    let mut rz = [0.0; 3];
                    let mut rr = [0.0; 3];
                    for i in 0..x.len() {
                        for c in 0..3 {
                            x[i][c] += step[c] * p[i][c];
                            r[i][c] -= step[c] * q[i][c];
                            z[i][c] = r[i][c] * d[i];
                            rz[c] += r[i][c] * z[i][c];
                            rr[c] += r[i][c] * r[i][c];
                        }
                    }
                    (rz, rr)
                })
                .collect();
            let (rz_new, rr_new) =
                partials
                    .into_iter()
                    .fold(([0.0; 3], [0.0; 3]), |(a, b), (c, d)| {
                        (
                            [a[0] + c[0], a[1] + c[1], a[2] + c[2]],
                            [b[0] + d[0], b[1] + d[1], b[2] + d[2]],
                        )
                    });
            rr = rr_new;
            let mut beta = [0.0; 3];
            for c in 0..3 {
                if active[c] && rz[c] > 0.0 {
                    beta[c] = rz_new[c] / rz[c];
                }
            }
            self.p.par_iter_mut().zip(&self.z).for_each(|(p, z)| {
                for c in 0..3 {
                    p[c] = z[c] + beta[c] * p[c];
                }
            });
            rz = rz_new;
            iterations += 1;
        }
        let relative_residual = (0..3)
            .map(|c| {
                if bb[c] > 0.0 {
                    (rr[c] / bb[c]).sqrt()
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        if !relative_residual.is_finite() {
            return Err(Error::solver("CG produced a non-finite residual"));
        }
        Ok(SolveStats {
            iterations,
            relative_residual,
        })
    }
}
