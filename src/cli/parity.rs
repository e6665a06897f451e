//! `tvdenoise parity IN`: runs the CPU (f64, CG solver) and the GPU (f32) backends on one
//! input and prints, stage by stage, how far apart they are, so that a new GPU or driver can
//! be checked in one command:
//! 1. the first jumps `[N_in]_e` (eq. 2);
//! 2. the first N-subproblem solve (eq. 14, CG warm-started at N_in);
//! 3. the normals after `--k` ALM iterations (Algorithm 1);
//! 4. the final normals (after `--max-iters` iterations or convergence);
//! 5. the final positions (Sun et al. vertex update).
//!
//! Normals are compared by angle (degrees); jumps and positions by distance, positions
//! relative to the bounding-box diagonal.

use std::path::PathBuf;
use std::time::Instant;
use tvdenoise::denoise::{run as denoise_run, Backend, DenoiseOptions, Problem};
use tvdenoise::filter::{rhs, FilterParams, NormalFilter};
use tvdenoise::gpu::{self, FaceField, GpuContext, GpuFilter, Stage};
use tvdenoise::operators::{jump, V3};
use tvdenoise::solver::{CgSolver, NSolver, SolverKind, SystemMatrix};
use tvdenoise::Result;

#[derive(clap::Args)]
pub struct Args {
    /// Input mesh (.obj, .off, .ply).
    pub input: PathBuf,
    /// Fidelity weight α (estimated from the input when omitted).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Penalty r (estimated from the input when omitted).
    #[arg(long)]
    pub r: Option<f64>,
    /// ALM iteration cap K of the full runs.
    #[arg(long, default_value_t = 70)]
    pub max_iters: usize,
    /// ALM iterations of the intermediate comparison (stage 3).
    #[arg(long, default_value_t = 5)]
    pub k: usize,
    /// Vertex-update iterations.
    #[arg(long, default_value_t = 35)]
    pub vertex_iters: usize,
    /// The ALM stop of the full runs (as `denoise`'s).
    #[command(flatten)]
    pub stop: super::denoise::StopArgs,
}

/// Largest and mean of a list of non-negative differences.
fn max_mean(v: &[f64]) -> (f64, f64) {
    let max = v.iter().copied().fold(0.0, f64::max);
    (max, v.iter().sum::<f64>() / v.len().max(1) as f64)
}

fn dist(a: V3, b: V3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Angle in degrees between two vectors; `None` where either is zero.
fn angle(a: V3, b: V3) -> Option<f64> {
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    if s == 0.0 && d == 0.0 {
        return None;
    }
    Some(s.atan2(d).to_degrees())
}

fn angles(a: &[V3], b: &[V3]) -> Vec<f64> {
    a.iter().zip(b).filter_map(|(x, y)| angle(*x, *y)).collect()
}

fn line(stage: &str, what: &str, v: &[f64], unit: &str) {
    let (max, mean) = max_mean(v);
    println!("{stage:<28} {what:<26} max {max:>10.3e} {unit:<4} mean {mean:>10.3e} {unit}");
}

pub fn run(args: Args) -> Result<()> {
    let mesh = tvdenoise::mesh::io::read_mesh(&args.input)?;
    let name = args.input.display().to_string();
    let problem = Problem::new(&mesh, &name)?;
    let opts = args.stop.apply(DenoiseOptions {
        alpha: args.alpha,
        r: args.r,
        max_iterations: args.max_iters,
        vertex_iterations: args.vertex_iters,
        solver: SolverKind::Cg,
        // The method's parity, not the parameter check's.
        holdout: false,
        ..DenoiseOptions::default()
    });
    opts.validate()?;
    if args.k == 0 {
        return Err(tvdenoise::Error::param("k", "must be at least 1"));
    }
    let (alpha, r) = problem.parameters(&opts);
    let params: FilterParams = opts.filter_params(alpha, r);
    let ctx = GpuContext::new()?;
    let topo = &problem.topology;
    let geom = &problem.geometry;
    println!(
        "{name}: {} vertices, {} faces, {} jump edges; alpha {alpha:.4} r {r:.4}",
        topo.n_vertices,
        topo.n_faces,
        topo.jump_edges.len()
    );
    println!("GPU: {}", ctx.describe());

    let t = Instant::now();
    let gpu = GpuFilter::new(&ctx, &problem, &params)?;
    println!(
        "GPU setup (assembly, upload, pipelines): {:.3} s",
        t.elapsed().as_secs_f64()
    );

    // 1. First jumps.
    gpu.run_stages(&[Stage::Jumps])?;
    let j_gpu = gpu.read_edge(gpu::EdgeField::Jumps)?;
    let j_cpu = jump(topo, &problem.normals_in);
    let d: Vec<f64> = j_gpu
        .iter()
        .zip(&j_cpu)
        .map(|(a, b)| dist(*a, *b))
        .collect();
    line("1. first jumps [N_in]_e", "|difference|", &d, "");

    // 2. First CG solve.
    gpu.run_stages(&[Stage::Rhs])?;
    let s_gpu = gpu.solve()?;
    let x_gpu = gpu.read_face(FaceField::Normals)?;
    let zero = vec![[0.0; 3]; topo.jump_edges.len()];
    let b = rhs(topo, geom, &problem.normals_in, &zero, &zero, alpha, r);
    let a = SystemMatrix::assemble(topo, geom, alpha, r);
    let mut cg = CgSolver::new(a, params.cg_tolerance, params.cg_max_iterations);
    let mut x_cpu = problem.normals_in.clone();
    let s_cpu = cg.solve(&b, &mut x_cpu)?;
    line(
        "2. first CG solve",
        "angle of solution",
        &angles(&x_gpu, &x_cpu),
        "deg",
    );
    println!(
        "{:<28} iterations gpu {} cpu {}, relative residual gpu {:.2e} cpu {:.2e}",
        "", s_gpu.iterations, s_cpu.iterations, s_gpu.relative_residual, s_cpu.relative_residual
    );

    // 3. After k ALM iterations.
    gpu.reset()?;
    let mut cpu = NormalFilter::new(topo, geom, params)?;
    let mut state = cpu.initial_state(&problem.normals_in);
    let k = args.k.min(args.max_iters);
    let (mut c_gpu, mut c_cpu) = (0.0, 0.0);
    for i in 0..k {
        c_gpu = gpu.step(i)?.0;
        c_cpu = cpu.step(&problem.normals_in, &mut state, i)?.0;
    }
    let n_gpu = gpu.read_face(FaceField::Normals)?;
    line(
        &format!("3. after {k} ALM iterations"),
        "normal angle",
        &angles(&n_gpu, &state.normals),
        "deg",
    );
    println!(
        "{:<28} change ||N^k - N^k-1||^2_V gpu {c_gpu:.6e} cpu {c_cpu:.6e}",
        ""
    );

    // 4./5. Full runs.
    let t = Instant::now();
    let cpu_out = denoise_run(
        &problem,
        &DenoiseOptions {
            backend: Backend::Cpu,
            ..opts.clone()
        },
        None,
        &mut |_| {},
    )?;
    let t_cpu = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let gpu_out = gpu::run_problem(
        &ctx,
        &problem,
        &params,
        args.vertex_iters,
        opts.trust_faces,
        &mut |_| {},
    )?;
    let t_gpu = t.elapsed().as_secs_f64();
    line(
        "4. final normals",
        "normal angle",
        &angles(&gpu_out.normals, &cpu_out.normals),
        "deg",
    );
    println!(
        "{:<28} ALM iterations gpu {} cpu {}, CG iterations gpu {} cpu {}",
        "",
        gpu_out.filter.iterations,
        cpu_out.report.iterations,
        gpu_out.filter.cg_iterations,
        cpu_out.report.cg_iterations
    );
    let diag = mesh.bbox_diagonal().max(f64::MIN_POSITIVE);
    let d: Vec<f64> = gpu_out
        .positions
        .iter()
        .zip(&cpu_out.positions)
        .map(|(g, c)| dist(problem.normalization.inverse(*g), *c) / diag)
        .collect();
    line("5. final positions", "distance / bbox diagonal", &d, "");
    let s = gpu_out.stats;
    println!(
        "time: cpu {t_cpu:.3} s, gpu {t_gpu:.3} s; GPU per ALM iteration: {:.1} dispatches, {:.2} readbacks \
         ({} CG iterations run, {} recorded); vertex update: {} dispatches, {} readback",
        s.dispatches_per_iteration(),
        s.readbacks_per_iteration(),
        s.cg_iterations,
        s.cg_recorded,
        s.vertex_dispatches,
        s.vertex_readbacks
    );
    Ok(())
}
