//! Normal filtering by weighted vectorial TV (eq. 8), minimised with the augmented
//! Lagrangian method of Sec. 4.2 (Algorithm 1), in f64 on the CPU.
//!
//! One iteration `k`, with λ and p living on the jump edges:
//! 1. N-subproblem (eq. 14): solve `(α S + r Dᵀ L D) N = α S N_in + Dᵀ L (λ + r p)`, then
//!    normalise every face normal ([`crate::solver`]).
//! 2. Weights (eq. 9) from the current N: `w_e = exp(−‖[N]_e‖⁴)` ([`weights`]).
//! 3. p-subproblem (eq. 15), edge by edge: shrinkage of `v_e = [N]_e − λ_e / r` by `w_e / r`
//!    ([`shrink`]).
//! 4. Multiplier: `λ ← λ + r (p − D N)` ([`update_multiplier`]).
//! 5. Stop when `‖N^k − N^{k−1}‖²_V < ε` or after `K` iterations (or, as an option, softly:
//!    [`FilterParams::stop_ramp`], [`SoftStop`]; not in the paper).
//!
//! Initialisation: λ = 0, p = 0, N^{-1} = 0. Each step is a free function so that the GPU
//! kernels can be checked against it one by one.

use crate::error::{Error, Result};
use crate::operators::{self, dist2_v, norm, transpose_jump_weighted, Geometry, V3};
use crate::solver::{CgSolver, CholeskySolver, NSolver, SolveStats, SolverKind, SystemMatrix};
use crate::topology::Topology;
use rayon::prelude::*;

/// Default of [`FilterParams::reweight_iterations`]: measured on the 21 inputs of
/// `../shared/data` (README "Parameters"): 25, 30 and 40 all lowered the mean error against
/// reweighting every iteration; 40 lowered it most.
pub const REWEIGHT_ITERATIONS: usize = 40;

/// Default of [`FilterParams::min_iterations`]: 0, the paper's stop. Holding the stop to
/// iteration 20 (with the weights held after 20) was measured as the default and left out
/// (README "Parameters"): better on meshes outside `../shared/data`, worse on it and on
/// generated shapes whose restarts and keeps are read on the first pass's output.
pub const MIN_ITERATIONS: usize = 0;

/// Default of [`FilterParams::stop_ramp`]: 1, the paper's hard stop. A soft stop over a factor
/// 2 (or 1.5) either side of ε was measured as the default and left out (README "Parameters",
/// "A soft ε stop"): it ends the largest jump with α and r (the airplane with 10% of its
/// vertices moved: 1.17–1.26° over α 130–160, where the hard stop jumps between 1.29° and
/// 2.28°), but with the rule fitted to the hard stop it cost the meshes outside
/// `../shared/data` 0.9% (0.2% at 1.5), and more of them moved by over 5% under α, r ± 5%.
pub const STOP_RAMP: f64 = 1.0;

/// Default of [`FilterParams::drift_factor`]. Where a run reaches the cap K, its last change
/// over the least it had reads how far it drifted from its most settled iterate: on a
/// 360-vertex torus with 5% of its vertices moved (α 10, r 0.05) the change falls to
/// 5.7·10⁻⁵ at iteration 17 and climbs to 1.6 by the cap (a ratio of 28,000), where the
/// output is 5.77° from the clean normals against 0.59° at iteration 17. 50 is over the
/// ratios of the runs that only wander near their least on the 21 inputs of `../shared/data`
/// (bunny with 10% moved: 11–43; bunny σ = 0.3: 1.1), whose outputs it leaves bit for bit;
/// at 10 or 1 those change too, and lose. 50 and 100 were measured on the other sets (README
/// "The method, as implemented", "Runs that drift away").
pub const DRIFT_FACTOR: f64 = 50.0;

/// Parameters of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterParams {
    /// Fidelity weight α of eq. (8) (units 1/length: set for the normalised mesh).
    pub alpha: f64,
    /// Penalty r of the augmented Lagrangian (eq. 11).
    pub r: f64,
    /// Iteration cap K (the paper: 70).
    pub max_iterations: usize,
    /// Stopping threshold ε on `‖N^k − N^{k−1}‖²_V` (the paper: 1e-5).
    pub eps: f64,
    /// ALM iterations whose weights w_e (eq. 9) are recomputed from the current N (the
    /// paper's Remark does so every iteration); after these the weights stay fixed. Not in
    /// the paper: with the weights moving, the change `‖N^k − N^{k−1}‖²_V` of a mesh with
    /// near-threshold edges oscillates around ε instead of falling, so the stopping iteration
    /// (and the result) jumped with tiny changes of α or r; with them fixed the rest is a
    /// convex weighted-TV problem whose ALM settles. `>= max_iterations` is the paper exactly.
    pub reweight_iterations: usize,
    /// ALM iterations run before the ε stop is read (the paper, and the default: 0). While the
    /// weights move, the change `‖N^k − N^{k−1}‖²_V` measures edges switching across the
    /// shrinkage threshold as much as convergence, and where it dips under ε by chance the
    /// run stops there, so the output can jump with α and r. On an airplane with 10% of its
    /// vertices moved by σ = 0.5 (r = 0.0875) it dipped to 0.98·10⁻⁵ at α = 145.7 (1.29°)
    /// and to 1.005·10⁻⁵ at α = 142, which ran on to 2.19°; with 20 here and the weights
    /// held after 20, α = 130–160 give 1.35–1.54°.
    pub min_iterations: usize,
    /// How soft the ε stop is (not in the paper; 1, the default, is its hard stop). Each
    /// iteration `k` from
    /// [`FilterParams::min_iterations`] on stops the run with the weight
    /// [`FilterParams::stop_weight`]: 0 for a change over `ε · stop_ramp`, 1 under
    /// `ε / stop_ramp`, ½ at ε, smooth in the change's logarithm between; the output is the
    /// normals where the run would stop, averaged over those weights ([`SoftStop`]). With the
    /// hard stop a change that dips to 0.98 ε ends the run where 1.01 ε does not, and the
    /// output jumps with α and r (the airplane above: 1.29° and 2.19°); with the weights the
    /// output follows the change, and so α and r, continuously.
    pub stop_ramp: f64,
    /// How far past its most settled iterate a run that reaches the cap K may have drifted
    /// before that iterate is taken instead of the cap's (not in the paper; `f64::INFINITY`
    /// is the paper's, the normals at K). Where the run ends at K without meeting ε and its
    /// last change `‖N^K − N^{K−1}‖²_V` is over `drift_factor` times the least change of the
    /// run, the output is the normals of the iteration with that least change
    /// ([`Settled`]). With the weights held (and even before), the normalisation of the
    /// N-subproblem's solution keeps Algorithm 1 from being a convex ALM, and on some meshes
    /// its change falls near ε and then grows by orders of magnitude: the field drifts away
    /// from the minimiser it was nearing. Only runs that reach the cap are touched; with the
    /// soft stop ([`FilterParams::stop_ramp`] > 1) only those whose soft stop took no weight.
    pub drift_factor: f64,
    /// N-subproblem solver.
    pub solver: SolverKind,
    /// CG relative residual target per channel.
    pub cg_tolerance: f64,
    /// CG iteration cap per solve.
    pub cg_max_iterations: usize,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            alpha: 100.0,
            r: 0.1,
            max_iterations: 70,
            eps: 1e-5,
            reweight_iterations: REWEIGHT_ITERATIONS,
            min_iterations: MIN_ITERATIONS,
            stop_ramp: STOP_RAMP,
            drift_factor: DRIFT_FACTOR,
            solver: SolverKind::Auto,
            cg_tolerance: 1e-6,
            cg_max_iterations: 500,
        }
    }
}

impl FilterParams {
    /// The weight with which the run stops after ALM iteration `k` (from 0) with `change`
    /// ([`FilterParams::stop_ramp`]): 0 before iteration [`FilterParams::min_iterations`];
    /// with a ramp of 1, 1 under ε and 0 otherwise (the paper's stop); else the smoothstep
    /// of `u = (1 − log(change / ε) / log(ramp)) / 2` clamped to [0, 1].
    pub fn stop_weight(&self, k: usize, change: f64) -> f64 {
        if k + 1 < self.min_iterations {
            return 0.0;
        }
        if self.stop_ramp <= 1.0 || self.eps <= 0.0 {
            return if change < self.eps { 1.0 } else { 0.0 };
        }
        if change <= 0.0 {
            return 1.0;
        }
        let u = (0.5 - 0.5 * (change / self.eps).ln() / self.stop_ramp.ln()).clamp(0.0, 1.0);
        u * u * (3.0 - 2.0 * u)
    }

    /// Checks every value's domain before any work starts.
    pub fn validate(&self) -> Result<()> {
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return Err(Error::param(
                "alpha",
                format!("must be a finite number > 0, got {}", self.alpha),
            ));
        }
        if !(self.r.is_finite() && self.r > 0.0) {
            return Err(Error::param(
                "r",
                format!("must be a finite number > 0, got {}", self.r),
            ));
        }
        if self.max_iterations == 0 {
            return Err(Error::param("max-iters", "must be at least 1"));
        }
        if self.reweight_iterations == 0 {
            return Err(Error::param("reweight-iters", "must be at least 1"));
        }
        if !(self.stop_ramp.is_finite() && self.stop_ramp >= 1.0) {
            return Err(Error::param(
                "stop-ramp",
                format!("must be a finite number >= 1, got {}", self.stop_ramp),
            ));
        }
        if self.drift_factor.is_nan() || self.drift_factor < 1.0 {
            return Err(Error::param(
                "drift-factor",
                format!(
                    "must be a number >= 1 (inf: never), got {}",
                    self.drift_factor
                ),
            ));
        }
        if !(self.eps.is_finite() && self.eps >= 0.0) {
            return Err(Error::param(
                "eps",
                format!("must be a finite number >= 0, got {}", self.eps),
            ));
        }
        if !(self.cg_tolerance.is_finite() && self.cg_tolerance > 0.0 && self.cg_tolerance < 1.0) {
            return Err(Error::param(
                "cg-tol",
                format!("must be in (0, 1), got {}", self.cg_tolerance),
            ));
        }
        if self.cg_max_iterations == 0 {
            return Err(Error::param("cg-max-iters", "must be at least 1"));
        }
        Ok(())
    }
}

/// What the filter did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FilterReport {
    /// ALM iterations done.
    pub iterations: usize,
    /// `‖N^k − N^{k−1}‖²_V` at the last iteration.
    pub final_change: f64,
    /// True when the stopping rule (not the cap K) ended the loop.
    pub converged: bool,
    /// The solver that ran (never [`SolverKind::Auto`] on the CPU: what it resolved to).
    pub solver: SolverKind,
    /// CG iterations over all solves (0 for Cholesky).
    pub cg_iterations: usize,
    /// Largest CG relative residual seen at the end of a solve.
    pub cg_max_residual: f64,
    /// Seconds spent assembling and factoring (or preparing) the solver.
    pub setup_seconds: f64,
    /// Seconds spent in the ALM iterations.
    pub iterate_seconds: f64,
    /// The share of the output from iterations before the last ([`SoftStop`]).
    pub blended_share: f64,
    /// Where the run reached the cap K and had drifted over [`FilterParams::drift_factor`]
    /// past its most settled iterate: that iterate's number (1-based, as `iterations`), whose
    /// normals are the output. `None` otherwise.
    pub settled_at: Option<usize>,
}

/// The most settled iterate of a run: the iteration with the least change
/// `‖N^k − N^{k−1}‖²_V` so far ([`FilterParams::drift_factor`]). The CPU filter keeps its
/// normals on the host, the GPU filter in a device buffer; both ask it when to copy them and,
/// at the end, whether to output them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    least: f64,
    at: usize,
}

impl Default for Settled {
    fn default() -> Self {
        Settled {
            least: f64::INFINITY,
            at: 0,
        }
    }
}

impl Settled {
    /// Takes iteration `k`'s (0-based) change; returns whether it is the least so far (its
    /// normals are then to be kept).
    pub fn observe(&mut self, k: usize, change: f64) -> bool {
        if change < self.least {
            self.least = change;
            self.at = k;
            true
        } else {
            false
        }
    }

    /// The least change seen (infinite before any).
    pub fn least(&self) -> f64 {
        self.least
    }

    /// Ends a run's report: its [`FilterReport::blended_share`] from `stop` and, where the run
    /// reached the cap with no soft-stop weight taken and drifted over `factor` past its most
    /// settled iterate, [`FilterReport::settled_at`] ([`Settled::fallback`]).
    pub fn conclude(&self, report: &mut FilterReport, stop: &SoftStop, factor: f64) {
        report.blended_share = stop.blended_share();
        if !report.converged && report.blended_share == 0.0 {
            report.settled_at = self
                .fallback(report.iterations, report.final_change, factor)
                .map(|k| k + 1);
        }
    }

    /// For a run that ended after `iterations` with `final_change`, not meeting ε and with no
    /// soft-stop weight taken: the 0-based iteration whose normals to output instead of the
    /// last, where the last change is over `factor` times the least. `None` to keep the last.
    pub fn fallback(&self, iterations: usize, final_change: f64, factor: f64) -> Option<usize> {
        let drifted = final_change > factor * self.least;
        (drifted && self.least.is_finite() && self.at + 1 < iterations).then_some(self.at)
    }
}

/// The soft ε stop ([`FilterParams::stop_ramp`]): the output is the expected normals of a run
/// that stops after each iteration with its [`FilterParams::stop_weight`] `t_k`, i.e.
/// `Σ_k t_k Π_{j<k} (1 − t_j) N^k`, the mass left at the last iteration going to its normals,
/// then normalised face by face. A weight of 1 ends the run; with weights of 0 and 1 only (a
/// ramp of 1) the output is the normals where the run stopped, as the paper's. The CPU and the
/// GPU filter share it.
#[derive(Debug, Clone)]
pub struct SoftStop {
    sum: Option<Vec<V3>>,
    remaining: f64,
}

impl Default for SoftStop {
    fn default() -> Self {
        SoftStop {
            sum: None,
            remaining: 1.0,
        }
    }
}

impl SoftStop {
    /// Whether an iteration of stop weight `t` needs its normals passed to [`SoftStop::add`]
    /// (0 < t < 1; a GPU run reads them back only then).
    pub fn needs_normals(t: f64) -> bool {
        t > 0.0 && t < 1.0
    }

    /// Takes iteration weight `t` and, where [`SoftStop::needs_normals`], its normals;
    /// returns whether the run stops here (t ≥ 1: the mass left goes to these normals, which
    /// are the last ones, passed to [`SoftStop::finish`]).
    pub fn add(&mut self, t: f64, normals: Option<&[V3]>) -> bool {
        if t >= 1.0 {
            return true;
        }
        if let (true, Some(n)) = (Self::needs_normals(t), normals) {
            let w = self.remaining * t;
            let sum = self.sum.get_or_insert_with(|| vec![[0.0; 3]; n.len()]);
            sum.par_iter_mut().zip(n).for_each(|(s, x)| {
                for c in 0..3 {
                    s[c] += w * x[c];
                }
            });
            self.remaining -= w;
        }
        false
    }

    /// The share of the output from iterations before the last (0 for the paper's stop).
    pub fn blended_share(&self) -> f64 {
        1.0 - self.remaining
    }

    /// The output from the run's `last` normals (of the iteration it stopped at, or of the
    /// cap K): `last` itself where no earlier iteration took any weight.
    pub fn finish(self, last: Vec<V3>) -> Vec<V3> {
        let Some(mut sum) = self.sum else {
            return last;
        };
        let w = self.remaining;
        sum.par_iter_mut().zip(&last).for_each(|(s, x)| {
            for c in 0..3 {
                s[c] += w * x[c];
            }
        });
        normalize(&mut sum);
        sum
    }
}

/// The weight of eq. (9) for one jump: `w_e = exp(−‖[N]_e‖⁴)`.
#[inline]
pub fn weight(j: V3) -> f64 {
    let n2 = j[0] * j[0] + j[1] * j[1] + j[2] * j[2];
    (-(n2 * n2)).exp()
}

/// The shrinkage of eq. (15) for one edge: with `v = [N]_e − λ_e / r`,
/// `p_e = (1 − w_e / (r ‖v‖)) v` if `‖v‖ > w_e / r`, else 0.
#[inline]
pub fn shrink_one(j: V3, l: V3, we: f64, r: f64) -> V3 {
    let v = [j[0] - l[0] / r, j[1] - l[1] / r, j[2] - l[2] / r];
    let nv = norm(v);
    let t = we / r;
    if nv > t {
        let s = 1.0 - t / nv;
        [s * v[0], s * v[1], s * v[2]]
    } else {
        [0.0; 3]
    }
}

/// Weights of eq. (9) from jumps, edge by edge ([`weight`]).
pub fn weights(jumps: &[V3]) -> Vec<f64> {
    jumps.par_iter().map(|&j| weight(j)).collect()
}

/// The p-subproblem (eq. 15) edge by edge: with `v = [N]_e − λ_e / r`,
/// `p_e = (1 − w_e / (r ‖v‖)) v` if `‖v‖ > w_e / r`, else 0.
pub fn shrink(jumps: &[V3], lambda: &[V3], w: &[f64], r: f64) -> Vec<V3> {
    jumps
        .par_iter()
        .zip(lambda)
        .zip(w)
        .map(|((&j, &l), &we)| shrink_one(j, l, we, r))
        .collect()
}

/// The multiplier update `λ ← λ + r (p − D N)`.
pub fn update_multiplier(lambda: &mut [V3], p: &[V3], jumps: &[V3], r: f64) {
    lambda
        .par_iter_mut()
        .zip(p)
        .zip(jumps)
        .for_each(|((l, p), j)| {
            for c in 0..3 {
                l[c] += r * (p[c] - j[c]);
            }
        });
}

/// The right-hand side of the N-subproblem: `α S N_in + Dᵀ L (λ + r p)`.
pub fn rhs(
    topo: &Topology,
    geom: &Geometry,
    n_in: &[V3],
    lambda: &[V3],
    p: &[V3],
    alpha: f64,
    r: f64,
) -> Vec<V3> {
    let q: Vec<V3> = lambda
        .par_iter()
        .zip(p)
        .map(|(l, p)| [l[0] + r * p[0], l[1] + r * p[1], l[2] + r * p[2]])
        .collect();
    let mut b = transpose_jump_weighted(topo, &geom.jump_lengths, &q);
    b.par_iter_mut()
        .zip(n_in)
        .zip(&geom.areas)
        .for_each(|((b, n), &s)| {
            for c in 0..3 {
                b[c] += alpha * s * n[c];
            }
        });
    b
}

/// Normalises every row to unit length; a (near) zero row stays zero (a degenerate face
/// with no neighbours has no direction to take).
pub fn normalize(n: &mut [V3]) {
    n.par_iter_mut().for_each(|v| {
        let l = norm(*v);
        if l > 1e-300 && l.is_finite() {
            *v = [v[0] / l, v[1] / l, v[2] / l];
        } else {
            *v = [0.0; 3];
        }
    });
}

/// Checks per-face fidelity factors `c_τ` of eq. (8) before any work starts: `None` (the
/// paper, every `c_τ = 1`) or `n_faces` finite numbers > 0, else an [`Error::param`]. A zero
/// factor would leave a face with no fidelity term and the system of eq. (14) singular where
/// the face has no jump edges; a negative or non-finite one is no weight at all. The CPU
/// ([`NormalFilter::with_fidelity_weights`]) and the GPU filter
/// ([`crate::gpu::GpuFilter::with_fidelity_weights`]) both call it, so they refuse the same inputs.
pub(crate) fn validate_fidelity_weights(weights: Option<&[f64]>, n_faces: usize) -> Result<()> {
    if let Some(w) = weights {
        if w.len() != n_faces || w.iter().any(|&c| !(c.is_finite() && c > 0.0)) {
            return Err(Error::param(
                "fidelity weights",
                format!("must be {n_faces} finite positive numbers, one per face"),
            ));
        }
    }
    Ok(())
}

/// The state of Algorithm 1 between iterations.
#[derive(Debug, Clone)]
pub struct AlmState {
    pub normals: Vec<V3>,
    pub lambda: Vec<V3>,
    pub p: Vec<V3>,
    /// The weights w_e of the last iteration that recomputed them.
    pub weights: Vec<f64>,
}

/// A stateful normal filter over one mesh: the system is assembled and the solver prepared
/// (factored) once, and then reused for every iteration (and every call of [`run`](Self::run)
/// with the same α and r).
pub struct NormalFilter<'a> {
    topo: &'a Topology,
    geom: &'a Geometry,
    params: FilterParams,
    kind: SolverKind,
    solver: Box<dyn NSolver + 'a>,
    /// `Dᵀ L` as a CSR matrix (faces × jump edges), so the right-hand side is one SpMV.
    dtl: nalgebra_sparse::CsrMatrix<f64>,
    /// Per-face factors `c_τ` of the fidelity term (`α Σ_τ c_τ s_τ ‖N_τ − N_in,τ‖²`), or
    /// `None` for the paper's eq. (8), every `c_τ = 1` ([`NormalFilter::with_fidelity_weights`]).
    fidelity_weights: Option<Vec<f64>>,
    /// `α S N_in` (with `S` scaled by the fidelity weights), fixed for the run once `N_in` is known.
    fidelity: Vec<V3>,
    /// Scratch: `λ + r p` on edges and the right-hand side on faces.
    q: Vec<V3>,
    b: Vec<V3>,
    previous: Vec<V3>,
    setup_seconds: f64,
}

/// `Dᵀ L` as a CSR matrix: row τ holds `d_{e,τ} l_e` for each jump edge e of τ
/// (`d = +1` on `τ1`, `−σ_e` on `τ2`).
fn transpose_jump_matrix(
    topo: &Topology,
    geom: &Geometry,
) -> Result<nalgebra_sparse::CsrMatrix<f64>> {
    let n = topo.n_faces;
    let offsets: Vec<usize> = topo.face_jump_offsets.iter().map(|&o| o as usize).collect();
    let cols: Vec<usize> = topo.face_jumps.iter().map(|&j| j as usize).collect();
    let vals = operators::face_jump_coefficients(topo, &geom.jump_lengths);
    // face_jumps lists each face's jump edges in increasing order, so the CSR data is valid.
    nalgebra_sparse::CsrMatrix::try_from_csr_data(n, topo.jump_edges.len(), offsets, cols, vals)
        .map_err(|e| Error::solver(format!("could not build the D^T L matrix: {e}")))
}

impl<'a> NormalFilter<'a> {
    /// Assembles `α S + r Dᵀ L D` and prepares the chosen solver.
    pub fn new(topo: &'a Topology, geom: &'a Geometry, params: FilterParams) -> Result<Self> {
        Self::with_fidelity_weights(topo, geom, params, None)
    }

    /// As [`NormalFilter::new`], with the fidelity term of eq. (8) weighed face by face:
    /// `α Σ_τ c_τ s_τ ‖N_τ − N_in,τ‖²` for `weights[τ] = c_τ > 0` (not in the paper). A face
    /// whose input normal is known to be exact (all its vertices unmoved by impulsive noise)
    /// is held by a large `c_τ`, and a face whose input normal is noise is left to the TV term
    /// by a small one ([`crate::params::held_face_weights`]). The stop still weighs the change
    /// by the face areas alone, so that it reads the same field as the unweighted run's.
    pub fn with_fidelity_weights(
        topo: &'a Topology,
        geom: &'a Geometry,
        params: FilterParams,
        weights: Option<&[f64]>,
    ) -> Result<Self> {
        params.validate()?;
        validate_fidelity_weights(weights, topo.n_faces)?;
        let t0 = std::time::Instant::now();
        let a = SystemMatrix::assemble_weighted(topo, geom, params.alpha, params.r, weights);
        let kind = params.solver.resolve(topo, geom, params.alpha, params.r);
        let solver: Box<dyn NSolver> = match kind {
            SolverKind::Cholesky => Box::new(CholeskySolver::new(&a)?),
            SolverKind::Cg | SolverKind::Auto => Box::new(CgSolver::new(
                a,
                params.cg_tolerance,
                params.cg_max_iterations,
            )),
        };
        let dtl = transpose_jump_matrix(topo, geom)?;
        let (t, e) = (topo.n_faces, topo.jump_edges.len());
        Ok(NormalFilter {
            topo,
            geom,
            params,
            kind,
            solver,
            dtl,
            fidelity_weights: weights.map(<[f64]>::to_vec),
            fidelity: Vec::new(),
            q: vec![[0.0; 3]; e],
            b: vec![[0.0; 3]; t],
            previous: vec![[0.0; 3]; t],
            setup_seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// Initial state: λ = 0, p = 0, N = N_in (the warm start of the first CG solve).
    pub fn initial_state(&self, n_in: &[V3]) -> AlmState {
        let e = self.topo.jump_edges.len();
        AlmState {
            normals: n_in.to_vec(),
            lambda: vec![[0.0; 3]; e],
            p: vec![[0.0; 3]; e],
            weights: vec![0.0; e],
        }
    }

    /// ALM iteration `k` (from 0) in place; returns `‖N^k − N^{k−1}‖²_V` and the solve's
    /// stats. The weights are recomputed while `k < reweight_iterations`.
    ///
    /// The same steps as [`rhs`], [`normalize`], [`operators::jump`], [`weights`], [`shrink`] and
    /// [`update_multiplier`] (which the GPU kernels are checked against), fused into one pass
    /// over the faces and one over the edges, with no allocation.
    pub fn step(
        &mut self,
        n_in: &[V3],
        state: &mut AlmState,
        k: usize,
    ) -> Result<(f64, SolveStats)> {
        let (alpha, r) = (self.params.alpha, self.params.r);
        let first = k == 0;
        let reweight = k < self.params.reweight_iterations;
        if self.fidelity.len() != n_in.len() {
            let c = self.fidelity_weights.as_deref();
            self.fidelity = n_in
                .par_iter()
                .zip(&self.geom.areas)
                .enumerate()
                .map(|(i, (n, &s))| {
                    let a = alpha * s * c.map_or(1.0, |c| c[i]);
                    [a * n[0], a * n[1], a * n[2]]
                })
                .collect();
        }
        // b = α S N_in + Dᵀ L (λ + r p)
        self.q
            .par_iter_mut()
            .zip(&state.lambda)
            .zip(&state.p)
            .for_each(|((q, l), p)| *q = [l[0] + r * p[0], l[1] + r * p[1], l[2] + r * p[2]]);
        let (offsets, cols, vals) = (
            self.dtl.row_offsets(),
            self.dtl.col_indices(),
            self.dtl.values(),
        );
        let q = &self.q;
        self.b
            .par_iter_mut()
            .with_min_len(1024)
            .zip(&self.fidelity)
            .enumerate()
            .for_each(|(i, (b, fid))| {
                let mut acc = *fid;
                for k in offsets[i]..offsets[i + 1] {
                    let (v, x) = (vals[k], q[cols[k]]);
                    acc[0] += v * x[0];
                    acc[1] += v * x[1];
                    acc[2] += v * x[2];
                }
                *b = acc;
            });
        self.previous.copy_from_slice(&state.normals);
        let stats = self.solver.solve(&self.b, &mut state.normals)?;
        normalize(&mut state.normals);
        // Edge pass: jump, weight (9), shrinkage (15), multiplier update.
        let topo = self.topo;
        let normals = &state.normals;
        state
            .p
            .par_iter_mut()
            .with_min_len(1024)
            .zip(&mut state.lambda)
            .zip(&mut state.weights)
            .zip(&topo.jump_edges)
            .for_each(|(((p, l), w), e)| {
                let (a, b) = (normals[e.faces[0] as usize], normals[e.faces[1] as usize]);
                let j = [
                    a[0] - e.sign * b[0],
                    a[1] - e.sign * b[1],
                    a[2] - e.sign * b[2],
                ];
                if reweight {
                    *w = weight(j);
                }
                *p = shrink_one(j, *l, *w, r);
                for c in 0..3 {
                    l[c] += r * (p[c] - j[c]);
                }
            });
        // N^{-1} = 0, so the first change is ‖N^0‖²_V.
        let change = if first {
            operators::inner_v(self.geom, &state.normals, &state.normals)
        } else {
            dist2_v(self.geom, &state.normals, &self.previous)
        };
        Ok((change, stats))
    }

    /// Runs Algorithm 1 from `n_in`; `progress(k)` is called after each iteration.
    pub fn run(
        &mut self,
        n_in: &[V3],
        mut progress: impl FnMut(usize),
    ) -> Result<(Vec<V3>, FilterReport)> {
        let t0 = std::time::Instant::now();
        let mut state = self.initial_state(n_in);
        let mut report = FilterReport {
            solver: self.kind,
            setup_seconds: self.setup_seconds,
            ..Default::default()
        };
        let mut stop = SoftStop::default();
        let mut settled = Settled::default();
        let mut settled_normals: Vec<V3> = Vec::new();
        let track = self.params.drift_factor.is_finite();
        for k in 0..self.params.max_iterations {
            let (change, stats) = self.step(n_in, &mut state, k)?;
            report.iterations = k + 1;
            report.final_change = change;
            report.cg_iterations += stats.iterations;
            report.cg_max_residual = report.cg_max_residual.max(stats.relative_residual);
            progress(k + 1);
            if !change.is_finite() {
                return Err(Error::solver(
                    "the normal filter diverged (non-finite normals)",
                ));
            }
            if track && settled.observe(k, change) {
                settled_normals.clone_from(&state.normals);
            }
            if stop.add(self.params.stop_weight(k, change), Some(&state.normals)) {
                report.converged = true;
                break;
            }
        }
        settled.conclude(&mut report, &stop, self.params.drift_factor);
        let normals = if report.settled_at.is_some() {
            settled_normals
        } else {
            stop.finish(state.normals)
        };
        report.iterate_seconds = t0.elapsed().as_secs_f64();
        Ok((normals, report))
    }
}
