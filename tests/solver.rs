//! The N-subproblem solvers (eq. 14): what `auto` picks, and that the pick is the
//! Jacobi CG's weak spot.

use tvdenoise::denoise::{run, DenoiseOptions, Problem};
use tvdenoise::generate;
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::solver::{diagonal_margin, SolverKind, AUTO_CHOLESKY_MARGIN};

fn noisy_cube() -> Problem {
    let clean = generate::cube(20);
    let noisy = add_noise(
        &clean,
        &NoiseOptions {
            sigma: 0.2,
            mode: NoiseMode::Normal,
            fraction: 1.0,
            seed: 9,
        },
    )
    .expect("noise");
    Problem::new(&noisy, "cube").expect("problem")
}

#[test]
fn the_margin_is_the_diagonal_excess_of_the_system() {
    let p = noisy_cube();
    let (t, g) = (&p.topology, &p.geometry);
    // By hand: Σ α s_τ over Σ r (sum of each face's jump-edge lengths).
    let (alpha, r) = (50.0, 2.0);
    let mut per_face = vec![0.0; t.n_faces];
    for (e, l) in t.jump_edges.iter().zip(&g.jump_lengths) {
        per_face[e.faces[0] as usize] += l;
        per_face[e.faces[1] as usize] += l;
    }
    let want = alpha * g.areas.iter().sum::<f64>() / (r * per_face.iter().sum::<f64>());
    let got = diagonal_margin(t, g, alpha, r);
    assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
    // α / r is all that moves it.
    let twice = diagonal_margin(t, g, 2.0 * alpha, r);
    assert!((twice / got - 2.0).abs() < 1e-12);
    assert!((diagonal_margin(t, g, alpha, 2.0 * r) / got - 0.5).abs() < 1e-12);
}

#[test]
fn auto_factors_only_the_weakly_dominant_systems() {
    let p = noisy_cube();
    let (t, g) = (&p.topology, &p.geometry);
    // The CAD rule's parameters keep the CG; the planar restart's r = 24 (α 0.4 ×) factors.
    let (alpha, r) = p.parameters(&DenoiseOptions::default());
    assert!(diagonal_margin(t, g, alpha, r) > AUTO_CHOLESKY_MARGIN);
    assert_eq!(SolverKind::Auto.resolve(t, g, alpha, r), SolverKind::Cg);
    let (pa, pr) = tvdenoise::params::planar_parameters(alpha, r, 1.0);
    assert!(diagonal_margin(t, g, pa, pr) < AUTO_CHOLESKY_MARGIN);
    assert_eq!(SolverKind::Auto.resolve(t, g, pa, pr), SolverKind::Cholesky);
    // The explicit kinds stand for themselves.
    for k in [SolverKind::Cg, SolverKind::Cholesky] {
        assert_eq!(k.resolve(t, g, pa, pr), k);
        assert_eq!(k.resolve(t, g, alpha, r), k);
    }
    assert!(SolverKind::Auto.may_factor(1000) && !SolverKind::Cg.may_factor(1000));
    assert!(!SolverKind::Auto.may_factor(tvdenoise::solver::AUTO_CHOLESKY_MAX_FACES + 1));
    assert_eq!("auto".parse::<SolverKind>().ok(), Some(SolverKind::Auto));
    assert!("lu".parse::<SolverKind>().is_err());
}

/// Where `auto` factors, the CG it replaces needs many times the iterations per ALM step, and
/// both give the same result (the factor is exact, the CG stops at a relative residual of
/// 1e-6).
#[test]
fn the_factor_replaces_a_crawling_cg_with_the_same_result() {
    let p = noisy_cube();
    let (alpha, r) = p.parameters(&DenoiseOptions::default());
    let (pa, pr) = tvdenoise::params::planar_parameters(alpha, r, 1.0);
    let opts = |solver| DenoiseOptions {
        alpha: Some(pa),
        r: Some(pr),
        passes: 1,
        solver,
        ..DenoiseOptions::default()
    };
    let auto = run(&p, &opts(SolverKind::Auto), None, &mut |_| {}).expect("auto");
    let cg = run(&p, &opts(SolverKind::Cg), None, &mut |_| {}).expect("cg");
    assert_eq!(auto.report.solver, SolverKind::Cholesky.describe());
    assert_eq!(auto.report.cg_iterations, 0);
    let per_step = cg.report.cg_iterations as f64 / cg.report.iterations as f64;
    eprintln!(
        "planar system: CG {per_step:.1} iterations per ALM step ({} steps), factored {} steps",
        cg.report.iterations, auto.report.iterations
    );
    assert!(per_step > 30.0, "{per_step}");
    let worst = auto
        .positions
        .iter()
        .zip(&cg.positions)
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "{worst}");
}
