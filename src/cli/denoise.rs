//! `tvdenoise denoise IN -o OUT`: the main job.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;
use tvdenoise::denoise::{Backend, DenoiseOptions};
use tvdenoise::mesh::io::{
    check_output, install_interrupt_cleanup, read_mesh, write_mesh, WriteOptions,
};
use tvdenoise::parts::Prepared;
use tvdenoise::resources;
use tvdenoise::solver::SolverKind;
use tvdenoise::{Error, Result};

/// How the ALM stops ([`tvdenoise::filter::FilterParams`]): shared by `denoise`'s options and
/// `tune`, whose oracle is the oracle of one stop.
#[derive(clap::Args, Debug, Clone)]
pub struct StopArgs {
    /// ALM iterations that recompute the weights w_e (eq. 9) from the current normals; they
    /// stay fixed after. Not in the paper (it recomputes them every iteration: give the
    /// --max-iters value for that, with --min-iters 0); see README "Parameters".
    #[arg(long = "reweight-iters", default_value_t = tvdenoise::filter::REWEIGHT_ITERATIONS)]
    pub reweight_iters: usize,
    /// ALM iterations run before the ε stop is read (the paper, and the default: 0). The
    /// change of an iteration whose weights moved says little of convergence; 20, with
    /// --reweight-iters 20, makes the output follow α and r more smoothly (README
    /// "Parameters").
    #[arg(long = "min-iters", default_value_t = tvdenoise::filter::MIN_ITERATIONS)]
    pub min_iters: usize,
    /// How soft the ε stop is: each ALM iteration stops the run with a weight that goes from
    /// 0 at a change of ε × F to 1 at ε / F, and the output is the normals averaged over those
    /// weights, so that it follows α and r continuously. 1 (the default) is the paper's hard
    /// stop; 2 was measured (README "Parameters", "A soft ε stop").
    #[arg(long = "stop-ramp", default_value_t = tvdenoise::filter::STOP_RAMP)]
    pub stop_ramp: f64,
    /// A pass that reaches the cap K with its last change over F times the least change it
    /// had outputs the normals of that least change, its most settled iterate, instead of the
    /// cap's: the run drifted away from the minimiser it was nearing. Not in the paper; inf
    /// is the paper's (README "The method, as implemented", "Runs that drift away").
    #[arg(long = "drift-factor", default_value_t = tvdenoise::filter::DRIFT_FACTOR)]
    pub drift_factor: f64,
}

impl StopArgs {
    /// These arguments in `opts`.
    pub fn apply(&self, opts: DenoiseOptions) -> DenoiseOptions {
        DenoiseOptions {
            reweight_iterations: self.reweight_iters,
            min_iterations: self.min_iters,
            stop_ramp: self.stop_ramp,
            drift_factor: self.drift_factor,
            ..opts
        }
    }
}

/// Options shared by every command that runs the denoiser.
#[derive(clap::Args, Debug, Clone)]
pub struct MethodArgs {
    /// Fidelity weight α (eq. 8), for the mesh normalised to bounding-box diagonal 1.
    /// Default: estimated from the input (eq. 16).
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: Option<f64>,
    /// ALM penalty r (eq. 11). Default: estimated from the input (see README "Parameters").
    #[arg(long, allow_negative_numbers = true)]
    pub r: Option<f64>,
    /// Cap K on ALM iterations.
    #[arg(long = "max-iters", default_value_t = 70)]
    pub max_iters: usize,
    /// Stopping threshold ε on ‖N^k − N^{k−1}‖²_V (normalised mesh).
    #[arg(long, default_value_t = 1e-5, allow_negative_numbers = true)]
    pub eps: f64,
    #[command(flatten)]
    pub stop: StopArgs,
    /// Sun et al. vertex-update iterations.
    #[arg(long = "vertex-iters", default_value_t = 35)]
    pub vertex_iters: usize,
    /// N-subproblem solver on the CPU: auto (per pass: cholesky where the system is weakly
    /// diagonally dominant, as with planar shapes, cg otherwise), cholesky (exact, factored
    /// once) or cg (Jacobi PCG). The GPU always runs its Jacobi PCG.
    #[arg(long, default_value = "auto")]
    pub solver: SolverKind,
    /// Where to run: cpu, gpu (an error without an adapter) or auto (GPU when present).
    #[arg(long, default_value = "cpu")]
    pub backend: Backend,
    /// CG relative residual target per channel.
    #[arg(long = "cg-tol", default_value_t = 1e-6)]
    pub cg_tol: f64,
    /// Turn off the fold repair (turning back folded input normals, unfolding triangles
    /// after the vertex update). With --reweight-iters equal to --max-iters, --plain-vertex-update
    /// and --passes 1: the paper's method exactly.
    #[arg(long = "no-fold-repair")]
    pub no_fold_repair: bool,
    /// Sun et al.'s vertex update as published: every face weight 1. By default the faces
    /// along the creases of a piecewise-flat shape (and all faces under impulsive noise) weigh
    /// by how well they fit their filtered normal, and under impulsive noise on a detailed
    /// surface the vertices the noise did not move keep their input positions. See README
    /// "The method, as implemented".
    #[arg(long = "plain-vertex-update")]
    pub plain_vertex_update: bool,
    /// Passes of the whole method: pass k >= 2 denoises the previous output with alpha
    /// times 4^(k-1); a shape of planes (planar restart) or largely tangential noise gets
    /// one more. Not in the paper; 1 is the paper's single pass. See README "Parameters".
    #[arg(long, default_value_t = tvdenoise::denoise::PASSES)]
    pub passes: usize,
    /// Skip the hold-out check of the estimated alpha and r: by default, on meshes of 32
    /// vertices to 150k faces (under impulsive noise smooth shapes and CAD shapes without
    /// flat planes), the rule's alpha and r and their neighbours on a grid are scored by
    /// how well they predict vertices held out of the input (and, on smooth shapes under
    /// Gaussian noise, the face normals of patches held out), and one that predicts them
    /// clearly better is taken (three to nine more runs per held-out mesh; small meshes
    /// hold out in several). See README "The hold-out check".
    #[arg(long = "no-holdout")]
    pub no_holdout: bool,
    /// Filter an input that reads clean too: by default, with alpha and r both estimated, an
    /// input whose neighbouring vertices' offsets agree as a surface's own shape makes them
    /// (not as noise does) is left as it is. See README "Nearly clean inputs".
    #[arg(long = "denoise-clean")]
    pub denoise_clean: bool,
}

impl MethodArgs {
    /// The library options these arguments stand for.
    pub fn options(&self) -> DenoiseOptions {
        self.stop.apply(DenoiseOptions {
            alpha: self.alpha,
            r: self.r,
            max_iterations: self.max_iters,
            eps: self.eps,
            vertex_iterations: self.vertex_iters,
            solver: self.solver,
            backend: self.backend,
            cg_tolerance: self.cg_tol,
            repair_folds: !self.no_fold_repair,
            trust_faces: !self.plain_vertex_update,
            passes: self.passes,
            holdout: !self.no_holdout,
            leave_clean: !self.denoise_clean,
            ..DenoiseOptions::default()
        })
    }
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input mesh (.obj, .off, .ply).
    pub input: PathBuf,
    /// Output mesh (.obj, .off, .ply); written atomically.
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub method: MethodArgs,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// No progress bar and no summary (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Times of the stages the library does not see.
#[derive(serde::Serialize)]
struct Summary<'a> {
    input: String,
    output: String,
    #[serde(flatten)]
    report: &'a tvdenoise::DenoiseReport,
    read_seconds: f64,
    write_seconds: f64,
    total_seconds: f64,
    peak_memory_bytes: Option<u64>,
}

pub fn run(args: Args) -> Result<()> {
    let t_start = Instant::now();
    let opts = args.method.options();
    opts.validate()?;
    check_output(Some(&args.input), &args.output, args.force)?;
    install_interrupt_cleanup();

    let t = Instant::now();
    let mesh = read_mesh(&args.input)?;
    let read_seconds = t.elapsed().as_secs_f64();

    if opts.backend == Backend::Cpu {
        let need = resources::estimate_cpu_bytes(
            mesh.n_vertices(),
            mesh.n_faces(),
            opts.solver.may_factor(mesh.n_faces()),
        );
        let avail = resources::available_bytes();
        if !args.quiet && !args.json {
            eprintln!(
                "{}: {} vertices, {} faces; the CPU path needs about {}{}",
                args.input.display(),
                mesh.n_vertices(),
                mesh.n_faces(),
                resources::mib(need),
                avail
                    .map(|a| format!(" ({} available)", resources::mib(a)))
                    .unwrap_or_default()
            );
        }
        if let Some(avail) = avail {
            if need > avail {
                return Err(Error::Resource {
                    message: format!(
                        "{}: denoising {} faces on the CPU needs about {}, but only {} is available",
                        args.input.display(),
                        mesh.n_faces(),
                        resources::mib(need),
                        resources::mib(avail)
                    ),
                });
            }
        }
    }

    let t = Instant::now();
    let context = args.input.display().to_string();
    let prepared = Prepared::new(&mesh, &context, &opts)?;
    let prepare_seconds = t.elapsed().as_secs_f64();

    let bar = ProgressBar::with_draw_target(
        Some((opts.max_iterations * opts.passes) as u64),
        ProgressDrawTarget::hidden(),
    );
    bar.set_style(
        ProgressStyle::with_template("{spinner} ALM {pos}/{len} [{elapsed_precise}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let t_run = Instant::now();
    let mut shown = false;
    let quiet = args.quiet;
    let mut progress = |k: usize| {
        bar.set_position(k as u64);
        if !quiet && !shown && t_run.elapsed().as_secs_f64() > 1.0 {
            bar.set_draw_target(ProgressDrawTarget::stderr());
            shown = true;
        }
    };
    let mut out = prepared.run(&opts, None, &mut progress)?;
    bar.finish_and_clear();
    out.report.prepare_seconds = prepare_seconds;

    let t = Instant::now();
    let report = out.report.clone();
    let denoised = out.into_mesh(&mesh);
    write_mesh(
        &args.output,
        &denoised,
        &WriteOptions {
            force: args.force,
            ..Default::default()
        },
    )?;
    let write_seconds = t.elapsed().as_secs_f64();

    let summary = Summary {
        input: args.input.display().to_string(),
        output: args.output.display().to_string(),
        report: &report,
        read_seconds,
        write_seconds,
        total_seconds: t_start.elapsed().as_secs_f64(),
        peak_memory_bytes: resources::peak_rss_bytes(),
    };
    if args.json {
        let text = serde_json::to_string_pretty(&summary)
            .map_err(|e| Error::solver(format!("could not serialise the summary: {e}")))?;
        println!("{text}");
    } else if !args.quiet {
        print_summary(&summary);
    }
    Ok(())
}

fn print_summary(s: &Summary) {
    let r = s.report;
    println!("{} -> {}", s.input, s.output);
    println!("mesh: {} vertices, {} faces, {} edges ({} boundary, {} non-manifold, {} inconsistently oriented), {} degenerate faces, {} unreferenced vertices, {} components",
        r.n_vertices, r.n_faces, r.n_edges, r.n_boundary_edges, r.n_nonmanifold_edges, r.n_inconsistent_edges, r.n_degenerate_faces, r.n_unreferenced_vertices, r.n_components);
    let src = |est: bool| if est { "estimated" } else { "given" };
    println!(
        "parameters: x = E/tvEnergy = {:.1}, alpha = {:.4} ({}), r = {:.4} ({})",
        r.x,
        r.alpha,
        src(r.alpha_estimated),
        r.r,
        src(r.r_estimated)
    );
    if r.coarse {
        println!("{}", coarse_caution(r));
    }
    if let Some(e) = &r.estimate {
        println!(
            "surface: {} (flatness {:.2} from normal spread {:.3}{}, plainness {:.2} from erosion {}), {} noise, height noise {:.3} (median) / {:.3} (rms) of the edge length",
            e.surface(),
            e.flatness,
            e.normal_spread,
            if e.facing > tvdenoise::params::FACING_MIN {
                format!(
                    ", {:.3} over the cap of directions of a surface facing one way by {:.2}",
                    tvdenoise::params::cap_spread(e.normal_spread, e.facing),
                    e.facing
                )
            } else {
                String::new()
            },
            e.plainness,
            e.erosion.map_or("not needed".to_string(), |g| format!("{g:.3}")),
            if e.impulsive { "impulsive" } else { "Gaussian" },
            e.height_noise.0,
            e.height_noise.1
        );
    }
    for line in decisions(r) {
        println!("{line}");
    }
    if let Some(rule) = &r.rule {
        let lines = decisions(rule);
        println!(
            "the rule's own run: alpha = {:.4}, r = {:.4}{}",
            rule.alpha,
            rule.r,
            if lines.is_empty() {
                ""
            } else {
                ", where it read:"
            }
        );
        for line in lines {
            println!("  {line}");
        }
    }
    if let Some(h) = &r.holdout {
        let rule = h.candidates[0];
        let c = h.candidates[h.chosen];
        let patches = match (h.patches, h.mode) {
            (0, _) => String::new(),
            (_, tvdenoise::holdout::Mode::Impulsive) => " (their faces scored too)".to_string(),
            (n, tvdenoise::holdout::Mode::Gaussian) => match h.patch_detail {
                _ if h.patch_use == tvdenoise::holdout::PatchUse::Rank => {
                    format!(" and {n} patches (a piecewise-flat shape read mostly curved: the vertices' score says whether, the patches' which)")
                }
                Some(d) => {
                    let limit = tvdenoise::holdout::PATCH_DETAIL_RATIO;
                    if tvdenoise::holdout::vertices_must_agree(Some(d)) {
                        format!(" and {n} patches (detail {d:.2}, from {limit}: the vertices' score must agree)")
                    } else {
                        format!(" and {n} patches (detail {d:.2}, under {limit}: their score stands alone)")
                    }
                }
                None => format!(" and {n} patches"),
            },
        };
        println!(
            "hold-out check: {} vertices in {} fold(s){patches} held out with noise {:.3} of the edge length, {} candidates in {:.2} s: {}",
            h.held_out,
            h.folds,
            h.sigma,
            h.candidates.len(),
            h.seconds,
            if h.chosen == 0 {
                "the rule's alpha and r kept".to_string()
            } else if h.refused && r.unseen_by(&c) {
                format!(
                    "alpha = {:.4}, r = {:.4} scored best, but its held-out runs kept no unmoved vertex where the output kept them, put candidates back and filtered again with their faces held: the rule's output kept",
                    c.alpha, c.r
                )
            } else if h.refused {
                format!(
                    "alpha = {:.4}, r = {:.4} scored best, but its run on the input failed or kept no unmoved vertex where its held-out runs did: the rule's output kept",
                    c.alpha, c.r
                )
            } else {
                format!(
                    "alpha = {:.4}, r = {:.4} taken over the rule's {:.4}, {:.4} (score {:.3} of the rule's{})",
                    c.alpha,
                    c.r,
                    rule.alpha,
                    rule.r,
                    c.score / rule.score,
                    match (c.patch_score, rule.patch_score) {
                        (Some(a), Some(b)) => format!(", patches {:.3}", a / b),
                        _ => String::new(),
                    }
                )
            }
        );
    }
    if !r.parts.is_empty() {
        println!(
            "parts: {} denoised apart, each with its own parameters (the lines above are the largest's):",
            r.parts.len()
        );
        for (k, p) in r.parts.iter().enumerate() {
            let restart = [
                (p.planar_restart, ", planar restart"),
                (p.curved_restart, ", curved restart"),
                (p.plain_restart, ", plain restart"),
                (p.detail_restart, ", detailed restart"),
                (p.impulse_restart, ", impulse restart"),
                (p.impulse_kept.is_some(), ", unmoved vertices kept"),
                (p.coarse, ", coarse"),
                (p.reads_clean.is_some(), ", read clean and left as it is"),
            ]
            .iter()
            .filter(|(on, _)| *on)
            .map(|(_, s)| *s)
            .collect::<String>();
            println!(
                "  part {}: {} faces, {}{}, alpha = {:.4}, r = {:.4}{restart}, {} passes, {} ALM iterations{}",
                k + 1,
                p.n_faces,
                p.surface,
                if p.impulsive { ", impulsive noise" } else { "" },
                p.alpha,
                p.r,
                p.output_passes,
                p.iterations,
                if p.converged { "" } else { " (iteration cap)" }
            );
        }
    }
    println!("backend: {}, solver: {}", r.backend, r.solver);
    // Where nothing was filtered, the `clean:` line above says why.
    if r.reads_clean.is_none() || !r.parts.is_empty() {
        print_filter_line(r);
    }
    if let Some(f) = &r.fold_repair {
        println!(
            "fold repair: {} input normals turned back; {} folded faces after the vertex update, {} left after {} rounds",
            r.n_folded_input, f.folded_before, f.folded_after, f.rounds
        );
    }
    if let Some(g) = &r.gpu_stats {
        println!(
            "gpu: {:.1} dispatches and {:.2} readbacks per ALM iteration; vertex update {} dispatches, {} readbacks",
            g.dispatches_per_iteration(),
            g.readbacks_per_iteration(),
            g.vertex_dispatches,
            g.vertex_readbacks
        );
    }
    let mut holdout = r.holdout.as_ref().map_or(String::new(), |h| {
        format!(", hold-out check {:.3} s", h.seconds)
    });
    if let Some(t) = r.clean_check_seconds {
        holdout.push_str(&format!(", clean check (the filter's run, read) {t:.3} s"));
    }
    println!(
        "time: read {:.3} s, prepare {:.3} s, setup {:.3} s, filter {:.3} s, vertex update ({} iterations) {:.3} s{holdout}, write {:.3} s, total {:.3} s",
        s.read_seconds, r.prepare_seconds, r.setup_seconds, r.filter_seconds, r.vertex_iterations, r.vertex_seconds, s.write_seconds, s.total_seconds
    );
    if let Some(p) = s.peak_memory_bytes {
        println!("peak memory: {}", resources::mib(p));
    }
}

/// The summary's `normal filter:` line: passes, ALM and CG iterations, the last change.
fn print_filter_line(r: &tvdenoise::DenoiseReport) {
    let mut held = match r.min_iterations {
        0 => String::new(),
        m => format!(", no stop before iteration {m}"),
    };
    if r.stop_ramp > 1.0 {
        held += &format!(", the eps stop soft over a factor {}", r.stop_ramp);
    }
    if !r.settled_at.is_empty() {
        let at: Vec<String> = r.settled_at.iter().map(|k| k.to_string()).collect();
        held += &format!(
            "; {} drifted over {}x past its most settled iterate, whose normals it took (iteration {})",
            if r.settled_at.len() == 1 { "a pass" } else { "passes" },
            r.drift_factor,
            at.join(", ")
        );
    }
    println!(
        "normal filter: {} pass{}, {} ALM iterations in all ({}; weights recomputed in the first {} of each pass{held}), final ||N^k - N^(k-1)||^2_V = {:.3e}, {} CG iterations (max relative residual {:.1e})",
        r.passes,
        if r.passes == 1 { "" } else { "es" },
        r.iterations,
        if r.converged { "converged" } else { "iteration cap" },
        r.reweight_iterations,
        r.final_change,
        r.cg_iterations,
        r.cg_max_residual
    );
}

/// The summary's `caution:` line for a coarse input ([`tvdenoise::DenoiseReport::coarse`]).
fn coarse_caution(r: &tvdenoise::DenoiseReport) -> String {
    let limit = tvdenoise::params::COARSE_VERTICES;
    let what = if r.parts.is_empty() {
        format!("{} vertices is under {limit}", r.n_vertices)
    } else {
        let n = r.parts.iter().filter(|p| p.coarse).count();
        format!(
            "{n} of the {} parts have under {limit} vertices",
            r.parts.len()
        )
    };
    // The record of the input's size band on the generated set (README "Evaluation and
    // benchmark", where the caution is measured): under the hold-out check's minimum nothing
    // tests the rule's α and r, and such inputs fail seven times as often as the others.
    let min = tvdenoise::holdout::HOLDOUT_MIN_VERTICES;
    let record = if !r.parts.is_empty() {
        ": on the project's generated meshes 22 of the 248 such inputs came out worse than they \
         went in"
            .to_string()
    } else if r.holdout.is_none() && r.n_vertices < min {
        format!(
            ", and under {min} the hold-out check cannot test them: on the project's generated \
             meshes 11 of the 32 such inputs came out worse than they went in"
        )
    } else {
        format!(
            ": on the project's generated meshes 11 of the 216 such inputs ({min} to {} vertices) \
             came out worse than they went in",
            limit - 1
        )
    };
    format!(
        "caution: {what}, too few for the estimated parameters to be sure{record} (README \
         \"Evaluation and benchmark\", `params::COARSE_VERTICES`). Compare the output with the \
         input, or give --alpha and --r (`tvdenoise tune` finds them against a clean mesh)"
    )
}

/// The curved restart's search for r, where it ran ([`tvdenoise::DenoiseReport::curved_search`]):
/// how far the first try moved the surface, and where the search ended.
fn curved_search(r: &tvdenoise::DenoiseReport) -> String {
    let (Some(first), Some(last)) = (r.curved_search.first(), r.curved_search.last()) else {
        return String::new();
    };
    format!(
        "; the first try moved the surface {:.2}x as far as the noise did, so r was searched down in {} runs: {} at r = {:.4} ({:.2}x{})",
        first.displacement_ratio,
        r.curved_search.len() - 1,
        if last.kept { "kept" } else { "none kept, the last" },
        last.r,
        last.displacement_ratio,
        if last.converged { "" } else { ", at the iteration cap" }
    )
}

/// Which bound a clean reading `c` is over, in words ([`tvdenoise::denoise::leaves_clean`]).
fn clean_bound(c: f64) -> String {
    if c > tvdenoise::params::CLEAN_COHERENCE {
        format!("over {}", tvdenoise::params::CLEAN_COHERENCE)
    } else {
        format!(
            "over {}, where all its faces meet at creases and the filter has no planes to flatten",
            tvdenoise::params::CLEAN_COHERENCE_CREASED
        )
    }
}

/// The summary's lines of the decisions read on a run's outputs (restarts, kept vertices,
/// the noise's kind), for the final run and, where the hold-out check took another α and r,
/// the rule's own ([`tvdenoise::DenoiseReport::rule`]).
fn decisions(r: &tvdenoise::DenoiseReport) -> Vec<String> {
    let mut out = Vec::new();
    let gain = tvdenoise::params::CLEAN_AGREEMENT_GAIN;
    let before = r.estimate.as_ref().map_or(0.0, |e| e.offset_coherence);
    match (r.reads_clean, r.filtered_coherence) {
        (Some(c), after) => out.push(format!(
            "clean: neighbouring vertices' offsets from their neighbours' mean agree (correlation {c:.2}, {}; noise makes them disagree, about -0.24), as the surface's own shape makes them{}: the input reads clean, and the output is the input, nothing filtered. To filter it anyway give --denoise-clean, or --alpha and --r",
            clean_bound(c),
            after.map_or(String::new(), |a| format!(
                ", and the filter's output agrees little more ({a:.2}: {:.0}% of the disagreement taken away, under {:.0}%; what it would take is the surface's own)",
                100.0 * tvdenoise::params::agreement_gain(c, a),
                100.0 * gain
            ))
        )),
        (None, Some(after)) => out.push(format!(
            "clean: neighbouring vertices' offsets from their neighbours' mean agree (correlation {before:.2}, {}), as a clean surface's do, but the filter's output agrees far more ({after:.2}: {:.0}% of the disagreement taken away, {:.0}% or more): what it took away was noise, so the output is the filter's",
            clean_bound(before),
            100.0 * tvdenoise::params::agreement_gain(before, after),
            100.0 * gain
        )),
        (None, None) => {}
    }
    if let Some(c) = r.curved_share {
        out.push(format!(
            "planes: {:.1}% of the first pass's output is off its dominant planes (crease bands left out){}",
            100.0 * c,
            if r.planar_restart {
                format!(
                    ": a shape of planes, so the first pass was run again with the alpha and r above, eps = {:.1e} and {} passes",
                    r.eps, r.output_passes
                )
            } else if r.curved_restart && r.smooth_with_planes {
                ": read as smooth but with planes (a curved CAD shape), so the first pass was run again with the curved parameters of the CAD alpha above".to_string()
            } else if r.smooth_with_planes {
                ": read as smooth but with planes; the curved CAD parameters were tried and not kept (they moved the surface further than the noise did)".to_string()
            } else if r.curved_restart {
                format!(
                    ": mostly curved (a mean jump of {:.4} per edge off the creases), so the first pass was run again with the heavier smoothing above{}",
                    r.curved_jump.unwrap_or(0.0),
                    if r.curved_retry {
                        " (a second time at a lower r: the first try cut the side into facets)"
                            .to_string()
                    } else {
                        curved_search(r)
                    }
                )
            } else if let Some([first, restarted]) = r.crease_edges {
                format!(
                    ": mostly curved, but the heavier smoothing was not kept: it cut the side into facets or moved the surface further than the noise did (edges over {:.0} deg: {first} on the first output, {restarted} on the smoothed one{})",
                    tvdenoise::params::CREASE_BAND_DEG,
                    if r.curved_retry { ", second try" } else { "" }
                ) + &curved_search(r)
            } else if let Some(read) = r
                .plane_read_share
                .filter(|&a| a < tvdenoise::params::PLANE_READ_SHARE_FULL)
            {
                format!(
                    ": no reading, only {:.1}% of it lies off the crease bands (a mesh this coarse meets its neighbours at over {:.0} deg nearly everywhere), too little to read planes or curves from, so nothing was run again",
                    100.0 * read,
                    tvdenoise::params::CREASE_BAND_DEG
                )
            } else if c < tvdenoise::params::PLANAR_SHARE_CURVED
                && r.plane_rms_deg.is_some_and(|d| d > tvdenoise::params::PLANE_RMS_FLAT_DEG)
            {
                format!(
                    ": its planes' normals stray {:.2} deg (RMS) from their directions, so they are bands of a gently curved surface and no planar restart was made",
                    r.plane_rms_deg.unwrap_or(0.0)
                )
            } else {
                String::new()
            }
        ));
    }
    if let Some(d) = r.surface_detail {
        let tried = match r.displacements {
            Some([detail, plain, target]) => format!(
                "; run again plain: it moved the surface by {plain:.3} against {detail:.3} as read and the noise's {target:.3} (edge lengths), so the {} output is kept",
                if r.plain_restart { "plain" } else { "first" }
            ),
            None => String::new(),
        };
        out.push(format!(
            "detail: {d:.3e} on the first pass's output (plain below {:.0e}){tried}",
            tvdenoise::params::DETAIL_PLAIN
        ));
    }
    match (r.impulse_kept, r.missed_spikes) {
        (Some(kept), _) if r.exact_alone => out.push(format!(
            "exact planes: {kept} of {} vertices stand on two neighbouring faces of one exact plane, so the noise did not move them: they keep their input positions and the others are fitted to them",
            r.n_vertices
        )),
        (Some(kept), None) => out.push(format!(
            "impulsive noise on a surface with detail ({:.3e} on the output): {kept} of {} vertices, taken for unmoved, keep their input positions and the others are fitted to them{}",
            r.impulse_detail.unwrap_or(0.0),
            r.n_vertices,
            if r.impulse_restart {
                ", and the first pass was run again at the larger r above"
            } else {
                ""
            }
        )),
        (kept, Some(missed)) => {
            let spikes = r.estimate.map_or(0.0, |e| e.spike_share);
            // Read spiky by the offsets' kurtosis, not by the share.
            let by_kurtosis = match r.estimate {
                Some(e) if e.spiky_by_kurtosis => format!(
                    ", and the offsets' kurtosis {:.2} over {}",
                    e.offset_kurtosis,
                    tvdenoise::params::SPIKY_KURTOSIS
                ),
                _ => String::new(),
            };
            // What the share says, and what the re-reading of the kept vertices did.
            let (reading, reread) = match r.reread_moved {
                Some(more) => (
                    format!(
                        "from {}% to {}%: more were moved than taken",
                        100.0 * tvdenoise::params::REREAD_SHARE,
                        100.0 * tvdenoise::params::MISSED_SPIKE_SHARE_MAX
                    ),
                    format!(
                        "; so the kept ones were read again against the filtered normals' planes, up to {} times, and {more} more taken for moved{}",
                        tvdenoise::params::REREAD_ROUNDS,
                        match r.held_faces {
                            Some(held) => format!(
                                ", and the normals filtered again from the input's with the {held} faces of three kept vertices held"
                            ),
                            None => String::new(),
                        }
                    ),
                ),
                None => (missed_reading(missed, r.missed_change), String::new()),
            };
            match kept {
                Some(kept) => out.push(format!(
                    "single vertices stand off the surface ({:.2}% spikes{by_kurtosis}): {kept} of {} vertices, taken for unmoved, keep their input positions and the others are fitted to them (the output put back {:.2}% of them alone, {reading}){reread}{}",
                    100.0 * spikes,
                    r.n_vertices,
                    100.0 * missed,
                    match r.put_back {
                        Some(back) => format!(
                            "; under {}% the candidates missed few, so each was read again at its input position against the filtered normals' planes, and {back} that fit them as their kept neighbours do were put back{}",
                            100.0 * tvdenoise::params::PUT_BACK_SHARE,
                            match r.held_faces {
                                Some(held) => format!(
                                    "; then the normals were filtered again from the output's with the {held} faces of three kept vertices held"
                                ),
                                None => String::new(),
                            }
                        ),
                        None => String::new(),
                    }
                )),
                None => out.push(format!(
                    "single vertices stand off the surface ({:.2}% spikes{by_kurtosis}), but the output put back {:.2}% of those taken for unmoved alone (over {}%): more were moved, and every vertex keeps its output position",
                    100.0 * spikes,
                    100.0 * missed,
                    100.0 * tvdenoise::params::MISSED_SPIKE_SHARE
                )),
            }
        }
        (None, None) => {}
    }
    if let (Some(exact), Some(_), false) = (r.exact_kept, r.impulse_kept, r.exact_alone) {
        out.push(format!("exact planes: {exact} of the kept vertices stand on two neighbouring faces of one exact plane"));
    }
    if let (Some([_, detailed, target]), Some([reading, own])) =
        (r.detail_displacements, r.detail_reading)
    {
        out.push(format!(
            "detail lost: read plain, but the output moved the surface at the scale of a few edges by {reading:.3} against the noise's own {own:.3} there (edge lengths; over {}x), so the first pass was run again with a detailed surface's alpha and r: it moved it by {detailed:.3} in all (the noise {target:.3}), and the {} output is kept",
            tvdenoise::params::PLAIN_DISPLACEMENT_MAX,
            if r.detail_restart { "detailed" } else { "plain" }
        ));
    }
    if let (true, Some(e)) = (r.tangential_noise, &r.estimate) {
        out.push(format!(
            "noise: largely tangential (mean jump / height noise {:.2} >= {}), so {} passes",
            e.tangential_ratio(),
            tvdenoise::params::TANGENTIAL_NOISE_RATIO,
            r.output_passes
        ));
    }
    out
}

/// Why the vertices taken for unmoved were kept though the output put some back alone
/// ([`tvdenoise::params::MissedSpikes::keep`]): few of them, or, between
/// [`tvdenoise::params::MISSED_SPIKE_SHARE`] and [`tvdenoise::params::MISSED_SPIKE_SHARE_MAX`],
/// little of the output's change to them at those spikes.
fn missed_reading(missed: f64, change: Option<f64>) -> String {
    use tvdenoise::params::{MISSED_CHANGE_MAX, MISSED_SPIKE_SHARE, MISSED_SPIKE_SHARE_MAX};
    match change {
        Some(c) if missed >= MISSED_SPIKE_SHARE => format!(
            "over {}% but under {}%, and only {:.1}% of the output's change to them at those (under {}%): it mostly moved vertices it should have left",
            100.0 * MISSED_SPIKE_SHARE,
            100.0 * MISSED_SPIKE_SHARE_MAX,
            100.0 * c,
            100.0 * MISSED_CHANGE_MAX
        ),
        _ => format!("under {}%", 100.0 * MISSED_SPIKE_SHARE),
    }
}
