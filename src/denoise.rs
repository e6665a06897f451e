//! The whole method in one place: normalise, estimate parameters, filter the normals
//! (Algorithm 1), update the vertices (Sun et al.), map back — on the CPU or the GPU.
//!
//! [`denoise`] is the one-call entry point; [`Problem`] is the prepared mesh (topology and
//! normalised geometry) that both backends and the parity tools share.

use crate::error::{Error, Result};
use crate::filter::{FilterParams, NormalFilter};
use crate::mesh::Mesh;
use crate::operators::{Geometry, V3};
use crate::params::{estimate, Estimate, Normalization};
use crate::solver::SolverKind;
use crate::topology::Topology;
use std::sync::Arc;
use std::time::Instant;

/// Rounds of fold repair and vertex-update steps per round (see
/// [`crate::vertex_update::repair_folds`]).
const FOLD_REPAIR_ROUNDS: usize = 10;
const FOLD_REPAIR_SUN_ITERATIONS: usize = 5;

/// An input normal is taken as folded over when it makes more than 105° with the smoothed
/// normal of its neighbourhood (cosine below −0.25), well past the creases the smoothing
/// blurs. Measured: at 0 (90°) fandisk σ = 0.3 lost 5%; at −0.5 igea iso σ = 0.3 lost 7%.
const FOLD_COS: f64 = -0.25;

/// Default number of passes ([`DenoiseOptions::passes`]). A second pass removes what noise
/// the first left: measured on the 21 inputs of `../shared/data` (α₂ = 4α, same r, with the
/// one-pass rule), it lowered the MSAE on 17 (by up to 18%, fandisk iso σ = 0.3) and raised
/// it by at most 0.2% on the others. It mostly stops within a few ALM iterations, its input
/// being close to its answer. A third pass (16 α) gained another 0.4–1.6% on six inputs (iso
/// σ = 0.2–0.3, impulsive) for 2–4 more iterations; the rule is fitted for two (`--passes 3`
/// is there to try).
pub const PASSES: usize = 2;

/// The factor on α from one pass to the next: the later pass's input is much less noisy, so
/// it keeps closer to it. Measured over the 21 inputs (factors 2, 3, 4, 6, 10), 4 gave the
/// lowest geometric mean MSAE; 2 made six inputs worse.
pub const REFINE_ALPHA_FACTOR: f64 = 4.0;

/// Where the normal filter and the vertex update run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// f64 on the CPU (the reference).
    #[default]
    Cpu,
    /// f32 WGSL compute shaders through wgpu; an error when no adapter exists.
    Gpu,
    /// The GPU when an adapter exists, else the CPU (the choice is reported).
    Auto,
}

impl std::str::FromStr for Backend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "cpu" => Ok(Backend::Cpu),
            "gpu" => Ok(Backend::Gpu),
            "auto" => Ok(Backend::Auto),
            other => Err(Error::param(
                "backend",
                format!("'{other}' is not one of cpu, gpu, auto"),
            )),
        }
    }
}

/// Options of a denoising run. `None` for α or r means "estimate from the input".
#[derive(Debug, Clone, PartialEq)]
pub struct DenoiseOptions {
    pub alpha: Option<f64>,
    pub r: Option<f64>,
    pub max_iterations: usize,
    pub eps: f64,
    /// See [`FilterParams::reweight_iterations`].
    pub reweight_iterations: usize,
    /// See [`FilterParams::min_iterations`].
    pub min_iterations: usize,
    /// See [`FilterParams::stop_ramp`].
    pub stop_ramp: f64,
    /// See [`FilterParams::drift_factor`].
    pub drift_factor: f64,
    pub vertex_iterations: usize,
    pub solver: SolverKind,
    pub backend: Backend,
    pub cg_tolerance: f64,
    pub cg_max_iterations: usize,
    /// Unfold triangles the vertex update left folded over ([`crate::vertex_update::repair_folds`];
    /// not in the paper). On by default.
    pub repair_folds: bool,
    /// Weight the faces of the vertex update by how well they fit their filtered normal
    /// ([`crate::vertex_update::trust_floors`]; not in the paper): along the creases of a
    /// piecewise-flat shape and everywhere under impulsive noise; and under impulsive noise
    /// on a detailed surface, keep the vertices the noise did not move at their input
    /// positions ([`Problem::impulse_candidates`]). On by default; off is Sun et al.'s update
    /// as published.
    pub trust_faces: bool,
    /// Passes of the whole method (not in the paper, which makes one): pass k ≥ 2 takes the
    /// previous output as its input, with α multiplied by [`REFINE_ALPHA_FACTOR`] per pass.
    /// 1 is the paper's method. With α and r both estimated, a shape of planes (planar
    /// restart) or noise with a strong tangential part gets one more
    /// ([`crate::params::PLANAR_EXTRA_PASSES`], [`crate::params::TANGENTIAL_EXTRA_PASSES`]).
    pub passes: usize,
    /// Check the estimated α and r against their neighbours by a hold-out of the input's
    /// vertices (and, on smooth shapes under Gaussian noise, of patches), and take a
    /// neighbour that predicts them clearly better ([`crate::holdout`]; not in the paper).
    /// Runs with α and r both estimated, on meshes of
    /// [`crate::holdout::HOLDOUT_MIN_VERTICES`] vertices to
    /// [`crate::holdout::HOLDOUT_MAX_FACES`] faces (under impulsive noise from
    /// [`crate::holdout::IMPULSE_HOLDOUT_MIN_VERTICES`] vertices, on smooth shapes and, over r
    /// only, on CAD shapes without flat planes: [`crate::holdout::checks`]), where it costs
    /// three to nine more runs per held-out mesh. On by default.
    pub holdout: bool,
    /// Where the output of a spiky input put back from 0.8% to 2% of the vertices taken for
    /// unmoved alone ([`crate::params::MissedSpikes::dense`]: dense impulses), keep them and
    /// read the kept ones again against the filtered normals' planes, fitting those found
    /// moved too ([`crate::params::REREAD_ROUNDS`]; not in the paper); where it put back under
    /// 0.4% ([`crate::params::MissedSpikes::sparse`]: sparse impulses), read the candidates
    /// again at their input positions and put back those that fit as their kept neighbours do
    /// ([`crate::params::put_back_unmoved`]). Off, the vertices are kept by
    /// [`crate::params::MissedSpikes::keep`] alone, and not read again. On by default; the
    /// hold-out check's candidates run without it, so that it compares α and r alone.
    pub reread_kept: bool,
    /// With [`DenoiseOptions::reread_kept`], where the kept vertices were read again (dense
    /// impulses): filter the normals again from the input's with the faces of three kept
    /// vertices held at theirs ([`crate::params::HELD_FACE_WEIGHT`]; not in the paper), and
    /// fit the moved vertices to that field; where the candidates were read again (sparse
    /// impulses), the same from the output's normals, at α × [`REFINE_ALPHA_FACTOR`] as a
    /// refinement pass. Off, they are fitted to the first filtering's. On by default.
    pub hold_kept_faces: bool,
    /// With α and r both estimated, leave an input that reads clean as it is
    /// ([`crate::params::Estimate::reads_clean`]: neighbouring umbrella offsets agree, as the
    /// surface's own shape makes them, not as noise does; not in the paper): the output is the
    /// input, nothing filtered ([`DenoiseReport::reads_clean`]). On by default; off, such an
    /// input is denoised as any other (`--denoise-clean`).
    pub leave_clean: bool,
}

impl Default for DenoiseOptions {
    fn default() -> Self {
        let f = FilterParams::default();
        DenoiseOptions {
            alpha: None,
            r: None,
            max_iterations: f.max_iterations,
            eps: f.eps,
            reweight_iterations: f.reweight_iterations,
            min_iterations: f.min_iterations,
            stop_ramp: f.stop_ramp,
            drift_factor: f.drift_factor,
            vertex_iterations: 35,
            solver: f.solver,
            backend: Backend::Cpu,
            cg_tolerance: f.cg_tolerance,
            cg_max_iterations: f.cg_max_iterations,
            repair_folds: true,
            trust_faces: true,
            passes: PASSES,
            holdout: true,
            reread_kept: true,
            hold_kept_faces: true,
            leave_clean: true,
        }
    }
}

impl DenoiseOptions {
    /// Checks the options' domains (α, r, iteration counts) before any work.
    pub fn validate(&self) -> Result<()> {
        self.filter_params(1.0, 1.0).validate()?;
        for (name, v) in [("alpha", self.alpha), ("r", self.r)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::param(
                        name,
                        format!("must be a finite number > 0, got {v}"),
                    ));
                }
            }
        }
        if self.passes == 0 {
            return Err(Error::param("passes", "must be at least 1"));
        }
        if self.vertex_iterations == 0 {
            return Err(Error::param("vertex-iters", "must be at least 1"));
        }
        Ok(())
    }

    /// The filter parameters with α and r filled in.
    pub fn filter_params(&self, alpha: f64, r: f64) -> FilterParams {
        FilterParams {
            alpha,
            r,
            max_iterations: self.max_iterations,
            eps: self.eps,
            reweight_iterations: self.reweight_iterations,
            min_iterations: self.min_iterations,
            stop_ramp: self.stop_ramp,
            drift_factor: self.drift_factor,
            solver: self.solver,
            cg_tolerance: self.cg_tolerance,
            cg_max_iterations: self.cg_max_iterations,
        }
    }
}

/// A mesh prepared for filtering: connectivity, the normalised positions and geometry, and
/// the noisy normals `N_in`.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Connectivity, shared with the refined problems of later passes ([`Problem::refined`]).
    pub topology: Arc<Topology>,
    pub faces: Arc<Vec<[u32; 3]>>,
    /// Positions in the normalised frame.
    pub positions: Vec<V3>,
    /// Positions as given (the output adds the scaled displacement to these, so vertices
    /// that do not move keep their exact input coordinates).
    pub input_positions: Vec<V3>,
    pub normalization: Normalization,
    pub geometry: Geometry,
    /// Noisy face normals `N_in` (zero for degenerate faces). Faces folded over by the noise
    /// (normal against the smoothed normals of their neighbourhood) are turned back, unless
    /// the problem was made with `orient_folds = false` ([`Problem::with_fold_orientation`]).
    pub normals_in: Vec<V3>,
    /// Number of input normals turned back.
    pub n_folded_input: usize,
    /// Parameters estimated from the input (used where the options leave them open).
    pub estimate: Estimate,
    /// Under impulsive noise on a detailed smooth shape, the vertices taken for moved ones
    /// ([`crate::params::impulse_candidates`]); where the input does not read spiky
    /// ([`Problem::spike_candidates`], which take their place) and the output has detail, the
    /// output keeps the others at their input positions. `None` elsewhere, and on the refined
    /// problems of later passes. Their presence starts the impulse restart.
    pub impulse_candidates: Option<Vec<bool>>,
    /// On a shape read as [`crate::params::Estimate::spiky`], the vertices taken for
    /// moved ones ([`crate::params::spike_candidates`]); the output keeps the others at their
    /// input positions unless the output itself says many of them were moved too
    /// ([`crate::params::MissedSpikes::keep`]).
    pub spike_candidates: Option<Vec<bool>>,
}

impl Problem {
    /// Checks the mesh and prepares it. `context` (usually the file name) prefixes errors.
    pub fn new(mesh: &Mesh, context: &str) -> Result<Self> {
        Self::with_fold_orientation(mesh, context, true)
    }

    /// [`Problem::new`], choosing whether folded input normals are turned back (`false`: the
    /// paper's method exactly).
    pub fn with_fold_orientation(mesh: &Mesh, context: &str, orient_folds: bool) -> Result<Self> {
        check_mesh(mesh, context)?;
        let (lo, hi) = mesh.bounding_box();
        let normalization = Normalization::from_bbox(lo, hi);
        let positions: Vec<V3> = mesh
            .positions
            .iter()
            .map(|&p| normalization.forward(p))
            .collect();
        let mut topology = Topology::new(mesh.positions.len(), &mesh.faces);
        let geometry = Geometry::new(&topology, &positions, &mesh.faces);
        if geometry.n_degenerate_faces == mesh.faces.len() {
            return Err(Error::invalid_mesh(
                context,
                "every face is degenerate (zero area): there are no normals to filter",
            ));
        }
        let mut normals_in = geometry.normals.clone();
        topology.orient_nonmanifold(&normals_in);
        let mut magnitudes: Vec<f64> = crate::operators::jump(&topology, &normals_in)
            .iter()
            .map(|j| crate::operators::norm(*j))
            .collect();
        // The vectorial TV of eq. (6) from the same jumps.
        let tv: f64 = magnitudes
            .iter()
            .zip(&geometry.jump_lengths)
            .map(|(m, l)| m * l)
            .sum();
        let total_length: f64 = geometry.jump_lengths.iter().sum();
        let smooth = crate::params::smooth_normals(
            &topology,
            &geometry.areas,
            &normals_in,
            crate::params::FEATURE_PASSES,
        );
        let normal_spread = crate::params::normal_spread(&geometry.areas, &smooth);
        // Faces not oriented alike sum to nothing of the shape: read as closed.
        let facing = if topology.n_inconsistent_edges == 0 {
            crate::params::facing(&geometry.areas, &geometry.normals)
        } else {
            0.0
        };
        // The erosion test costs 56 more averaging rounds; piecewise-flat shapes do not use it.
        let erosion = (crate::params::surface_flatness(normal_spread, facing) < 1.0)
            .then(|| crate::params::erosion(&topology, &geometry, &normals_in, &smooth));
        let geometric = erosion.is_some().then(|| {
            crate::params::geometric_erosion(
                &topology,
                &geometry,
                &positions,
                &mesh.faces,
                &normals_in,
            )
        });
        let offsets = crate::params::umbrella_offsets(
            &topology,
            &positions,
            &mesh.faces,
            &geometry.areas,
            &smooth,
        );
        let (height_noise, height_tail) = crate::params::height_noise_and_tail(&offsets);
        let offset_kurtosis = crate::params::offset_kurtosis(&offsets);
        // Read along the input's own vertex normals: the smoothed ones of a coarse mesh bend
        // its offsets with its neighbours' shape.
        let offset_coherence = coherence_along(&topology, &positions, &mesh.faces, &geometry);
        let residual = crate::params::detrended(&topology, &mesh.faces, &offsets);
        let (spike_count, spike_share) = crate::params::spike_count_and_share(
            &crate::params::spikes(&topology, &mesh.faces, &residual),
        );
        let estimate = estimate(
            crate::params::InputStatistics {
                n_vertices: topology.n_vertices,
                n_edges: topology.edges.len(),
                tv_energy: tv,
                total_length,
                n_jump_edges: topology.jump_edges.len(),
                normal_spread,
                facing,
                erosion,
                geometric_erosion: geometric.map(|g| g.0),
                curvature_jump: geometric.map(|g| g.1),
                height_noise,
                height_tail,
                offset_kurtosis,
                offset_coherence,
                spike_count,
                spike_share,
                fitted_height_noise: crate::params::fitted_height_noise(
                    &topology,
                    &positions,
                    &mesh.faces,
                    &geometry.areas,
                    &smooth,
                ),
                detrended_height_noise: crate::params::detrended_height_noise(&residual),
            },
            &mut magnitudes,
        );
        drop(magnitudes);
        // Impulsive noise on a detailed smooth shape: the vertices it moved (see
        // `run`, which keeps the others where they were).
        let impulse_candidates =
            (estimate.impulsive && estimate.flatness < 0.5 && estimate.plainness < 0.5)
                .then(|| crate::params::impulse_candidates(&offsets, height_noise.0));
        // Single vertices standing off the surface: the vertices moved, read past the
        // shape's bumps (see `run`, which may keep the others where they were).
        let spike_candidates = estimate
            .spiky
            .then(|| crate::params::spike_candidates(&residual));
        drop(residual);
        drop(offsets);
        let mut n_folded_input = 0;
        if orient_folds {
            for (n, s) in normals_in.iter_mut().zip(&smooth) {
                if crate::operators::dot(*n, *s) < FOLD_COS {
                    *n = [-n[0], -n[1], -n[2]];
                    n_folded_input += 1;
                }
            }
        }
        Ok(Problem {
            topology: Arc::new(topology),
            faces: Arc::new(mesh.faces.clone()),
            positions,
            input_positions: mesh.positions.clone(),
            normalization,
            geometry,
            normals_in,
            n_folded_input,
            estimate,
            impulse_candidates,
            spike_candidates,
        })
    }

    /// The problem of a refinement pass: the same connectivity, frame and estimate, with
    /// `positions` (normalised frame, the previous pass's output) as the new noisy mesh, so
    /// `N_in` and the geometry come from them. `input_positions` is left empty: only the
    /// first problem maps results back to the input frame.
    pub fn refined(&self, positions: Vec<V3>) -> Problem {
        let geometry = Geometry::new(&self.topology, &positions, &self.faces);
        Problem {
            topology: Arc::clone(&self.topology),
            faces: Arc::clone(&self.faces),
            positions,
            input_positions: Vec::new(),
            normalization: self.normalization,
            normals_in: geometry.normals.clone(),
            geometry,
            n_folded_input: 0,
            estimate: self.estimate,
            impulse_candidates: None,
            spike_candidates: None,
        }
    }

    /// α and r for a run: the options' values where given, the estimate's otherwise.
    pub fn parameters(&self, opts: &DenoiseOptions) -> (f64, f64) {
        (
            opts.alpha.unwrap_or(self.estimate.alpha),
            opts.r.unwrap_or(self.estimate.r),
        )
    }
}

/// The checks every mesh passes before it is prepared: it has faces, its faces name existing
/// vertices, and its coordinates are finite. `context` (usually the file name) prefixes errors.
pub(crate) fn check_mesh(mesh: &Mesh, context: &str) -> Result<()> {
    if mesh.faces.is_empty() {
        return Err(Error::invalid_mesh(
            context,
            "the mesh has no faces: nothing to denoise",
        ));
    }
    let nv = mesh.positions.len();
    for (i, f) in mesh.faces.iter().enumerate() {
        if let Some(&v) = f.iter().find(|&&v| v as usize >= nv) {
            return Err(Error::invalid_mesh(
                context,
                format!("face {i} uses vertex {v}, but there are only {nv} vertices"),
            ));
        }
    }
    if let Some(i) = mesh
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(Error::invalid_mesh(
            context,
            format!("vertex {i} has a non-finite coordinate"),
        ));
    }
    Ok(())
}

/// What a run did, for the summary line and `--json`.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct DenoiseReport {
    pub n_vertices: usize,
    pub n_faces: usize,
    pub n_edges: usize,
    pub n_boundary_edges: usize,
    pub n_nonmanifold_edges: usize,
    pub n_inconsistent_edges: usize,
    pub n_degenerate_faces: usize,
    pub n_unreferenced_vertices: usize,
    pub n_components: usize,
    /// `x = E / tvEnergy` of the input.
    pub x: f64,
    /// The input statistics and the parameters the default rule derived from them.
    pub estimate: Option<Estimate>,
    /// The α and r used (by the first pass; pass k uses α · 4^(k−1), [`REFINE_ALPHA_FACTOR`]).
    pub alpha: f64,
    pub r: f64,
    /// Passes run ([`DenoiseOptions::passes`], plus the first again after a planar, plain or
    /// curved restart, kept or not); the counts and times below are their sums.
    pub passes: usize,
    /// Passes that made the output: [`DenoiseOptions::passes`], plus
    /// [`crate::params::PLANAR_EXTRA_PASSES`] after a planar restart or
    /// [`crate::params::TANGENTIAL_EXTRA_PASSES`] for tangential noise.
    pub output_passes: usize,
    /// Whether the default ran the extra passes for noise with a strong tangential part
    /// ([`crate::params::Estimate::tangential_noise`]; α and r both estimated, no planar restart).
    pub tangential_noise: bool,
    /// The stopping threshold ε of the passes that made the output (the caller's, or
    /// [`crate::params::planar_eps`] of it after a planar restart).
    pub eps: f64,
    /// [`crate::params::curved_share_off_creases`] of the first pass's output (when α and r were both
    /// estimated and more than one pass was asked for).
    pub curved_share: Option<f64>,
    /// [`crate::params::PlaneReading::plane_rms_deg`] of the same output: how far its plane
    /// faces' normals stray from their planes' (a gently bent sheet's "planes" stray by more
    /// than [`crate::params::PLANE_RMS_FLAT_DEG`] and are no planes).
    pub plane_rms_deg: Option<f64>,
    /// [`crate::params::PlaneReading::read_share`] of the same output: the share of its area
    /// off the crease bands, which the planes were read on.
    pub plane_read_share: Option<f64>,
    /// Whether all passes were run again at [`crate::params::DENSE_IMPULSE_FACTOR`] of α and r
    /// (those above): a smooth input read spiky whose output put back too many single
    /// vertices for the unmoved ones to be kept.
    pub dense_impulse_restart: bool,
    /// Whether the first pass was run again with planar parameters (α and r above are those).
    pub planar_restart: bool,
    /// Whether the first pass was run again with [`crate::params::curved_parameters`] (or
    /// [`crate::params::curved_parameters_impulsive`]) and kept: a piecewise-flat shape whose
    /// first output is mostly curved, or a shape read as smooth whose first output has planes
    /// ([`DenoiseReport::smooth_with_planes`]); α and r above are those.
    pub curved_restart: bool,
    /// [`crate::params::mean_jump_off_creases`] of the first pass's output, where the curved
    /// restart was tried: the turn per edge its r follows.
    pub curved_jump: Option<f64>,
    /// [`crate::params::surface_detail`] of the first pass's output, on smooth shapes the rule
    /// did not already take for plain (α and r both estimated, more than one pass, no planar
    /// restart).
    pub surface_detail: Option<f64>,
    /// Whether the first pass was run again with the plainness that `surface_detail` gave
    /// (α and r above are those): tried where it reads plainer than the input did, kept where
    /// the plain output's [`crate::params::normal_displacement`] is the nearer to the noise's.
    pub plain_restart: bool,
    /// Whether the first pass was run again with the parameters of a detailed surface and
    /// kept: the input read plain, but the plain output's
    /// [`crate::params::normal_displacement`] was over
    /// [`crate::params::PLAIN_DISPLACEMENT_MAX`] × the noise's (α and r above are those).
    pub detail_restart: bool,
    /// Under impulsive noise, the vertices kept at their input positions (those not taken
    /// for moved ones: [`Problem::spike_candidates`] less the output's spikes, or
    /// [`Problem::impulse_candidates`] where the input does not read spiky).
    pub impulse_kept: Option<usize>,
    /// How many vertices the input proves unmoved ([`crate::params::exactly_unmoved`]: on
    /// two neighbouring faces of one exact plane), where any are. They keep their input
    /// positions: with the vertices another reading keeps, or alone where none does (counted
    /// in [`DenoiseReport::impulse_kept`] too).
    pub exact_kept: Option<usize>,
    /// Whether the proved vertices were kept alone: no other reading kept any
    /// ([`DenoiseReport::exact_kept`]).
    pub exact_alone: bool,
    /// Whether the first pass was run again at r × [`crate::params::IMPULSE_R_FACTOR`]
    /// (impulsive noise on a surface whose first output has detail; α and r above are those).
    pub impulse_restart: bool,
    /// Where those vertices were read: [`crate::params::surface_detail`] of the first pass's
    /// output ([`DenoiseReport::surface_detail`]) or, where that was not read, of the output
    /// before they were put back (they are kept where it reads detailed, plainness under 0.5).
    pub impulse_detail: Option<f64>,
    /// On a shape read as spiky ([`crate::params::Estimate::spiky`]): the share of the vertices taken for unmoved at which the output's
    /// displacement stands alone ([`crate::params::spikes`]); where
    /// [`crate::params::MissedSpikes::keep`] says so, those vertices but the spikes keep
    /// their input positions ([`DenoiseReport::impulse_kept`]).
    pub missed_spikes: Option<f64>,
    /// With [`DenoiseReport::missed_spikes`]: the share of the output's squared displacement
    /// over the vertices taken for unmoved that is at those spikes
    /// ([`crate::params::MissedSpikes::change`]).
    pub missed_change: Option<f64>,
    /// Where the kept vertices were read again ([`crate::params::MissedSpikes::dense`],
    /// [`DenoiseOptions::reread_kept`]): how many of them the re-readings took for moved
    /// ([`crate::params::reread_moved`]) and fitted with the others.
    pub reread_moved: Option<usize>,
    /// Where the kept vertices or the candidates were read again
    /// ([`DenoiseOptions::hold_kept_faces`]): how many faces, all three of their vertices
    /// kept, the second filtering held at their input normals
    /// ([`crate::params::HELD_FACE_WEIGHT`]) before the moved vertices were fitted again.
    pub held_faces: Option<usize>,
    /// Where the candidates were read again ([`crate::params::MissedSpikes::sparse`],
    /// [`DenoiseOptions::reread_kept`]): how many of them were put back at their input
    /// positions ([`crate::params::put_back_unmoved`]).
    pub put_back: Option<usize>,
    /// Where the input read plain under Gaussian noise on a smooth shape: the first output's
    /// [`crate::params::detail_displacement`] and the noise's own at that scale (the target of
    /// [`DenoiseReport::displacements`] times [`crate::params::white_noise_detail_share`]);
    /// over [`crate::params::PLAIN_DISPLACEMENT_MAX`] × the latter the detailed restart is
    /// tried.
    pub detail_reading: Option<[f64; 2]>,
    /// Where the detailed restart was tried: the displacement of the output it started from,
    /// of the restarted one, and the target, as in [`DenoiseReport::displacements`].
    pub detail_displacements: Option<[f64; 3]>,
    /// Where the plain or the curved restart was tried: the displacement of the first output,
    /// of the restarted one, and the target ([`crate::params::DISCREPANCY_FACTOR`] × height
    /// noise); the restart is kept where the restarted one is the nearer and not over 1.1×.
    pub displacements: Option<[f64; 3]>,
    /// Where the curved restart was tried: the edges over [`crate::params::CREASE_BAND_DEG`]
    /// on the first output and on the (last) restarted one.
    pub crease_edges: Option<[usize; 2]>,
    /// Whether the curved restart added creases (facets) and was tried once more at
    /// [`crate::params::CURVED_RETRY_R_FACTOR`] × its r.
    pub curved_retry: bool,
    /// Where the curved restart's first try moved the surface further than the noise did (and
    /// cut no facets): that try, then the runs of the search for its r ([`CurvedTry`]), in
    /// order.
    pub curved_search: Vec<CurvedTry>,
    /// Whether the curved restart was tried on a shape the input read as smooth, for the
    /// planes of its first output ([`crate::params::planes_on_smooth`]).
    pub smooth_with_planes: bool,
    /// Whether the input has under [`crate::params::COARSE_VERTICES`] vertices while α or r
    /// was estimated: the rule's readings rest on few vertices, and some such inputs came out
    /// worse than they went in (the summary's `caution:` line says so).
    pub coarse: bool,
    /// Where the input read clean and was left as it is ([`DenoiseOptions::leave_clean`]): its
    /// [`crate::params::Estimate::offset_coherence`]. Nothing was filtered, and the output's
    /// positions are the input's.
    pub reads_clean: Option<f64>,
    /// Where the input read clean: [`crate::params::offset_coherence`] of the filter's output
    /// ([`output_coherence`]). Where it takes away under [`crate::params::CLEAN_AGREEMENT_GAIN`]
    /// of the input's disagreement ([`crate::params::agreement_gain`]) the input is left as it
    /// is ([`DenoiseReport::reads_clean`]); from it up the filter took away noise, and its
    /// output stays.
    pub filtered_coherence: Option<f64>,
    /// Where the input read clean and was left as it is: the seconds of the filter's run
    /// whose output was read ([`DenoiseReport::filtered_coherence`]).
    pub clean_check_seconds: Option<f64>,
    /// Whether α / r came from the estimate (true) or the user (false).
    pub alpha_estimated: bool,
    pub r_estimated: bool,
    pub backend: String,
    pub solver: String,
    /// ALM iterations over all passes.
    pub iterations: usize,
    /// Whether every pass met ε before K.
    pub converged: bool,
    /// `‖N^k − N^{k−1}‖²_V` at the last iteration (of the last pass).
    pub final_change: f64,
    pub cg_iterations: usize,
    pub cg_max_residual: f64,
    /// ALM iterations that recomputed the weights (eq. 9) before they were fixed.
    pub reweight_iterations: usize,
    /// ALM iterations run before the ε stop was read.
    pub min_iterations: usize,
    /// How soft the ε stop was ([`FilterParams::stop_ramp`]; 1: the paper's hard stop).
    pub stop_ramp: f64,
    /// [`FilterParams::drift_factor`] of the run.
    pub drift_factor: f64,
    /// For each pass counted in [`DenoiseReport::iterations`] (the first output's and any
    /// restart's) that reached the cap K and had drifted past its most settled iterate
    /// ([`FilterParams::drift_factor`]): that iterate's number, whose normals the pass took.
    /// Empty where every pass met ε or ended where it was most settled.
    pub settled_at: Vec<usize>,
    pub vertex_iterations: usize,
    /// Seconds: preparing the mesh (topology, geometry, estimate).
    pub prepare_seconds: f64,
    /// Seconds: assembling/factoring the system (and GPU upload).
    pub setup_seconds: f64,
    /// Seconds: ALM iterations.
    pub filter_seconds: f64,
    /// Seconds: vertex update.
    pub vertex_seconds: f64,
    /// Dispatches, readbacks and CG work of a GPU run.
    pub gpu_stats: Option<crate::gpu::GpuStats>,
    /// Input normals turned back because their face was folded over.
    pub n_folded_input: usize,
    /// What the fold repair after the vertex update did.
    pub fold_repair: Option<crate::vertex_update::FoldRepair>,
    /// The parts denoised apart ([`crate::parts`]), in the order of their first faces; empty
    /// when the whole mesh was one problem.
    pub parts: Vec<crate::parts::PartSummary>,
    /// The hold-out check of the estimated α and r, where it ran ([`crate::holdout`]); where
    /// it took another candidate than the rule's, α and r above are that candidate's and the
    /// counts and times are of its run.
    pub holdout: Option<crate::holdout::Selection>,
    /// Where the hold-out check took another candidate than the rule's, the report of the
    /// rule's own run: its α and r, and the decisions read on its outputs (the restarts of
    /// README "Parameters", `detail_reading`, kept vertices), which the rerun at the
    /// candidate's α and r, given as if by the user, does not make. `None` otherwise.
    pub rule: Option<Box<DenoiseReport>>,
}

impl DenoiseReport {
    /// [`DenoiseReport::coarse`] from the mesh's vertex count and whether α or r was
    /// estimated.
    pub fn reads_coarse(&self) -> bool {
        self.n_vertices < crate::params::COARSE_VERTICES
            && (self.alpha_estimated || self.r_estimated)
    }

    /// Whether the hold-out check's candidate `c` saw nothing of what made this (the rule's)
    /// output: the output read sparse impulses, put candidates back and filtered again with
    /// the kept faces held, and `c`'s held-out runs kept no vertex. Its score then says nothing
    /// of the output, and the check is refused ([`crate::holdout::Selection::refused`]).
    pub fn unseen_by(&self, c: &crate::holdout::Candidate) -> bool {
        !c.kept && self.put_back.is_some() && self.held_faces.is_some()
    }
}

/// The result of a run: the denoised positions (input frame), the filtered normals and the
/// report.
#[derive(Debug, Clone)]
pub struct Denoised {
    pub positions: Vec<V3>,
    pub normals: Vec<V3>,
    pub report: DenoiseReport,
}

impl Denoised {
    /// The input mesh with the denoised positions (faces and attributes unchanged).
    pub fn into_mesh(self, input: &Mesh) -> Mesh {
        Mesh {
            positions: self.positions,
            faces: input.faces.clone(),
            attributes: input.attributes.clone(),
        }
    }
}

/// Denoises a mesh with the given options: the one-call entry point.
///
/// ```
/// use tvdenoise::{denoise, DenoiseOptions, Mesh};
/// // A unit square made of two triangles, one vertex lifted slightly.
/// let mesh = Mesh::new(
///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.01], [0.0, 1.0, 0.0]],
///     vec![[0, 1, 2], [0, 2, 3]],
/// );
/// let out = denoise(&mesh, &DenoiseOptions::default()).unwrap();
/// assert_eq!(out.n_vertices(), 4);
/// ```
pub fn denoise(mesh: &Mesh, opts: &DenoiseOptions) -> Result<Mesh> {
    let prepared = crate::parts::Prepared::new(mesh, "mesh", opts)?;
    let out = prepared.run(opts, None, &mut |_| {})?;
    Ok(out.into_mesh(mesh))
}

/// Runs the method on a prepared problem. `gpu` is the device to use for the GPU backend
/// (one is opened when `None`); `progress(k)` is called after each ALM iteration.
///
/// With α and r both estimated, an input that reads clean ([`leaves_clean`]) is left as it is
/// ([`DenoiseOptions::leave_clean`]) where the filter's output, read the same way
/// ([`output_coherence`]), takes away under [`crate::params::CLEAN_AGREEMENT_GAIN`] of its
/// disagreement; elsewhere the rule's run is followed by the hold-out check
/// ([`crate::holdout`]) where it applies; where it takes another candidate, the method runs
/// again with that α and r (as if given), and [`DenoiseReport::holdout`] says so.
pub fn run(
    problem: &Problem,
    opts: &DenoiseOptions,
    gpu: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
) -> Result<Denoised> {
    if !leaves_clean(problem, opts) {
        return run_filtered(problem, opts, gpu, progress);
    }
    // The filter's output tells what it took away: where neighbours' offsets agree far more
    // after it than before, it took away what made them disagree, noise, and its output
    // stays; where they agree about as much, it took the surface's own shape.
    let t0 = Instant::now();
    let filtered = run_filtered(problem, opts, gpu, progress)?;
    let after = output_coherence(problem, &filtered.positions);
    let gain = crate::params::agreement_gain(problem.estimate.offset_coherence, after);
    let mut out = if gain >= crate::params::CLEAN_AGREEMENT_GAIN {
        filtered
    } else {
        let mut left = left_clean(problem, opts);
        left.report.clean_check_seconds = Some(t0.elapsed().as_secs_f64());
        left
    };
    out.report.filtered_coherence = Some(after);
    Ok(out)
}

/// [`crate::params::offset_coherence`] of `positions` on the problem's connectivity, read
/// as [`Problem::new`] reads the input's.
pub fn output_coherence(problem: &Problem, positions: &[V3]) -> f64 {
    let geometry = Geometry::new(&problem.topology, positions, &problem.faces);
    coherence_along(&problem.topology, positions, &problem.faces, &geometry)
}

/// [`crate::params::offset_coherence`] of the umbrella offsets of `positions`, along their own
/// vertex normals (from `geometry`'s face normals and areas).
fn coherence_along(
    topology: &Topology,
    positions: &[V3],
    faces: &[[u32; 3]],
    geometry: &Geometry,
) -> f64 {
    crate::params::offset_coherence(
        &topology.edges,
        &crate::params::umbrella_offsets(
            topology,
            positions,
            faces,
            &geometry.areas,
            &geometry.normals,
        ),
    )
}

/// [`run`] past the clean test: the rule's run and, where it applies, the hold-out check.
fn run_filtered(
    problem: &Problem,
    opts: &DenoiseOptions,
    gpu: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
) -> Result<Denoised> {
    let Some(mode) = crate::holdout::applies(problem, opts) else {
        return run_rule(problem, opts, gpu, progress);
    };
    // One device for the rule's run, the candidates' and the rerun.
    let owned = match (gpu, opts.backend) {
        (None, Backend::Gpu) => Some(crate::gpu::GpuContext::new()?),
        (None, Backend::Auto) => crate::gpu::GpuContext::new().ok(),
        _ => None,
    };
    let gpu = gpu.or(owned.as_ref());
    let rule = run_rule(problem, opts, gpu, progress)?;
    if !crate::holdout::checks(problem, mode, &rule.report) {
        return Ok(rule);
    }
    // The candidates run on the CPU whatever the backend, in parallel: the check chooses the
    // same α and r on both backends (given the same rule's α and r), and on lavapipe, which
    // runs one candidate at a time, bone (3k faces, 81 runs) took 39 s of checking.
    let check_opts = DenoiseOptions {
        backend: Backend::Cpu,
        reread_kept: false,
        ..opts.clone()
    };
    let candidate_run = |p: &Problem, o: &DenoiseOptions| -> Result<(Vec<V3>, bool)> {
        let d = run_rule(p, o, None, &mut |_| {})?;
        Ok((d.positions, d.report.impulse_kept.is_some()))
    };
    let Some(selection) = crate::holdout::select(
        problem,
        &check_opts,
        rule.report.alpha,
        rule.report.r,
        mode,
        crate::holdout::patch_use(problem, mode, &rule.report),
        &candidate_run,
    )?
    else {
        return Ok(rule);
    };
    if selection.chosen == 0 {
        let mut rule = rule;
        rule.report.holdout = Some(selection);
        return Ok(rule);
    }
    let c = selection.candidates[selection.chosen];
    // The rule's output stays, the check refused.
    let refuse = |mut rule: Denoised, mut selection: crate::holdout::Selection| {
        selection.refused = true;
        rule.report.holdout = Some(selection);
        Ok(rule)
    };
    // Where the chosen candidate's held-out runs had none of what made the rule's output.
    if rule.report.unseen_by(&c) {
        return refuse(rule, selection);
    }
    let chosen = DenoiseOptions {
        alpha: Some(c.alpha),
        r: Some(c.r),
        ..opts.clone()
    };
    // The candidate was scored on the held-out meshes; where its outputs kept the unmoved
    // vertices there, and on the input its output keeps none, it is not the run the check
    // scored, and the rule's output stays (as it does where the candidate's run fails).
    let rerun = run_rule(problem, &chosen, gpu, progress);
    let lost_keep = |o: &Denoised| c.kept && o.report.impulse_kept.is_none();
    let mut out = match rerun {
        Ok(o) if !lost_keep(&o) => o,
        _ => return refuse(rule, selection),
    };
    out.report.rule = Some(Box::new(rule.report));
    out.report.alpha_estimated = true;
    out.report.r_estimated = true;
    out.report.coarse = out.report.reads_coarse();
    out.report.holdout = Some(selection);
    Ok(out)
}

/// The report's counts of the mesh and the options' settings, with the α and r a run on
/// `problem` starts from ([`Problem::parameters`]).
fn base_report(problem: &Problem, opts: &DenoiseOptions) -> DenoiseReport {
    let (alpha, r) = problem.parameters(opts);
    DenoiseReport {
        n_vertices: problem.topology.n_vertices,
        n_faces: problem.topology.n_faces,
        n_edges: problem.topology.edges.len(),
        n_boundary_edges: problem.topology.n_boundary_edges,
        n_nonmanifold_edges: problem.topology.n_nonmanifold_edges,
        n_inconsistent_edges: problem.topology.n_inconsistent_edges,
        n_degenerate_faces: problem.geometry.n_degenerate_faces,
        n_unreferenced_vertices: problem.topology.n_unreferenced_vertices(),
        n_components: problem.topology.n_components,
        x: problem.estimate.x,
        estimate: Some(problem.estimate),
        alpha,
        r,
        eps: opts.eps,
        alpha_estimated: opts.alpha.is_none(),
        r_estimated: opts.r.is_none(),
        reweight_iterations: opts.reweight_iterations,
        min_iterations: opts.min_iterations,
        stop_ramp: opts.stop_ramp,
        drift_factor: opts.drift_factor,
        vertex_iterations: opts.vertex_iterations,
        ..Default::default()
    }
}

/// Whether a run may leave `problem` as it is ([`DenoiseOptions::leave_clean`]; [`run`] reads
/// the filter's output first): α and r both left to the rule, and the input reads clean. A
/// shape of planes (flatness 0.5 and up) with planes to flatten (from [`crate::params::PLANE_READ_SHARE_FULL`] of its area off the crease
/// bands, [`crate::params::planes_off_creases`]) reads clean only where some of its vertices
/// stand exactly on planes too ([`crate::params::exactly_unmoved`]). There the creases make
/// the offsets agree whatever faint noise does on the planes, and the filter flattens the
/// planes again: fandisk under σ = 0.02 reads 0.31, and its output is 0.81° from an input at
/// 2.24°; clean, it reads 0.32 with 3,347 of its 6,475 vertices exact. A coarse shape whose
/// faces all meet at creases has no planes to flatten (the 486-vertex ant: none of its area
/// off the bands, 12.6° → 26.5° under σ = 0.02), and there it reads clean from the lower
/// bound [`crate::params::CLEAN_COHERENCE_CREASED`]: every edge of it is a jump, which the
/// filter can only wear down.
pub fn leaves_clean(problem: &Problem, opts: &DenoiseOptions) -> bool {
    let e = &problem.estimate;
    if !opts.leave_clean
        || opts.alpha.is_some()
        || opts.r.is_some()
        || e.offset_coherence <= crate::params::CLEAN_COHERENCE_CREASED
    {
        return false;
    }
    // Every face at a crease: nothing for the filter to flatten, and a lower reading suffices.
    if !has_planes_to_flatten(problem) {
        return true;
    }
    e.reads_clean()
        && (e.flatness < 0.5
            || crate::params::exactly_unmoved(
                &problem.topology,
                &problem.faces,
                &problem.positions,
                &problem.geometry.normals,
            )
            .contains(&true))
}

/// Whether the input has planes for the filter to flatten: at least
/// [`crate::params::PLANE_READ_SHARE_FULL`] of its area off the crease bands
/// ([`crate::params::planes_off_creases`]), as the first output's planes are read.
pub fn has_planes_to_flatten(problem: &Problem) -> bool {
    crate::params::planes_off_creases(&problem.topology, &problem.geometry).read_share
        >= crate::params::PLANE_READ_SHARE_FULL
}

/// The input as it is, where it reads clean ([`leaves_clean`]): its positions and normals,
/// and a report that says why nothing was filtered.
fn left_clean(problem: &Problem, opts: &DenoiseOptions) -> Denoised {
    let mut report = base_report(problem, opts);
    report.reads_clean = Some(problem.estimate.offset_coherence);
    report.converged = true;
    report.backend = "none".into();
    report.solver = "none".into();
    // The output is the input: the caution of a coarse input's estimated parameters has
    // nothing to say of it.
    report.coarse = false;
    Denoised {
        positions: problem.input_positions.clone(),
        normals: problem.geometry.normals.clone(),
        report,
    }
}

/// [`run`] without the hold-out check: the rule's α and r (after its restarts) or the
/// options'.
fn run_rule(
    problem: &Problem,
    opts: &DenoiseOptions,
    gpu: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
) -> Result<Denoised> {
    opts.validate()?;
    let (alpha, r) = problem.parameters(opts);
    opts.filter_params(alpha, r).validate()?;
    let mut report = base_report(problem, opts);
    report.coarse = report.reads_coarse();
    // `auto` takes a real GPU only: a software adapter (lavapipe) is slower than the CPU path.
    let owned: Option<crate::gpu::GpuContext>;
    let mut auto_note = None;
    let device = match opts.backend {
        Backend::Cpu => None,
        Backend::Gpu => match gpu {
            Some(c) => Some(c),
            None => {
                owned = Some(crate::gpu::GpuContext::new()?);
                owned.as_ref()
            }
        },
        Backend::Auto => {
            let found = match gpu {
                Some(c) => Some(c),
                None => {
                    owned = crate::gpu::GpuContext::new().ok();
                    owned.as_ref()
                }
            };
            match found {
                Some(c) if !c.is_software() => Some(c),
                Some(c) => {
                    auto_note = Some(format!(
                        "auto: the only adapter, {}, is a software one and slower than the CPU",
                        c.describe()
                    ));
                    None
                }
                None => {
                    auto_note = Some("auto: no GPU adapter".to_string());
                    None
                }
            }
        }
    };
    if device.is_none() {
        report.backend = match auto_note {
            Some(n) => format!("cpu ({n})"),
            None => "cpu".into(),
        };
    }
    let (mut normals, mut positions) =
        run_pass(problem, alpha, r, opts, device, progress, &mut report)?;
    let (mut alpha, mut r) = (alpha, r);
    // The options of the passes that leave the output (ε changes with a planar restart).
    let mut opts_out = opts.clone();
    // A shape of planes only, recognised on the first pass's output where the noise is gone,
    // wants other parameters than the CAD branch's (see `params::PLANAR_ALPHA_FACTOR`): with both
    // estimated, the first pass is run again from the input with them.
    if opts.passes >= 2 && opts.alpha.is_none() && opts.r.is_none() {
        let geometry = Geometry::new(&problem.topology, &positions, &problem.faces);
        let planes = crate::params::planes_off_creases(&problem.topology, &geometry);
        let share = planes.curved_share;
        let q = crate::params::planarity_of(planes);
        report.curved_share = Some(share);
        report.plane_rms_deg = Some(planes.plane_rms_deg);
        report.plane_read_share = Some(planes.read_share);
        if q > 0.0 {
            (alpha, r) = crate::params::planar_parameters(alpha, r, q);
            report.alpha = alpha;
            report.r = r;
            report.planar_restart = true;
            opts_out.eps = crate::params::planar_eps(opts.eps, q);
            report.eps = opts_out.eps;
            if q >= 0.5 {
                opts_out.passes = opts.passes + crate::params::PLANAR_EXTRA_PASSES;
            }
            // The discarded first run's convergence says nothing about the output.
            report.converged = true;
            (normals, positions) =
                run_pass(problem, alpha, r, &opts_out, device, progress, &mut report)?;
        } else {
            let e = &problem.estimate;
            // A piecewise-flat shape whose smooth curved parts are most of it (a capped
            // cylinder) wants the heavier smoothing of a curved surface, kept short of facets.
            // (Only where the CAD branch leads: smooth shapes are all curved.)
            let support = crate::params::reading_support(planes);
            let t = crate::params::curvedness(share) * e.flatness * support;
            // The restart to try, if any: its α and r, and which one it is.
            // A shape the input read as smooth whose first output has planes (a sphere cut
            // flat) is a curved CAD shape: the same heavier-than-CAD smoothing, from the CAD α.
            let planes = crate::params::planes_on_smooth(share) * support;
            let candidate = if e.flatness >= 0.5 && t > 0.0 {
                let m = crate::params::mean_jump_off_creases(&problem.topology, &geometry);
                report.curved_jump = Some(m);
                Some((
                    if e.impulsive {
                        crate::params::curved_parameters_impulsive(alpha, r, t, m)
                    } else {
                        crate::params::curved_parameters(alpha, r, t, m)
                    },
                    RestartKind::Curved,
                ))
            } else if e.flatness < 0.5 && planes > 0.0 {
                let m = crate::params::mean_jump_off_creases(&problem.topology, &geometry);
                report.curved_jump = Some(m);
                let cad = crate::params::ShapeClass {
                    flatness: 1.0,
                    ..e.shape()
                };
                let (a_cad, r_cad) = crate::params::default_parameters(e.x, cad);
                let (a_c, r_c) = crate::params::curved_parameters(a_cad, r_cad, 1.0, m);
                let mix = |u: f64, v: f64| (u.ln() * (1.0 - planes) + v.ln() * planes).exp();
                report.smooth_with_planes = true;
                Some((
                    (mix(alpha, a_c), mix(r, r_c)),
                    RestartKind::SmoothWithPlanes,
                ))
            } else if e.flatness < 1.0 && e.plainness < 1.0 {
                // A smooth surface without detail whose curvature varies (an ellipsoid, a coarse
                // torus) reads as detailed at low noise, where the input's erosion cannot tell
                // its curvature from detail; the first pass's output, the noise gone, can.
                let detail = crate::params::surface_detail(
                    &problem.topology,
                    &geometry,
                    &positions,
                    &problem.faces,
                    &geometry.normals,
                );
                report.surface_detail = Some(detail);
                let p = crate::params::detail_plainness(detail);
                if e.impulsive {
                    // Impulsive noise on a surface with detail: its unmoved vertices will be
                    // kept (see the end of `run`), and the rest want a larger r.
                    let impulse = (alpha, r * crate::params::IMPULSE_R_FACTOR);
                    (problem.impulse_candidates.is_some() && opts.trust_faces && p < 0.5)
                        .then_some((impulse, RestartKind::Impulse))
                } else {
                    (p > e.plainness + 0.01).then(|| {
                        let shape = crate::params::ShapeClass {
                            plainness: p,
                            ..e.shape()
                        };
                        (
                            crate::params::default_parameters(e.x, shape),
                            RestartKind::Plain,
                        )
                    })
                }
            } else {
                None
            };
            if let Some((mut restart_params, kind)) = candidate {
                // Bumps at the noise's scale read plain too, and a cylinder's smoothing could
                // take away what is not curved: the check keeps the restarted output only where
                // it did not take anything of the shape away.
                let first = Candidate {
                    params: restart_params,
                    kind,
                    positions: &positions,
                };
                let mut outcome =
                    restart(problem, &first, &opts_out, device, progress, &mut report)?;
                if kind == RestartKind::Impulse {
                    // Kept without the discrepancy check: its displacements say nothing.
                    report.displacements = None;
                }
                if kind == RestartKind::Curved
                    && matches!(outcome, Restarted::Rejected { faceted: false })
                    && report.displacements.is_some_and(moved_too_far)
                {
                    // Too far, not faceted: r is searched down to where the smoothing moves
                    // the surface as far as the noise did.
                    let (searched, r_found) =
                        search_curved_r(problem, &first, &opts_out, device, progress, &mut report)?;
                    outcome = searched;
                    restart_params.1 = r_found;
                }
                if matches!(outcome, Restarted::Rejected { faceted: true }) {
                    // Past the facet cliff: once more, well below it.
                    restart_params.1 *= crate::params::CURVED_RETRY_R_FACTOR;
                    report.curved_retry = true;
                    let again = Candidate {
                        params: restart_params,
                        ..first
                    };
                    outcome = restart(problem, &again, &opts_out, device, progress, &mut report)?;
                }
                if let Restarted::Kept(n, p) = outcome {
                    (alpha, r) = restart_params;
                    if kind == RestartKind::Plain {
                        report.plain_restart = true;
                    } else if kind == RestartKind::Impulse {
                        report.impulse_restart = true;
                    } else {
                        report.curved_restart = true;
                    }
                    (normals, positions) = (n, p);
                }
            }
            // The converse: on a surface the input read as plain, an output that moved the
            // surface further than the noise did has lost detail at the noise's scale (bumps a
            // few edges wide erode like noise): the first pass is run again with the parameters
            // of a detailed surface. (The output checked is the first pass's: a kept plain
            // restart is within the bound by its own check.)
            if e.flatness < 0.5 && e.plainness > 0.0 && !e.impulsive {
                let (_, whole_target) = displacement_and_target(problem, &positions);
                // Read at the scale of a few edges: the noise's low-frequency part, left in
                // any output, is not detail lost. The noise's own part at that scale is the
                // share of white noise the averaging leaves on this mesh.
                let target =
                    whole_target * crate::params::white_noise_detail_share(&problem.topology);
                let d = crate::params::detail_displacement(
                    &problem.topology,
                    &problem.faces,
                    &problem.positions,
                    &positions,
                    e.mean_edge_length,
                );
                report.detail_reading = Some([d, target]);
                if d > crate::params::PLAIN_DISPLACEMENT_MAX * target {
                    let shape = crate::params::ShapeClass {
                        plainness: 0.0,
                        ..e.shape()
                    };
                    let detailed = crate::params::default_parameters(e.x, shape);
                    let candidate = Candidate {
                        params: detailed,
                        kind: RestartKind::Detailed,
                        positions: &positions,
                    };
                    // Its displacements go to their own field; the plain restart's stay.
                    let plain_tried = report.displacements.take();
                    let outcome = restart(
                        problem,
                        &candidate,
                        &opts_out,
                        device,
                        progress,
                        &mut report,
                    )?;
                    report.detail_displacements = report.displacements.take();
                    report.displacements = plain_tried;
                    if let Restarted::Kept(n, p) = outcome {
                        (alpha, r) = detailed;
                        report.detail_restart = true;
                        (normals, positions) = (n, p);
                    }
                }
            }
            if e.tangential_noise() {
                // Noise with a strong tangential part: one more refinement pass.
                opts_out.passes = opts.passes + crate::params::TANGENTIAL_EXTRA_PASSES;
                report.tangential_noise = true;
            }
        }
    }
    // Refinement passes (not in the paper): the previous output is the new input, α grows.
    report.output_passes = opts_out.passes;
    (normals, positions) = refine(
        problem,
        (normals, positions),
        alpha,
        r,
        &opts_out,
        device,
        progress,
        &mut report,
    )?;
    report.n_folded_input = problem.n_folded_input;
    // The vertices the input proves unmoved ([`crate::params::exactly_unmoved`]: on two
    // faces of one exact plane) are kept by every keep below, and alone where no other
    // reading keeps any.
    let exact = opts
        .trust_faces
        .then(|| {
            crate::params::exactly_unmoved(
                &problem.topology,
                &problem.faces,
                &problem.positions,
                &problem.geometry.normals,
            )
        })
        .filter(|exact| exact.contains(&true));
    report.exact_kept = exact.as_ref().map(|x| x.iter().filter(|&&u| u).count());
    let with_exact = |mut unmoved: Vec<bool>| {
        if let Some(exact) = &exact {
            for (u, &x) in unmoved.iter_mut().zip(exact) {
                *u |= x;
            }
        }
        unmoved
    };
    // Two-phase impulse removal: the vertices the noise did not move keep their input
    // positions (not with Sun et al.'s update as published), and the moved ones are fitted to
    // them ([`keep_unmoved`]). Where the input does not read spiky, by the umbrella offsets'
    // candidates on a surface with detail, read once the noise is gone ([`surface_detail`]):
    // on the first pass's output where that was read (so this and the impulse restart agree),
    // else on the output.
    if let (true, Some(moved), None) = (
        opts.trust_faces,
        &problem.impulse_candidates,
        &problem.spike_candidates,
    ) {
        let detail = report.surface_detail.unwrap_or_else(|| {
            let geometry = Geometry::new(&problem.topology, &positions, &problem.faces);
            crate::params::surface_detail(
                &problem.topology,
                &geometry,
                &positions,
                &problem.faces,
                &geometry.normals,
            )
        });
        report.impulse_detail = Some(detail);
        if crate::params::detail_plainness(detail) < 0.5 {
            let unmoved = with_exact(moved.iter().map(|&m| !m).collect());
            report.impulse_kept = Some(keep_unmoved(problem, &normals, &mut positions, &unmoved));
        }
    }
    // On a spiky input, by its spikes' candidates (read past the bumps and creases): unless the output put back single vertices the candidates had left
    // (then many more were moved than they took, and keeping the rest would keep the noise).
    if let (true, Some(moved)) = (opts.trust_faces, &problem.spike_candidates) {
        let displacement = crate::params::signed_normal_displacements(
            &problem.topology,
            &problem.faces,
            &problem.positions,
            &positions,
            problem.estimate.mean_edge_length.max(1e-12),
        );
        let check =
            crate::params::missed_spikes(&problem.topology, &problem.faces, &displacement, moved);
        report.missed_spikes = Some(check.share);
        report.missed_change = Some(check.change);
        let dense = opts.reread_kept && check.dense();
        let sparse = opts.reread_kept
            && check.sparse()
            && problem.topology.n_vertices >= crate::params::PUT_BACK_MIN_VERTICES;
        if check.keep() || dense {
            let mut unmoved = with_exact(check.unmoved);
            let mut kept = keep_unmoved(problem, &normals, &mut positions, &unmoved);
            if dense {
                // Dense impulses: the kept vertices are read again against the filtered
                // normals' planes, now that the moved ones found are fitted, and those that
                // stand off them are fitted too (`REREAD_ROUNDS`).
                let e = &problem.estimate;
                let floor = e.height_noise.0 * e.mean_edge_length;
                let mut more = 0;
                for _ in 0..crate::params::REREAD_ROUNDS {
                    let misfit = crate::params::plane_misfit(
                        &problem.topology,
                        &problem.faces,
                        &normals,
                        &positions,
                    );
                    let n =
                        crate::params::reread_moved(&misfit, &mut unmoved, exact.as_deref(), floor);
                    if n == 0 {
                        break;
                    }
                    more += n;
                    kept = keep_unmoved(problem, &normals, &mut positions, &unmoved);
                }
                report.reread_moved = Some(more);
                if opts.hold_kept_faces {
                    // Then the normals are filtered again with the kept faces held, and the
                    // moved vertices fitted to that field.
                    normals = refilter_held(
                        problem,
                        alpha,
                        r,
                        &opts_out,
                        &unmoved,
                        device,
                        progress,
                        &mut report,
                    )?;
                    kept = keep_unmoved(problem, &normals, &mut positions, &unmoved);
                }
            }
            if sparse {
                // Sparse impulses: the candidates are read again at their input positions
                // against the filtered normals' planes, and those that fit as their kept
                // neighbours do are put back (a bend's unmoved vertices, taken for moved).
                let fitted = crate::params::plane_misfit(
                    &problem.topology,
                    &problem.faces,
                    &normals,
                    &positions,
                );
                let mut at_input = positions.clone();
                for ((p, p0), &u) in at_input.iter_mut().zip(&problem.positions).zip(&unmoved) {
                    if !u {
                        *p = *p0;
                    }
                }
                let at_input = crate::params::plane_misfit(
                    &problem.topology,
                    &problem.faces,
                    &normals,
                    &at_input,
                );
                let n = crate::params::put_back_unmoved(
                    &problem.topology,
                    &problem.faces,
                    &fitted,
                    &at_input,
                    &mut unmoved,
                );
                if n > 0 {
                    kept = keep_unmoved(problem, &normals, &mut positions, &unmoved);
                }
                report.put_back = Some(n);
                if opts.hold_kept_faces {
                    // Then, as a refinement pass does, the normals are filtered again from
                    // the output's own (at α × `REFINE_ALPHA_FACTOR`), with the kept faces
                    // held to theirs, which are the input's, and the moved vertices fitted
                    // to that field.
                    let refined = problem.refined(positions.clone());
                    normals = refilter_held(
                        &refined,
                        alpha * REFINE_ALPHA_FACTOR,
                        r,
                        &opts_out,
                        &unmoved,
                        device,
                        progress,
                        &mut report,
                    )?;
                    kept = keep_unmoved(problem, &normals, &mut positions, &unmoved);
                }
            }
            report.impulse_kept = Some(kept);
        } else if opts.alpha.is_none()
            && opts.r.is_none()
            && problem.estimate.flatness < 0.5
            && !problem.estimate.impulsive
        {
            // The output put back many single vertices the candidates had left: many more
            // vertices moved than stand alone, too many to keep the rest. On a smooth shape
            // α, read from x, took the noise for sparse jumps: all passes run again with α
            // and r at `DENSE_IMPULSE_FACTOR` of theirs.
            let f = crate::params::DENSE_IMPULSE_FACTOR;
            (alpha, r) = (alpha * f, r * f);
            // The discarded run's convergence says nothing about the output, and its normals
            // and positions are not needed any more: freed before the run.
            report.converged = true;
            drop(std::mem::take(&mut normals));
            drop(std::mem::take(&mut positions));
            let first = run_pass(problem, alpha, r, &opts_out, device, progress, &mut report)?;
            (normals, positions) = refine(
                problem,
                first,
                alpha,
                r,
                &opts_out,
                device,
                progress,
                &mut report,
            )?;
            report.dense_impulse_restart = true;
            report.alpha = alpha;
            report.r = r;
        }
    }
    // Where nothing was kept (a shape of planes, or one too coarse to read the moved vertices
    // by their offsets), the proved ones alone.
    if let (None, Some(exact)) = (report.impulse_kept, &exact) {
        report.impulse_kept = Some(keep_unmoved(problem, &normals, &mut positions, exact));
        report.exact_alone = true;
    }
    if positions.iter().any(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(Error::solver(
            "the vertex update produced non-finite positions",
        ));
    }
    // Back to the input frame as input + scaled displacement (exact for unmoved vertices).
    let scale = problem.normalization.scale;
    for ((p, p0), pn) in positions
        .iter_mut()
        .zip(&problem.input_positions)
        .zip(&problem.positions)
    {
        *p = [
            p0[0] + (p[0] - pn[0]) * scale,
            p0[1] + (p[1] - pn[1]) * scale,
            p0[2] + (p[2] - pn[2]) * scale,
        ];
    }
    Ok(Denoised {
        positions,
        normals,
        report,
    })
}

/// The refinement passes after the first (not in the paper): each takes the previous output
/// for its input, α grown by [`REFINE_ALPHA_FACTOR`] per pass; `first` is the first pass's
/// normals and positions.
#[allow(clippy::too_many_arguments)]
fn refine(
    problem: &Problem,
    first: (Vec<V3>, Vec<V3>),
    alpha: f64,
    r: f64,
    opts: &DenoiseOptions,
    device: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
    report: &mut DenoiseReport,
) -> Result<(Vec<V3>, Vec<V3>)> {
    let (mut normals, mut positions) = first;
    for pass in 1..opts.passes {
        // The previous pass's normals are not needed any more: free them before this pass.
        drop(std::mem::take(&mut normals));
        let refined = problem.refined(positions);
        let alpha_k = alpha * REFINE_ALPHA_FACTOR.powi(pass as i32);
        (normals, positions) = run_pass(&refined, alpha_k, r, opts, device, progress, report)?;
    }
    Ok((normals, positions))
}

/// A restart to try: its α and r, which restart it is, and the first output's positions
/// (normalised frame) it is judged against.
#[derive(Clone, Copy)]
struct Candidate<'a> {
    params: (f64, f64),
    kind: RestartKind,
    positions: &'a [V3],
}

/// One run of the curved restart's search for r ([`DenoiseReport::curved_search`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CurvedTry {
    /// The r tried (at the restart's α).
    pub r: f64,
    /// The output's displacement over the noise's ([`DenoiseReport::displacements`]).
    pub displacement_ratio: f64,
    /// Whether the discrepancy and facet checks kept it.
    pub kept: bool,
    /// Whether its ALM met ε before the iteration cap (for a run turned down, and for the
    /// first try, whose run the report does not keep: the first pass's).
    pub converged: bool,
}

/// Which restart a [`Candidate`] is.
#[derive(Clone, Copy, PartialEq, Eq)]
enum RestartKind {
    /// A smooth shape's, with the plainness of its first output.
    Plain,
    /// A smooth shape read as plain whose first output moved the surface further than the
    /// noise did: the parameters of the same shape with plainness 0.
    Detailed,
    /// Impulsive noise on a smooth shape whose first output has detail: r ×
    /// [`crate::params::IMPULSE_R_FACTOR`], kept without a check (the unmoved vertices keep
    /// their input positions in the end).
    Impulse,
    /// A mostly curved CAD shape's ([`crate::params::curved_parameters`]).
    Curved,
    /// A shape read as smooth whose first output has planes: the curved parameters from the
    /// CAD α. Its first output is the smooth branch's, smoothed harder than the restart and
    /// with its rims rounded off, so the discrepancy check only bounds how far the restarted
    /// output moved, and there is no facet check (any sharp rim would read as new creases:
    /// on a sphere cut by four planes it sent every input to the retry, 1.12–1.20× the
    /// oracle's error without it, 1.46–1.49× with it).
    SmoothWithPlanes,
}

/// What [`restart`] gave.
enum Restarted {
    /// The restarted output is kept: its filtered normals and positions.
    Kept(Vec<V3>, Vec<V3>),
    /// The first output stays; `faceted` where a curved restart was turned down for the
    /// creases it added.
    Rejected { faceted: bool },
}

/// Runs the first pass again from the input at the candidate's α and r and keeps it where
/// [`discrepancy`] prefers it to the first output (for the curved restart under impulsive noise
/// that check is skipped; for [`RestartKind::SmoothWithPlanes`] only its bound on the
/// displacement counts) and, for the curved restart, where it has at most
/// [`crate::params::CURVED_FACET_CREASE_FACTOR`] times the first output's edges over
/// [`crate::params::CREASE_BAND_DEG`] (more means the side was cut into facets):
/// [`Restarted::Kept`] with the report's α, r and convergence theirs, or
/// [`Restarted::Rejected`] with the report's convergence left as the first pass had it (its
/// counts and times include the discarded run either way).
fn restart(
    problem: &Problem,
    candidate: &Candidate,
    opts: &DenoiseOptions,
    device: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
    report: &mut DenoiseReport,
) -> Result<Restarted> {
    let (alpha, r) = candidate.params;
    let first = candidate.positions;
    let converged = report.converged;
    report.converged = true;
    let (normals, positions) = run_pass(problem, alpha, r, opts, device, progress, report)?;
    let (d, mut keep) = discrepancy(problem, first, &positions);
    let mut faceted = false;
    report.displacements = Some(d);
    match candidate.kind {
        RestartKind::SmoothWithPlanes => {
            keep = d[1] <= crate::params::PLAIN_DISPLACEMENT_MAX * d[2];
        }
        // The first (plain) output is over the bound: the detailed one is kept where it is
        // within it, or else the nearer.
        RestartKind::Detailed => {
            keep |= d[1] <= crate::params::PLAIN_DISPLACEMENT_MAX * d[2];
        }
        RestartKind::Impulse => keep = true,
        RestartKind::Plain | RestartKind::Curved => {}
    }
    if candidate.kind == RestartKind::Curved {
        // A side cut into facets has many more creases than the first output.
        let creases = |q: &[V3]| {
            let g = Geometry::new(&problem.topology, q, &problem.faces);
            crate::params::crease_edges(&problem.topology, &g)
        };
        let c = [creases(first), creases(&positions)];
        report.crease_edges = Some(c);
        faceted = c[1] as f64 > crate::params::CURVED_FACET_CREASE_FACTOR * c[0] as f64;
        // Under impulsive noise most vertices did not move, and the displacement a smoothing
        // may make is not the median noise's: the facet check alone decides (on capped
        // cylinders the discrepancy check turned down restarts that halved the error).
        if problem.estimate.impulsive {
            keep = true;
        }
        keep &= !faceted;
    }
    if keep {
        report.alpha = alpha;
        report.r = r;
        Ok(Restarted::Kept(normals, positions))
    } else {
        report.converged = converged;
        Ok(Restarted::Rejected { faceted })
    }
}

/// Whether a restart's displacements (`[first, restarted, target]`, [`discrepancy`]) say it
/// moved the surface more than [`crate::params::PLAIN_DISPLACEMENT_MAX`] times as far as the
/// noise did.
fn moved_too_far(d: [f64; 3]) -> bool {
    d[1] > crate::params::PLAIN_DISPLACEMENT_MAX * d[2]
}

/// The curved restart's r, searched where its first try moved the surface further than the
/// noise did without cutting the side into facets (Morozov's discrepancy principle, as
/// [`discrepancy`] reads it; not in the paper). r is lowered by
/// [`crate::params::CURVED_RETRY_R_FACTOR`] while the output still moves too far, then bisected
/// (geometrically) between the last r too far and the first too near, up to
/// [`crate::params::CURVED_SEARCH_RUNS`] runs; the first run the check keeps is taken. A kept
/// run that ended at the iteration cap without meeting ε stands on a stretch of r where the
/// output jumps with r (README "Parameters"), so r × [`crate::params::CURVED_NUDGE`] is tried
/// once and taken where it is kept too and meets ε. The first try and each run are listed in
/// [`DenoiseReport::curved_search`]. Returns the outcome and its r (the last tried where none
/// was kept, and then [`Restarted::Rejected`]).
fn search_curved_r(
    problem: &Problem,
    first: &Candidate,
    opts: &DenoiseOptions,
    device: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
    report: &mut DenoiseReport,
) -> Result<(Restarted, f64)> {
    let alpha = first.params.0;
    let mut too_far = first.params.1;
    let mut too_near: Option<f64> = None;
    // Lists a run just made (its displacements and convergence are the report's).
    let record = |report: &mut DenoiseReport, r: f64, kept: bool| {
        let d = report.displacements.unwrap_or([0.0, 0.0, 1.0]);
        report.curved_search.push(CurvedTry {
            r,
            displacement_ratio: d[1] / d[2].max(1e-12),
            kept,
            converged: report.converged,
        });
    };
    record(report, too_far, false);
    let mut try_r = |r: f64, report: &mut DenoiseReport| -> Result<Restarted> {
        let candidate = Candidate {
            params: (alpha, r),
            ..*first
        };
        let outcome = restart(problem, &candidate, opts, device, progress, report)?;
        record(report, r, matches!(outcome, Restarted::Kept(..)));
        Ok(outcome)
    };
    let mut r = too_far;
    for _ in 0..crate::params::CURVED_SEARCH_RUNS {
        r = match too_near {
            None => too_far * crate::params::CURVED_RETRY_R_FACTOR,
            Some(near) => (near * too_far).sqrt(),
        };
        match try_r(r, report)? {
            Restarted::Kept(n, p) => {
                if report.converged {
                    return Ok((Restarted::Kept(n, p), r));
                }
                let kept_report = (
                    report.alpha,
                    report.r,
                    report.displacements,
                    report.crease_edges,
                );
                let nudged = r * crate::params::CURVED_NUDGE;
                return match try_r(nudged, report)? {
                    Restarted::Kept(n2, p2) if report.converged => {
                        Ok((Restarted::Kept(n2, p2), nudged))
                    }
                    _ => {
                        (
                            report.alpha,
                            report.r,
                            report.displacements,
                            report.crease_edges,
                        ) = kept_report;
                        report.converged = false;
                        Ok((Restarted::Kept(n, p), r))
                    }
                };
            }
            Restarted::Rejected { faceted: true } => {
                return Ok((Restarted::Rejected { faceted: true }, r))
            }
            Restarted::Rejected { faceted: false } => {
                if report.displacements.is_some_and(moved_too_far) {
                    too_far = r;
                } else {
                    too_near = Some(r);
                }
            }
        }
    }
    Ok((Restarted::Rejected { faceted: false }, r))
}

/// Morozov's discrepancy principle between a first output and a restarted one (positions in
/// the normalised frame): their [`crate::params::normal_displacement`] from the input and the
/// noise's own ([`crate::params::DISCREPANCY_FACTOR`] × the median height noise), and whether
/// the restarted one is to be kept: nearer to the noise's in ratio, and not more than
/// [`crate::params::PLAIN_DISPLACEMENT_MAX`] times it (an output that moved the surface further
/// than the noise did has taken away some of the shape).
fn discrepancy(problem: &Problem, first: &[V3], restarted: &[V3]) -> ([f64; 3], bool) {
    let (d_first, target) = displacement_and_target(problem, first);
    let (d_restarted, _) = displacement_and_target(problem, restarted);
    let miss = |d: f64| (d.max(1e-12) / target.max(1e-12)).ln().abs();
    let keep = d_restarted <= crate::params::PLAIN_DISPLACEMENT_MAX * target
        && miss(d_restarted) < miss(d_first);
    ([d_first, d_restarted, target], keep)
}

/// An output's [`crate::params::normal_displacement`] from the input (positions in the
/// normalised frame) and the noise's own, [`crate::params::DISCREPANCY_FACTOR`] × the median
/// height noise.
fn displacement_and_target(problem: &Problem, output: &[V3]) -> (f64, f64) {
    let e = &problem.estimate;
    let d = crate::params::normal_displacement(
        &problem.topology,
        &problem.faces,
        &problem.positions,
        output,
        e.mean_edge_length,
    );
    (d, crate::params::DISCREPANCY_FACTOR * e.height_noise.0)
}

/// Puts the vertices `unmoved` marks back at their input positions (normalised frame) and
/// fits the others to them: [`crate::params::REFIT_ITERATIONS`] steps of Sun et al.'s update
/// with the last pass's filtered `normals`, the unmoved vertices held. Without the fit the
/// moved vertices sit where the smoothed output had them, off their exact neighbours by the
/// output's own shrinkage. Returns how many were kept.
fn keep_unmoved(
    problem: &Problem,
    normals: &[V3],
    positions: &mut [V3],
    unmoved: &[bool],
) -> usize {
    for ((p, p0), &u) in positions.iter_mut().zip(&problem.positions).zip(unmoved) {
        if u {
            *p = *p0;
        }
    }
    let mut scratch = positions.to_vec();
    for _ in 0..crate::params::REFIT_ITERATIONS {
        crate::vertex_update::step(
            &problem.topology,
            &problem.faces,
            normals,
            positions,
            &mut scratch,
        );
        for ((p, q), &u) in positions.iter_mut().zip(&scratch).zip(unmoved) {
            if !u {
                *p = *q;
            }
        }
    }
    unmoved.iter().filter(|&&u| u).count()
}

/// The impulses' second filtering ([`crate::params::HELD_FACE_WEIGHT`]): Algorithm 1 at α
/// and r from `problem`'s input normals, with the fidelity of eq. (8) raised on the faces
/// whose three vertices `unmoved` keeps and lowered on the others
/// ([`crate::params::held_face_weights`]). On `device` where the backend is the GPU
/// ([`crate::gpu::filter_weighted`]), else on the CPU. Returns the filtered normals; how
/// many faces were held (`held_faces`), the iterations and the times go to `report`.
#[allow(clippy::too_many_arguments)]
fn refilter_held(
    problem: &Problem,
    alpha: f64,
    r: f64,
    opts: &DenoiseOptions,
    unmoved: &[bool],
    device: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
    report: &mut DenoiseReport,
) -> Result<Vec<V3>> {
    let weights = crate::params::held_face_weights(&problem.faces, unmoved);
    let held = weights
        .iter()
        .filter(|&&c| c == crate::params::HELD_FACE_WEIGHT)
        .count();
    let params = opts.filter_params(alpha, r);
    let offset = report.iterations;
    let mut at = |k| progress(offset + k);
    let (normals, f) = if let Some(ctx) = device {
        let (normals, f, stats) =
            crate::gpu::filter_weighted(ctx, problem, &params, &weights, &mut at)?;
        match &mut report.gpu_stats {
            Some(s) => s.add(&stats),
            None => report.gpu_stats = Some(stats),
        }
        (normals, f)
    } else {
        let mut filter = NormalFilter::with_fidelity_weights(
            &problem.topology,
            &problem.geometry,
            params,
            Some(&weights),
        )?;
        filter.run(&problem.normals_in, at)?
    };
    report.iterations += f.iterations;
    // The output's normals are this run's: its convergence and last change are the report's.
    report.converged = report.converged && f.converged;
    report.final_change = f.final_change;
    report.settled_at.extend(f.settled_at);
    report.cg_iterations += f.cg_iterations;
    report.cg_max_residual = report.cg_max_residual.max(f.cg_max_residual);
    report.setup_seconds += f.setup_seconds;
    report.filter_seconds += f.iterate_seconds;
    report.held_faces = Some(held);
    Ok(normals)
}

/// The vertex update's face floors for one pass ([`crate::vertex_update::trust_floors`], read
/// with the problem's flatness and noise kind), or `None` for Sun et al.'s update as
/// published ([`DenoiseOptions::trust_faces`] off).
pub(crate) fn vertex_trust(
    problem: &Problem,
    normals: &[V3],
    trust_faces: bool,
) -> Option<Vec<f64>> {
    if !trust_faces {
        return None;
    }
    crate::vertex_update::trust_floors(
        &problem.topology,
        normals,
        problem.estimate.flatness,
        problem.estimate.impulsive,
    )
}

/// One pass of the method on `problem` at α and r: filter the normals (Algorithm 1), update
/// the vertices (Sun et al.), repair folds. Returns the filtered normals and the new positions
/// (normalised frame) and adds the pass's counts and times to `report`; `progress` is called
/// with the ALM iterations of all passes so far.
fn run_pass(
    problem: &Problem,
    alpha: f64,
    r: f64,
    opts: &DenoiseOptions,
    device: Option<&crate::gpu::GpuContext>,
    progress: &mut dyn FnMut(usize),
    report: &mut DenoiseReport,
) -> Result<(Vec<V3>, Vec<V3>)> {
    let params = &opts.filter_params(alpha, r);
    let offset = report.iterations;
    let progress = &mut |k: usize| progress(offset + k);
    let topo = &problem.topology;
    let first = report.passes == 0;
    let (normals, mut positions, filter) = if let Some(ctx) = device {
        report.backend = format!("gpu: {}", ctx.describe());
        report.solver = "cg (f32, GPU)".into();
        let out = crate::gpu::run_problem(
            ctx,
            problem,
            params,
            opts.vertex_iterations,
            opts.trust_faces,
            progress,
        )?;
        report.vertex_seconds += out.vertex_seconds;
        match &mut report.gpu_stats {
            Some(s) => s.add(&out.stats),
            None => report.gpu_stats = Some(out.stats),
        }
        (out.normals, out.positions, out.filter)
    } else {
        let mut filter = NormalFilter::new(topo, &problem.geometry, *params)?;
        let (normals, f) = filter.run(&problem.normals_in, &mut *progress)?;
        // `auto` may pick another solver per pass: the report lists each one used.
        let name = f.solver.describe();
        if !report.solver.split(" + ").any(|s| s == name) {
            report.solver = if report.solver.is_empty() {
                name.to_string()
            } else {
                format!("{} + {name}", report.solver)
            };
        }
        let t = Instant::now();
        let mut positions = problem.positions.clone();
        let floors = vertex_trust(problem, &normals, opts.trust_faces);
        crate::vertex_update::update_vertices(
            topo,
            &problem.faces,
            &normals,
            floors.as_deref(),
            &mut positions,
            opts.vertex_iterations,
        );
        report.vertex_seconds += t.elapsed().as_secs_f64();
        (normals, positions, f)
    };
    report.passes += 1;
    report.settled_at.extend(filter.settled_at);
    report.iterations += filter.iterations;
    report.converged = filter.converged && (first || report.converged);
    report.final_change = filter.final_change;
    report.cg_iterations += filter.cg_iterations;
    report.cg_max_residual = report.cg_max_residual.max(filter.cg_max_residual);
    report.setup_seconds += filter.setup_seconds;
    report.filter_seconds += filter.iterate_seconds;
    if opts.repair_folds {
        let t = Instant::now();
        let repair = crate::vertex_update::repair_folds(
            topo,
            &problem.faces,
            &normals,
            &mut positions,
            FOLD_REPAIR_ROUNDS,
            FOLD_REPAIR_SUN_ITERATIONS,
        );
        report.vertex_seconds += t.elapsed().as_secs_f64();
        // The repair of the last pass is the one that leaves the output.
        report.fold_repair = Some(repair);
    }
    Ok((normals, positions))
}
