//! The whole CPU method on generated meshes with known ground truth.

use tvdenoise::denoise::{run, DenoiseOptions, Problem};
use tvdenoise::generate;
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::operators::Geometry;
use tvdenoise::solver::SolverKind;
use tvdenoise::topology::Topology;
use tvdenoise::Mesh;

fn normals(m: &Mesh) -> Vec<[f64; 3]> {
    let t = Topology::new(m.n_vertices(), &m.faces);
    Geometry::new(&t, &m.positions, &m.faces).normals
}

/// Mean angle in degrees between the face normals of two meshes with the same faces.
fn mean_angle(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| {
            (x[0] * y[0] + x[1] * y[1] + x[2] * y[2])
                .clamp(-1.0, 1.0)
                .acos()
        })
        .sum();
    s / a.len() as f64 * 180.0 / std::f64::consts::PI
}

/// `clean` with noise of `sigma` mean edge lengths on every vertex.
fn noisy(clean: &Mesh, sigma: f64, mode: NoiseMode, seed: u64) -> Mesh {
    add_noise(
        clean,
        &NoiseOptions {
            sigma,
            mode,
            fraction: 1.0,
            seed,
        },
    )
    .unwrap()
}

fn noisy_cube() -> (Mesh, Mesh) {
    let clean = generate::cube(20); // 2,402 V / 4,800 F as in NOTES.md
    let noisy = noisy(&clean, 0.2, NoiseMode::Normal, 42);
    (clean, noisy)
}

#[test]
fn noisy_cube_is_recovered_with_flat_faces_and_sharp_edges() {
    let (clean, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    let out = run(&problem, &DenoiseOptions::default(), None, &mut |_| {}).unwrap();
    let denoised = out.into_mesh(&noisy);
    let (nc, nn, nd) = (normals(&clean), normals(&noisy), normals(&denoised));
    let before = mean_angle(&nn, &nc);
    let after = mean_angle(&nd, &nc);
    eprintln!("cube: noisy {before:.3}°, denoised {after:.3}°");
    assert!(before > 8.0, "the noise must be real: {before}");
    assert!(after < 2.0, "mean normal error {after:.3}° ≥ 2°");
    // Flat faces: on each side, the 95th percentile of the angle to the side's normal is small.
    let mut err: Vec<f64> = nd
        .iter()
        .zip(&nc)
        .map(|(a, b)| {
            (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        })
        .collect();
    err.sort_by(|a, b| a.total_cmp(b));
    let p90 = err[err.len() * 9 / 10];
    assert!(p90 < 3.0, "90th percentile {p90:.2}°");
    // Sharp edges: faces along the creases keep their side's normal, so the TV of the
    // denoised normals is close to the clean cube's 12 √2.
    let t = Topology::new(denoised.n_vertices(), &denoised.faces);
    let g = Geometry::new(&t, &denoised.positions, &denoised.faces);
    let tv = tvdenoise::operators::total_variation(&t, &g, &g.normals);
    let tv_clean = 12.0 * 2f64.sqrt();
    assert!(
        (tv - tv_clean).abs() / tv_clean < 0.25,
        "TV {tv:.3} vs clean {tv_clean:.3}"
    );
    // The output keeps the frame: the centroid barely moves.
    let c = |m: &Mesh| {
        m.positions
            .iter()
            .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]])
    };
    let (c0, c1) = (c(&clean), c(&denoised));
    let n = clean.n_vertices() as f64;
    assert!((0..3).all(|k| ((c0[k] - c1[k]) / n).abs() < 0.01));
}

/// The refinement pass: pass 2 starts from pass 1's output (so `passes: 1` is pass 1 and
/// nothing else), runs at 4 α and the same r, and on this cube (isotropic noise, which the
/// first pass leaves most of) it lowers the error. The report sums the passes.
#[test]
fn a_second_pass_refines_the_first() {
    use tvdenoise::denoise::REFINE_ALPHA_FACTOR;
    let clean = generate::cube(20);
    let noisy = noisy(&clean, 0.3, NoiseMode::Isotropic, 7);
    let problem = Problem::new(&noisy, "cube").unwrap();
    let (alpha, r) = problem.parameters(&DenoiseOptions::default());
    // Sun et al.'s vertex update throughout: the weighted one reads the problem's estimate,
    // which the pass made by hand below reads anew from pass 1's output.
    let one = DenoiseOptions {
        passes: 1,
        trust_faces: false,
        ..Default::default()
    };
    let first = run(&problem, &one, None, &mut |_| {}).unwrap();
    // α and r given: the planar check (which would take this cube for planes and start
    // over) stays out, so the passes are the rule's first and its refinement.
    let given = DenoiseOptions {
        alpha: Some(alpha),
        r: Some(r),
        trust_faces: false,
        ..Default::default()
    };
    let two = run(&problem, &given, None, &mut |_| {}).unwrap();
    assert_eq!(first.report.passes, 1);
    assert_eq!(two.report.passes, 2);
    // Pass 2 by hand: pass 1's output as a new input, at 4 α.
    let input2 = first.clone().into_mesh(&noisy);
    let p2 = Problem::new(&input2, "pass 1").unwrap();
    let by_hand = DenoiseOptions {
        alpha: Some(alpha * REFINE_ALPHA_FACTOR),
        r: Some(r),
        passes: 1,
        trust_faces: false,
        ..Default::default()
    };
    let second = run(&p2, &by_hand, None, &mut |_| {}).unwrap();
    assert_eq!(
        two.report.iterations,
        first.report.iterations + second.report.iterations
    );
    // The same second pass up to the frame (p2 is renormalised to its own bounding box).
    let d = mean_angle(&two.normals, &second.normals);
    assert!(
        d < 0.5,
        "built-in and by-hand second pass differ by {d:.3}°"
    );
    let nc = normals(&clean);
    let e1 = mean_angle(&normals(&first.into_mesh(&noisy)), &nc);
    let e2 = mean_angle(&normals(&two.into_mesh(&noisy)), &nc);
    eprintln!("cube iso 0.3: one pass {e1:.3}°, two passes {e2:.3}°");
    assert!(
        e2 < 0.97 * e1,
        "the second pass did not help: {e1:.3}° -> {e2:.3}°"
    );
}

#[test]
fn weights_are_fixed_after_the_reweight_iterations() {
    use tvdenoise::filter::{self, FilterParams, NormalFilter};
    let (_, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    let params = FilterParams {
        alpha: problem.estimate.alpha,
        r: problem.estimate.r,
        reweight_iterations: 3,
        ..FilterParams::default()
    };
    let (topo, geom) = (&problem.topology, &problem.geometry);
    let mut f = NormalFilter::new(topo, geom, params).unwrap();
    let mut state = f.initial_state(&problem.normals_in);
    let fresh = |n: &[[f64; 3]]| filter::weights(&tvdenoise::operators::jump(topo, n));
    let mut fixed = Vec::new();
    for k in 0..6 {
        f.step(&problem.normals_in, &mut state, k).unwrap();
        if k < 3 {
            // Recomputed from this iteration's normals (the paper's Remark).
            assert_eq!(state.weights, fresh(&state.normals), "iteration {k}");
            fixed = state.weights.clone();
        } else {
            assert_eq!(state.weights, fixed, "iteration {k}: the weights moved");
        }
    }
    // The normals did move after the third iteration, so fresh weights would differ.
    let moved = fresh(&state.normals)
        .iter()
        .zip(&fixed)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved > 1e-6, "{moved}");
}

#[test]
fn the_stop_is_read_only_from_the_min_iterations_on() {
    use tvdenoise::filter::{FilterParams, NormalFilter};
    let (_, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    let run_with = |min_iterations: usize| {
        let params = FilterParams {
            alpha: problem.estimate.alpha,
            r: problem.estimate.r,
            reweight_iterations: 40,
            min_iterations,
            ..FilterParams::default()
        };
        let mut f = NormalFilter::new(&problem.topology, &problem.geometry, params).unwrap();
        f.run(&problem.normals_in, |_| {}).unwrap().1
    };
    // The paper's stop: the first iteration under ε.
    let free = run_with(0);
    assert!(free.converged && free.iterations > 1, "{free:?}");
    assert!(free.final_change < 1e-5, "{free:?}");
    // Held past it: the run goes on to the given iteration, and stops under ε there or later.
    let min = free.iterations + 5;
    let held = run_with(min);
    assert!(held.converged, "{held:?}");
    assert!(held.iterations >= min, "{} < {min}", held.iterations);
    assert!(held.final_change < 1e-5, "{held:?}");
}

#[test]
fn the_output_is_the_same_on_any_number_of_threads() {
    // 19k faces: every parallel sum (the CG's dot products, the ALM's change) runs over
    // several chunks, and with rayon's own reductions the rounding followed how the threads
    // split the work (igea's outputs differed in their last digits from run to run).
    let clean = generate::bumpy_sphere(40, 0.03, 8.0);
    let noisy = noisy(&clean, 0.2, NoiseMode::Normal, 5);
    assert!(noisy.faces.len() > 4 * tvdenoise::operators::SUM_CHUNK);
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| tvdenoise::denoise(&noisy, &DenoiseOptions::default()).unwrap())
    };
    let one = on(1);
    for threads in [2, 3, 8] {
        assert!(
            on(threads).positions == one.positions,
            "{threads} threads gave another output than one"
        );
    }
}

#[test]
fn cholesky_and_cg_agree() {
    let (_, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    let mut opts = DenoiseOptions {
        solver: SolverKind::Cholesky,
        ..Default::default()
    };
    let a = run(&problem, &opts, None, &mut |_| {}).unwrap();
    opts.solver = SolverKind::Cg;
    let b = run(&problem, &opts, None, &mut |_| {}).unwrap();
    let d = mean_angle(&a.normals, &b.normals);
    eprintln!(
        "cholesky vs cg: {d:.5}° mean, iterations {} vs {}",
        a.report.iterations, b.report.iterations
    );
    assert!(d < 0.01, "{d}°");
    assert!(b.report.cg_iterations > 0);
}

#[test]
fn bad_parameters_are_refused_before_work() {
    let (_, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    for opts in [
        DenoiseOptions {
            alpha: Some(0.0),
            ..Default::default()
        },
        DenoiseOptions {
            alpha: Some(-1.0),
            ..Default::default()
        },
        DenoiseOptions {
            r: Some(f64::NAN),
            ..Default::default()
        },
        DenoiseOptions {
            r: Some(f64::INFINITY),
            ..Default::default()
        },
        DenoiseOptions {
            max_iterations: 0,
            ..Default::default()
        },
        DenoiseOptions {
            vertex_iterations: 0,
            ..Default::default()
        },
        DenoiseOptions {
            eps: -1.0,
            ..Default::default()
        },
        DenoiseOptions {
            passes: 0,
            ..Default::default()
        },
        DenoiseOptions {
            stop_ramp: 0.5,
            ..Default::default()
        },
        DenoiseOptions {
            stop_ramp: f64::NAN,
            ..Default::default()
        },
    ] {
        let e = run(&problem, &opts, None, &mut |_| {}).unwrap_err();
        assert!(
            matches!(e, tvdenoise::Error::InvalidParameter { .. }),
            "{e}"
        );
    }
}

#[test]
fn imperfect_meshes_give_finite_results() {
    let (_, noisy) = noisy_cube();
    let mut m = noisy.clone();
    // Flip some faces, add a duplicate, a degenerate face, a collapsed face, a stray vertex,
    // and a second component.
    for f in m.faces.iter_mut().step_by(7) {
        f.swap(0, 1);
    }
    let f0 = m.faces[10];
    m.faces.push(f0);
    let v = m.positions.len() as u32;
    m.positions.push([0.5, 0.5, 0.5]);
    m.positions.push([0.5, 0.5, 0.5]);
    m.positions.push([0.5, 0.5, 0.5]);
    m.faces.push([v, v + 1, v + 2]); // zero area, alone
    m.faces.push([f0[0], f0[0], f0[1]]); // collapsed
    m.positions.push([7.0, 7.0, 7.0]); // unreferenced
    let other = generate::sphere(3);
    let base = m.positions.len() as u32;
    m.positions
        .extend(other.positions.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
    m.faces
        .extend(other.faces.iter().map(|f| f.map(|i| i + base)));
    let problem = Problem::new(&m, "imperfect").unwrap();
    for solver in [SolverKind::Cg, SolverKind::Cholesky] {
        let opts = DenoiseOptions {
            solver,
            ..Default::default()
        };
        let out = run(&problem, &opts, None, &mut |_| {}).unwrap();
        assert!(out.positions.iter().flatten().all(|c| c.is_finite()));
        assert!(out.normals.iter().flatten().all(|c| c.is_finite()));
        assert_eq!(out.report.n_components, 3); // cube (with its extra faces), the lone degenerate face, sphere
                                                // The unreferenced vertex does not move.
        assert_eq!(out.positions[(base - 1) as usize], [7.0, 7.0, 7.0]);
    }
}

#[test]
fn meshes_that_cannot_be_denoised_are_errors() {
    let empty = Mesh::new(vec![[0.0; 3]; 3], vec![]);
    let e = Problem::new(&empty, "empty.obj").unwrap_err().to_string();
    assert!(e.contains("empty.obj") && e.contains("no faces"), "{e}");
    let flat = Mesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        vec![[0, 1, 2]],
    );
    let e = Problem::new(&flat, "flat.obj").unwrap_err().to_string();
    assert!(e.contains("flat.obj") && e.contains("degenerate"), "{e}");
    let nan = Mesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0]],
        vec![[0, 1, 2]],
    );
    assert!(Problem::new(&nan, "nan.obj").is_err());
    let oob = Mesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0]], vec![[0, 1, 2]]);
    assert!(Problem::new(&oob, "oob.obj").is_err());
}

#[test]
fn the_soft_stop_weight_ramps_from_eps_times_the_ramp_down_to_eps_over_it() {
    use tvdenoise::filter::FilterParams;
    let p = FilterParams {
        eps: 1e-5,
        stop_ramp: 2.0,
        ..FilterParams::default()
    };
    assert_eq!(p.stop_weight(10, 2e-5), 0.0);
    assert_eq!(p.stop_weight(10, 3e-5), 0.0);
    assert_eq!(p.stop_weight(10, 0.5e-5), 1.0);
    assert_eq!(p.stop_weight(10, 0.0), 1.0);
    assert!((p.stop_weight(10, 1e-5) - 0.5).abs() < 1e-12);
    // Smooth and falling with the change between.
    let mut last = 1.0;
    for i in 0..=100 {
        let change = 0.5e-5 * 4f64.powf(i as f64 / 100.0);
        let t = p.stop_weight(10, change);
        assert!(t <= last && (0.0..=1.0).contains(&t), "{change}: {t}");
        assert!(last - t < 0.05, "a jump at {change}: {last} -> {t}");
        last = t;
    }
    // Before the min iterations nothing stops; a ramp of 1 is the paper's hard stop.
    let held = FilterParams {
        min_iterations: 20,
        ..p
    };
    assert_eq!(held.stop_weight(18, 0.0), 0.0);
    assert_eq!(held.stop_weight(19, 0.0), 1.0);
    let hard = FilterParams {
        stop_ramp: 1.0,
        ..p
    };
    assert_eq!(hard.stop_weight(3, 0.99e-5), 1.0);
    assert_eq!(hard.stop_weight(3, 1.01e-5), 0.0);
}

/// The noisy cube's filter at its estimated α and r with the ε stop's ramp `stop_ramp`: the
/// problem, the parameters, and the run's output and report.
fn cube_run_with_ramp(
    stop_ramp: f64,
) -> (
    Problem,
    tvdenoise::filter::FilterParams,
    Vec<[f64; 3]>,
    tvdenoise::filter::FilterReport,
) {
    use tvdenoise::filter::{FilterParams, NormalFilter};
    let (_, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    let params = FilterParams {
        alpha: problem.estimate.alpha,
        r: problem.estimate.r,
        stop_ramp,
        ..FilterParams::default()
    };
    let (out, report) = NormalFilter::new(&problem.topology, &problem.geometry, params)
        .unwrap()
        .run(&problem.normals_in, |_| {})
        .unwrap();
    (problem, params, out, report)
}

/// Runs Algorithm 1 step by step and returns every iteration's change and normals, up to the
/// first change under `until` (or the cap).
fn iterates(
    problem: &Problem,
    params: tvdenoise::filter::FilterParams,
    until: f64,
) -> Vec<(f64, Vec<[f64; 3]>)> {
    let mut f =
        tvdenoise::filter::NormalFilter::new(&problem.topology, &problem.geometry, params).unwrap();
    let mut state = f.initial_state(&problem.normals_in);
    let mut out = Vec::new();
    for k in 0..params.max_iterations {
        let (change, _) = f.step(&problem.normals_in, &mut state, k).unwrap();
        out.push((change, state.normals.clone()));
        if change < until {
            break;
        }
    }
    out
}

#[test]
fn the_soft_stop_gives_the_iterates_mean_over_their_stop_weights() {
    use tvdenoise::filter::normalize;
    let (problem, params, out, report) = cube_run_with_ramp(2.0);
    // The same by hand: Σ_k t_k Π_{j<k} (1 − t_j) N^k, the mass left on the last.
    let its = iterates(&problem, params, params.eps / params.stop_ramp);
    assert_eq!(its.len(), report.iterations);
    assert!(report.converged);
    let mut sum = vec![[0.0; 3]; out.len()];
    let mut left = 1.0;
    let mut blended = 0;
    for (k, (change, n)) in its.iter().enumerate() {
        let t = params.stop_weight(k, *change);
        let w = if k + 1 == its.len() { left } else { left * t };
        if w > 0.0 && k + 1 < its.len() {
            blended += 1;
        }
        for (s, x) in sum.iter_mut().zip(n) {
            for c in 0..3 {
                s[c] += w * x[c];
            }
        }
        left -= w;
    }
    normalize(&mut sum);
    // The run passed through the ramp: earlier iterates are part of the output.
    assert!(blended >= 1, "no iterate in the ramp");
    assert!(report.blended_share > 0.0 && report.blended_share < 1.0);
    let d = out
        .iter()
        .zip(&sum)
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0, f64::max);
    assert!(d < 1e-12, "{d}");
    // The last iterate alone differs: the blend is not a no-op.
    assert!(mean_angle(&out, &its[its.len() - 1].1) > 0.0);
}

#[test]
fn with_a_ramp_of_one_the_output_is_the_first_iterate_under_eps() {
    let (problem, params, out, report) = cube_run_with_ramp(1.0);
    let its = iterates(&problem, params, params.eps);
    assert_eq!(report.iterations, its.len());
    assert_eq!(report.blended_share, 0.0);
    assert!(its[its.len() - 1].0 < params.eps);
    assert!(its[..its.len() - 1].iter().all(|(c, _)| *c >= params.eps));
    assert_eq!(out, its[its.len() - 1].1);
}

#[test]
fn the_settled_iterate_is_taken_only_where_the_run_drifted_past_it() {
    use tvdenoise::filter::Settled;
    let mut s = Settled::default();
    assert_eq!(s.fallback(0, 1.0, 100.0), None, "no iteration seen");
    let changes = [1.0, 1e-3, 2e-5, 5e-5, 1e-4, 4e-3];
    let least: Vec<bool> = changes
        .iter()
        .enumerate()
        .map(|(k, &c)| s.observe(k, c))
        .collect();
    assert_eq!(least, [true, true, true, false, false, false]);
    assert_eq!(s.least(), 2e-5);
    // The last change (4e-3) is 200x the least (at iteration 2, 0-based).
    assert_eq!(s.fallback(6, 4e-3, 100.0), Some(2));
    assert_eq!(s.fallback(6, 4e-3, 250.0), None);
    assert_eq!(s.fallback(6, 4e-3, f64::INFINITY), None);
    // Where the last iteration is the least, the last is the settled one.
    let mut t = Settled::default();
    t.observe(0, 1e-2);
    t.observe(1, 1e-9);
    assert_eq!(t.fallback(2, 1e-9, 1.0), None);
}

#[test]
fn a_run_that_drifts_away_at_the_cap_outputs_its_most_settled_iterate() {
    use tvdenoise::filter::{FilterParams, NormalFilter};
    let (clean, noisy) = tvdenoise::testdata::drifting_torus();
    assert_eq!(clean.n_vertices(), 360);
    let problem = Problem::new(&noisy, "torus").unwrap();
    let params = FilterParams {
        alpha: 10.0,
        r: 0.05,
        ..FilterParams::default()
    };
    let run = |p: FilterParams| {
        NormalFilter::new(&problem.topology, &problem.geometry, p)
            .unwrap()
            .run(&problem.normals_in, |_| {})
            .unwrap()
    };
    let (out, report) = run(params);
    let (cap, cap_report) = run(FilterParams {
        drift_factor: f64::INFINITY,
        ..params
    });
    assert!(!report.converged && !cap_report.converged);
    assert_eq!(
        cap_report.settled_at, None,
        "the paper's stop keeps the cap's"
    );
    let at = report
        .settled_at
        .expect("the run drifted: its settled iterate is taken");
    // The output is that iterate exactly: the normals of the step-by-step run at `at`, whose
    // change is the least of all 70, and the last over the drift factor times it.
    let steps = iterates(&problem, params, 0.0);
    assert_eq!(steps.len(), params.max_iterations);
    let least = steps.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
    assert_eq!(steps[at - 1].0, least);
    assert!(steps.last().unwrap().0 > params.drift_factor * least);
    assert_eq!(out, steps[at - 1].1);
    assert_eq!(cap, steps.last().unwrap().1);
    // And it is the better one against the clean normals, by far.
    let nc = normals(&clean);
    let (settled, last) = (mean_angle(&out, &nc), mean_angle(&cap, &nc));
    eprintln!("torus: iteration {at} {settled:.3}°, the cap {last:.3}°");
    assert!(settled < 0.5 * last, "{settled:.3}° against {last:.3}°");
}

/// Fidelity weights (`NormalFilter::with_fidelity_weights`, not in the paper): all 1 is the
/// paper's filter bit for bit; faces held by a large weight stay nearer their input normals
/// than the paper's filter leaves them, and faces freed by a small one are smoothed further.
#[test]
fn fidelity_weights_hold_and_free_faces_and_all_ones_are_the_papers_filter() {
    use tvdenoise::filter::{FilterParams, NormalFilter};
    let (_, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    let params = FilterParams {
        alpha: problem.estimate.alpha,
        r: problem.estimate.r,
        solver: SolverKind::Cg,
        ..FilterParams::default()
    };
    let (topo, geom, n_in) = (&problem.topology, &problem.geometry, &problem.normals_in);
    let run_with = |weights: Option<&[f64]>| {
        let mut f = NormalFilter::with_fidelity_weights(topo, geom, params, weights).unwrap();
        f.run(n_in, |_| {}).unwrap()
    };
    let (plain, plain_report) = {
        let mut f = NormalFilter::new(topo, geom, params).unwrap();
        f.run(n_in, |_| {}).unwrap()
    };
    let ones = vec![1.0; topo.n_faces];
    let (same, same_report) = run_with(Some(&ones));
    assert_eq!(same, plain);
    assert_eq!(same_report.iterations, plain_report.iterations);
    // Every other face held at 100, the rest freed at 0.1.
    let weights: Vec<f64> = (0..topo.n_faces)
        .map(|i| if i % 2 == 0 { 100.0 } else { 0.1 })
        .collect();
    let (weighted, _) = run_with(Some(&weights));
    let off_input = |n: &[[f64; 3]], held: bool| {
        let pick = |v: &[[f64; 3]]| -> Vec<[f64; 3]> {
            v.iter()
                .enumerate()
                .filter(|(i, _)| (i % 2 == 0) == held)
                .map(|(_, x)| *x)
                .collect()
        };
        mean_angle(&pick(n), &pick(n_in))
    };
    let (held_plain, held_weighted) = (off_input(&plain, true), off_input(&weighted, true));
    let (free_plain, free_weighted) = (off_input(&plain, false), off_input(&weighted, false));
    eprintln!(
        "off the input normals: held {held_plain:.3}° -> {held_weighted:.3}°, free {free_plain:.3}° -> {free_weighted:.3}°"
    );
    assert!(
        held_weighted < 0.5 * held_plain,
        "{held_plain} -> {held_weighted}"
    );
    assert!(
        free_weighted > free_plain,
        "{free_plain} -> {free_weighted}"
    );
}

#[test]
fn fidelity_weights_must_be_one_positive_number_per_face() {
    use tvdenoise::filter::{FilterParams, NormalFilter};
    let (_, noisy) = noisy_cube();
    let problem = Problem::new(&noisy, "cube").unwrap();
    let (topo, geom) = (&problem.topology, &problem.geometry);
    let n = topo.n_faces;
    let params = FilterParams::default();
    for bad in [
        vec![1.0; n - 1],
        vec![0.0; n],
        vec![-1.0; n],
        vec![f64::NAN; n],
        vec![f64::INFINITY; n],
    ] {
        let e = NormalFilter::with_fidelity_weights(topo, geom, params, Some(&bad));
        assert!(e.is_err(), "weights {:?}... accepted", &bad[..2]);
    }
}
