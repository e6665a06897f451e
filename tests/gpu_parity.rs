//! End to end, GPU vs CPU (CG solver, f64) through `tvdenoise::denoise::run`, on fandisk and
//! bunny (`../shared/data/noisy/{name}_normal_s0.2.obj`) with the parameters estimated from
//! the input:
//! * mean angle between the two backends' final face normals < 0.05°;
//! * their MSAE (mean face-normal angle, eq. 18 as printed) against the clean mesh
//!   (`../shared/data/clean/{name}.obj`) within 2% of each other;
//! * vertex positions within 1e-4 of the bounding-box diagonal for 99.9% of the vertices, and
//!   within 1e-3 for all: at a few unstable faces the method itself amplifies rounding (the
//!   CPU's CG and Cholesky runs differ there by more than the GPU and the CPU CG do; the test
//!   prints both).
//!
//! And on a generated noisy cube, the planar restart: both backends recognise it and agree.
//!
//! The measured values are printed (`--nocapture`).

use tvdenoise::denoise::{run, Problem};
use tvdenoise::gpu::context::context_for_tests;
use tvdenoise::solver::SolverKind;
use tvdenoise::{Backend, DenoiseOptions, Mesh};

fn load(rel: &str) -> Option<Mesh> {
    let path = tvdenoise::testdata::shared_data("gpu_parity", rel)?;
    Some(tvdenoise::mesh::io::read_mesh(&path).expect("readable mesh"))
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> Option<f64> {
    let la = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let lb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
    if la == 0.0 || lb == 0.0 {
        return None;
    }
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let s = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    Some(
        s.atan2(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .to_degrees(),
    )
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

fn msae_deg(denoised: &Mesh, clean: &Mesh) -> f64 {
    let angles = tvdenoise::metrics::face_normal_angles(denoised, clean).expect("same faces");
    mean(angles.into_iter().filter(|a| a.is_finite()))
}

fn parity(name: &str) {
    let (Some(noisy), Some(clean)) = (
        load(&format!("noisy/{name}_normal_s0.2.obj")),
        load(&format!("clean/{name}.obj")),
    ) else {
        return;
    };
    let Some(ctx) = context_for_tests(&format!("gpu_parity {name}")) else {
        return;
    };
    let problem = Problem::new(&noisy, name).unwrap();
    // The fold repair after the vertex update is the same CPU code for both backends, but
    // its yes/no decisions per face amplify f32 rounding on the few unstable faces, so the
    // backends are compared on what they compute themselves: the filter and the update.
    // The method's parity: the hold-out check (nine more runs each) is left out.
    let base = DenoiseOptions {
        solver: SolverKind::Cg,
        repair_folds: false,
        holdout: false,
        ..DenoiseOptions::default()
    };
    let cpu_opts = DenoiseOptions {
        backend: Backend::Cpu,
        ..base.clone()
    };
    let gpu_opts = DenoiseOptions {
        backend: Backend::Gpu,
        ..base
    };
    let t = std::time::Instant::now();
    let cpu = run(&problem, &cpu_opts, None, &mut |_| {}).unwrap();
    let t_cpu = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let gpu = run(&problem, &gpu_opts, Some(&ctx), &mut |_| {}).unwrap();
    let t_gpu = t.elapsed().as_secs_f64();

    let normal_angles: Vec<f64> = cpu
        .normals
        .iter()
        .zip(&gpu.normals)
        .filter_map(|(a, b)| angle_deg(*a, *b))
        .collect();
    let mean_angle = mean(normal_angles.iter().copied());
    let max_angle = normal_angles.iter().copied().fold(0.0, f64::max);
    let diag = noisy.bbox_diagonal();
    let pos_diff = |a: &[[f64; 3]], b: &[[f64; 3]]| -> Vec<f64> {
        a.iter()
            .zip(b)
            .map(|(a, b)| {
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                    / diag
            })
            .collect()
    };
    let mut d = pos_diff(&cpu.positions, &gpu.positions);
    d.sort_by(f64::total_cmp);
    let max_pos = d.last().copied().unwrap_or(0.0);
    let p999 = d[(d.len() * 999 / 1000).min(d.len() - 1)];
    let n_over = d.iter().filter(|&&x| x > 1e-4).count();
    // The method's own sensitivity, for scale: the CPU's two solvers against each other.
    let chol_opts = DenoiseOptions {
        solver: SolverKind::Cholesky,
        ..cpu_opts.clone()
    };
    let chol = run(&problem, &chol_opts, None, &mut |_| {}).unwrap();
    let chol_angle = cpu
        .normals
        .iter()
        .zip(&chol.normals)
        .filter_map(|(a, b)| angle_deg(*a, *b))
        .fold(0.0, f64::max);
    let chol_pos = pos_diff(&cpu.positions, &chol.positions)
        .into_iter()
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: for scale, CPU CG vs CPU Cholesky: max angle {chol_angle:.2e} deg, max position diff {chol_pos:.2e}"
    );
    let (cpu_rep, gpu_rep) = (cpu.report.clone(), gpu.report.clone());
    let msae_cpu = msae_deg(&cpu.into_mesh(&noisy), &clean);
    let msae_gpu = msae_deg(&gpu.into_mesh(&noisy), &clean);
    let msae_rel = (msae_gpu - msae_cpu).abs() / msae_cpu;
    eprintln!(
        "{name}: alpha {:.1} r {:.3}; ALM iterations cpu {} gpu {}, CG iterations cpu {} gpu {}",
        cpu_rep.alpha,
        cpu_rep.r,
        cpu_rep.iterations,
        gpu_rep.iterations,
        cpu_rep.cg_iterations,
        gpu_rep.cg_iterations
    );
    eprintln!(
        "{name}: normals GPU vs CPU mean {mean_angle:.2e} deg, max {max_angle:.2e} deg; \
         MSAE cpu {msae_cpu:.4} deg gpu {msae_gpu:.4} deg (rel. diff {msae_rel:.2e}); \
         position diff x bbox diagonal: max {max_pos:.2e}, 99.9th percentile {p999:.2e}, \
         {n_over} of {} vertices over 1e-4; time cpu {t_cpu:.2} s gpu {t_gpu:.2} s ({})",
        d.len(),
        ctx.describe()
    );
    assert!(mean_angle < 0.05, "{name}: mean angle {mean_angle}");
    assert!(msae_rel < 0.02, "{name}: MSAE differ by {msae_rel}");
    // A handful of faces sit where the iteration is unstable: there the CPU's own CG and
    // Cholesky runs end tens of degrees apart (printed above), and f32 rounding tips the GPU
    // the same way. So 1e-4 holds for 99.9% of the vertices, and the maximum must stay an
    // order below the CPU solvers' own disagreement bound of 1e-3.
    assert!(
        p999 < 1e-4,
        "{name}: 99.9% of positions differ by up to {p999} x diagonal"
    );
    assert!(
        max_pos < 1e-3,
        "{name}: positions differ by {max_pos} x diagonal"
    );
}

#[test]
fn parity_fandisk() {
    parity("fandisk");
}

#[test]
fn parity_bunny() {
    parity("bunny");
}

/// The planar restart on the GPU: a generated noisy cube is recognised as planes by both
/// backends (the check reads the first pass's output, so each reads its own), both run the
/// passes again with the same planar α and r, and their results agree (MSAE within 5%).
#[test]
fn parity_planar_restart() {
    use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
    let Some(ctx) = context_for_tests("gpu_parity planar restart") else {
        return;
    };
    // 4,800 faces: at 1,728 the crease bands left by the first pass hold 2.9% of the area,
    // and the cube is not recognised (README "Default against the oracle").
    let clean = tvdenoise::generate::cube(20);
    let noisy = add_noise(
        &clean,
        &NoiseOptions {
            sigma: 0.2,
            mode: NoiseMode::Normal,
            fraction: 1.0,
            seed: 3,
        },
    )
    .unwrap();
    let problem = Problem::new(&noisy, "cube").unwrap();
    // The rule's restart is what is compared: no hold-out check after it.
    let opts = |backend| DenoiseOptions {
        backend,
        repair_folds: false,
        holdout: false,
        ..DenoiseOptions::default()
    };
    let cpu = run(&problem, &opts(Backend::Cpu), None, &mut |_| {}).unwrap();
    let gpu = run(&problem, &opts(Backend::Gpu), Some(&ctx), &mut |_| {}).unwrap();
    for (what, r) in [("cpu", &cpu.report), ("gpu", &gpu.report)] {
        eprintln!(
            "planar restart {what}: curved share {:?}, alpha {:.2}, r {:.2}, {} passes",
            r.curved_share, r.alpha, r.r, r.passes
        );
        let planar_passes = tvdenoise::denoise::PASSES + tvdenoise::params::PLANAR_EXTRA_PASSES;
        assert!(
            r.planar_restart && r.output_passes == planar_passes && r.passes == 1 + planar_passes,
            "{what}: {r:?}"
        );
    }
    assert!((cpu.report.alpha / gpu.report.alpha - 1.0).abs() < 1e-12);
    assert!((cpu.report.r / gpu.report.r - 1.0).abs() < 1e-12);
    let (c, g) = (
        msae_deg(&cpu.into_mesh(&noisy), &clean),
        msae_deg(&gpu.into_mesh(&noisy), &clean),
    );
    eprintln!("planar restart: MSAE cpu {c:.4} deg, gpu {g:.4} deg");
    assert!(c < 0.8 && (g - c).abs() < 0.05 * c, "cpu {c} gpu {g}");
}

/// A mesh of two parts on the GPU: a sphere beside a cube, each part run with its own
/// parameters on one device; the two backends read the same parts and parameters and agree
/// (MSAE within 5%).
#[test]
fn parity_parts() {
    use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
    use tvdenoise::parts::Prepared;
    let Some(ctx) = context_for_tests("gpu_parity parts") else {
        return;
    };
    let (sphere, cube) = (
        tvdenoise::generate::sphere(12),
        tvdenoise::generate::cube(20),
    );
    let clean = tvdenoise::generate::side_by_side(&sphere, &cube, 3.0);
    let noisy = add_noise(
        &clean,
        &NoiseOptions {
            sigma: 0.2,
            mode: NoiseMode::Normal,
            fraction: 1.0,
            seed: 4,
        },
    )
    .unwrap();
    let opts = |backend| DenoiseOptions {
        backend,
        holdout: false,
        ..DenoiseOptions::default()
    };
    let prepared = Prepared::new(&noisy, "sphere and cube", &opts(Backend::Cpu)).unwrap();
    assert_eq!(prepared.n_parts(), 2);
    let cpu = prepared
        .run(&opts(Backend::Cpu), None, &mut |_| {})
        .unwrap();
    let gpu = prepared
        .run(&opts(Backend::Gpu), Some(&ctx), &mut |_| {})
        .unwrap();
    assert!(
        gpu.report.backend.starts_with("gpu"),
        "{}",
        gpu.report.backend
    );
    for (c, g) in cpu.report.parts.iter().zip(&gpu.report.parts) {
        eprintln!("parts: cpu {c:?}\n       gpu {g:?}");
        assert_eq!(c.surface, g.surface);
        assert_eq!(c.planar_restart, g.planar_restart);
        assert!((c.alpha / g.alpha - 1.0).abs() < 1e-12 && (c.r / g.r - 1.0).abs() < 1e-12);
    }
    let (c, g) = (
        msae_deg(&cpu.into_mesh(&noisy), &clean),
        msae_deg(&gpu.into_mesh(&noisy), &clean),
    );
    eprintln!("parts: MSAE cpu {c:.4} deg, gpu {g:.4} deg");
    assert!(c < 1.5 && (g - c).abs() < 0.05 * c, "cpu {c} gpu {g}");
}

/// The impulses' second filtering with the kept faces held, on the GPU: a 1k-vertex lens with
/// 10% of its vertices moved by σ = 0.5 (seed 37) reads sparse, puts candidates back and
/// filters the normals again with per-face fidelity weights. Both backends hold faces, the
/// GPU runs every ALM iteration (the second filtering's too), and the MSAE agree within 5%.
#[test]
fn parity_held_faces() {
    use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
    let Some(ctx) = context_for_tests("gpu_parity held faces") else {
        return;
    };
    let clean = tvdenoise::generate::lens(1.0 / 12.0);
    let noisy = add_noise(
        &clean,
        &NoiseOptions {
            sigma: 0.5,
            mode: NoiseMode::Impulsive,
            fraction: 0.1,
            seed: 37,
        },
    )
    .expect("noise");
    let problem = Problem::new(&noisy, "lens").expect("problem");
    let opts = |backend| DenoiseOptions {
        backend,
        holdout: false,
        ..DenoiseOptions::default()
    };
    let cpu = run(&problem, &opts(Backend::Cpu), None, &mut |_| {}).expect("cpu");
    let gpu = run(&problem, &opts(Backend::Gpu), Some(&ctx), &mut |_| {}).expect("gpu");
    for (what, r) in [("cpu", &cpu.report), ("gpu", &gpu.report)] {
        eprintln!(
            "held faces {what}: {:?} held, {:?} put back, {:?} kept, {} iterations",
            r.held_faces, r.put_back, r.impulse_kept, r.iterations
        );
        assert!(
            r.held_faces.is_some() && r.put_back.is_some(),
            "{what}: {r:?}"
        );
    }
    let stats = gpu.report.gpu_stats.expect("gpu counters");
    assert_eq!(
        stats.alm_iterations, gpu.report.iterations,
        "{:?}",
        gpu.report
    );
    let (c, g) = (
        msae_deg(&cpu.into_mesh(&noisy), &clean),
        msae_deg(&gpu.into_mesh(&noisy), &clean),
    );
    eprintln!("held faces: MSAE cpu {c:.4} deg, gpu {g:.4} deg");
    assert!((g - c).abs() < 0.05 * c, "cpu {c} gpu {g}");
}
