//! The hold-out check of the estimated α and r (`src/holdout.rs`): where it runs, that it
//! leaves the rule's output alone where the rule is near the oracle, and that where it takes
//! another candidate the output is better.

use tvdenoise::denoise::{run, DenoiseOptions, Denoised, Problem};
use tvdenoise::holdout::{
    Candidate, Mode, PatchUse, Selection, HOLDOUT_FOLD_VERTICES, HOLDOUT_MARGIN,
    HOLDOUT_MIN_VERTICES,
};
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::{generate, Mesh};

fn noisy(mesh: &Mesh, sigma: f64, mode: NoiseMode, fraction: f64, seed: u64) -> Mesh {
    add_noise(
        mesh,
        &NoiseOptions {
            sigma,
            mode,
            fraction,
            seed,
        },
    )
    .expect("noise")
}

fn denoise(problem: &Problem, holdout: bool) -> Denoised {
    let opts = DenoiseOptions {
        holdout,
        ..DenoiseOptions::default()
    };
    run(problem, &opts, None, &mut |_| {}).expect("denoise")
}

/// The output at a given α and r, as `--alpha` and `--r` give it (no check).
fn denoise_at(problem: &Problem, alpha: f64, r: f64) -> Denoised {
    let opts = DenoiseOptions {
        alpha: Some(alpha),
        r: Some(r),
        ..DenoiseOptions::default()
    };
    run(problem, &opts, None, &mut |_| {}).expect("denoise")
}

fn msae_deg(d: Denoised, input: &Mesh, clean: &Mesh) -> f64 {
    let m = d.into_mesh(input);
    let a = tvdenoise::metrics::face_normal_angles(&m, clean).expect("angles");
    a.iter().sum::<f64>() / a.len() as f64
}

#[test]
fn on_fandisk_the_check_keeps_the_rules_output_bit_for_bit() {
    // The rule is within 2% of the oracle on both (README "Default against the oracle").
    // Under impulsive noise a shape of planes is not checked at all.
    for (file, mode) in [
        ("noisy/fandisk_normal_s0.2.obj", Some(Mode::Gaussian)),
        ("noisy/fandisk_impulsive_p0.1_s0.5.obj", None),
    ] {
        let Some(path) = tvdenoise::testdata::shared_data("holdout on fandisk", file) else {
            return;
        };
        let mesh = tvdenoise::mesh::io::read_mesh(&path).expect("read");
        let problem = Problem::new(&mesh, file).expect("prepare");
        let checked = denoise(&problem, true);
        let h = checked.report.holdout.clone();
        assert_eq!(h.as_ref().map(|h| h.mode), mode, "{file}");
        if let Some(h) = h {
            assert_eq!(h.chosen, 0, "{file}: {h:?}");
            assert!(h.held_out > 0 && h.candidates.len() > 1);
            // A shape of planes holds out no patches: their filling would round the creases.
            assert_eq!(h.patches, 0, "{file}");
            assert_eq!(h.patch_detail, None, "{file}");
            assert!(h.candidates.iter().all(|c| c.patch_score.is_none()));
        }
        let rule = denoise(&problem, false);
        assert!(rule.report.holdout.is_none());
        // The rule's output stays, so there is no report of it beside the final one.
        assert!(checked.report.rule.is_none(), "{file}");
        assert_eq!(checked.positions, rule.positions, "{file}");
    }
}

#[test]
fn a_bumpy_sphere_with_a_few_vertices_moved_gets_a_lighter_alpha_and_comes_out_better() {
    // 12k faces, 5% of the vertices moved by σ = 0.5: the rule reads the input spiky and
    // keeps the unmoved vertices, but smooths the moved ones too little (1.99°, input 3.57°).
    let clean = generate::bumpy_sphere(32, 0.03, 12.0);
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 0.05, 37);
    let problem = Problem::new(&input, "bumpy sphere").expect("prepare");
    let rule = denoise(&problem, false);
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Impulsive);
    assert_ne!(h.chosen, 0, "{h:?}");
    let taken = h.candidates[h.chosen];
    assert!(taken.alpha < h.candidates[0].alpha, "{h:?}");
    assert_eq!(
        (checked.report.alpha, checked.report.r),
        (taken.alpha, taken.r)
    );
    let (a, b) = (
        msae_deg(rule, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("bumpy sphere, 5% moved: rule {a:.3}°, checked {b:.3}°");
    assert!(b < 0.7 * a, "checked {b:.3}° against the rule's {a:.3}°");
}

#[test]
fn a_thin_torus_under_isotropic_noise_gets_heavier_smoothing_and_comes_out_better() {
    // 2.9k faces, tube 0.25, σ = 0.3 isotropic: the rule's α reads the noise too light, and
    // with the paper's stop (`drift_factor` infinite) its run drifts away by the cap.
    let clean = generate::torus(60, 24, 0.25);
    let input = noisy(&clean, 0.3, NoiseMode::Isotropic, 1.0, 37);
    let problem = Problem::new(&input, "torus").expect("prepare");
    let with = |holdout: bool, drift_factor: f64| {
        let opts = DenoiseOptions {
            holdout,
            drift_factor,
            ..DenoiseOptions::default()
        };
        run(&problem, &opts, None, &mut |_| {}).expect("denoise")
    };
    let paper = f64::INFINITY;
    let rule = with(false, paper);
    let checked = with(true, paper);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Gaussian);
    assert_ne!(h.chosen, 0, "{h:?}");
    // The fresh noise has the level the input reads (σ = 0.3, read within a fifth).
    assert!((h.sigma - 0.3).abs() < 0.06, "{h:?}");
    let (a, b) = (
        msae_deg(rule, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("torus, σ = 0.3 isotropic, the paper's stop: rule {a:.3}°, checked {b:.3}°");
    assert!(b < 0.9 * a, "checked {b:.3}° against the rule's {a:.3}°");
    // By default the rule's run takes its most settled iterate instead (measured: 4.275°
    // against 5.226°), and the check still takes the same heavier candidate (4.402°), within
    // 5% of it: the drift was most of what the check made up for here.
    let rule = with(false, tvdenoise::filter::DRIFT_FACTOR);
    assert!(
        !rule.report.settled_at.is_empty(),
        "{:?}",
        rule.report.settled_at
    );
    let checked = with(true, tvdenoise::filter::DRIFT_FACTOR);
    assert_eq!(
        checked.report.holdout.as_ref().map(|h| h.chosen),
        Some(h.chosen)
    );
    let (c, d) = (
        msae_deg(rule, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("torus, by default: rule {c:.3}°, checked {d:.3}°");
    assert!(c < 0.9 * a && d < 1.05 * c, "rule {c:.3}°, checked {d:.3}°");
}

#[test]
fn on_a_bumpy_sphere_the_patches_take_a_candidate_the_vertices_alone_would_not() {
    // 12k faces, isotropic σ = 0.3: the candidate the patches take scores within the
    // vertices' margin (0.977 of the rule's), so the vertices alone keep the rule's 11.54°.
    let clean = generate::bumpy_sphere(32, 0.03, 12.0);
    let input = noisy(&clean, 0.3, NoiseMode::Isotropic, 0.1, 37);
    let problem = Problem::new(&input, "bumpy sphere").expect("prepare");
    let rule = denoise(&problem, false);
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Gaussian);
    assert!(h.patches >= tvdenoise::holdout::PATCH_TARGET, "{h:?}");
    assert_ne!(h.chosen, 0, "{h:?}");
    let (c, r) = (h.candidates[h.chosen], h.candidates[0]);
    assert!(
        c.score > r.score * (1.0 - tvdenoise::holdout::HOLDOUT_MARGIN),
        "{h:?}"
    );
    assert!(
        c.patch_t.expect("patch t") < -tvdenoise::holdout::PATCH_T,
        "{h:?}"
    );
    let (a, b) = (
        msae_deg(rule, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("bumpy sphere, isotropic σ = 0.3: rule {a:.3}°, checked {b:.3}°");
    assert!(b < 0.92 * a, "checked {b:.3}° against the rule's {a:.3}°");
}

#[test]
fn a_coarse_sphere_is_checked_in_folds_and_comes_out_better() {
    // 300 faces, σ = 0.2 along the normals: one fold would hold out 19 vertices, too few to
    // tell the candidates apart; the folds hold out nearly all of them once.
    let clean = generate::sphere(5);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 1.0, 11);
    assert!(input.positions.len() < HOLDOUT_FOLD_VERTICES);
    let problem = Problem::new(&input, "coarse sphere").expect("prepare");
    let rule = denoise(&problem, false);
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Gaussian);
    assert!(h.folds > 1, "{h:?}");
    assert!(h.held_out > input.positions.len() / 2, "{h:?}");
    assert_ne!(h.chosen, 0, "{h:?}");
    let (a, b) = (
        msae_deg(rule, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("coarse sphere, σ = 0.2: rule {a:.3}°, checked {b:.3}°");
    assert!(b < 0.8 * a, "checked {b:.3}° against the rule's {a:.3}°");
}

#[test]
fn the_check_runs_only_with_both_parameters_estimated_on_meshes_it_can_read() {
    let clean = generate::sphere(16);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 1.0, 1);
    let problem = Problem::new(&input, "sphere").expect("prepare");
    let opts = DenoiseOptions::default();
    // 1.5k vertices: checked under Gaussian noise, a smooth shape, with patches too.
    assert!(input.positions.len() >= HOLDOUT_MIN_VERTICES);
    assert_eq!(
        tvdenoise::holdout::applies(&problem, &opts),
        Some(Mode::Gaussian)
    );
    let checked = run(&problem, &opts, None, &mut |_| {}).expect("denoise");
    let h = checked.report.holdout.expect("the check ran");
    assert!(problem.estimate.flatness < tvdenoise::holdout::PATCH_MAX_FLATNESS);
    assert!(h.patches > 0, "{h:?}");
    // A plain sphere under noise along its normals: its patches' filling takes the noise and
    // hardly anything else, so their score may stand without the vertices'.
    assert!(
        h.patch_detail
            .is_some_and(|d| d > 0.5 && d < tvdenoise::holdout::PATCH_DETAIL_RATIO),
        "{h:?}"
    );
    assert!(h
        .candidates
        .iter()
        .all(|c| c.patch_score.is_some_and(f64::is_finite) && c.patch_t.is_some()));
    for given in [
        DenoiseOptions {
            alpha: Some(100.0),
            ..opts.clone()
        },
        DenoiseOptions {
            r: Some(0.1),
            ..opts.clone()
        },
        DenoiseOptions {
            holdout: false,
            ..opts.clone()
        },
    ] {
        assert_eq!(tvdenoise::holdout::applies(&problem, &given), None);
        let out = run(&problem, &given, None, &mut |_| {}).expect("denoise");
        assert!(out.report.holdout.is_none());
    }
    // Too few vertices to hold out, even in folds.
    let small = noisy(&generate::sphere(2), 0.2, NoiseMode::Normal, 1.0, 1);
    let problem = Problem::new(&small, "small sphere").expect("prepare");
    assert!(small.positions.len() < HOLDOUT_MIN_VERTICES);
    assert_eq!(tvdenoise::holdout::applies(&problem, &opts), None);
    // A shape of planes under impulsive noise: the impulses would be put back on the planes
    // only, which says nothing of the creases. It may be checked until the rule's output
    // reads its planes, and then it is not.
    let cube = generate::cube(24);
    let input = noisy(&cube, 0.5, NoiseMode::Impulsive, 0.1, 2);
    let problem = Problem::new(&input, "cube").expect("prepare");
    assert!(problem.estimate.impulsive || problem.estimate.spiky);
    assert!(problem.estimate.flatness >= 0.5);
    assert_eq!(
        tvdenoise::holdout::applies(&problem, &opts),
        Some(Mode::Impulsive)
    );
    let out = run(&problem, &opts, None, &mut |_| {}).expect("denoise");
    assert!(!tvdenoise::holdout::without_flat_planes(&out.report));
    assert!(out.report.holdout.is_none());
}

#[test]
fn a_coarse_torus_takes_a_later_round_and_comes_out_better_than_the_first_rounds_choice() {
    // 320 faces, σ = 0.2 along the normals: the first round takes the grid's corner, α and
    // r / 16 (14.39°); the grid around that one takes a quarter of its α (7.45°), and the
    // third round half of that (7.11°).
    let clean = generate::torus(20, 8, 0.4);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 1.0, 11);
    let problem = Problem::new(&input, "coarse torus").expect("prepare");
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Gaussian);
    let taken = h.candidates[h.chosen];
    assert!(taken.round >= 1, "{h:?}");
    // What the first round alone would have taken, run on the input.
    let first: Vec<_> = h
        .candidates
        .iter()
        .copied()
        .filter(|c| c.round == 0)
        .collect();
    let i = tvdenoise::holdout::Selection::choose(&first, h.held_out);
    assert_ne!(i, 0, "{h:?}");
    let first_round = denoise_at(&problem, first[i].alpha, first[i].r);
    let (a, b) = (
        msae_deg(first_round, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("coarse torus, σ = 0.2: first round {a:.3}°, checked {b:.3}°");
    assert!(
        b < 0.8 * a,
        "checked {b:.3}° against the first round's {a:.3}°"
    );
}

#[test]
fn under_impulsive_noise_the_held_out_vertices_faces_choose_better_than_their_positions() {
    // 1.3k faces, 10% moved by σ = 0.5: the faces around the held-out impulses have clean
    // input normals; their score takes α / 16 at r / 4 (1.23°), where the vertices' positions
    // alone take a quarter of α (2.68°; the rule 3.96°).
    let clean = generate::torus(40, 16, 0.4);
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 0.1, 37);
    let problem = Problem::new(&input, "torus").expect("prepare");
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Impulsive);
    assert_eq!(h.patches, h.held_out, "{h:?}");
    assert!(h.candidates.iter().all(|c| c.patch_score.is_some()));
    // The vertices' choice alone: the candidates without their faces' scores.
    let by_vertices: Vec<_> = h
        .candidates
        .iter()
        .map(|c| tvdenoise::holdout::Candidate {
            patch_score: None,
            patch_t: None,
            ..*c
        })
        .collect();
    let i = tvdenoise::holdout::Selection::choose(&by_vertices, h.held_out);
    assert_ne!(i, h.chosen, "{h:?}");
    let vertices_only = denoise_at(&problem, h.candidates[i].alpha, h.candidates[i].r);
    let (a, b) = (
        msae_deg(vertices_only, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("torus, 10% moved: the vertices' choice {a:.3}°, checked {b:.3}°");
    assert!(
        b < 0.7 * a,
        "checked {b:.3}° against the vertices' choice {a:.3}°"
    );
}

#[test]
fn a_cad_shape_without_flat_planes_is_checked_under_impulsive_noise_over_r_only() {
    // A lens of 2k faces (two caps meeting at a sharp rim), 10% moved by σ = 0.5: a CAD shape
    // whose rule's output reads no planes. The check keeps the rule's α and scores r / 16
    // best. But the rule's output read sparse impulses, put the candidates that fit back and
    // filtered the normals again from its own with the kept faces held (0.378°), and the
    // held-out runs kept no vertex, so they had none of that: the check is refused, and the
    // rule's output stays, better than r / 16's (0.763°). (Before that second filtering the
    // check took r / 16, 0.813° against the rule's 0.932°.)
    let clean = generate::lens(1.0 / 12.0);
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 0.1, 37);
    let problem = Problem::new(&input, "lens").expect("prepare");
    assert!(problem.estimate.flatness >= tvdenoise::holdout::IMPULSE_HOLDOUT_MAX_FLATNESS);
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Impulsive);
    assert_eq!(
        h.candidates.len(),
        tvdenoise::holdout::IMPULSE_CAD_GRID.len(),
        "{h:?}"
    );
    let rule_alpha = h.candidates[0].alpha;
    assert!(h.candidates.iter().all(|c| c.alpha == rule_alpha), "{h:?}");
    assert_ne!(h.chosen, 0, "{h:?}");
    let c = h.candidates[h.chosen];
    assert!(c.r < h.candidates[0].r);
    assert!(h.refused && !c.kept, "{h:?}");
    let rule = denoise(&problem, false);
    assert!(tvdenoise::holdout::without_flat_planes(&rule.report));
    assert!(rule.report.put_back.is_some(), "{:?}", rule.report);
    assert!(rule.report.held_faces.is_some(), "{:?}", rule.report);
    assert_eq!(checked.positions, rule.positions, "the rule's output stays");
    let (a, b) = (
        msae_deg(rule, &input, &clean),
        msae_deg(denoise_at(&problem, c.alpha, c.r), &input, &clean),
    );
    eprintln!("lens, 10% moved: rule {a:.3}°, at the check's choice {b:.3}°");
    assert!(
        a < 0.8 * b,
        "the rule's {a:.3}° against the check's choice {b:.3}°"
    );
}

#[test]
fn a_coarse_lens_under_impulsive_noise_is_checked_in_folds() {
    // 107 vertices, 10% moved by σ = 0.5: eight folds hold out 24 impulses, and r / 4 stands
    // ten standard errors below the rule's (3.36°; the rule 10.46°, worse than the input's
    // 5.75°).
    let clean = generate::lens(0.25);
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 0.1, 11);
    let problem = Problem::new(&input, "coarse lens").expect("prepare");
    assert!(input.positions.len() < 400);
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Impulsive);
    assert!(h.folds > 1, "{h:?}");
    assert_ne!(h.chosen, 0, "{h:?}");
    let (rule, checked) = (
        msae_deg(denoise(&problem, false), &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("coarse lens, 10% moved: rule {rule:.3}°, checked {checked:.3}°");
    assert!(
        checked < 0.5 * rule,
        "checked {checked:.3}° against the rule's {rule:.3}°"
    );
}

#[test]
fn where_a_restart_replaced_the_rules_parameters_the_check_scores_the_rules_own_too() {
    // A cone of 1.1k vertices under σ = 0.3 along the normals (`generate cone --n 12`, `noise
    // --sigma 0.3 --seed 11`): the curved restart takes α × 0.3 and a lower r (2.98° after the
    // check), and the rule's own α and r, scored beside the restart's grid, give 2.13°.
    let clean = generate::cone(1.0 / 12.0);
    let input = noisy(&clean, 0.3, NoiseMode::Normal, 1.0, 11);
    let problem = Problem::new(&input, "cone").expect("prepare");
    let (own_alpha, own_r) = (problem.estimate.alpha, problem.estimate.r);
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Gaussian);
    let base = h.candidates[0];
    assert!(
        (base.alpha / own_alpha - 1.0).abs() > 0.01,
        "no restart replaced the rule's α: {h:?}"
    );
    let own = h
        .candidates
        .iter()
        .position(|c| {
            c.round == 0
                && (c.alpha / own_alpha - 1.0).abs() < 1e-9
                && (c.r / own_r - 1.0).abs() < 1e-9
        })
        .expect("the rule's own α and r among the first round's candidates");
    assert_ne!(own, 0);
    // The check took another candidate: the final report is its rerun's, which makes no
    // restart (its α and r are given), and the rule's own report stands beside it with the
    // restart that replaced its α and r.
    assert_ne!(h.chosen, 0, "{h:?}");
    assert!(!checked.report.curved_restart);
    let rule = checked
        .report
        .rule
        .as_deref()
        .expect("the rule's own report");
    assert!(rule.curved_restart, "{rule:?}");
    assert_eq!((rule.alpha, rule.r), (base.alpha, base.r));
    assert!(rule.holdout.is_none() && rule.rule.is_none());
    // The first round's grid alone, as the check ran before, and the check now.
    let grid: Vec<_> = h
        .candidates
        .iter()
        .copied()
        .filter(|c| c.round == 0)
        .take(own)
        .collect();
    let i = tvdenoise::holdout::Selection::choose(&grid, h.held_out);
    let grid_only = denoise_at(&problem, grid[i].alpha, grid[i].r);
    let (a, b) = (
        msae_deg(grid_only, &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!("cone, σ = 0.3: the restart's grid {a:.3}°, with the rule's own {b:.3}°");
    assert!(b < 0.85 * a, "checked {b:.3}° against the grid's {a:.3}°");
}

#[test]
fn on_a_shape_read_piecewise_flat_and_mostly_curved_the_patches_rank_the_vertices_choices() {
    // A 422-vertex UV sphere (`generate uv-sphere --n 15`) under isotropic σ = 0.3: its thin
    // polar triangles read as a piecewise-flat shape, whose first output is mostly curved, so
    // the curved restart is taken. The vertices' score takes three candidates within 0.5% of
    // each other; the patches put one of them clearly below the vertices' best.
    let clean = generate::uv_sphere(15);
    let input = noisy(&clean, 0.3, NoiseMode::Isotropic, 1.0, 5);
    let problem = Problem::new(&input, "uv sphere").expect("prepare");
    let checked = denoise(&problem, true);
    let h = checked.report.holdout.clone().expect("the check ran");
    assert_eq!(h.mode, Mode::Gaussian);
    assert_eq!(h.patch_use, PatchUse::Rank, "{h:?}");
    let rule = checked
        .report
        .rule
        .as_deref()
        .expect("the rule's own report");
    assert!(rule.curved_restart, "{rule:?}");
    assert!(h.patches > 0, "{h:?}");
    // The vertices alone, replayed on the same scores: their best of the first round's.
    let first: Vec<_> = h
        .candidates
        .iter()
        .copied()
        .filter(|c| c.round == 0)
        .map(|c| Candidate {
            patch_score: None,
            patch_t: None,
            ..c
        })
        .collect();
    let by_vertices = Selection::choose(&first, h.held_out);
    assert_ne!(by_vertices, 0, "{h:?}");
    let c = h.candidates[h.chosen];
    let v = first[by_vertices];
    assert!(
        (c.alpha, c.r) != (v.alpha, v.r),
        "the patches ranked the vertices' best first: {h:?}"
    );
    // Only candidates the vertices take are ranked: the chosen one is among them.
    let rule_score = h.candidates[0].score;
    assert!(c.score < rule_score * (1.0 - HOLDOUT_MARGIN), "{c:?}");
    let (vertices, ranked) = (
        msae_deg(denoise_at(&problem, v.alpha, v.r), &input, &clean),
        msae_deg(checked, &input, &clean),
    );
    eprintln!(
        "uv sphere, isotropic σ = 0.3: the vertices' choice {vertices:.3}°, ranked {ranked:.3}°"
    );
    assert!(
        ranked < 0.97 * vertices,
        "ranked {ranked:.3}° against the vertices' choice {vertices:.3}°"
    );
}
