//! Each GPU kernel against the CPU function it mirrors, on random data over a synthetic mesh
//! and over a real one (`../shared/data/noisy/fandisk_normal_s0.2.obj`), plus the 2D
//! dispatch path (forced by a small workgroups-per-dimension override), the split-binding
//! path (forced by a small storage-binding override: buffers over it are bound as several
//! windows) and the refusal of meshes that do not fit even when split.
//!
//! Tolerances (the GPU is f32, the reference f64; inputs are O(1) unless said otherwise):
//! * element-wise kernels (jumps, weights, multiplier, normalise, Jacobi, residual):
//!   max abs error ≤ 1e-6 (a few f32 ulps of O(1) values);
//! * shrinkage: ≤ 1e-5 (λ/r amplifies the input rounding by 1/r);
//! * gathers (rhs, SpMV): max abs error ≤ 1e-5 × the largest |value| of the output;
//! * reductions (dot products, ‖·‖²_V): relative error ≤ 1e-5 per channel;
//! * one CG solve to 1e-6: solution error ≤ 1e-4 × max |x| (f32 solve), iteration counts
//!   within 2 of the f64 CG;
//! * vertex update: ≤ 1e-6 after one step, ≤ 2e-5 after 35 (normalised frame, diagonal 1);
//! * three ALM iterations: normals within 0.01° of the CPU's;
//! * whole runs (soft stop, per-face fidelity factors of eq. 8): normals within 0.01° of the
//!   CPU's, on the same iteration.
//!
//! The measured maxima are printed (run with `--nocapture`).

use tvdenoise::denoise::Problem;
use tvdenoise::filter::{self, FilterParams, NormalFilter};
use tvdenoise::gpu::context::context_for_tests;
use tvdenoise::gpu::kernels::{Kernel, KERNELS};
use tvdenoise::gpu::layout::{SLOT_BB, SLOT_CHANGE, SLOT_PQ, SLOT_RR, SLOT_RZ};
use tvdenoise::gpu::{EdgeField, FaceField, GpuContext, GpuFilter, GpuOptions, Stage};
use tvdenoise::operators::{self, V3};
use tvdenoise::solver::{CgSolver, NSolver, SystemMatrix};
use tvdenoise::Mesh;

/// xorshift64*: reproducible random numbers without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self, s: f64) -> f64 {
        s * (2.0 * self.next() - 1.0)
    }
    fn v3(&mut self, s: f64) -> V3 {
        [self.sym(s), self.sym(s), self.sym(s)]
    }
    fn field(&mut self, n: usize, s: f64) -> Vec<V3> {
        (0..n).map(|_| self.v3(s)).collect()
    }
}

/// A noisy height field: a 40 × 40 grid with random heights (3,200 faces, boundary too).
fn synthetic_mesh() -> Mesh {
    let n = 41;
    let mut rng = Rng(7);
    let mut positions = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f64 / 40.0, j as f64 / 40.0);
            positions.push([x, y, 0.2 * (x * 3.0).sin() * y + rng.sym(0.005)]);
        }
    }
    let mut faces = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32 + 1, a + n as u32);
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh::new(positions, faces)
}

fn real_mesh(name: &str) -> Option<Mesh> {
    let path = tvdenoise::testdata::shared_data(name, &format!("noisy/{name}"))?;
    Some(tvdenoise::mesh::io::read_mesh(&path).expect("readable mesh"))
}

/// The input's default α and r; the weights are recomputed in the first 2 ALM iterations
/// only, so that the step-by-step comparison covers fixed weights too.
fn params_for(problem: &Problem) -> FilterParams {
    FilterParams {
        alpha: problem.estimate.alpha,
        r: problem.estimate.r,
        reweight_iterations: 2,
        ..FilterParams::default()
    }
}

fn max_abs_scalar(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn max_abs(a: &[V3], b: &[V3]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]).abs()))
        .fold(0.0, f64::max)
}

fn max_norm(a: &[V3]) -> f64 {
    a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn dot3(a: &[V3], b: &[V3]) -> V3 {
    let mut s = [0.0; 3];
    for (x, y) in a.iter().zip(b) {
        for c in 0..3 {
            s[c] += x[c] * y[c];
        }
    }
    s
}

fn rel3(gpu: [f32; 4], cpu: V3) -> f64 {
    (0..3)
        .map(|c| (gpu[c] as f64 - cpu[c]).abs() / cpu[c].abs().max(1e-30))
        .fold(0.0, f64::max)
}

fn angle_deg(a: V3, b: V3) -> f64 {
    let c = operators_cross(a, b);
    let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    s.atan2(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .to_degrees()
}

fn operators_cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn report(label: &str, what: &str, err: f64, tol: f64) {
    eprintln!("{label:>10} {what:<28} max error {err:.3e} (tolerance {tol:.0e})");
    assert!(err <= tol, "{label}: {what}: error {err:e} > {tol:e}");
}

/// Every kernel on `problem` with random inputs (and the problem's own N_in where the
/// kernel's input is the mesh).
fn check_kernels(ctx: &GpuContext, problem: &Problem, label: &str, opts: GpuOptions) {
    let topo = &problem.topology;
    let geom = &problem.geometry;
    let params = params_for(problem);
    let (nf, ne) = (topo.n_faces, topo.jump_edges.len());
    let gpu = GpuFilter::with_options(ctx, problem, &params, opts).expect("GPU filter");
    let mut rng = Rng(0x5eed ^ nf as u64);

    // Jumps (eq. 2).
    let n = rng.field(nf, 1.0);
    gpu.upload_face(FaceField::Normals, &n).unwrap();
    gpu.run_stages(&[Stage::Jumps]).unwrap();
    let j_gpu = gpu.read_edge(EdgeField::Jumps).unwrap();
    report(
        label,
        "jumps",
        max_abs(&j_gpu, &operators::jump(topo, &n)),
        1e-6,
    );

    // Weights (eq. 9).
    let jumps = rng.field(ne, 1.2);
    gpu.upload_edge(EdgeField::Jumps, &jumps).unwrap();
    gpu.run_stages(&[Stage::Weights]).unwrap();
    let w_gpu = gpu.read_weights().unwrap();
    let w_cpu = filter::weights(&jumps);
    let err = w_gpu
        .iter()
        .zip(&w_cpu)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    report(label, "weights", err, 1e-6);

    // Shrinkage (eq. 15), with weights in [0, 1] and λ of the size r·jumps.
    let lambda = rng.field(ne, 0.3 * params.r);
    let w: Vec<f64> = (0..ne).map(|_| rng.next()).collect();
    gpu.upload_edge(EdgeField::Lambda, &lambda).unwrap();
    gpu.upload_weights(&w).unwrap();
    gpu.run_stages(&[Stage::Shrink]).unwrap();
    let p_gpu = gpu.read_edge(EdgeField::P).unwrap();
    let p_cpu = filter::shrink(&jumps, &lambda, &w, params.r);
    report(label, "shrink", max_abs(&p_gpu, &p_cpu), 1e-5);

    // Multiplier update.
    gpu.upload_edge(EdgeField::P, &p_cpu).unwrap();
    gpu.run_stages(&[Stage::Multiplier]).unwrap();
    let l_gpu = gpu.read_edge(EdgeField::Lambda).unwrap();
    let mut l_cpu = lambda.clone();
    filter::update_multiplier(&mut l_cpu, &p_cpu, &jumps, params.r);
    report(label, "multiplier", max_abs(&l_gpu, &l_cpu), 1e-6);

    // Right-hand side α S N_in + Dᵀ L (λ + r p).
    gpu.upload_edge(EdgeField::Lambda, &lambda).unwrap();
    gpu.run_stages(&[Stage::Rhs]).unwrap();
    let b_gpu = gpu.read_face(FaceField::Rhs).unwrap();
    let b_cpu = filter::rhs(
        topo,
        geom,
        &problem.normals_in,
        &lambda,
        &p_cpu,
        params.alpha,
        params.r,
    );
    report(
        label,
        "rhs (rel. to max |b|)",
        max_abs(&b_gpu, &b_cpu) / max_norm(&b_cpu),
        1e-5,
    );

    // Normalisation, with a zero row.
    let mut n2 = rng.field(nf, 1.0);
    n2[0] = [0.0; 3];
    gpu.upload_face(FaceField::Normals, &n2).unwrap();
    gpu.run_stages(&[Stage::Normalize]).unwrap();
    let nn_gpu = gpu.read_face(FaceField::Normals).unwrap();
    filter::normalize(&mut n2);
    report(label, "normalize", max_abs(&nn_gpu, &n2), 1e-6);

    // SpMV on A = α S + r Dᵀ L D.
    let a = SystemMatrix::assemble(topo, geom, params.alpha, params.r);
    let x = rng.field(nf, 1.0);
    gpu.upload_face(FaceField::CgP, &x).unwrap();
    gpu.run_stages(&[Stage::SpmvDirection]).unwrap();
    let y_gpu = gpu.read_face(FaceField::CgQ).unwrap();
    let mut y_cpu = vec![[0.0; 3]; nf];
    a.mul(&x, &mut y_cpu);
    report(
        label,
        "spmv (rel. to max |Ax|)",
        max_abs(&y_gpu, &y_cpu) / max_norm(&y_cpu),
        1e-5,
    );

    // Jacobi z = r / diag(A), and the residual r = b − q.
    let r = rng.field(nf, 1.0);
    gpu.upload_face(FaceField::CgR, &r).unwrap();
    gpu.run_stages(&[Stage::Jacobi]).unwrap();
    let z_gpu = gpu.read_face(FaceField::CgZ).unwrap();
    let z_cpu: Vec<V3> = r
        .iter()
        .zip(&a.diagonal)
        .map(|(v, &d)| {
            let inv = if d > 0.0 { 1.0 / d } else { 1.0 };
            [v[0] * inv, v[1] * inv, v[2] * inv]
        })
        .collect();
    report(
        label,
        "jacobi (rel. to max |z|)",
        max_abs(&z_gpu, &z_cpu) / max_norm(&z_cpu),
        1e-6,
    );
    let (bq, q) = (rng.field(nf, 1.0), rng.field(nf, 1.0));
    gpu.upload_face(FaceField::Rhs, &bq).unwrap();
    gpu.upload_face(FaceField::CgQ, &q).unwrap();
    gpu.run_stages(&[Stage::CgResidual]).unwrap();
    let res_gpu = gpu.read_face(FaceField::CgR).unwrap();
    let res_cpu: Vec<V3> = bq
        .iter()
        .zip(&q)
        .map(|(b, q)| [b[0] - q[0], b[1] - q[1], b[2] - q[2]])
        .collect();
    report(label, "cg residual", max_abs(&res_gpu, &res_cpu), 1e-6);

    // Two-stage reductions: b·b, p·q, r·z and r·r per channel.
    let (rr_, zz, pp, qq) = (
        rng.field(nf, 1.0),
        rng.field(nf, 1.0),
        rng.field(nf, 1.0),
        rng.field(nf, 1.0),
    );
    gpu.upload_face(FaceField::CgR, &rr_).unwrap();
    gpu.upload_face(FaceField::CgZ, &zz).unwrap();
    gpu.upload_face(FaceField::CgP, &pp).unwrap();
    gpu.upload_face(FaceField::CgQ, &qq).unwrap();
    gpu.upload_face(FaceField::Rhs, &bq).unwrap();
    gpu.run_stages(&[
        Stage::PartialBb,
        Stage::FinalBb,
        Stage::PartialPq,
        Stage::FinalPq,
        Stage::PartialRzRr,
        Stage::FinalRzRr,
    ])
    .unwrap();
    let steer = gpu.read_steer().unwrap();
    let err = [
        rel3(steer.sums[SLOT_BB as usize], dot3(&bq, &bq)),
        rel3(steer.sums[SLOT_RR as usize], dot3(&rr_, &rr_)),
        // Random-sign sums can nearly cancel: compare p·q and r·z relative to Σ|terms|.
        (0..3)
            .map(|c| {
                let e = (steer.sums[SLOT_PQ as usize][c] as f64 - dot3(&pp, &qq)[c]).abs();
                e / pp
                    .iter()
                    .zip(&qq)
                    .map(|(a, b)| (a[c] * b[c]).abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max),
        (0..3)
            .map(|c| {
                let e = (steer.sums[SLOT_RZ as usize][c] as f64 - dot3(&rr_, &zz)[c]).abs();
                e / rr_
                    .iter()
                    .zip(&zz)
                    .map(|(a, b)| (a[c] * b[c]).abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    report(label, "dot products (relative)", err, 1e-5);

    // ‖N − N_prev‖²_V.
    let (na, nb) = (rng.field(nf, 1.0), rng.field(nf, 1.0));
    gpu.upload_face(FaceField::Normals, &na).unwrap();
    gpu.upload_face(FaceField::NormalsPrev, &nb).unwrap();
    gpu.run_stages(&[Stage::ChangePartial, Stage::FinalChange])
        .unwrap();
    let change_gpu = gpu.read_steer().unwrap().total(SLOT_CHANGE);
    let change_cpu = operators::dist2_v(geom, &na, &nb);
    report(
        label,
        "change ||N-N'||^2_V (rel.)",
        (change_gpu - change_cpu).abs() / change_cpu,
        1e-5,
    );

    // One CG solve of the first N-subproblem, warm-started at N_in, vs the f64 CG.
    gpu.reset().unwrap();
    gpu.run_stages(&[Stage::Rhs]).unwrap();
    let stats_gpu = gpu.solve().unwrap();
    let x_gpu = gpu.read_face(FaceField::Normals).unwrap();
    let zero = vec![[0.0; 3]; ne];
    let b0 = filter::rhs(
        topo,
        geom,
        &problem.normals_in,
        &zero,
        &zero,
        params.alpha,
        params.r,
    );
    let mut cg = CgSolver::new(a, params.cg_tolerance, params.cg_max_iterations);
    let mut x_cpu = problem.normals_in.clone();
    let stats_cpu = cg.solve(&b0, &mut x_cpu).unwrap();
    eprintln!(
        "{label:>10} cg iterations gpu {} cpu {}, residual gpu {:.2e} cpu {:.2e}",
        stats_gpu.iterations,
        stats_cpu.iterations,
        stats_gpu.relative_residual,
        stats_cpu.relative_residual
    );
    report(
        label,
        "cg solve (rel. to max |x|)",
        max_abs(&x_gpu, &x_cpu) / max_norm(&x_cpu),
        1e-4,
    );
    assert!(
        stats_gpu.iterations.abs_diff(stats_cpu.iterations) <= 2,
        "CG iteration counts differ: gpu {} cpu {}",
        stats_gpu.iterations,
        stats_cpu.iterations
    );

    // Vertex update: one step and 35 steps with unit normals.
    let mut normals = rng.field(nf, 1.0);
    filter::normalize(&mut normals);
    gpu.upload_face(FaceField::Normals, &normals).unwrap();
    let one_gpu = gpu
        .update_vertices(Some(&problem.positions), None, 1)
        .unwrap();
    let mut one_cpu = problem.positions.clone();
    tvdenoise::vertex_update::step(
        topo,
        &problem.faces,
        &normals,
        &problem.positions,
        &mut one_cpu,
    );
    report(
        label,
        "vertex update, 1 step",
        max_abs(&one_gpu, &one_cpu),
        1e-6,
    );
    let many_gpu = gpu
        .update_vertices(Some(&problem.positions), None, 35)
        .unwrap();
    let mut many_cpu = problem.positions.clone();
    tvdenoise::vertex_update::update_vertices(
        topo,
        &problem.faces,
        &normals,
        None,
        &mut many_cpu,
        35,
    );
    report(
        label,
        "vertex update, 35 steps",
        max_abs(&many_gpu, &many_cpu),
        2e-5,
    );
    // The weighted update (vertex_update::step_weighted): floors of 0.1 on every other face,
    // 1 on the rest; the random normals make most weights fall to the floor.
    let floors: Vec<f64> = (0..nf)
        .map(|f| if f % 2 == 0 { 0.1 } else { 1.0 })
        .collect();
    let one_gpu = gpu
        .update_vertices(Some(&problem.positions), Some(&floors), 1)
        .unwrap();
    let mut one_cpu = problem.positions.clone();
    tvdenoise::vertex_update::step_weighted(
        topo,
        &problem.faces,
        &normals,
        &floors,
        &problem.positions,
        &mut one_cpu,
    );
    report(
        label,
        "weighted vertex update, 1 step",
        max_abs(&one_gpu, &one_cpu),
        1e-6,
    );
    let many_gpu = gpu
        .update_vertices(Some(&problem.positions), Some(&floors), 35)
        .unwrap();
    let mut many_cpu = problem.positions.clone();
    tvdenoise::vertex_update::update_vertices(
        topo,
        &problem.faces,
        &normals,
        Some(&floors),
        &mut many_cpu,
        35,
    );
    report(
        label,
        "weighted vertex update, 35 steps",
        max_abs(&many_gpu, &many_cpu),
        2e-5,
    );

    // Four ALM iterations, step by step, vs the CPU filter with the CG solver; the weights
    // are recomputed in the first two only (params_for), so the last two run on fixed ones.
    gpu.reset().unwrap();
    let mut cpu = NormalFilter::new(topo, geom, params).unwrap();
    let mut state = cpu.initial_state(&problem.normals_in);
    for k in 0..4 {
        let (c_gpu, _) = gpu.step(k).unwrap();
        let (c_cpu, _) = cpu.step(&problem.normals_in, &mut state, k).unwrap();
        let n_gpu = gpu.read_face(FaceField::Normals).unwrap();
        let max_angle = n_gpu
            .iter()
            .zip(&state.normals)
            .map(|(a, b)| angle_deg(*a, *b))
            .fold(0.0, f64::max);
        eprintln!(
            "{label:>10} ALM iteration {}: change gpu {c_gpu:.6e} cpu {c_cpu:.6e}, max angle {max_angle:.2e} deg",
            k + 1
        );
        assert!((c_gpu - c_cpu).abs() <= 1e-3 * c_cpu.abs() + 1e-9);
        report(label, "ALM normals (degrees)", max_angle, 0.01);
        let w_gpu = gpu.read_weights().unwrap();
        report(
            label,
            "ALM weights (fixed after 2)",
            max_abs_scalar(&w_gpu, &state.weights),
            1e-4,
        );
    }
}

#[test]
fn kernels_match_cpu_on_random_data() {
    let Some(ctx) = context_for_tests("kernels_match_cpu_on_random_data") else {
        return;
    };
    eprintln!("device: {}", ctx.describe());
    let problem = Problem::new(&synthetic_mesh(), "grid").unwrap();
    check_kernels(&ctx, &problem, "grid", GpuOptions::default());
}

#[test]
fn kernels_match_cpu_on_fandisk() {
    let Some(mesh) = real_mesh("fandisk_normal_s0.2.obj") else {
        return;
    };
    let Some(ctx) = context_for_tests("kernels_match_cpu_on_fandisk") else {
        return;
    };
    let problem = Problem::new(&mesh, "fandisk").unwrap();
    check_kernels(&ctx, &problem, "fandisk", GpuOptions::default());
}

/// The GPU run reads the ε stop only from `min_iterations` on, as the CPU's does: with the
/// stop held past where the free run ends, both run on to it, and agree on where they stop.
#[test]
fn the_gpu_stop_is_held_to_the_min_iterations_as_the_cpus() {
    let Some(ctx) = context_for_tests("the_gpu_stop_is_held_to_the_min_iterations_as_the_cpus")
    else {
        return;
    };
    let problem = Problem::new(&synthetic_mesh(), "grid").unwrap();
    let gpu_run = |min_iterations: usize| {
        let params = FilterParams {
            min_iterations,
            ..params_for(&problem)
        };
        let gpu = GpuFilter::new(&ctx, &problem, &params).unwrap();
        gpu.run(|_| {}).unwrap().1
    };
    let free = gpu_run(0);
    assert!(free.converged && free.iterations > 1, "{free:?}");
    let min = free.iterations + 4;
    let held = gpu_run(min);
    let params = FilterParams {
        min_iterations: min,
        ..params_for(&problem)
    };
    let mut cpu = NormalFilter::new(&problem.topology, &problem.geometry, params).unwrap();
    let (_, cpu_held) = cpu.run(&problem.normals_in, |_| {}).unwrap();
    eprintln!(
        "stop free at {}, held to {min}: GPU {}, CPU {}",
        free.iterations, held.iterations, cpu_held.iterations
    );
    assert!(held.converged && held.iterations >= min, "{held:?}");
    assert_eq!(held.iterations, cpu_held.iterations);
}

/// The GPU's soft ε stop blends the same iterates as the CPU's: both runs take their
/// earlier iterates into the output with about the same share, and end on the same normals;
/// with a ramp of 1 neither blends.
#[test]
fn the_gpu_soft_stop_blends_the_iterates_as_the_cpus() {
    let Some(ctx) = context_for_tests("the_gpu_soft_stop_blends_the_iterates_as_the_cpus") else {
        return;
    };
    let problem = Problem::new(&synthetic_mesh(), "grid").unwrap();
    for ramp in [1.0, 2.0] {
        let params = FilterParams {
            stop_ramp: ramp,
            ..params_for(&problem)
        };
        let gpu = GpuFilter::new(&ctx, &problem, &params).unwrap();
        let (gn, gr) = gpu.run(|_| {}).unwrap();
        let mut cpu = NormalFilter::new(&problem.topology, &problem.geometry, params).unwrap();
        let (cn, cr) = cpu.run(&problem.normals_in, |_| {}).unwrap();
        let worst = gn
            .iter()
            .zip(&cn)
            .map(|(a, b)| angle_deg(*a, *b))
            .fold(0.0, f64::max);
        eprintln!(
            "stop ramp {ramp}: iterations GPU {} CPU {}, blended share GPU {:.4} CPU {:.4}, worst angle {worst:.2e} deg",
            gr.iterations, cr.iterations, gr.blended_share, cr.blended_share
        );
        assert!(gr.converged && cr.converged);
        assert_eq!(gr.iterations, cr.iterations);
        if ramp == 1.0 {
            assert_eq!((gr.blended_share, cr.blended_share), (0.0, 0.0));
        } else {
            assert!(cr.blended_share > 0.0, "{cr:?}");
            assert!(
                (gr.blended_share - cr.blended_share).abs() < 0.02,
                "{gr:?} {cr:?}"
            );
        }
        assert!(worst < 1e-2, "{worst} deg");
    }
}

/// The drifting torus ([`tvdenoise::testdata::drifting_torus`]): the GPU takes the same
/// most settled iterate as the CPU, and outputs its normals (those of a GPU run capped there;
/// within 0.05° of the CPU's, which are 17 f32 iterations away).
#[test]
fn the_gpu_takes_the_settled_iterate_of_a_drifting_run_as_the_cpu() {
    let name = "the_gpu_takes_the_settled_iterate_of_a_drifting_run_as_the_cpu";
    let Some(ctx) = context_for_tests(name) else {
        return;
    };
    let (_, noisy) = tvdenoise::testdata::drifting_torus();
    let problem = Problem::new(&noisy, "torus").unwrap();
    let params = FilterParams {
        alpha: 10.0,
        r: 0.05,
        ..FilterParams::default()
    };
    let (gn, gr) = GpuFilter::new(&ctx, &problem, &params)
        .unwrap()
        .run(|_| {})
        .unwrap();
    let mut cpu = NormalFilter::new(&problem.topology, &problem.geometry, params).unwrap();
    let (cn, cr) = cpu.run(&problem.normals_in, |_| {}).unwrap();
    let at = cr.settled_at.expect("the CPU run drifted");
    assert_eq!(gr.settled_at, Some(at), "{gr:?}");
    let capped = FilterParams {
        max_iterations: at,
        drift_factor: f64::INFINITY,
        ..params
    };
    let (gc, gcr) = GpuFilter::new(&ctx, &problem, &capped)
        .unwrap()
        .run(|_| {})
        .unwrap();
    assert_eq!((gcr.iterations, gcr.settled_at), (at, None));
    let worst = |a: &[V3], b: &[V3]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| angle_deg(*x, *y))
            .fold(0.0, f64::max)
    };
    let (to_capped, to_cpu) = (worst(&gn, &gc), worst(&gn, &cn));
    eprintln!("drifting torus: settled at {at}; GPU to its capped run {to_capped:.2e} deg, to the CPU {to_cpu:.2e} deg");
    assert!(to_capped < 1e-4, "{to_capped} deg");
    assert!(to_cpu < 0.05, "{to_cpu} deg");
}

/// Forces a 10-workgroups-per-dimension limit so that every dispatch spills into a 2D grid
/// (with idle workgroups at the end), and checks kernels and a whole run against the 1D one.
#[test]
fn two_dimensional_dispatch() {
    let Some(ctx) = context_for_tests("two_dimensional_dispatch") else {
        return;
    };
    let problem = Problem::new(&synthetic_mesh(), "grid").unwrap();
    let forced = GpuOptions {
        max_workgroups_per_dim: Some(10),
        ..GpuOptions::default()
    };
    let params = FilterParams {
        max_iterations: 8,
        ..params_for(&problem)
    };
    let gpu2 = GpuFilter::with_options(&ctx, &problem, &params, forced).unwrap();
    for stage in [
        Stage::Jumps,
        Stage::Rhs,
        Stage::VertexUpdate(0),
        Stage::PartialRzRr,
    ] {
        let (x, y) = gpu2.dispatch_dims(stage).unwrap();
        eprintln!("{stage:?}: {x} x {y} workgroups");
        assert!(x <= 10 && y > 1, "{stage:?} is not a 2D dispatch");
    }
    check_kernels(&ctx, &problem, "grid 2D", forced);
    let gpu1 = GpuFilter::new(&ctx, &problem, &params).unwrap();
    let (n1, r1) = gpu1.run(|_| {}).unwrap();
    let (n2, r2) = gpu2.run(|_| {}).unwrap();
    let p1 = gpu1.update_vertices(None, None, 35).unwrap();
    let p2 = gpu2.update_vertices(None, None, 35).unwrap();
    eprintln!(
        "1D vs 2D: normals {:.2e}, positions {:.2e}, iterations {} / {}",
        max_abs(&n1, &n2),
        max_abs(&p1, &p2),
        r1.iterations,
        r2.iterations
    );
    assert!(max_abs(&n1, &n2) <= 1e-6 && max_abs(&p1, &p2) <= 1e-6);
    assert_eq!(r1.cg_iterations, r2.cg_iterations);
}

/// Forces a storage-binding limit of 40,000 bytes (windows of 32 KiB) on a generated CAD part
/// (6,080 faces), so that every face field, jump-edge field and CSR array is split over 2 to
/// 5 bindings; checks every kernel against the CPU, and a whole run and vertex update
/// against the unsplit layout (bitwise: only the addressing differs).
#[test]
fn split_bindings_match_unsplit() {
    let Some(ctx) = context_for_tests("split_bindings_match_unsplit") else {
        return;
    };
    let l = &ctx.limits;
    eprintln!(
        "device: {}; max_storage_buffer_binding_size {}, max_buffer_size {}, \
         max_storage_buffers_per_shader_stage {}, min_storage_buffer_offset_alignment {}",
        ctx.describe(),
        l.max_storage_buffer_binding_size,
        l.max_buffer_size,
        l.max_storage_buffers_per_shader_stage,
        l.min_storage_buffer_offset_alignment
    );
    let problem = Problem::new(&tvdenoise::generate::cad_part(20), "cad part").unwrap();
    let limit = 40_000u64;
    assert!(problem.topology.n_faces as u64 * 16 > 2 * limit);
    let split = GpuOptions {
        max_storage_binding_size: Some(limit),
        ..GpuOptions::default()
    };
    let params = FilterParams {
        max_iterations: 10,
        ..params_for(&problem)
    };
    let gpu2 = GpuFilter::with_options(&ctx, &problem, &params, split).unwrap();
    let gpu1 = GpuFilter::new(&ctx, &problem, &params).unwrap();
    for k in KERNELS {
        let c1 = gpu1.binding_chunks(k.kernel);
        let c2 = gpu2.binding_chunks(k.kernel);
        eprintln!("{:>15}: windows {c2:?}", k.name);
        assert!(c1.iter().all(|&c| c == 1), "{}: {c1:?}", k.name);
        assert_eq!(c2.len(), k.bindings.len());
    }
    let split_count = |kernel: Kernel| {
        gpu2.binding_chunks(kernel)
            .iter()
            .filter(|&&c| c > 1)
            .count()
    };
    // Face fields, jump-edge fields and the CSR arrays are split.
    assert!(split_count(Kernel::Rhs) >= 5, "rhs");
    assert!(split_count(Kernel::Spmv) >= 4, "spmv");
    assert!(split_count(Kernel::Jumps) >= 3, "jumps");
    assert!(split_count(Kernel::VertexUpdate) >= 3, "vertex_update");
    assert!(gpu2.binding_chunks(Kernel::Shrink).iter().any(|&c| c >= 4));
    check_kernels(&ctx, &problem, "cad split", split);
    let (n1, r1) = gpu1.run(|_| {}).unwrap();
    let (n2, r2) = gpu2.run(|_| {}).unwrap();
    let p1 = gpu1.update_vertices(None, None, 35).unwrap();
    let p2 = gpu2.update_vertices(None, None, 35).unwrap();
    eprintln!(
        "unsplit vs split: normals {:.2e}, positions {:.2e}, iterations {} / {}, CG {} / {}, \
         bitwise {}",
        max_abs(&n1, &n2),
        max_abs(&p1, &p2),
        r1.iterations,
        r2.iterations,
        r1.cg_iterations,
        r2.cg_iterations,
        n1 == n2 && p1 == p2
    );
    assert!(max_abs(&n1, &n2) <= 1e-6 && max_abs(&p1, &p2) <= 1e-6);
    assert_eq!(r1.iterations, r2.iterations);
    assert_eq!(r1.cg_iterations, r2.cg_iterations);
}

/// A mesh that does not fit even with split bindings is refused with an error naming the
/// buffer (or kernel) and the limit, not a device-lost crash: a buffer over the (lowered)
/// buffer size limit, and split bindings over the (lowered) per-stage binding count. A low
/// storage-binding limit alone is no longer a reason to refuse.
#[test]
fn oversized_mesh_is_refused() {
    let Some(ctx) = context_for_tests("oversized_mesh_is_refused") else {
        return;
    };
    let problem = Problem::new(&synthetic_mesh(), "grid").unwrap();
    let params = params_for(&problem);
    let refused = |opts: GpuOptions| {
        let err = GpuFilter::with_options(&ctx, &problem, &params, opts)
            .err()
            .expect("refused");
        let msg = err.to_string();
        eprintln!("{msg}");
        msg
    };
    let msg = refused(GpuOptions {
        max_buffer_size: Some(4096),
        ..GpuOptions::default()
    });
    assert!(
        msg.contains("4096") && msg.contains("'face field") && msg.contains("buffer size limit"),
        "{msg}"
    );
    let msg = refused(GpuOptions {
        max_storage_binding_size: Some(4096),
        max_storage_buffers_per_stage: Some(8),
        ..GpuOptions::default()
    });
    assert!(
        msg.contains("4096") && msg.contains("kernel '") && msg.contains("of 8"),
        "{msg}"
    );
    // A binding limit that splitting can meet (at most 26 storage bindings per kernel here,
    // within lavapipe's 32 storage buffers per stage) runs.
    let gpu = GpuFilter::with_options(
        &ctx,
        &problem,
        &params,
        GpuOptions {
            max_storage_binding_size: Some(16384),
            ..GpuOptions::default()
        },
    )
    .unwrap();
    gpu.run_stages(&[Stage::Jumps]).unwrap();
    // The device still works afterwards.
    let gpu = GpuFilter::new(&ctx, &problem, &params).unwrap();
    gpu.run_stages(&[Stage::Jumps]).unwrap();
}

/// Meshes with no or few jump edges (one triangle; the two-triangle square of the docs; two
/// disconnected triangles) run on the GPU and agree with the CPU.
#[test]
fn tiny_meshes_run() {
    let Some(ctx) = context_for_tests("tiny_meshes_run") else {
        return;
    };
    let meshes = [
        Mesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        ),
        Mesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.01],
                [0.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        ),
        Mesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [3.0, 0.0, 0.0],
                [4.0, 0.0, 0.1],
                [3.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        ),
    ];
    for (i, mesh) in meshes.iter().enumerate() {
        let problem = Problem::new(mesh, "tiny").unwrap();
        let opts = tvdenoise::DenoiseOptions::default();
        let cpu = tvdenoise::denoise::run(&problem, &opts, None, &mut |_| {}).unwrap();
        let gpu_opts = tvdenoise::DenoiseOptions {
            backend: tvdenoise::Backend::Gpu,
            ..opts
        };
        let gpu = tvdenoise::denoise::run(&problem, &gpu_opts, Some(&ctx), &mut |_| {}).unwrap();
        let (dn, dp) = (
            max_abs(&cpu.normals, &gpu.normals),
            max_abs(&cpu.positions, &gpu.positions),
        );
        eprintln!("tiny mesh {i}: normals {dn:.2e}, positions {dp:.2e}");
        assert!(dn < 1e-5 && dp < 1e-5);
    }
}

/// The per-face fidelity factors of eq. (8), `c_τ` of `α Σ_τ c_τ s_τ ‖N_τ − N_in,τ‖²`, on the
/// synthetic grid: 1 on most faces, [`tvdenoise::params::HELD_FACE_WEIGHT`] on every fifth and
/// [`tvdenoise::params::FREE_FACE_WEIGHT`] on every eleventh of the rest.
fn mixed_fidelity_weights(n_faces: usize) -> Vec<f64> {
    use tvdenoise::params::{FREE_FACE_WEIGHT, HELD_FACE_WEIGHT};
    (0..n_faces)
        .map(|i| {
            if i % 5 == 0 {
                HELD_FACE_WEIGHT
            } else if i % 11 == 7 {
                FREE_FACE_WEIGHT
            } else {
                1.0
            }
        })
        .collect()
}

/// The GPU filter with per-face fidelity factors (eq. 8; `α C S + r Dᵀ L D` in eq. 14) ends
/// on the CPU's normals (`NormalFilter::with_fidelity_weights`, f64) within 0.01°, on the same
/// iteration; the factors move the result measurably away from the unweighted run's (by over
/// ten times that tolerance, on both backends), so the comparison can fail; and factors of 1
/// give the unweighted GPU run bit for bit.
#[test]
fn the_gpu_fidelity_weights_match_the_cpus() {
    let Some(ctx) = context_for_tests("the_gpu_fidelity_weights_match_the_cpus") else {
        return;
    };
    let problem = Problem::new(&synthetic_mesh(), "grid").unwrap();
    let (topo, geom) = (&problem.topology, &problem.geometry);
    let params = params_for(&problem);
    let weights = mixed_fidelity_weights(topo.n_faces);
    let mut calls = 0;
    let (gw, gwr, stats) =
        tvdenoise::gpu::filter_weighted(&ctx, &problem, &params, &weights, &mut |_| calls += 1)
            .unwrap();
    assert_eq!(calls, gwr.iterations);
    assert_eq!(stats.alm_iterations, gwr.iterations);
    let mut cpu = NormalFilter::with_fidelity_weights(topo, geom, params, Some(&weights)).unwrap();
    let (cw, cwr) = cpu.run(&problem.normals_in, |_| {}).unwrap();
    let (gu, gur) = GpuFilter::new(&ctx, &problem, &params)
        .unwrap()
        .run(|_| {})
        .unwrap();
    let mut cpu_plain = NormalFilter::new(topo, geom, params).unwrap();
    let (cu, _) = cpu_plain.run(&problem.normals_in, |_| {}).unwrap();
    let worst = |a: &[V3], b: &[V3]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| angle_deg(*x, *y))
            .fold(0.0, f64::max)
    };
    let to_cpu = worst(&gw, &cw);
    let (gpu_moved, cpu_moved) = (worst(&gw, &gu), worst(&cw, &cu));
    eprintln!(
        "fidelity weights: iterations GPU {} CPU {} (unweighted GPU {}); weighted GPU vs CPU \
         max angle {to_cpu:.2e} deg, max abs {:.2e}; weighted vs unweighted: GPU {gpu_moved:.2e} \
         deg, CPU {cpu_moved:.2e} deg",
        gwr.iterations,
        cwr.iterations,
        gur.iterations,
        max_abs(&gw, &cw)
    );
    assert_eq!(gwr.iterations, cwr.iterations, "{gwr:?} {cwr:?}");
    assert_eq!(gwr.converged, cwr.converged);
    assert!(to_cpu < 1e-2, "{to_cpu} deg");
    assert!(
        gpu_moved > 0.1 && cpu_moved > 0.1,
        "{gpu_moved} {cpu_moved} deg"
    );

    // Factors of 1: the weighted buffers hold what the unweighted run reads.
    let ones = vec![1.0; topo.n_faces];
    let (g1, g1r, _) =
        tvdenoise::gpu::filter_weighted(&ctx, &problem, &params, &ones, &mut |_| {}).unwrap();
    assert_eq!(g1r.iterations, gur.iterations);
    assert!(
        g1.iter()
            .flatten()
            .zip(gu.iter().flatten())
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "factors of 1 differ from the unweighted run by {:.2e}",
        max_abs(&g1, &gu)
    );
}

/// Bad fidelity factors (wrong length, NaN, infinite, 0, negative) are a parameter error on
/// the GPU, as on the CPU, before anything runs: never a panic.
#[test]
fn bad_gpu_fidelity_weights_are_an_error() {
    let Some(ctx) = context_for_tests("bad_gpu_fidelity_weights_are_an_error") else {
        return;
    };
    let problem = Problem::new(&synthetic_mesh(), "grid").unwrap();
    let (topo, geom) = (&problem.topology, &problem.geometry);
    let params = params_for(&problem);
    let n = topo.n_faces;
    let with = |i: usize, c: f64| {
        let mut w = vec![1.0; n];
        w[i] = c;
        w
    };
    let cases = [
        ("too short", vec![1.0; n - 1]),
        ("too long", vec![1.0; n + 1]),
        ("empty", Vec::new()),
        ("NaN", with(n / 2, f64::NAN)),
        ("infinite", with(0, f64::INFINITY)),
        ("zero", with(n - 1, 0.0)),
        ("negative", with(3, -1.0)),
    ];
    for (what, w) in &cases {
        let is_param = |e: &tvdenoise::Error| matches!(e, tvdenoise::Error::InvalidParameter { name, .. } if name == "fidelity weights");
        let gpu = GpuFilter::with_fidelity_weights(
            &ctx,
            &problem,
            &params,
            GpuOptions::default(),
            Some(w),
        );
        let e = gpu.err().unwrap_or_else(|| panic!("{what}: accepted"));
        assert!(is_param(&e), "{what}: {e}");
        let e = tvdenoise::gpu::filter_weighted(&ctx, &problem, &params, w, &mut |_| {})
            .err()
            .unwrap_or_else(|| panic!("{what}: filter_weighted accepted"));
        assert!(is_param(&e), "{what}: {e}");
        let cpu = NormalFilter::with_fidelity_weights(topo, geom, params, Some(w));
        let c = cpu
            .err()
            .unwrap_or_else(|| panic!("{what}: the CPU accepted"));
        assert_eq!(c.to_string(), e.to_string(), "{what}");
        eprintln!("bad fidelity weights, {what}: {e}");
    }
}
