//! The default rule's shape statistics (normal spread, erosion, height noise) and the rule's
//! classes, on generated meshes whose shape and noise are known.

use tvdenoise::denoise::Problem;
use tvdenoise::generate;
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::params::{self, default_parameters, normal_spread, ShapeClass};
use tvdenoise::Mesh;

fn noisy(mesh: &Mesh, sigma: f64, mode: NoiseMode, seed: u64) -> Mesh {
    add_noise(
        mesh,
        &NoiseOptions {
            sigma,
            mode,
            fraction: 0.1,
            seed,
        },
    )
    .expect("noise")
}

/// `mesh` under impulsive noise of σ = 0.5: `fraction` of the vertices moved.
fn impulsive(mesh: &Mesh, fraction: f64, seed: u64) -> Mesh {
    add_noise(
        mesh,
        &NoiseOptions {
            sigma: 0.5,
            mode: NoiseMode::Impulsive,
            fraction,
            seed,
        },
    )
    .expect("noise")
}

/// `mesh` with 20% of its vertices moved by σ = 0.3 (seed 11), as `generate-set` makes it.
fn moved_fifth(mesh: &Mesh) -> Mesh {
    add_noise(
        mesh,
        &NoiseOptions {
            sigma: 0.3,
            mode: NoiseMode::Impulsive,
            fraction: 0.2,
            seed: 11,
        },
    )
    .expect("noise")
}

/// Mean face-normal angle (degrees) of a run's output against the clean mesh.
fn msae_deg(d: tvdenoise::denoise::Denoised, input: &Mesh, clean: &Mesh) -> f64 {
    let m = d.into_mesh(input);
    let a = tvdenoise::metrics::face_normal_angles(&m, clean).expect("angles");
    a.iter().sum::<f64>() / a.len() as f64
}

/// Mean face-normal angle (degrees) of `mesh` itself (a noisy input) against the clean mesh.
fn msae_deg_of(mesh: &Mesh, clean: &Mesh) -> f64 {
    let a = tvdenoise::metrics::face_normal_angles(mesh, clean).expect("angles");
    a.iter().sum::<f64>() / a.len() as f64
}

/// The output keeps exactly `kept` vertices at their input positions, bit for bit: of those
/// in `moved`, no more than the `put_back` ones ([`params::put_back_unmoved`], which may put
/// back the output's own spikes too), and the others of those not in `moved`; it moves every
/// other vertex in `moved`.
fn assert_kept_bit_for_bit(out: &Mesh, input: &Mesh, moved: &[bool], kept: usize, put_back: usize) {
    let at_input = |v: usize| out.positions[v] == input.positions[v];
    let kept_found = (0..moved.len())
        .filter(|&v| !moved[v] && at_input(v))
        .count();
    let back_found = (0..moved.len())
        .filter(|&v| moved[v] && at_input(v))
        .count();
    assert!(back_found <= put_back, "{back_found} > {put_back}");
    assert_eq!(kept_found + back_found, kept);
}

/// The rule's run on `problem` (the default but for the hold-out check).
fn run_default(problem: &Problem) -> tvdenoise::denoise::Denoised {
    // The rule's run: these tests are of the rule and its restarts. The hold-out check after
    // it, which may take another α and r, is tested in tests/holdout.rs.
    let opts = tvdenoise::denoise::DenoiseOptions {
        holdout: false,
        ..Default::default()
    };
    tvdenoise::denoise::run(problem, &opts, None, &mut |_| {}).expect("run")
}

/// The rule's run as [`run_default`], without reading the kept vertices or the candidates
/// again (`DenoiseOptions::reread_kept` off).
fn run_not_read_again(problem: &Problem) -> tvdenoise::denoise::Denoised {
    let opts = tvdenoise::denoise::DenoiseOptions {
        holdout: false,
        reread_kept: false,
        ..Default::default()
    };
    tvdenoise::denoise::run(problem, &opts, None, &mut |_| {}).expect("run")
}

/// The default run, the hold-out check included.
fn run_checked(problem: &Problem) -> tvdenoise::denoise::Denoised {
    let opts = tvdenoise::denoise::DenoiseOptions::default();
    tvdenoise::denoise::run(problem, &opts, None, &mut |_| {}).expect("run")
}

/// A run on `problem` at the given α and r (both given: no restart).
fn run_at(problem: &Problem, alpha: f64, r: f64) -> tvdenoise::denoise::Denoised {
    let opts = tvdenoise::denoise::DenoiseOptions {
        alpha: Some(alpha),
        r: Some(r),
        ..Default::default()
    };
    tvdenoise::denoise::run(problem, &opts, None, &mut |_| {}).expect("run")
}

fn estimate(mesh: &Mesh) -> tvdenoise::params::Estimate {
    Problem::new(mesh, "test").expect("problem").estimate
}

/// [`normal_spread`] of a mesh's own (unaveraged) face normals.
fn spread_of(m: &Mesh) -> f64 {
    let t = tvdenoise::topology::Topology::new(m.n_vertices(), &m.faces);
    let g = tvdenoise::operators::Geometry::new(&t, &m.positions, &m.faces);
    normal_spread(&g.areas, &g.normals)
}

#[test]
fn normal_spread_counts_planes_not_faces() {
    // A clean cube: six normals, six bins of 864.
    let s = spread_of(&generate::cube(10));
    assert!((s - 6.0 / 864.0).abs() < 1e-9, "cube spread {s}");
    // The same at 4× the faces: the measure does not scale with the resolution.
    assert!((spread_of(&generate::cube(20)) - s).abs() < 1e-9);
    // A sphere fills most bins.
    let s = spread_of(&generate::sphere(24));
    assert!(s > 0.6, "sphere spread {s}");
    // Nothing to count.
    assert_eq!(normal_spread(&[], &[]), 0.0);
}

#[test]
fn a_surface_that_faces_one_way_reads_its_spread_over_its_cap() {
    // Closed: the area vectors sum to zero, noise or not, and the spread is read as it is.
    let sphere = generate::sphere(24);
    let e = estimate(&noisy(&sphere, 0.2, NoiseMode::Normal, 3));
    assert!(e.facing < 1e-9, "sphere facing {}", e.facing);
    // Its upper half: open, facing one way. The normals fill only their hemisphere, so
    // against the whole sphere they look like a few planes; over the hemisphere they do not.
    let half = generate::scan(24, 0.0, 12.0);
    let e = estimate(&noisy(&half, 0.2, NoiseMode::Normal, 3));
    eprintln!(
        "hemisphere: facing {:.3}, spread {:.3}, over its cap {:.3}, flatness {:.2}",
        e.facing,
        e.normal_spread,
        params::cap_spread(e.normal_spread, e.facing),
        e.flatness
    );
    assert!(
        (e.facing - 0.5).abs() < 0.05,
        "hemisphere facing {}",
        e.facing
    );
    assert!(params::flatness(e.normal_spread) > 0.5, "{e:?}");
    assert!(e.flatness < 0.01, "{e:?}");
    // The same half with the faces of one side (x > 0) flipped: they are not oriented alike.
    // Their raw sum still reads as facing one way, but says nothing of the shape, so the mesh
    // is read as a closed surface's.
    let mut flipped = half.clone();
    for f in flipped.faces.iter_mut() {
        if f.iter()
            .map(|&v| half.positions[v as usize][0])
            .sum::<f64>()
            > 0.0
        {
            f.swap(1, 2);
        }
    }
    let t = tvdenoise::topology::Topology::new(flipped.n_vertices(), &flipped.faces);
    let g = tvdenoise::operators::Geometry::new(&t, &flipped.positions, &flipped.faces);
    assert!(t.n_inconsistent_edges > 0);
    assert!(params::facing(&g.areas, &g.normals) > 0.3);
    let e = estimate(&noisy(&flipped, 0.2, NoiseMode::Normal, 3));
    assert_eq!(e.facing, 0.0, "{e:?}");
    // A plane faces one way wholly; its cap is read at CAP_MIN.
    let up = [[0.0, 0.0, 1.0]; 2];
    assert!((params::facing(&[1.0, 2.0], &up) - 1.0).abs() < 1e-12);
    assert_eq!(params::cap_spread(0.2, params::FACING_MIN), 0.2);
    assert!((params::cap_spread(0.2, 0.5) - 0.4).abs() < 1e-12);
    assert!((params::cap_spread(0.02, 1.0) - 0.02 / params::CAP_MIN).abs() < 1e-12);
    assert_eq!(params::cap_spread(0.9, 0.5), 1.0);
}

#[test]
fn noisy_cad_shapes_are_flat_and_smooth_ones_are_not() {
    for (name, mesh) in [
        ("cube", generate::cube(24)),
        ("part", generate::cad_part(16)),
    ] {
        for mode in [
            NoiseMode::Normal,
            NoiseMode::Isotropic,
            NoiseMode::Impulsive,
        ] {
            let e = estimate(&noisy(&mesh, 0.3, mode, 3));
            assert!(
                e.flatness > 0.99,
                "{name} {mode:?}: flatness {}",
                e.flatness
            );
            assert!(
                e.erosion.is_none(),
                "{name}: erosion computed for a flat shape"
            );
            assert!((0.6..=1.0).contains(&e.r), "{name} {mode:?}: r {}", e.r);
        }
    }
    let e = estimate(&noisy(&generate::sphere(24), 0.2, NoiseMode::Normal, 3));
    assert!(e.flatness < 0.01, "sphere flatness {}", e.flatness);
}

#[test]
fn erosion_tells_noise_from_detail() {
    // On a sphere, averaging removes only noise: R(k) levels off and the ratio is ≈ 0.5.
    for (sigma, mode) in [(0.2, NoiseMode::Normal), (0.3, NoiseMode::Isotropic)] {
        let problem =
            Problem::new(&noisy(&generate::sphere(32), sigma, mode, 5), "sphere").expect("problem");
        let e = problem.estimate;
        let g = e.erosion.expect("erosion on a smooth shape");
        assert!(g < 0.58, "sphere {mode:?}: erosion {g}");
        assert!(e.plainness > 0.99);
        // Plain shapes are smoothed hard: the plain α, and r for the surface's curvature.
        let c = e.curvature_jump.expect("curvature with the erosion");
        assert!(
            (e.alpha - params::ALPHA_PLAIN).abs() < 1e-9
                && (e.r / params::plain_r(c) - 1.0).abs() < 1e-9,
            "{e:?}"
        );
    }
    // The same sphere with bumps about six edges wide: averaging keeps eroding them.
    let e = estimate(&noisy(
        &generate::bumpy_sphere(32, 0.04, 9.0),
        0.2,
        NoiseMode::Normal,
        5,
    ));
    let g = e.erosion.expect("erosion on a smooth shape");
    assert!(g > 0.66, "bumpy sphere: erosion {g}");
    assert!(e.plainness < 0.01);
    assert!(e.alpha > 100.0, "detail must be kept: α {}", e.alpha);
}

#[test]
fn a_coarse_or_lightly_noisy_sphere_reads_plain() {
    // A 3.9k-face cube-sphere: its faces shrink towards the cube's corners, so graph averaging
    // tilts even its clean normals, and at σ = 0.1 that tilt reads as detail (measured 1.70).
    let clean = generate::sphere(18);
    let input = noisy(&clean, 0.1, NoiseMode::Normal, 7);
    let problem = Problem::new(&input, "sphere").expect("problem");
    let e = problem.estimate;
    let graph = e.erosion.expect("erosion on a smooth shape");
    assert!(graph > params::EROSION_DETAIL, "graph erosion {graph}");
    // The finite-volume diffusion keeps a sphere's normals: only the noise is removed.
    let g = e
        .geometric_erosion
        .expect("geometric erosion with the erosion");
    assert!(g < params::GEOMETRIC_EROSION_PLAIN, "geometric erosion {g}");
    assert!(e.plainness > 0.99, "{e:?}");
    let default = run_default(&problem);
    // What the graph erosion alone made of it: the rule without the geometric reading.
    let (alpha, r) = default_parameters(
        e.x,
        ShapeClass {
            mean_jump: e.mean_jump,
            impulsive: e.impulsive,
            flatness: e.flatness,
            plainness: params::plainness(graph),
            height_noise: e.height_noise,
            normal_spread: e.normal_spread,
            mean_edge_length: problem.geometry.jump_lengths.iter().sum::<f64>()
                / problem.geometry.jump_lengths.len() as f64,
            curvature_jump: e.curvature_jump.expect("curvature"),
        },
    );
    let detailed = run_at(&problem, alpha, r);
    let err = |d| msae_deg(d, &input, &clean);
    let (plain, detail) = (err(default), err(detailed));
    eprintln!("sphere 3.9k σ = 0.1: read as plain {plain:.3}°, as detailed (α {alpha:.0}, r {r:.3}) {detail:.3}°");
    assert!(plain < 0.6 * detail, "{plain:.3}° vs {detail:.3}°");

    // The plain r is that of the mesh's resolution: a finer sphere is smoothed over more rings.
    let fine = estimate(&noisy(&generate::sphere(54), 0.1, NoiseMode::Normal, 7));
    assert!(fine.plainness > 0.99, "{fine:?}");
    assert!(
        e.r < 0.4 * fine.r,
        "3.9k faces r {}, 35k faces r {}",
        e.r,
        fine.r
    );

    // Detail still reads as detail at low noise: the bumpy sphere under σ = 0.05.
    let e = estimate(&noisy(
        &generate::bumpy_sphere(32, 0.04, 9.0),
        0.05,
        NoiseMode::Normal,
        5,
    ));
    let g = e
        .geometric_erosion
        .expect("geometric erosion on a smooth shape");
    assert!(
        g > params::GEOMETRIC_EROSION_DETAIL,
        "bumpy sphere: geometric erosion {g}"
    );
    assert!(e.plainness < 0.01, "{e:?}");
}

#[test]
fn a_torus_is_smoothed_short_of_facets() {
    // 11.5k faces, tube radius 0.4: plain, but its tube turns 2.4× faster per edge than a
    // sphere's of the same resolution, and TV cuts it into facets above r/α ≈ 0.0095.
    let clean = generate::torus(120, 48, 0.4);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 500);
    let problem = Problem::new(&input, "torus").expect("problem");
    let e = problem.estimate;
    assert!(e.plainness > 0.99, "{e:?}");
    let c = e.curvature_jump.expect("curvature on a smooth shape");
    let sphere = estimate(&noisy(&generate::sphere(27), 0.2, NoiseMode::Normal, 500));
    let c_sphere = sphere.curvature_jump.expect("curvature on a smooth shape");
    assert!(c > 2.0 * c_sphere, "torus {c}, sphere {c_sphere}");
    let default = run_default(&problem);
    // The plain r of that sphere, on the torus, with the paper's stop: its run drifts into
    // facets by the cap. By default it takes its most settled iterate instead, short of them
    // (measured 0.811° against 13.7°), which its own r still beats.
    let sphere_r = |drift_factor: f64| {
        let opts = tvdenoise::denoise::DenoiseOptions {
            alpha: Some(e.alpha),
            r: Some(params::plain_r(c_sphere)),
            drift_factor,
            ..Default::default()
        };
        tvdenoise::denoise::run(&problem, &opts, None, &mut |_| {}).expect("run")
    };
    let err = |d| msae_deg(d, &input, &clean);
    let own = err(default);
    let (other, settled) = (
        err(sphere_r(f64::INFINITY)),
        err(sphere_r(tvdenoise::filter::DRIFT_FACTOR)),
    );
    eprintln!(
        "torus σ = 0.2: its own r {:.3} {own:.3}°, the sphere's r {:.3} {other:.3}° ({settled:.3}° at its settled iterate)",
        e.r,
        params::plain_r(c_sphere)
    );
    assert!(own < 1.2 && own < 0.25 * other, "{own:.3}° vs {other:.3}°");
    assert!(
        own < settled && settled < 0.5 * other,
        "{own:.3}° vs {settled:.3}°"
    );
}

#[test]
fn a_smooth_surface_read_as_detailed_is_restarted_plain_where_the_noise_says_so() {
    // An ellipsoid 2 × 1 × 0.7 (the 8.7k-face sphere scaled): plain, but its curvature varies,
    // so at σ = 0.1 the input's erosion reads detail; the first pass's output does not.
    let mut clean = generate::sphere(27);
    for p in &mut clean.positions {
        *p = [2.0 * p[0], p[1], 0.7 * p[2]];
    }
    let input = noisy(&clean, 0.1, NoiseMode::Normal, 400);
    let problem = Problem::new(&input, "ellipsoid").expect("problem");
    assert!(problem.estimate.plainness < 0.01, "{:?}", problem.estimate);
    let default = run_default(&problem);
    let detail = default
        .report
        .surface_detail
        .expect("read on a smooth shape");
    assert!(detail < params::DETAIL_PLAIN, "surface detail {detail}");
    assert!(
        default.report.plain_restart,
        "{:?}",
        default.report.displacements
    );
    // The input's parameters, given: no restart.
    let given = run_at(&problem, problem.estimate.alpha, problem.estimate.r);
    assert!(!given.report.plain_restart && given.report.surface_detail.is_none());
    let err = |d| msae_deg(d, &input, &clean);
    let (plain, detailed) = (err(default), err(given));
    eprintln!("ellipsoid σ = 0.1: restarted plain {plain:.3}°, as read {detailed:.3}°");
    assert!(plain < 0.6 * detailed, "{plain:.3}° vs {detailed:.3}°");

    // A coarse bumpy sphere (3.9k faces, bumps four edges wide): its first output reads plain
    // too, but the plain output moves the surface further than the noise did (it takes the
    // bumps away), so the restart is not kept.
    let clean = generate::bumpy_sphere(18, 0.03, 12.0);
    let input = noisy(&clean, 0.1, NoiseMode::Normal, 600);
    let problem = Problem::new(&input, "bumpy").expect("problem");
    let default = run_default(&problem);
    let [_, d_plain, target] = default.report.displacements.expect("the restart is tried");
    assert!(
        d_plain > params::PLAIN_DISPLACEMENT_MAX * target,
        "{d_plain} vs {target}"
    );
    assert!(!default.report.plain_restart);
}

#[test]
fn a_surface_read_as_plain_that_loses_its_detail_is_restarted_detailed() {
    // A bumpy sphere of 6.9k faces whose bumps are four to five edges wide: under σ = 0.1 the
    // averaging erodes them like noise and the input reads plain, but the plain output moves
    // the surface further than the noise did (it takes the bumps away).
    let clean = generate::bumpy_sphere(24, 0.03, 12.0);
    let input = noisy(&clean, 0.1, NoiseMode::Normal, 3);
    let problem = Problem::new(&input, "bumpy").expect("problem");
    assert!(problem.estimate.plainness > 0.99, "{:?}", problem.estimate);
    let default = run_default(&problem);
    assert!(
        default.report.detail_restart,
        "{:?}",
        default.report.detail_displacements
    );
    let [_, d_detailed, target] = default.report.detail_displacements.expect("tried");
    let [reading, read_target] = default.report.detail_reading.expect("read");
    assert!(
        reading > params::PLAIN_DISPLACEMENT_MAX * read_target
            && d_detailed <= params::PLAIN_DISPLACEMENT_MAX * target,
        "{reading} {read_target} {d_detailed} {target}"
    );
    // The input's (plain) parameters, given: no restart, and the bumps are gone.
    let given = run_at(&problem, problem.estimate.alpha, problem.estimate.r);
    assert!(!given.report.detail_restart);
    let noisy_err = msae_deg_of(&input, &clean);
    let err = |d| msae_deg(d, &input, &clean);
    let (detailed, plain) = (err(default), err(given));
    eprintln!(
        "bumpy sphere σ = 0.1: input {noisy_err:.3}°, restarted detailed {detailed:.3}°, plain {plain:.3}°"
    );
    assert!(
        plain > noisy_err,
        "{plain:.3}° vs the input's {noisy_err:.3}°"
    );
    assert!(
        detailed < 0.7 * noisy_err,
        "{detailed:.3}° vs {noisy_err:.3}°"
    );

    // A plain sphere under the same noise: its plain output moves the surface no further than
    // the noise did, and stays.
    let input = noisy(&generate::sphere(24), 0.1, NoiseMode::Normal, 3);
    let problem = Problem::new(&input, "sphere").expect("problem");
    assert!(problem.estimate.plainness > 0.99);
    let default = run_default(&problem);
    assert!(!default.report.detail_restart, "{:?}", default.report);
}

#[test]
fn the_detail_displacement_keeps_white_noise_and_drops_a_smooth_wave() {
    // On a generated sphere, an "output" that is the input moved along the normals by white
    // noise reads, at the scale of a few edges, the white-noise share of that noise's median;
    // one moved by a smooth wave of the same size reads little of it.
    let mesh = generate::sphere(16);
    let topo = tvdenoise::topology::Topology::new(mesh.n_vertices(), &mesh.faces);
    let h = tvdenoise::noise::mean_edge_length(&mesh).expect("edges");
    let share = params::white_noise_detail_share(&topo);
    assert!(share > 0.85 && share < 1.0, "{share}");
    let white = noisy(&mesh, 0.2, NoiseMode::Normal, 9);
    // The unit sphere's radius moved by 0.2 (2z) mean edge lengths.
    let wave: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .map(|p| {
            let a = 1.0 + 0.2 * (2.0 * p[2]).sin() * h;
            [p[0] * a, p[1] * a, p[2] * a]
        })
        .collect();
    let read = |out: &[[f64; 3]]| {
        let whole = params::normal_displacement(&topo, &mesh.faces, &mesh.positions, out, h);
        let part = params::detail_displacement(&topo, &mesh.faces, &mesh.positions, out, h);
        (whole, part)
    };
    let (whole, part) = read(&white.positions);
    assert!(
        (part / whole / share - 1.0).abs() < 0.1,
        "white: {part} of {whole}, share {share}"
    );
    let (whole, part) = read(&wave);
    assert!(part < 0.1 * whole, "wave: {part} of {whole}");
}

#[test]
fn a_plain_uv_sphere_whose_output_keeps_the_noises_smooth_part_is_not_restarted_detailed() {
    // A latitude-longitude sphere (1.7k vertices, thin triangles at the poles) under σ = 0.3:
    // its plain output moves the surface 1.19× as far as the noise did, as a whole, since no
    // output can take away the noise's low-frequency part. At the scale of a few edges it
    // moves it as far as the noise's own part there: nothing of the shape was lost, and the
    // detailed α and r, which the restart would run, leave it much noisier.
    let clean = generate::uv_sphere(30);
    let input = noisy(&clean, 0.3, NoiseMode::Normal, 3);
    let problem = Problem::new(&input, "uv sphere").expect("problem");
    let e = problem.estimate;
    assert!(e.plainness > 0.99 && e.flatness < 0.5, "{e:?}");
    let default = run_default(&problem);
    let [reading, target] = default.report.detail_reading.expect("read");
    assert!(
        reading <= params::PLAIN_DISPLACEMENT_MAX * target,
        "{reading} vs {target}"
    );
    assert!(!default.report.detail_restart);
    let detailed = params::default_parameters(
        e.x,
        params::ShapeClass {
            plainness: 0.0,
            ..e.shape()
        },
    );
    let given = run_at(&problem, detailed.0, detailed.1);
    let err = |d| msae_deg(d, &input, &clean);
    let (plain, detailed) = (err(default), err(given));
    let noisy_err = msae_deg_of(&input, &clean);
    eprintln!(
        "uv sphere σ = 0.3: input {noisy_err:.3}°, plain {plain:.3}°, detailed {detailed:.3}°"
    );
    assert!(plain < 0.8 * detailed, "{plain:.3}° vs {detailed:.3}°");
}

#[test]
fn a_mostly_curved_cad_shape_is_smoothed_harder() {
    // A capped cylinder (8.6k faces): piecewise-flat by its normals, but its smooth side is two
    // thirds of it, and the CAD α fitted on fandisk and the part leaves its noise.
    let clean = generate::cylinder(96, 30, 1.0, 2.0);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 702);
    let problem = Problem::new(&input, "cylinder").expect("problem");
    assert!(problem.estimate.flatness > 0.99, "{:?}", problem.estimate);
    let default = run_default(&problem);
    let share = default.report.curved_share.expect("the planar check ran");
    assert!(share > params::CURVED_SHARE_HIGH, "curved share {share}");
    assert!(
        default.report.curved_restart,
        "{:?}",
        default.report.displacements
    );
    assert!(!default.report.planar_restart && !default.report.plain_restart);
    let given = run_at(&problem, problem.estimate.alpha, problem.estimate.r);
    assert!(!given.report.curved_restart);
    let err = |d| msae_deg(d, &input, &clean);
    let (curved, cad) = (err(default), err(given));
    eprintln!("cylinder σ = 0.2: curved restart {curved:.3}°, the CAD parameters {cad:.3}°");
    assert!(curved < 0.75 * cad, "{curved:.3}° vs {cad:.3}°");
}

#[test]
fn the_curved_restarts_r_falls_as_the_side_turns_faster() {
    // Off the crease bands, a clean capped cylinder's edges turn by 2π/n across the side (and
    // not at all along it or on the caps): the mean falls with more vertices around.
    let jump = |mesh: &Mesh| {
        let p = Problem::new(mesh, "cylinder").expect("problem");
        params::mean_jump_off_creases(&p.topology, &p.geometry)
    };
    let (j64, j96, j160) = (
        jump(&generate::cylinder(64, 20, 1.0, 2.0)),
        jump(&generate::cylinder(96, 30, 1.0, 2.0)),
        jump(&generate::cylinder(160, 50, 1.0, 2.0)),
    );
    assert!(j64 > 1.3 * j96 && j96 > 1.3 * j160, "{j64} {j96} {j160}");
    assert!(j64 < std::f64::consts::TAU / 64.0, "{j64}");
    // A shape of planes turns nowhere off its creases.
    assert!(jump(&generate::cube(12)) < 1e-9);
    // r/α falls with the turn, within its clamp; α is the CAD one times the factor.
    let q = |m: f64| params::curved_r_per_alpha(m);
    assert!(
        q(j64) < q(j96) && q(j96) <= q(j160),
        "{} {} {}",
        q(j64),
        q(j96),
        q(j160)
    );
    assert_eq!(q(10.0), params::CURVED_R_PER_ALPHA_MIN);
    assert_eq!(q(0.0), params::CURVED_R_PER_ALPHA_MAX);
    let (a, r) = params::curved_parameters(200.0, 1.0, 1.0, params::CURVED_JUMP_REF);
    assert!((a - 200.0 * params::CURVED_ALPHA_FACTOR).abs() < 1e-9);
    assert!((r - params::CURVED_R_PER_ALPHA * a).abs() < 1e-9);
    // At curvedness 0 nothing changes.
    assert_eq!(
        params::curved_parameters(200.0, 1.0, 0.0, 0.05),
        (200.0, 1.0)
    );
    // Under impulsive noise: the same α, the same r times the factor (the CAD r still bounds
    // it before the factor, where the rule's r is higher).
    for (r0, m) in [(1.0, params::CURVED_JUMP_REF), (0.7, 0.01)] {
        let (a, r) = params::curved_parameters(200.0, r0, 1.0, m);
        let (ai, ri) = params::curved_parameters_impulsive(200.0, r0, 1.0, m);
        assert_eq!(a, ai);
        assert!(
            (ri - params::CURVED_IMPULSIVE_R_FACTOR * r).abs() < 1e-9,
            "{ri} {r}"
        );
    }
}

#[test]
fn a_slender_cylinder_is_smoothed_short_of_facets() {
    // A rod (48 vertices around, 4.6k faces) under σ = 0.3: its side turns by 0.13 per edge,
    // and the r/α that suits a wider cylinder (0.012) cuts it into facets.
    let clean = generate::cylinder(48, 40, 0.5, 3.0);
    let input = noisy(&clean, 0.3, NoiseMode::Normal, 703);
    let problem = Problem::new(&input, "rod").expect("problem");
    let default = run_default(&problem);
    assert!(default.report.curved_restart, "{:?}", default.report);
    let q = default.report.r / default.report.alpha;
    assert!(q < 0.008, "r/α {q}");
    let faceted = run_at(&problem, default.report.alpha, 0.012 * default.report.alpha);
    let err = |d| msae_deg(d, &input, &clean);
    let (rule, fixed) = (err(default), err(faceted));
    eprintln!("rod σ = 0.3: r/α {q:.4} {rule:.3}°, r/α 0.012 {fixed:.3}°");
    assert!(rule < 0.8 * fixed, "{rule:.3}° vs {fixed:.3}°");
}

#[test]
fn a_rods_flat_columns_are_strips_not_planes() {
    // A rod of 64 vertices around (12.8k faces) under σ = 0.3: on the first pass's output two
    // neighbouring columns of its side, 5.6° apart, fall within one plane direction and hold
    // 3% of the area. Counted as planes, they made the rod read 0.40 curved and kept the CAD
    // branch; as strips (a sixth of their edges or more on other faces) it reads curved.
    let clean = generate::cylinder(64, 90, 0.5, 4.0);
    let input = noisy(&clean, 0.3, NoiseMode::Normal, 7);
    let problem = Problem::new(&input, "rod").expect("problem");
    let default = run_default(&problem);
    let share = default.report.curved_share.expect("curved share");
    assert!(share > 0.8, "curved share {share}");
    assert!(default.report.curved_restart, "{:?}", default.report);
    let cad = run_at(&problem, problem.estimate.alpha, problem.estimate.r);
    let err = |d| msae_deg(d, &input, &clean);
    let (rule, fixed) = (err(default), err(cad));
    eprintln!(
        "rod σ = 0.3: curved share {share:.3}, {rule:.3}° against the CAD parameters' {fixed:.3}°"
    );
    assert!(rule < 0.6 * fixed, "{rule:.3}° vs {fixed:.3}°");
}

#[test]
fn a_curved_restart_that_cuts_facets_is_tried_again_lower() {
    // A rod of 56 vertices around (12.2k faces) under σ = 0.3: the rule's r/α for its turn per
    // edge is past the facet cliff here. The faceted output has more creases than the first
    // pass's; the second try at a third of the r keeps the side smooth.
    let clean = generate::cylinder(56, 100, 0.4, 4.0);
    let input = noisy(&clean, 0.3, NoiseMode::Normal, 7);
    let problem = Problem::new(&input, "rod").expect("problem");
    let default = run_default(&problem);
    let report = &default.report;
    assert!(report.curved_retry && report.curved_restart, "{report:?}");
    let [first, kept] = report.crease_edges.expect("crease edges");
    assert!(
        kept <= first,
        "{kept} creases against the first output's {first}"
    );
    let faceted = run_at(
        &problem,
        report.alpha,
        report.r / params::CURVED_RETRY_R_FACTOR,
    );
    let err = |d| msae_deg(d, &input, &clean);
    let (retried, cut) = (err(default), err(faceted));
    eprintln!("rod σ = 0.3: second try {retried:.3}°, the first try's r {cut:.3}°");
    assert!(retried < 0.4 * cut, "{retried:.3}° vs {cut:.3}°");
}

#[test]
fn under_impulsive_noise_the_curved_restart_is_judged_by_its_facets_alone() {
    // The rod of the strip test under impulsive noise (10% of the vertices, σ = 0.5): most
    // vertices did not move, so the median height noise is no measure of how far the smoothing
    // may move the surface, and the discrepancy check turned the restart down.
    let clean = generate::cylinder(64, 90, 0.5, 4.0);
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 23);
    let problem = Problem::new(&input, "rod").expect("problem");
    assert!(problem.estimate.impulsive);
    let default = run_default(&problem);
    assert!(default.report.curved_restart, "{:?}", default.report);
    let cad = run_at(&problem, problem.estimate.alpha, problem.estimate.r);
    let err = |d| msae_deg(d, &input, &clean);
    let (curved, fixed) = (err(default), err(cad));
    eprintln!("rod, impulsive: curved restart {curved:.3}°, the CAD parameters {fixed:.3}°");
    // Measured 0.121° against 0.171° (0.141° against 0.512° before the sparse impulses'
    // normals were filtered again with the kept faces held, which mends most of what the CAD
    // parameters lose).
    assert!(curved < 0.8 * fixed, "{curved:.3}° vs {fixed:.3}°");
}

#[test]
fn a_sphere_cut_flat_is_smoothed_as_a_curved_cad_shape() {
    // A sphere (19k faces) cut by the planes z = ±0.7: two flat caps, a quarter of the area,
    // behind sharp rims. The input's statistics read it as smooth (its normals spread over the
    // sphere), and the smooth branch's heavy smoothing rounds the rims; its first output has
    // planes, so it is restarted with the curved CAD parameters.
    let mut clean = generate::sphere(40);
    for p in &mut clean.positions {
        p[2] = p[2].clamp(-0.7, 0.7);
    }
    let input = noisy(&clean, 0.3, NoiseMode::Normal, 32);
    let problem = Problem::new(&input, "cut sphere").expect("problem");
    assert!(problem.estimate.flatness < 0.5, "{:?}", problem.estimate);
    let default = run_default(&problem);
    let report = &default.report;
    let share = report.curved_share.expect("curved share");
    assert!(
        share < params::SMOOTH_PLANES_SHARE_LOW,
        "curved share {share}"
    );
    assert!(
        report.smooth_with_planes && report.curved_restart,
        "{report:?}"
    );
    let smooth = run_at(&problem, problem.estimate.alpha, problem.estimate.r);
    let err = |d| msae_deg(d, &input, &clean);
    let (cad, round) = (err(default), err(smooth));
    eprintln!(
        "cut sphere σ = 0.3: curved CAD parameters {cad:.3}°, the smooth branch's {round:.3}°"
    );
    assert!(cad < 0.8 * round, "{cad:.3}° vs {round:.3}°");
}

#[test]
fn height_noise_reads_the_normal_displacement_in_every_mode() {
    let cube = generate::cube(24);
    let level = |sigma: f64, mode: NoiseMode| estimate(&noisy(&cube, sigma, mode, 9)).height_noise;
    let (m1, _) = level(0.1, NoiseMode::Normal);
    let (m3, _) = level(0.3, NoiseMode::Normal);
    // Gaussian: the umbrella offset has std ≈ σ √(1 + 1/6); its median 0.674 of that.
    assert!(
        (0.6 * 0.3..0.9 * 0.3).contains(&m3),
        "median at σ = 0.3: {m3}"
    );
    assert!(
        (0.6 * 0.1..0.9 * 0.1).contains(&m1),
        "median at σ = 0.1: {m1}"
    );
    // Near proportional (measured 2.67: the averaged normal it projects on is itself noisy).
    assert!(
        (2.4..3.3).contains(&(m3 / m1)),
        "not proportional: {m1} {m3}"
    );
    // Isotropic noise of the same σ moves vertices along the normal just as much; the normal
    // jumps ν it makes are larger, the height noise is not.
    let (mi, _) = level(0.3, NoiseMode::Isotropic);
    assert!(
        (mi / m3 - 1.0).abs() < 0.15,
        "isotropic {mi} vs normal {m3}"
    );
    let nu = |mode| estimate(&noisy(&cube, 0.3, mode, 9)).mean_jump;
    assert!(nu(NoiseMode::Isotropic) > 1.15 * nu(NoiseMode::Normal));
    // Impulsive noise: most vertices stay, the median is small, the rms is not.
    let (med, rms) = level(0.5, NoiseMode::Impulsive);
    assert!(med < 0.5 * rms, "impulsive median {med} rms {rms}");
    // A clean cube: none on its faces (the median); only the crease vertices are off their
    // neighbours' mean.
    let (m0, r0) = estimate(&cube).height_noise;
    assert!(m0 < 1e-9, "clean median {m0}");
    assert!(r0 > 0.0 && r0 < rms, "clean rms {r0}");
}

#[test]
fn the_rule_blends_its_classes_continuously() {
    let base = ShapeClass {
        mean_jump: 0.4,
        impulsive: false,
        flatness: 0.0,
        plainness: 0.0,
        height_noise: (0.15, 0.22),
        normal_spread: 0.3,
        mean_edge_length: 0.015,
        curvature_jump: 0.03,
    };
    let x = 200.0;
    let organic = default_parameters(x, base);
    let cad = default_parameters(
        x,
        ShapeClass {
            flatness: 1.0,
            ..base
        },
    );
    let half = default_parameters(
        x,
        ShapeClass {
            flatness: 0.5,
            ..base
        },
    );
    // Organic: α = 1.5 x below x = 350, r = 0.05.
    assert!((organic.0 - 300.0).abs() < 1e-9 && (organic.1 - 0.05).abs() < 1e-12);
    // CAD: r from ν, at the floor of its range for this ν; α from the height noise.
    use tvdenoise::params::{CAD_ALPHA_GAUSSIAN, CAD_R_MIN, SPREAD_EXPONENT, SPREAD_REF};
    assert!((cad.1 - CAD_R_MIN).abs() < 1e-12, "{}", cad.1);
    let expect =
        CAD_ALPHA_GAUSSIAN * (0.3f64 / SPREAD_REF).powf(SPREAD_EXPONENT) / (0.015f64.sqrt() * 0.15);
    assert!((cad.0 / expect - 1.0).abs() < 1e-9, "{} vs {expect}", cad.0);
    // Halfway: α halfway in log scale, r halfway.
    assert!((half.0 - (organic.0 * cad.0).sqrt()).abs() < 1e-6 * half.0);
    assert!((half.1 - 0.5 * (organic.1 + cad.1)).abs() < 1e-12);
    // Plainness is ignored on flat shapes (creases are kept) and wins on smooth ones.
    let plain_cad = default_parameters(
        x,
        ShapeClass {
            flatness: 1.0,
            plainness: 1.0,
            ..base
        },
    );
    assert_eq!(plain_cad, cad);
    let plain = default_parameters(
        x,
        ShapeClass {
            plainness: 1.0,
            ..base
        },
    );
    assert!(
        (plain.0 - params::ALPHA_PLAIN).abs() < 1e-9
            && (plain.1 - params::plain_r(0.03)).abs() < 1e-12,
        "{plain:?}"
    );
    // The plain r falls with the curvature as measured, inside its clamp.
    let ratio = params::plain_r(params::PLAIN_CURVATURE_REF)
        / params::plain_r(2.0 * params::PLAIN_CURVATURE_REF);
    assert!(
        (ratio - 2f64.powf(params::PLAIN_CURVATURE_EXPONENT)).abs() < 1e-9,
        "{ratio}"
    );
    assert_eq!(params::plain_r(1e-12), params::ALPHA_PLAIN * 0.2);
    assert_eq!(params::plain_r(10.0), params::ALPHA_PLAIN * 0.002);
    // Degenerate statistics never give a non-finite or non-positive parameter.
    for s in [
        ShapeClass {
            mean_jump: 0.0,
            height_noise: (0.0, 0.0),
            normal_spread: 0.0,
            mean_edge_length: 0.0,
            flatness: 1.0,
            ..base
        },
        ShapeClass {
            impulsive: true,
            flatness: 0.3,
            ..base
        },
    ] {
        for x in [0.0, 1.0, 1e4, f64::INFINITY] {
            let (a, r) = default_parameters(x, s);
            assert!(
                a.is_finite() && a > 0.0 && r.is_finite() && r > 0.0,
                "{s:?} x={x}"
            );
        }
    }
}

/// The rule against the oracle (a local `tune`, factors 1/2 to 2) on generated shapes of each
/// class: the default must be within 15% of the best MSAE found, or 60% under impulsive noise
/// on the CAD part (measured: sphere 1.000, part with isotropic noise 1.005, part with
/// impulsive noise 1.04, 1.12 since the unmoved vertices are kept on CAD shapes, 1.39 since
/// the vertices its planes prove unmoved are kept: that took the default from 0.94° to 0.58°
/// and the oracle, at half the α, from 0.84° to 0.42°; 1.50 since dense impulses are read
/// again, the default 0.45° and the oracle 0.30°; on the 8.9k-face part the default is
/// within 1.01–1.07 of its oracle; the rule of the previous version gave the sphere 3–9× its
/// oracle's error).
#[test]
fn the_default_is_near_the_oracle_on_each_class() {
    use tvdenoise::tune::{tune, TuneMetric};
    let cases = [
        ("sphere", generate::sphere(24), 0.2, NoiseMode::Normal, 1.15),
        (
            "part",
            generate::cad_part(16),
            0.2,
            NoiseMode::Isotropic,
            1.15,
        ),
        (
            "part",
            generate::cad_part(16),
            0.5,
            NoiseMode::Impulsive,
            1.6,
        ),
    ];
    for (name, clean, sigma, mode, bound) in cases {
        let noisy = noisy(&clean, sigma, mode, 5);
        let res = tune(
            &noisy,
            &clean,
            &tvdenoise::DenoiseOptions::default(),
            TuneMetric::Msae,
            1,
            &mut |_| {},
        )
        .expect("tune");
        let ratio = res.default.msae_deg / res.best.msae_deg;
        eprintln!("{name} {mode:?}: default / oracle {ratio:.3}");
        assert!(
            ratio < bound,
            "{name} {mode:?}: default {:.3}° vs oracle {:.3}° ({ratio:.3})",
            res.default.msae_deg,
            res.best.msae_deg
        );
    }
}

/// [`tvdenoise::params::curved_share`] of a mesh's own face normals.
fn curved_of(m: &Mesh) -> f64 {
    let t = tvdenoise::topology::Topology::new(m.n_vertices(), &m.faces);
    let g = tvdenoise::operators::Geometry::new(&t, &m.positions, &m.faces);
    tvdenoise::params::curved_share(&g.areas, &g.normals)
}

#[test]
fn curved_share_finds_the_planes() {
    use tvdenoise::params::{planar_parameters, planarity, PLANAR_ALPHA_FACTOR, R_PLANAR};
    // A cube is all planes, a sphere none; the part's bulge is 16% of its area (and its step
    // a slanted strip too small to count as a plane), a share of which is within 5° of its
    // side's plane.
    assert!(curved_of(&generate::cube(12)) < 1e-9);
    let sphere = curved_of(&generate::sphere(24));
    assert!(sphere > 0.9, "sphere {sphere}");
    let part = curved_of(&generate::cad_part(16));
    assert!((0.1..0.25).contains(&part), "part {part}");
    // A rotated cube is still all planes (the directions are found, not assumed).
    let mut cube = generate::cube(12);
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    for p in &mut cube.positions {
        *p = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
    }
    assert!(curved_of(&cube) < 1e-9);
    // Planarity: 1 for planes, 0 for the part's share, monotone between; the parameters move
    // all the way at 1 and not at all at 0.
    assert_eq!(planarity(0.0), 1.0);
    assert_eq!(planarity(part), 0.0);
    let mut last = 1.0;
    for k in 0..=40 {
        let q = planarity(k as f64 * 0.001);
        assert!(q <= last && (0.0..=1.0).contains(&q));
        last = q;
    }
    let (a, r) = planar_parameters(100.0, 1.0, 0.0);
    assert!((a - 100.0).abs() < 1e-9 && (r - 1.0).abs() < 1e-12);
    let (a, r) = planar_parameters(100.0, 1.0, 1.0);
    assert!((a - PLANAR_ALPHA_FACTOR * 100.0).abs() < 1e-9 && (r - R_PLANAR).abs() < 1e-9);
}

/// The crease bands a first pass leaves on a coarse, noisy cube are what made it look curved;
/// with them left out it reads as planes, while the part's curved patch still counts.
#[test]
fn the_planar_check_leaves_the_crease_bands_out() {
    use tvdenoise::denoise::{run, DenoiseOptions};
    use tvdenoise::params::{curved_share_off_creases, PLANAR_SHARE_CURVED, PLANAR_SHARE_FLAT};
    let first_pass = |m: &Mesh| {
        let problem = Problem::new(m, "m").expect("problem");
        let opts = DenoiseOptions {
            passes: 1,
            ..DenoiseOptions::default()
        };
        let out = run(&problem, &opts, None, &mut |_| {})
            .expect("run")
            .into_mesh(m);
        let t = tvdenoise::topology::Topology::new(out.n_vertices(), &out.faces);
        let g = tvdenoise::operators::Geometry::new(&t, &out.positions, &out.faces);
        (
            tvdenoise::params::curved_share(&g.areas, &g.normals),
            curved_share_off_creases(&t, &g),
        )
    };
    // 2,352 faces (14 squares a side) under σ = 0.3: the bands are a large share of the area.
    let (all, off) = first_pass(&noisy(&generate::cube(14), 0.3, NoiseMode::Normal, 65));
    eprintln!("coarse cube: curved share {all:.4}, off the crease bands {off:.4}");
    assert!(all > PLANAR_SHARE_FLAT, "{all}");
    assert!(off < 0.5 * PLANAR_SHARE_FLAT, "{off}");
    let (all, off) = first_pass(&noisy(&generate::cad_part(20), 0.2, NoiseMode::Normal, 42));
    eprintln!("part: curved share {all:.4}, off the crease bands {off:.4}");
    assert!(off > PLANAR_SHARE_CURVED, "{off}");
    // Clean shapes: a cube has only crease faces and planes, a sphere no creases at all.
    let of = |m: &Mesh| {
        let t = tvdenoise::topology::Topology::new(m.n_vertices(), &m.faces);
        let g = tvdenoise::operators::Geometry::new(&t, &m.positions, &m.faces);
        curved_share_off_creases(&t, &g)
    };
    assert!(of(&generate::cube(12)) < 1e-9);
    assert!(of(&generate::sphere(24)) > 0.9);
}

/// The default run reads the first pass's output: a noisy cube is recognised as planes and
/// denoised again with the planar parameters (and comes out far better than without), the
/// noisy part is not.
#[test]
fn a_cube_gets_the_planar_parameters_and_the_part_does_not() {
    use tvdenoise::denoise::DenoiseOptions;
    let clean = generate::cube(20);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 42);
    let problem = Problem::new(&input, "cube").expect("problem");
    let planar = run_default(&problem);
    assert!(planar.report.planar_restart);
    // The discarded first pass, then the restarted pipeline with its extra pass.
    let planar_passes = tvdenoise::denoise::PASSES + params::PLANAR_EXTRA_PASSES;
    assert_eq!(planar.report.output_passes, planar_passes);
    assert_eq!(planar.report.passes, 1 + planar_passes);
    assert!(planar
        .report
        .curved_share
        .is_some_and(|c| c < params::PLANAR_SHARE_FLAT));
    // Planes only: the restarted passes run to the tighter ε.
    let eps = DenoiseOptions::default().eps;
    assert!((planar.report.eps / (eps * params::PLANAR_EPS_FACTOR) - 1.0).abs() < 1e-12);
    let (a0, r0) = problem.parameters(&DenoiseOptions::default());
    let cad = run_at(&problem, a0, r0);
    assert!(!cad.report.planar_restart && cad.report.curved_share.is_none());
    let err = |d| msae_deg(d, &input, &clean);
    let (e_planar, e_cad) = (err(planar), err(cad));
    eprintln!("cube: planar {e_planar:.3}°, CAD branch {e_cad:.3}°");
    assert!(e_planar < 0.6 * e_cad, "{e_planar:.3}° vs {e_cad:.3}°");

    let part = generate::cad_part(16);
    let input = noisy(&part, 0.2, NoiseMode::Normal, 42);
    let problem = Problem::new(&input, "part").expect("problem");
    let out = run_default(&problem);
    assert!(!out.report.planar_restart, "{:?}", out.report.curved_share);
    assert_eq!(out.report.passes, tvdenoise::denoise::PASSES);
    assert_eq!(out.report.output_passes, tvdenoise::denoise::PASSES);
    assert_eq!(out.report.eps, eps);
}

/// The planar restart's extra refinement pass ([`params::PLANAR_EXTRA_PASSES`]) lowers the
/// error of a shape of planes against the same restart with the default passes only (on a
/// cube under isotropic noise, where the third pass gains most: measured 0.77° → 0.60° on a
/// 4.7k-face cube, README "Parameters").
#[test]
fn the_planar_restart_runs_an_extra_pass_that_helps() {
    use tvdenoise::denoise::{run, DenoiseOptions, PASSES};
    let clean = generate::cube(28);
    let input = noisy(&clean, 0.3, NoiseMode::Isotropic, 21);
    let problem = Problem::new(&input, "cube").expect("problem");
    let planar = run_default(&problem);
    assert!(
        planar.report.planar_restart,
        "{:?}",
        planar.report.curved_share
    );
    assert_eq!(
        planar.report.output_passes,
        PASSES + params::PLANAR_EXTRA_PASSES
    );
    // The same restarted pipeline (α, r and ε as the restart chose them) without the extra pass.
    let plain = DenoiseOptions {
        alpha: Some(planar.report.alpha),
        r: Some(planar.report.r),
        eps: planar.report.eps,
        passes: PASSES,
        ..Default::default()
    };
    let two = run(&problem, &plain, None, &mut |_| {}).expect("run");
    assert_eq!(two.report.output_passes, PASSES);
    let err = |d| msae_deg(d, &input, &clean);
    let (e_extra, e_two) = (err(planar), err(two));
    eprintln!("cube28 iso 0.3: {PASSES} passes {e_two:.3}°, with the extra pass {e_extra:.3}°");
    assert!(e_extra < 0.95 * e_two, "{e_extra:.3}° vs {e_two:.3}°");
}

#[test]
fn the_planar_eps_blends_with_the_planarity() {
    let eps = 1e-5;
    assert_eq!(params::planar_eps(eps, 0.0), eps);
    assert!((params::planar_eps(eps, 1.0) / (eps * params::PLANAR_EPS_FACTOR) - 1.0).abs() < 1e-12);
    let half = params::planar_eps(eps, 0.5);
    assert!(
        half < eps && half > eps * params::PLANAR_EPS_FACTOR,
        "{half}"
    );
    // Out-of-range planarity is clamped, not extrapolated.
    assert_eq!(params::planar_eps(eps, -1.0), eps);
    assert_eq!(params::planar_eps(eps, 2.0), params::planar_eps(eps, 1.0));
}

/// [`params::Estimate::tangential_ratio`] reads the tangential part of the noise: noise along
/// the normals stays below [`params::TANGENTIAL_NOISE_RATIO`], isotropic noise of σ ≥ 0.2
/// mean edge lengths goes above it, and impulsive noise is never taken for it.
#[test]
fn the_tangential_ratio_tells_isotropic_noise_from_noise_along_the_normals() {
    let t = params::TANGENTIAL_NOISE_RATIO;
    for (name, clean) in [
        ("part", generate::cad_part(16)),
        ("sphere", generate::sphere(40)),
    ] {
        for (sigma, mode) in [
            (0.2, NoiseMode::Normal),
            (0.3, NoiseMode::Normal),
            (0.2, NoiseMode::Isotropic),
            (0.3, NoiseMode::Isotropic),
            (0.5, NoiseMode::Impulsive),
        ] {
            let e = estimate(&noisy(&clean, sigma, mode, 5));
            let ratio = e.tangential_ratio();
            eprintln!(
                "{name} {mode:?} σ {sigma}: ratio {ratio:.3}, impulsive {}",
                e.impulsive
            );
            match mode {
                NoiseMode::Normal => assert!(ratio < t && !e.tangential_noise(), "{ratio}"),
                NoiseMode::Isotropic => assert!(ratio > t && e.tangential_noise(), "{ratio}"),
                NoiseMode::Impulsive => assert!(e.impulsive && !e.tangential_noise()),
            }
        }
    }
    // A clean mesh has no noise to read.
    assert!(!estimate(&generate::cad_part(16)).tangential_noise());
}

/// The extra refinement pass for largely tangential noise
/// ([`params::TANGENTIAL_EXTRA_PASSES`]): the default runs it on a part under isotropic noise
/// and it lowers the error against the same α and r with the default passes only (measured
/// 2.822° → 2.804°); noise
/// along the normals does not get it.
#[test]
fn isotropic_noise_gets_an_extra_pass_that_helps() {
    use tvdenoise::denoise::PASSES;
    let clean = generate::cad_part(20);
    let input = noisy(&clean, 0.3, NoiseMode::Isotropic, 21);
    let problem = Problem::new(&input, "part").expect("problem");
    let out = run_default(&problem);
    assert!(out.report.tangential_noise && !out.report.planar_restart);
    assert_eq!(
        out.report.output_passes,
        PASSES + params::TANGENTIAL_EXTRA_PASSES
    );
    let two = run_at(&problem, out.report.alpha, out.report.r);
    assert!(!two.report.tangential_noise && two.report.output_passes == PASSES);
    let err = |d| msae_deg(d, &input, &clean);
    let (e_extra, e_two) = (err(out), err(two));
    eprintln!("part iso 0.3: {PASSES} passes {e_two:.4}°, with the extra pass {e_extra:.4}°");
    assert!(e_extra < 0.998 * e_two, "{e_extra:.4}° vs {e_two:.4}°");

    let input = noisy(&clean, 0.3, NoiseMode::Normal, 21);
    let problem = Problem::new(&input, "part").expect("problem");
    let out = run_default(&problem);
    assert!(!out.report.tangential_noise && out.report.output_passes == PASSES);
}

#[test]
fn impulsive_noise_on_a_curved_side_is_read_by_the_heights() {
    // A rod of 56 vertices around (12.2k faces), 10% of its vertices moved by σ = 0.5: the
    // side's turn per edge (0.11) lifts the median jump, so mean / median falls under the
    // impulsive threshold of 1.8, but the median vertex did not move and the heights' root
    // mean square is several times their median. Gaussian noise on the same rod is not read so.
    let clean = generate::cylinder(56, 100, 0.4, 4.0);
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 61);
    let problem = Problem::new(&input, "rod").expect("problem");
    let e = problem.estimate;
    let jump_ratio = e.mean_jump / e.median_jump;
    let height_ratio = e.height_noise.1 / e.height_noise.0;
    eprintln!("impulsive rod: jump ratio {jump_ratio:.3}, height ratio {height_ratio:.2}");
    assert!(jump_ratio < 1.8, "the jumps alone would tell: {jump_ratio}");
    assert!(e.impulsive, "{e:?}");
    let default = run_default(&problem);
    let err = msae_deg(default, &input, &clean);
    for (sigma, seed) in [(0.1, 62), (0.3, 63)] {
        let gaussian = estimate(&noisy(&clean, sigma, NoiseMode::Normal, seed));
        assert!(!gaussian.impulsive, "σ = {sigma}: {gaussian:?}");
    }
    // Read as Gaussian it got 1.77° (the CAD branch's α, 4.2× the oracle's error).
    eprintln!("impulsive rod: {err:.3}°");
    assert!(err < 0.8, "{err:.3}°");
}

#[test]
fn impulsive_noise_on_many_vertices_is_read_by_the_heights_tail() {
    // A cube of 3k faces with 30% of its vertices moved by σ = 0.5 (the `noise` command's
    // default fraction): the jump ratio (≈ 1.4) and the heights' root mean square over their
    // median (≈ 2.5) both read Gaussian, but the top fifth of the offsets are the moved
    // vertices, far above the median.
    let clean = generate::cube(16);
    let moved = |sigma, fraction, seed| {
        add_noise(
            &clean,
            &NoiseOptions {
                sigma,
                mode: NoiseMode::Impulsive,
                fraction,
                seed,
            },
        )
        .expect("noise")
    };
    let input = moved(0.5, 0.3, 23);
    let problem = Problem::new(&input, "cube").expect("problem");
    let e = problem.estimate;
    eprintln!(
        "cube, 30% moved: jump ratio {:.3}, height ratio {:.2}, tail {:.2}",
        e.mean_jump / e.median_jump,
        e.height_noise.1 / e.height_noise.0,
        e.height_tail
    );
    assert!(
        e.height_tail > params::IMPULSIVE_TAIL_RATIO && e.impulsive,
        "{e:?}"
    );
    let before = msae_deg_of(&input, &clean);
    let after = msae_deg(run_default(&problem), &input, &clean);
    // Read as Gaussian it got 5.8° from 18.4° (α twice the impulsive reading's).
    eprintln!("cube, 30% moved: {before:.2}° -> {after:.3}°");
    assert!(after < 0.1 * before, "{before:.2}° -> {after:.3}°");
    // Gaussian noise on the same cube, down to σ = 0.05 where its creases make the tail.
    for (sigma, seed) in [(0.05, 24), (0.1, 25), (0.3, 26)] {
        let g = estimate(&noisy(&clean, sigma, NoiseMode::Normal, seed));
        assert!(
            g.height_tail < params::IMPULSIVE_TAIL_RATIO && !g.impulsive,
            "σ = {sigma}: {g:?}"
        );
    }
    // A smooth shape: the test is not made (the bend lifts the median, and the organic
    // impulsive α smooths too hard at 30%).
    let bumpy = add_noise(
        &generate::bumpy_sphere(32, 0.015, 12.0),
        &NoiseOptions {
            sigma: 0.5,
            mode: NoiseMode::Impulsive,
            fraction: 0.3,
            seed: 31,
        },
    )
    .expect("noise");
    let smooth = estimate(&bumpy);
    assert!(
        smooth.flatness < 0.5 && smooth.height_tail > params::IMPULSIVE_TAIL_RATIO,
        "{smooth:?}"
    );
    assert!(!smooth.impulsive, "{smooth:?}");
    // A coarse block (138 vertices): its creases alone fill the tail, so the test is not made.
    let coarse = estimate(&noisy(&generate::block(4), 0.1, NoiseMode::Normal, 11));
    assert!(
        coarse.height_tail > params::IMPULSIVE_TAIL_RATIO && !coarse.impulsive,
        "{coarse:?}"
    );
}

#[test]
fn under_impulsive_noise_a_detailed_surface_keeps_its_unmoved_vertices() {
    let impulsive = |mesh: &Mesh, seed| {
        add_noise(
            mesh,
            &NoiseOptions {
                sigma: 0.5,
                mode: NoiseMode::Impulsive,
                fraction: 0.05,
                seed,
            },
        )
        .expect("noise")
    };
    // A bumpy sphere of 12k faces, 5% of its vertices moved: filtering every vertex rounds
    // the bumps off, and the output was hardly better than the input.
    let clean = generate::bumpy_sphere(32, 0.015, 12.0);
    let input = impulsive(&clean, 31);
    let problem = Problem::new(&input, "bumpy").expect("problem");
    assert!(
        problem.impulse_candidates.is_some(),
        "impulsive noise on an organic shape"
    );
    // It reads spiky too, and the spikes' candidates are the ones kept by.
    let moved = problem.spike_candidates.clone().expect("spiky");
    let default = run_default(&problem);
    let r = &default.report;
    let kept = r.impulse_kept.expect("kept");
    assert!(r.impulse_restart && r.missed_spikes.is_some(), "{r:?}");
    assert!(
        kept > 8 * input.n_vertices() / 10,
        "{kept} of {}",
        input.n_vertices()
    );
    let put_back = default.report.put_back.unwrap_or(0);
    let out = default.into_mesh(&input);
    assert_kept_bit_for_bit(&out, &input, &moved, kept, put_back);
    let a = tvdenoise::metrics::face_normal_angles(&out, &clean).expect("angles");
    let after = a.iter().sum::<f64>() / a.len() as f64;
    let before = msae_deg_of(&input, &clean);
    // Sun et al.'s update as published moves every vertex.
    let plain = tvdenoise::denoise::run(
        &problem,
        &tvdenoise::denoise::DenoiseOptions {
            trust_faces: false,
            ..Default::default()
        },
        None,
        &mut |_| {},
    )
    .expect("run");
    assert!(plain.report.impulse_kept.is_none());
    let every = msae_deg(plain, &input, &clean);
    eprintln!(
        "bumpy sphere, 5% moved: input {before:.3}°, kept {after:.3}°, all moved {every:.3}°"
    );
    assert!(
        after < 0.5 * before && after < every,
        "{before:.3}° -> {after:.3}° ({every:.3}°)"
    );

    // A torus has no detail, so the detail reading would keep nothing; it reads spiky, and
    // the spike reading decides (its candidates read past the bend).
    let clean = generate::torus(40, 16, 0.4);
    let input = impulsive(&clean, 23);
    let problem = Problem::new(&input, "torus").expect("problem");
    assert!(
        problem.impulse_candidates.is_some() && problem.spike_candidates.is_some(),
        "{:?}",
        problem.estimate
    );
    let default = run_default(&problem);
    let r = &default.report;
    assert!(
        r.impulse_detail.is_none() && r.missed_spikes.is_some(),
        "{r:?}"
    );
    let before = msae_deg_of(&input, &clean);
    let after = msae_deg(default, &input, &clean);
    eprintln!("torus, 5% moved: input {before:.3}°, output {after:.3}°");
    assert!(after < 0.8 * before, "{before:.3}° -> {after:.3}°");
}

#[test]
fn smooth_normals_is_the_area_weighted_mean_over_each_faces_neighbours() {
    // The reference: each round, every face's normal becomes the renormalised sum of its own
    // times its area and each neighbour's (across a jump edge, its sign σ_e applied) times the
    // neighbour's area, in the order of the face's jump edges; the fast layout must agree bit
    // for bit. One face wound the other way round gives edges with σ_e = −1.
    let mut mesh = generate::jitter(&generate::cad_part(6), 0.3, 2);
    mesh.faces[17].swap(1, 2);
    let t = tvdenoise::topology::Topology::new(mesh.n_vertices(), &mesh.faces);
    let g = tvdenoise::operators::Geometry::new(&t, &mesh.positions, &mesh.faces);
    assert!(t.jump_edges.iter().any(|e| e.sign < 0.0));
    let mut reference = g.normals.clone();
    for _ in 0..5 {
        reference = (0..t.n_faces)
            .map(|f| {
                let n = &reference;
                let mut acc = [
                    n[f][0] * g.areas[f],
                    n[f][1] * g.areas[f],
                    n[f][2] * g.areas[f],
                ];
                for &j in t.jumps_of_face(f) {
                    let e = &t.jump_edges[j as usize];
                    let other = if e.faces[0] as usize == f {
                        e.faces[1]
                    } else {
                        e.faces[0]
                    } as usize;
                    let w = e.sign * g.areas[other];
                    for c in 0..3 {
                        acc[c] += w * n[other][c];
                    }
                }
                let l = (acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]).sqrt();
                [acc[0] / l, acc[1] / l, acc[2] / l]
            })
            .collect();
    }
    let fast = params::smooth_normals(&t, &g.areas, &g.normals, 5);
    assert_eq!(fast, reference);
    assert_eq!(
        params::smooth_normals(&t, &g.areas, &g.normals, 0),
        g.normals
    );
}

/// An open `n` × `n` grid of squares (two triangles each) over the unit square, mapped by `f`.
fn sheet(n: usize, f: impl Fn(f64, f64) -> [f64; 3]) -> Mesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(f(i as f64 / n as f64, j as f64 / n as f64));
        }
    }
    let mut faces = Vec::new();
    let row = (n + 1) as u32;
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let (a, b, c, d) = (
                j * row + i,
                j * row + i + 1,
                (j + 1) * row + i,
                (j + 1) * row + i + 1,
            );
            if (i + j) % 2 == 1 {
                faces.extend([[a, b, d], [a, d, c]]);
            } else {
                faces.extend([[a, b, c], [b, d, c]]);
            }
        }
    }
    Mesh::new(positions, faces)
}

#[test]
fn a_gently_bent_sheet_is_not_taken_for_planes() {
    // A sheet bent by 30° about one axis (80 × 80 squares, 12.8k faces) under σ = 0.2: its
    // normals sweep one arc, so 5° windows of it hold wide bands that pass for planes and the
    // curved share reads 0; but the bands' normals fill their windows (2.5° RMS about their
    // direction against at most 1.7° on the shapes of planes), and the planar restart, which
    // cut it into facets, is not taken. A flat sheet still is.
    let bend = 30f64.to_radians();
    let radius = 2.0 / bend;
    let clean = sheet(80, |u, v| {
        let a = (u - 0.5) * bend;
        [radius * a.sin(), v, radius * a.cos()]
    });
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 1);
    let problem = Problem::new(&input, "bent sheet").expect("problem");
    let default = run_default(&problem);
    let rms = default.report.plane_rms_deg.expect("plane rms");
    eprintln!(
        "bent sheet: curved share {:?}, plane rms {rms:.3}°",
        default.report.curved_share
    );
    assert!(rms > params::PLANE_RMS_CURVED_DEG, "{rms}");
    assert!(!default.report.planar_restart, "{:?}", default.report);
    // The planar parameters, as the restart would have run them.
    let (a, r) = params::planar_parameters(problem.estimate.alpha, problem.estimate.r, 1.0);
    let planar_opts = tvdenoise::denoise::DenoiseOptions {
        alpha: Some(a),
        r: Some(r),
        passes: 3,
        eps: params::planar_eps(1e-5, 1.0),
        ..Default::default()
    };
    let planar = tvdenoise::denoise::run(&problem, &planar_opts, None, &mut |_| {}).expect("run");
    let err = |d| msae_deg(d, &input, &clean);
    let (rule, faceted) = (err(default), err(planar));
    eprintln!("bent sheet: {rule:.3}° against the planar parameters' {faceted:.3}°");
    assert!(rule < 0.7 * faceted, "{rule:.3}° vs {faceted:.3}°");
    let flat = sheet(80, |u, v| [u, v, 0.0]);
    let input = noisy(&flat, 0.2, NoiseMode::Normal, 1);
    let flat_run = run_default(&Problem::new(&input, "flat sheet").expect("problem"));
    assert!(flat_run.report.planar_restart, "{:?}", flat_run.report);
    assert!(flat_run.report.plane_rms_deg.expect("rms") < params::PLANE_RMS_FLAT_DEG);
}

/// A coarse torus (320 faces, 20 × 8): every face meets a neighbour more than 20° away, the
/// crease bands cover it all and its reading of planes stands on no area. Before the reading
/// needed area, the torus was read as all curved and smoothed again, to 28.5° from an input
/// at 19.9°; now it keeps its first output. A coarse cube (108 faces) still reads as planes.
#[test]
fn a_reading_of_planes_over_no_area_starts_nothing_again() {
    let clean = generate::torus(20, 8, 0.4);
    assert_eq!(clean.faces.len(), 320);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 11);
    let problem = Problem::new(&input, "torus").expect("problem");
    let d = run_default(&problem);
    let r = &d.report;
    let read = r.plane_read_share.expect("read");
    assert!(read < params::PLANE_READ_SHARE_NONE, "read share {read}");
    assert!(
        !r.curved_restart && !r.planar_restart && !r.smooth_with_planes,
        "{r:?}"
    );
    let before = msae_deg_of(&input, &clean);
    let after = msae_deg(d, &input, &clean);
    assert!(after < before, "MSAE {before:.2} -> {after:.2} deg");

    let cube = generate::cube(3);
    let input = noisy(&cube, 0.1, NoiseMode::Normal, 11);
    let d = run_default(&Problem::new(&input, "cube").expect("problem"));
    let read = d.report.plane_read_share.expect("read");
    assert!(
        read >= params::PLANE_READ_SHARE_FULL && d.report.planar_restart,
        "{:?}",
        d.report
    );
}

#[test]
fn the_fitted_height_noise_reads_the_noise_and_not_the_bend() {
    let heights = |m: &Mesh| {
        let e = estimate(m);
        (
            e.umbrella_height_noise.0,
            e.fitted_height_noise.expect("fitted").0,
            e.height_noise.0,
        )
    };
    // A clean sphere of 192 faces: its bend per edge lifts the umbrella offset (≈ h / 4R), a
    // quadric fit to the two-ring takes it out. At 108 faces the two-ring wraps a third of
    // the sphere and the quadric misses it by half the umbrella's reading.
    for (n, share) in [(4, 0.3), (3, 0.65)] {
        let (umbrella, fitted, _) = heights(&generate::sphere(n));
        eprintln!("clean sphere({n}): umbrella {umbrella:.4}, fitted {fitted:.4}");
        assert!(umbrella > 0.1, "sphere({n}): umbrella {umbrella}");
        assert!(
            fitted < share * umbrella,
            "sphere({n}): fitted {fitted} vs umbrella {umbrella}"
        );
    }
    let coarse = generate::sphere(3);
    // Under Gaussian noise of σ = 0.1 mean edges the umbrella reads about three times what
    // the fit does, and the rule reads the fit's.
    let (umbrella, fitted, read) = heights(&noisy(&coarse, 0.1, NoiseMode::Normal, 21));
    assert!(
        fitted < params::BEND_SHARE_FULL * umbrella,
        "{fitted} vs {umbrella}"
    );
    assert_eq!(read, fitted);
    // On a fine noisy surface the two agree (both are scaled to the umbrella offset's
    // deviation under the same noise), and the rule reads the umbrella's as before.
    for (mesh, sigma) in [(generate::cube(24), 0.2), (generate::sphere(32), 0.3)] {
        let (umbrella, fitted, read) = heights(&noisy(&mesh, sigma, NoiseMode::Normal, 22));
        assert!(
            (fitted / umbrella - 1.0).abs() < 0.1,
            "σ = {sigma}: fitted {fitted} vs umbrella {umbrella}"
        );
        assert_eq!(read, umbrella);
    }
}

#[test]
fn the_height_noise_moves_to_the_fit_only_where_the_umbrella_reads_more() {
    let read = params::curvature_free_height_noise;
    assert_eq!(read((0.2, 0.3), None), (0.2, 0.3));
    assert_eq!(read((0.2, 0.3), Some((0.19, 0.25))), (0.2, 0.3));
    assert_eq!(read((0.2, 0.3), Some((0.3, 0.4))), (0.2, 0.3));
    assert_eq!(read((0.2, 0.3), Some((0.1, 0.2))), (0.1, 0.2));
    // Between the two shares, a continuous blend.
    let (m, _) = read((0.2, 0.3), Some((0.15, 0.25)));
    assert!(m > 0.15 && m < 0.2, "{m}");
    let (a, _) = read(
        (0.2, 0.3),
        Some((0.2 * params::BEND_SHARE_NONE - 1e-9, 0.25)),
    );
    assert!((a - 0.2).abs() < 1e-6, "{a}");
    // Of the fit's and the detrended offsets' readings, the lower median is the one moved to.
    let bend_free = params::bend_free_reading;
    assert_eq!(bend_free(None, None), None);
    assert_eq!(bend_free(Some((0.1, 0.2)), None), Some((0.1, 0.2)));
    assert_eq!(bend_free(None, Some((0.1, 0.2))), Some((0.1, 0.2)));
    assert_eq!(
        bend_free(Some((0.1, 0.2)), Some((0.05, 0.3))),
        Some((0.05, 0.3))
    );
    assert_eq!(
        bend_free(Some((0.05, 0.2)), Some((0.1, 0.1))),
        Some((0.05, 0.2))
    );
}

#[test]
fn a_coarse_noisy_torus_reads_its_noise_past_the_bend_and_comes_out_better_than_its_input() {
    // 180 faces, six edges around the tube: each edge turns the surface by 36°, the umbrella
    // offset read the bend as four times the noise and a quadric over the two-ring reads more
    // still, so α smoothed the tube into facets (13.0° from an input at 10.7°). The detrended
    // offsets read the noise, and α follows them.
    let clean = generate::torus(15, 6, 0.4);
    for seed in [11, 12, 13] {
        let input = noisy(&clean, 0.1, NoiseMode::Normal, seed);
        let e = estimate(&input);
        let detrended = e.detrended_height_noise.expect("detrended").0;
        eprintln!(
            "coarse torus seed {seed}: umbrella {:.3}, fitted {:.3}, detrended {detrended:.3}, α reads {:.3}",
            e.umbrella_height_noise.0,
            e.fitted_height_noise.map_or(f64::NAN, |f| f.0),
            e.alpha_height_noise.0
        );
        assert!(detrended < 0.5 * e.umbrella_height_noise.0, "{e:?}");
        assert_eq!(e.alpha_height_noise.0, detrended);
        // The shape's classification keeps the umbrella's reading.
        assert!(e.height_noise.0 > 2.0 * detrended, "{e:?}");
        let before = msae_deg_of(&input, &clean);
        let problem = Problem::new(&input, "coarse torus").expect("problem");
        let after = msae_deg(run_default(&problem), &input, &clean);
        eprintln!("coarse torus seed {seed}: {before:.2}° -> {after:.2}°");
        assert!(
            after < 0.8 * before,
            "seed {seed}: {before:.2}° -> {after:.2}°"
        );
        // With the hold-out check (in folds, on 160 vertices) it stays better than its input.
        let checked = msae_deg(run_checked(&problem), &input, &clean);
        eprintln!("coarse torus seed {seed}: checked {checked:.2}°");
        assert!(
            checked < before,
            "seed {seed}: {before:.2}° -> {checked:.2}°"
        );
    }
    // On a fine noisy surface the detrended reading is the higher, and α reads as before.
    for (mesh, sigma) in [(generate::sphere(24), 0.1), (generate::cube(16), 0.3)] {
        let e = estimate(&noisy(&mesh, sigma, NoiseMode::Normal, 22));
        assert!(
            e.detrended_height_noise.expect("detrended").0 > 0.9 * e.umbrella_height_noise.0,
            "σ = {sigma}: {e:?}"
        );
        assert_eq!(e.alpha_height_noise, e.height_noise);
    }
}

#[test]
fn a_coarse_noisy_sphere_comes_out_better_than_its_input() {
    // 192 faces, Gaussian noise of σ = 0.1 mean edges along the normals: read through the
    // umbrella offset the bend looked like 2.6 times the noise, α came out a third of what
    // the fit's reading gives and the output was worse than its input (12.2° against 11.3°).
    let clean = generate::sphere(4);
    for seed in [11, 12, 13] {
        let input = noisy(&clean, 0.1, NoiseMode::Normal, seed);
        let before = msae_deg_of(&input, &clean);
        let problem = Problem::new(&input, "coarse sphere").expect("problem");
        let after = msae_deg(run_default(&problem), &input, &clean);
        eprintln!("coarse sphere seed {seed}: {before:.2}° -> {after:.2}°");
        assert!(
            after < 0.9 * before,
            "seed {seed}: {before:.2}° -> {after:.2}°"
        );
    }
}

#[test]
fn single_vertices_off_a_bumpy_surface_read_as_plain_are_kept_where_they_were() {
    let noisy = |mesh: &Mesh, sigma, mode, fraction| {
        add_noise(
            mesh,
            &NoiseOptions {
                sigma,
                mode,
                fraction,
                seed: 23,
            },
        )
        .expect("noise")
    };
    // A 6.9k-face bumpy sphere, 5% of its vertices moved: it reads plain, not impulsive, and
    // the plain smoothing took its bumps (6.41° against an input at 3.51° before the spikes
    // were read).
    let clean = generate::bumpy_sphere(24, 0.03, 12.0);
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 0.05);
    let problem = Problem::new(&input, "bumpy").expect("problem");
    let e = problem.estimate;
    assert!(
        e.spiky && e.spike_share > params::IMPULSIVE_SPIKE_SHARE && !e.impulsive,
        "{e:?}"
    );
    assert!(problem.impulse_candidates.is_none());
    let moved = problem.spike_candidates.clone().expect("spiky");
    let default = run_default(&problem);
    let r = &default.report;
    let missed = r.missed_spikes.expect("read");
    let kept = r.impulse_kept.expect("kept");
    assert!(missed < params::MISSED_SPIKE_SHARE, "{missed}");
    // The kept vertices are those taken for unmoved less the few the output put back alone,
    // and they keep their input positions bit for bit; the candidates moved.
    let unmoved = moved.iter().filter(|&&m| !m).count();
    assert!(
        kept <= unmoved && kept > 95 * unmoved / 100,
        "{kept} of {unmoved}"
    );
    let put_back = default.report.put_back.unwrap_or(0);
    let out = default.into_mesh(&input);
    assert_kept_bit_for_bit(&out, &input, &moved, kept, put_back);
    let a = tvdenoise::metrics::face_normal_angles(&out, &clean).expect("angles");
    let after = a.iter().sum::<f64>() / a.len() as f64;
    let before = msae_deg_of(&input, &clean);
    eprintln!("bumpy sphere, 5% moved: input {before:.3}°, kept {after:.3}° (missed {missed:.4})");
    // 1.86° with the moved vertices fitted to the kept ones (2.08° before the fit).
    assert!(after < 0.56 * before, "{before:.3}° -> {after:.3}°");

    // 30% moved: the output puts back many single vertices the candidates missed (1.30% of
    // them, against under 1.05% by chance), and most of the output's change is there: kept
    // as they were, the others would keep the noise. Without reading them again, nothing is
    // kept: the noise is dense, and all passes run again at half of α and r, better than at
    // the α and r it would have kept.
    let input = noisy(&clean, 0.5, NoiseMode::Impulsive, 0.3);
    let problem = Problem::new(&input, "bumpy").expect("problem");
    assert!(problem.estimate.spiky, "{:?}", problem.estimate);
    let left = run_not_read_again(&problem);
    let missed = left.report.missed_spikes.expect("read");
    assert!(
        missed > params::MISSED_SPIKE_SHARE
            && missed < params::MISSED_SPIKE_SHARE_MAX
            && left.report.impulse_kept.is_none(),
        "{:?}",
        left.report
    );
    let r = &left.report;
    assert!(r.dense_impulse_restart, "{r:?}");
    let f = params::DENSE_IMPULSE_FACTOR;
    let (alpha, r_dense) = (r.alpha, r.r);
    let before = msae_deg_of(&input, &clean);
    let restarted = msae_deg(left, &input, &clean);
    let at = tvdenoise::denoise::DenoiseOptions {
        alpha: Some(alpha / f),
        r: Some(r_dense / f),
        reread_kept: false,
        ..Default::default()
    };
    let undense = tvdenoise::denoise::run(&problem, &at, None, &mut |_| {}).expect("run");
    let undense = msae_deg(undense, &input, &clean);
    // By default the kept ones are read again against the filtered normals' planes, those
    // standing off them fitted too, and the unmoved rest kept: better than the restart.
    let default = run_default(&problem);
    let d = &default.report;
    assert!(
        d.reread_moved.is_some_and(|n| n > 0)
            && d.impulse_kept.is_some()
            && !d.dense_impulse_restart,
        "{d:?}"
    );
    let after = msae_deg(default, &input, &clean);
    eprintln!(
        "bumpy sphere, 30% moved: input {before:.3}°, read again {after:.3}°, dense restart {restarted:.3}° (missed {missed:.4}), at twice α and r {undense:.3}°"
    );
    assert!(
        restarted < 0.98 * undense,
        "{restarted:.3}° against {undense:.3}°"
    );
    // Measured 6.96° read again, 9.95° restarted (input 19.21°).
    assert!(after < 0.8 * restarted, "{restarted:.3}° -> {after:.3}°");

    // Gaussian noise, even below the bumps' scale, has no spikes.
    for (sigma, mode) in [(0.05, NoiseMode::Normal), (0.2, NoiseMode::Isotropic)] {
        let p = Problem::new(&noisy(&clean, sigma, mode, 0.3), "bumpy").expect("problem");
        assert!(
            !p.estimate.spiky && p.spike_candidates.is_none(),
            "{sigma} {mode:?}: {:?}",
            p.estimate
        );
    }
}

#[test]
fn a_fine_mesh_whose_bumps_hide_most_spikes_still_reads_spiky_and_keeps_its_unmoved_vertices() {
    // Bumps under three edges wide (frequency 20 on a 6.9k-face sphere) hide most of the
    // moved vertices: 5% moved leave spikes on about 0.5% of the vertices, under the coarse
    // meshes' threshold of 0.8%. Read as Gaussian, the plain smoothing took the bumps (15.9°
    // from an input at 3.4°).
    let clean = generate::bumpy_sphere(24, 0.03, 20.0);
    let input = add_noise(
        &clean,
        &NoiseOptions {
            sigma: 0.5,
            mode: NoiseMode::Impulsive,
            fraction: 0.05,
            seed: 23,
        },
    )
    .expect("noise");
    let problem = Problem::new(&input, "bumpy").expect("problem");
    let e = problem.estimate;
    let n = problem.topology.n_vertices;
    assert!(n >= params::SPIKY_FINE_MIN_VERTICES, "{n}");
    assert!(
        e.spike_share > params::spiky_share(n) && e.spike_share < params::IMPULSIVE_SPIKE_SHARE,
        "{e:?}"
    );
    assert!(e.spiky && problem.spike_candidates.is_some(), "{e:?}");
    let default = run_default(&problem);
    assert!(
        default.report.impulse_kept.is_some(),
        "{:?}",
        default.report
    );
    let before = msae_deg_of(&input, &clean);
    let after = msae_deg(default, &input, &clean);
    eprintln!("fine bumps, 5% moved: input {before:.3}°, output {after:.3}°");
    // 2.84° measured.
    assert!(after < 0.9 * before, "{before:.3}° -> {after:.3}°");
    // On a coarse mesh the same share is a shape's own bends, not noise.
    assert_eq!(params::spiky_share(999), params::IMPULSIVE_SPIKE_SHARE);
}

/// [`params::exactly_unmoved`] on `mesh` as it reads it.
fn exact_on(mesh: &Mesh) -> Vec<bool> {
    let topo = tvdenoise::topology::Topology::new(mesh.n_vertices(), &mesh.faces);
    let geometry = tvdenoise::operators::Geometry::new(&topo, &mesh.positions, &mesh.faces);
    params::exactly_unmoved(&topo, &mesh.faces, &mesh.positions, &geometry.normals)
}

#[test]
fn two_coplanar_faces_prove_their_vertices_unmoved_only_in_general_position() {
    let mesh = |positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>| Mesh {
        positions,
        faces,
        ..Default::default()
    };
    // A square cut along its diagonal: both halves on one plane, no three corners on a line.
    let square = |lift: f64| {
        mesh(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, lift],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    };
    assert_eq!(exact_on(&square(0.0)), vec![true; 4]);
    // One corner off the plane by a thousandth of an edge: nothing is proved.
    assert_eq!(exact_on(&square(1e-3)), vec![false; 4]);
    // Two faces through the line a-b-c and a vertex v off it are coplanar wherever v is: they
    // prove nothing, v lifted or not.
    for lift in [0.0, 0.3] {
        let fan = mesh(
            vec![
                [-1.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, lift],
            ],
            vec![[3, 0, 1], [3, 1, 2]],
        );
        assert_eq!(exact_on(&fan), vec![false; 4], "lift {lift}");
    }
}

#[test]
fn a_shape_of_planes_under_impulsive_noise_keeps_the_vertices_its_exact_planes_prove_unmoved() {
    // A 576-face block (a regular grid on each side) and a 144-face capped cylinder, 5% of the
    // vertices moved. Their umbrella offsets cannot tell the moved vertices (zero on the
    // planes, large on every crease), so nothing was kept, and the smoothing moved all of
    // them: the block came out at 0.33° from an input at 3.45°, the cylinder at 2.23° from
    // 1.18°.
    let shapes = [
        ("block", generate::block(6)),
        ("cylinder", generate::cylinder(12, 4, 1.0, 2.0)),
    ];
    for (name, clean) in &shapes {
        let input = impulsive(clean, 0.05, 11);
        let moved: Vec<bool> = (0..clean.n_vertices())
            .map(|v| input.positions[v] != clean.positions[v])
            .collect();
        let n_moved = moved.iter().filter(|&&m| m).count();
        assert!(n_moved > 0, "{name}");
        let exact = exact_on(&input);
        // No moved vertex is taken for unmoved, and most unmoved ones are proved.
        assert!(
            (0..moved.len()).all(|v| !(moved[v] && exact[v])),
            "{name}: a moved vertex read exact"
        );
        let proved = exact.iter().filter(|&&u| u).count();
        assert!(
            proved > 8 * (moved.len() - n_moved) / 10,
            "{name}: {proved} of {}",
            moved.len() - n_moved
        );
        let problem = Problem::new(&input, name).expect("problem");
        let default = run_default(&problem);
        assert_eq!(default.report.exact_kept, Some(proved), "{name}");
        assert!(default.report.exact_alone, "{name}");
        // Nothing else read the moved vertices: the proved ones are all that is kept.
        let kept = default.report.impulse_kept.expect("kept");
        assert_eq!(kept, proved, "{name}");
        let before = msae_deg_of(&input, clean);
        assert_eq!(default.report.put_back, None, "{name}");
        let out = default.into_mesh(&input);
        assert_kept_bit_for_bit(&out, &input, &moved, kept, 0);
        let after = msae_deg_of(&out, clean);
        eprintln!("{name}, 5% moved: input {before:.3}°, output {after:.3}°");
        assert!(after < 0.5 * before, "{name}: {before:.3}° -> {after:.3}°");
    }
    // Noise that moves every vertex leaves no exact plane, and nothing is kept.
    let gaussian = noisy(&generate::block(6), 0.1, NoiseMode::Normal, 11);
    assert!(exact_on(&gaussian).iter().all(|&u| !u));
    let problem = Problem::new(&gaussian, "block").expect("problem");
    assert_eq!(run_default(&problem).report.exact_kept, None);
    // One plane by chance (two faces put back on theirs: one exact pair) proves nothing on a
    // mesh of 8k vertices; a plane of three faces (two pairs at a vertex) does.
    let clean = generate::block(32);
    let mut gaussian = noisy(&clean, 0.1, NoiseMode::Normal, 11);
    let quad = [gaussian.faces[0], gaussian.faces[1]];
    for v in quad.iter().flatten() {
        gaussian.positions[*v as usize] = clean.positions[*v as usize];
    }
    assert!(exact_on(&gaussian).iter().all(|&u| !u));
    let problem = Problem::new(&gaussian, "block").expect("problem");
    assert_eq!(run_default(&problem).report.exact_kept, None);
    let mut plane = noisy(&clean, 0.1, NoiseMode::Normal, 11);
    let normal = |f: [u32; 3]| {
        let [a, b, c] = f.map(|v| clean.positions[v as usize]);
        let n = tvdenoise::operators::cross(
            tvdenoise::operators::sub(b, a),
            tvdenoise::operators::sub(c, a),
        );
        let l = tvdenoise::operators::norm(n);
        n.map(|x| x / l)
    };
    // The faces around the quad's first on its plane, put back: a small exact plane.
    let patch: Vec<[u32; 3]> = plane
        .faces
        .iter()
        .copied()
        .filter(|f| {
            f.iter().any(|v| quad[0].contains(v))
                && tvdenoise::operators::dot(normal(*f), normal(quad[0])) > 0.999
        })
        .collect();
    assert!(patch.len() >= 3, "{}", patch.len());
    for v in patch.iter().flatten() {
        plane.positions[*v as usize] = clean.positions[*v as usize];
    }
    let proved = exact_on(&plane).iter().filter(|&&u| u).count();
    assert!(proved >= 2, "{proved}");
    let problem = Problem::new(&gaussian, "block").expect("problem");
    assert_eq!(run_default(&problem).report.exact_kept, None);
}

#[test]
fn where_the_spikes_are_read_the_vertices_the_planes_prove_unmoved_are_kept_too() {
    // The 8.9k-face part with 5% of its vertices moved reads spiky, and the spikes' candidates
    // take the vertices next to its creases for moved ones, so they were fitted with the
    // moved ones (0.749° from an input at 3.449°; with the proved ones kept, 0.333°).
    let clean = generate::cad_part(24);
    let input = impulsive(&clean, 0.05, 37);
    let problem = Problem::new(&input, "part").expect("problem");
    let candidates = problem.spike_candidates.clone().expect("spiky");
    let exact = exact_on(&input);
    // Some vertices the planes prove unmoved are among the spikes' candidates.
    let more = (0..exact.len())
        .filter(|&v| exact[v] && candidates[v])
        .count();
    assert!(more > 0);
    let default = run_default(&problem);
    let r = &default.report;
    assert_eq!(r.exact_kept, Some(exact.iter().filter(|&&u| u).count()));
    // Kept with the spikes' reading, not alone.
    assert!(!r.exact_alone && r.missed_spikes.is_some());
    let out = default.into_mesh(&input);
    assert!(
        (0..exact.len()).all(|v| !exact[v] || out.positions[v] == input.positions[v]),
        "a proved vertex moved"
    );
    let before = msae_deg_of(&input, &clean);
    let after = msae_deg_of(&out, &clean);
    eprintln!("part, 5% moved: input {before:.3}°, output {after:.3}° ({more} more kept)");
    assert!(after < 0.15 * before, "{before:.3}° -> {after:.3}°");
}

#[test]
fn the_offsets_kurtosis_is_three_for_gaussian_offsets_and_heavy_for_sparse_impulses() {
    // Box-Muller over a xorshift generator: Gaussian samples with no crate beside.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let gaussian: Vec<Option<f64>> = (0..20_000)
        .map(|_| {
            let (u, v) = (uniform(), uniform());
            Some((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos())
        })
        .collect();
    let k = params::offset_kurtosis(&gaussian);
    assert!((k - 3.0).abs() < 0.15, "{k}");
    // 5% of them ten times larger: the tail a few impulses make.
    let sparse: Vec<Option<f64>> = gaussian
        .iter()
        .enumerate()
        .map(|(i, g)| g.map(|g| if i % 20 == 0 { 10.0 * g } else { g }))
        .collect();
    assert!(params::offset_kurtosis(&sparse) > 3.0 * params::SPIKY_KURTOSIS);
    // Two values alike: 1; none varying, or none at all: 0. Missing offsets are left out.
    assert!((params::offset_kurtosis(&[Some(1.0), Some(-1.0), None]) - 1.0).abs() < 1e-12);
    assert_eq!(params::offset_kurtosis(&[Some(2.0); 4]), 0.0);
    assert_eq!(params::offset_kurtosis(&[None, None]), 0.0);
}

#[test]
fn sparse_impulses_hidden_in_a_scans_detail_read_spiky_by_the_kurtosis_and_come_out_better_than_the_input(
) {
    // `generate-set`'s 457-vertex scan (`generate scan --n 12`: bumps 0.03 high, frequency 12)
    // with 5% of its vertices moved by σ = 0.5, seed 11. Its detail at the edges' scale hides
    // the impulses from the spike share and the height readings; read as Gaussian noise it came
    // out at 11.24° from an input at 3.40°.
    let clean = generate::scan(12, 0.03, 12.0);
    let input = impulsive(&clean, 0.05, 11);
    let problem = Problem::new(&input, "scan").expect("prepare");
    let e = problem.estimate;
    assert!(!e.impulsive, "{e:?}");
    assert!(
        e.spike_share <= params::spiky_share(input.n_vertices()),
        "{e:?}"
    );
    assert!(e.offset_kurtosis > params::SPIKY_KURTOSIS, "{e:?}");
    assert!(e.spiky && e.spiky_by_kurtosis, "{e:?}");
    // The same scan under Gaussian noise reads near 3, and not spiky.
    let gaussian =
        Problem::new(&noisy(&clean, 0.1, NoiseMode::Normal, 11), "scan").expect("prepare");
    assert!(
        gaussian.estimate.offset_kurtosis < params::SPIKY_KURTOSIS,
        "{:?}",
        gaussian.estimate
    );
    assert!(!gaussian.estimate.spiky);
    let out =
        tvdenoise::denoise::run(&problem, &Default::default(), None, &mut |_| {}).expect("denoise");
    assert!(out.report.impulse_kept.is_some(), "{:?}", out.report);
    let (before, after) = (msae_deg_of(&input, &clean), msae_deg(out, &input, &clean));
    eprintln!("scan with 5% moved: input {before:.2}°, output {after:.2}°");
    assert!(
        after < 0.8 * before,
        "{after:.2}° against the input's {before:.2}°"
    );
}

#[test]
fn a_curved_restart_that_moves_the_surface_too_far_searches_its_r_down() {
    // `generate-set`'s 28-vertex scan (`generate scan --n 3`) under σ = 0.2 along the normals,
    // seed 11. A mesh this coarse reads piecewise-flat and mostly curved; the curved restart's
    // first try moved the surface 1.5× as far as the noise did and was dropped, which left the
    // first output (13.81°). The search lowers r to where the smoothing moves it no further
    // than the noise did.
    let clean = generate::scan(3, 0.03, 12.0);
    let input = noisy(&clean, 0.2, NoiseMode::Normal, 11);
    let problem = Problem::new(&input, "scan").expect("problem");
    let opts = tvdenoise::DenoiseOptions {
        holdout: false,
        ..Default::default()
    };
    let default = tvdenoise::denoise::run(&problem, &opts, None, &mut |_| {}).expect("denoise");
    let report = default.report.clone();
    let tries = &report.curved_search;
    assert!(tries.len() >= 2, "{report:?}");
    let (first, last) = (tries[0], tries[tries.len() - 1]);
    assert!(
        first.displacement_ratio > params::PLAIN_DISPLACEMENT_MAX && !first.kept,
        "{tries:?}"
    );
    // Each run lowers r below the first try's, and the one kept is within the bound.
    assert!(tries[1..].iter().all(|t| t.r < first.r), "{tries:?}");
    assert!(last.kept && report.curved_restart, "{tries:?}");
    assert!(
        last.displacement_ratio <= params::PLAIN_DISPLACEMENT_MAX,
        "{tries:?}"
    );
    assert!(
        (report.r - last.r).abs() < 1e-12,
        "{} vs {}",
        report.r,
        last.r
    );
    // Against the first output, which the dropped restart left.
    let first_output = run_at(&problem, problem.estimate.alpha, problem.estimate.r);
    let err = |d| msae_deg(d, &input, &clean);
    let (searched, kept_first) = (err(default), err(first_output));
    let before = msae_deg_of(&input, &clean);
    eprintln!(
        "scan σ = 0.2: input {before:.2}°, first output {kept_first:.2}°, searched {searched:.2}°"
    );
    assert!(
        searched < 0.9 * kept_first,
        "{searched:.2}° vs {kept_first:.2}°"
    );
    assert!(
        searched < before,
        "{searched:.2}° vs the input's {before:.2}°"
    );
}

#[test]
fn a_rereading_takes_for_moved_the_kept_vertices_far_off_the_planes_and_over_the_floor() {
    // Nine kept vertices misfit by 1 and one by 10; one more kept by 4; the median of the
    // kept is 1, so the threshold is 3 (or the floor where higher).
    let mut misfit = vec![1.0; 9];
    misfit.extend([10.0, 4.0, 50.0]);
    let base = {
        let mut u = vec![true; 11];
        u.push(false); // already taken for moved: not counted, not read
        u
    };
    let mut unmoved = base.clone();
    assert_eq!(params::reread_moved(&misfit, &mut unmoved, None, 0.0), 2);
    assert!(!unmoved[9] && !unmoved[10] && unmoved[..9].iter().all(|&u| u));
    // A floor over 4 leaves the vertex at 4 kept.
    let mut unmoved = base.clone();
    assert_eq!(params::reread_moved(&misfit, &mut unmoved, None, 5.0), 1);
    assert!(unmoved[10] && !unmoved[9]);
    // A vertex the input proves unmoved stays kept whatever its misfit.
    let mut proven = vec![false; 12];
    proven[9] = true;
    let mut unmoved = base.clone();
    assert_eq!(
        params::reread_moved(&misfit, &mut unmoved, Some(&proven), 0.0),
        1
    );
    assert!(unmoved[9] && !unmoved[10]);
    // Nothing kept: nothing read.
    let mut none = vec![false; 12];
    assert_eq!(params::reread_moved(&misfit, &mut none, None, 0.0), 0);
}

#[test]
fn a_candidate_is_put_back_where_it_fits_the_planes_as_its_kept_neighbours_do() {
    // A hexagonal fan: the centre 0 is a candidate, its ring 1..=6 is kept with fitted
    // misfits 1, 1, 1, 2, 2, 2 (median 2, so the bound is `PUT_BACK_FACTOR` × 2).
    let faces: Vec<[u32; 3]> = (0..6).map(|k| [0, 1 + k, 1 + (k + 1) % 6]).collect();
    let topo = tvdenoise::topology::Topology::new(7, &faces);
    let fitted = [0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
    let base: Vec<bool> = (0..7).map(|v| v != 0).collect();
    let put_back = |at_input: f64, unmoved: &mut Vec<bool>| {
        let mut input = [0.5; 7];
        input[0] = at_input;
        params::put_back_unmoved(&topo, &faces, &fitted, &input, unmoved)
    };
    let bound = params::PUT_BACK_FACTOR * 2.0;
    let mut unmoved = base.clone();
    assert_eq!(put_back(0.99 * bound, &mut unmoved), 1);
    assert!(unmoved.iter().all(|&u| u));
    let mut unmoved = base.clone();
    assert_eq!(put_back(1.01 * bound, &mut unmoved), 0);
    assert_eq!(unmoved, base);
    // A misfit not read stays a candidate.
    let mut unmoved = base.clone();
    assert_eq!(put_back(f64::NAN, &mut unmoved), 0);
    // Neighbours that are candidates too are no measure: nothing is put back, whatever fits.
    let mut none = vec![false; 7];
    assert_eq!(put_back(0.0, &mut none), 0);
    assert!(none.iter().all(|&u| !u));
}

#[test]
fn where_few_were_missed_the_candidates_that_fit_the_planes_are_put_back_and_the_output_is_better()
{
    // A lens of 1k vertices (`generate lens --n 12`) with 5% of them moved by σ = 0.5 (seed
    // 11, as `generate-set` makes it): its two sharp rims read as spikes to the candidates,
    // and the output puts back few of the vertices taken for unmoved alone.
    let clean = generate::lens(1.0 / 12.0);
    assert!(clean.n_vertices() >= params::PUT_BACK_MIN_VERTICES);
    let input = impulsive(&clean, 0.05, 11);
    let problem = Problem::new(&input, "lens").expect("problem");
    assert!(problem.estimate.spiky, "{:?}", problem.estimate);
    let put = run_default(&problem);
    let r = &put.report;
    assert!(
        r.missed_spikes.expect("read") < params::PUT_BACK_SHARE,
        "{r:?}"
    );
    let back = r.put_back.expect("put back");
    let kept = r.impulse_kept.expect("kept");
    assert!(back > 0, "{r:?}");
    let once = run_not_read_again(&problem);
    assert!(once.report.put_back.is_none(), "{:?}", once.report);
    // Those put back were fitted before: the keep holds more by them.
    assert_eq!(once.report.impulse_kept, Some(kept - back));
    let (after, before) = (
        msae_deg(put, &input, &clean),
        msae_deg(once, &input, &clean),
    );
    eprintln!("lens, 5% moved: fitted {before:.3}°, {back} put back {after:.3}°");
    assert!(after < 0.8 * before, "{before:.3}° -> {after:.3}°");
}

#[test]
fn the_faces_of_three_kept_vertices_are_held_and_the_others_freed() {
    let faces = [[0, 1, 2], [1, 2, 3], [2, 3, 4], [0, 2, 4]];
    let unmoved = [true, true, true, false, true];
    assert_eq!(
        params::held_face_weights(&faces, &unmoved),
        vec![
            params::HELD_FACE_WEIGHT,
            params::FREE_FACE_WEIGHT,
            params::FREE_FACE_WEIGHT,
            params::HELD_FACE_WEIGHT
        ]
    );
    const { assert!(params::HELD_FACE_WEIGHT > 1.0 && params::FREE_FACE_WEIGHT < 1.0) };
}

/// The rule's run with the impulses' second filtering and without it
/// (`DenoiseOptions::hold_kept_faces`): the first held some faces and the second none, and
/// both kept, read again and put back the same vertices, at their input positions, so only
/// the field the moved ones fit changed.
fn with_and_without_held_faces(
    problem: &Problem,
) -> (tvdenoise::denoise::Denoised, tvdenoise::denoise::Denoised) {
    let held = run_default(problem);
    let r = &held.report;
    let n_held = r.held_faces.expect("filtered again");
    assert!(n_held > 0 && n_held < r.n_faces, "{r:?}");
    let opts = tvdenoise::denoise::DenoiseOptions {
        holdout: false,
        hold_kept_faces: false,
        ..Default::default()
    };
    let first = tvdenoise::denoise::run(problem, &opts, None, &mut |_| {}).expect("run");
    assert!(first.report.held_faces.is_none(), "{:?}", first.report);
    assert_eq!(first.report.impulse_kept, r.impulse_kept);
    assert_eq!(first.report.reread_moved, r.reread_moved);
    assert_eq!(first.report.put_back, r.put_back);
    (held, first)
}

#[test]
fn where_the_kept_vertices_are_read_again_the_normals_filtered_with_their_faces_held_fit_better() {
    // A lens of 1k vertices (`generate lens --n 12`) with 20% of them moved by σ = 0.3 (seed
    // 11, as `generate-set` makes it): it reads dense, the kept vertices are read again, and
    // the normals are filtered again with the faces of three kept vertices held.
    let clean = generate::lens(1.0 / 12.0);
    let input = moved_fifth(&clean);
    let problem = Problem::new(&input, "lens").expect("problem");
    let (held, first) = with_and_without_held_faces(&problem);
    assert!(held.report.reread_moved.is_some(), "{:?}", held.report);
    let (after, before) = (
        msae_deg(held, &input, &clean),
        msae_deg(first, &input, &clean),
    );
    eprintln!("lens, 20% moved: first filtering {before:.3}°, kept faces held {after:.3}°");
    // Measured 1.331° against 0.880° (`eval` on the generated set).
    assert!(after < 0.8 * before, "{before:.3}° -> {after:.3}°");
}

#[test]
fn where_the_candidates_are_put_back_the_normals_filtered_again_with_the_kept_faces_held_fit_better(
) {
    // A lens of 1k vertices (`generate lens --n 12`) with 10% of them moved by σ = 0.5 (seed
    // 37): it reads sparse, the candidates that fit the filtered planes are put back, and the
    // normals are filtered again from the output's with the faces of three kept vertices held.
    let clean = generate::lens(1.0 / 12.0);
    let input = impulsive(&clean, 0.1, 37);
    let problem = Problem::new(&input, "lens").expect("problem");
    let (held, first) = with_and_without_held_faces(&problem);
    let r = &held.report;
    assert!(r.put_back.is_some() && r.reread_moved.is_none(), "{r:?}");
    let (after, before) = (
        msae_deg(held, &input, &clean),
        msae_deg(first, &input, &clean),
    );
    eprintln!("lens, 10% moved: first filtering {before:.3}°, kept faces held {after:.3}°");
    // Measured 0.932° against 0.378° (`denoise --no-holdout`).
    assert!(after < 0.6 * before, "{before:.3}° -> {after:.3}°");
}

#[test]
fn where_more_were_moved_than_taken_the_kept_vertices_are_read_again_and_the_output_is_better() {
    // A cone of 1.1k vertices (`generate cone --n 12`) with 20% of them moved by σ = 0.3
    // (seed 11, as `generate-set` makes it): it reads spiky, and the output puts back 1.09%
    // of the vertices taken for unmoved alone, over the 1.05% chance gives, while the
    // output's change is mostly elsewhere: the unmoved ones are kept, and read again.
    let clean = generate::cone(1.0 / 12.0);
    let input = moved_fifth(&clean);
    let problem = Problem::new(&input, "cone").expect("problem");
    assert!(problem.estimate.spiky, "{:?}", problem.estimate);
    let reread = run_default(&problem);
    let r = &reread.report;
    let missed = r.missed_spikes.expect("read");
    assert!(missed >= params::MISSED_SPIKE_SHARE, "{r:?}");
    let more = r.reread_moved.expect("read again");
    let kept = r.impulse_kept.expect("kept");
    assert!(more > 0, "{r:?}");
    let once = run_not_read_again(&problem);
    assert!(once.report.reread_moved.is_none(), "{:?}", once.report);
    // The vertices read again were kept once: the second keep holds fewer by them.
    assert_eq!(once.report.impulse_kept, Some(kept + more));
    let (after, before) = (
        msae_deg(reread, &input, &clean),
        msae_deg(once, &input, &clean),
    );
    eprintln!(
        "cone, 20% moved: kept once {before:.3}°, read again ({more} more moved) {after:.3}°"
    );
    // Measured 1.557° kept once, 1.074° read again (input 7.54°).
    assert!(after < 0.8 * before, "{before:.3}° -> {after:.3}°");
}

#[test]
fn neighbouring_offsets_of_noise_disagree_and_of_a_shape_agree() {
    let path = [[0u32, 1], [1, 2], [2, 3]];
    let alternating = [Some(1.0), Some(-1.0), Some(1.0), Some(-1.0)];
    assert!((params::offset_coherence(&path, &alternating) + 1.0).abs() < 1e-12);
    // 1, 2, 3, 4 about their mean 2.5: Σ a·b = 1.25 over Σ (a² + b²) / 2 = 2.75.
    let ramp = [Some(1.0), Some(2.0), Some(3.0), Some(4.0)];
    assert!((params::offset_coherence(&path, &ramp) - 1.25 / 2.75).abs() < 1e-12);
    // An end without an offset leaves its edges out: one edge read is too few.
    assert_eq!(
        params::offset_coherence(&path, &[Some(1.0), Some(2.0), None, None]),
        0.0
    );
    assert_eq!(params::offset_coherence(&path, &[Some(2.0); 4]), 0.0);
    assert_eq!(params::offset_coherence(&[], &[]), 0.0);
    // On a mesh: the clean sphere's offsets follow its triangulation from vertex to vertex;
    // noise along the normals makes neighbours disagree by about −0.24 (valence six).
    let clean = generate::sphere(24);
    let c = estimate(&clean).offset_coherence;
    assert!(c > params::CLEAN_COHERENCE, "clean sphere: {c}");
    for sigma in [0.1, 0.3] {
        let n = estimate(&noisy(&clean, sigma, NoiseMode::Normal, 4)).offset_coherence;
        assert!((-0.3..-0.15).contains(&n), "sphere under σ = {sigma}: {n}");
    }
}

/// A run of the method on `mesh` with `opts` (one problem, no parts).
fn run_on(mesh: &Mesh, opts: &tvdenoise::DenoiseOptions) -> tvdenoise::denoise::Denoised {
    let problem = Problem::new(mesh, "test").expect("problem");
    tvdenoise::denoise::run(&problem, opts, None, &mut |_| {}).expect("run")
}

#[test]
fn an_input_that_reads_clean_is_left_as_it_is() {
    let clean = generate::sphere(24);
    let opts = tvdenoise::DenoiseOptions::default();
    let left = run_on(&clean, &opts);
    assert_eq!(left.positions, clean.positions, "the output is the input");
    assert!(left
        .report
        .reads_clean
        .is_some_and(|c| c > params::CLEAN_COHERENCE));
    assert_eq!(left.report.iterations, 0);
    // Filtered anyway (`--denoise-clean`, or α and r given), the clean sphere moves: what the
    // gate spares it.
    let filtered = run_on(
        &clean,
        &tvdenoise::DenoiseOptions {
            leave_clean: false,
            ..opts.clone()
        },
    );
    assert!(filtered.report.reads_clean.is_none());
    let moved = msae_deg(filtered.clone(), &clean, &clean);
    assert!(moved > 0.01, "filtered, the clean sphere moved {moved} deg");
    let given = run_on(
        &clean,
        &tvdenoise::DenoiseOptions {
            alpha: Some(filtered.report.alpha),
            r: Some(filtered.report.r),
            ..opts.clone()
        },
    );
    assert!(given.report.reads_clean.is_none());
    assert_ne!(given.positions, clean.positions);
    // Under the issue's noise it is filtered.
    let input = noisy(&clean, 0.1, NoiseMode::Normal, 4);
    let out = run_on(&input, &opts);
    assert!(out.report.reads_clean.is_none());
    assert!(msae_deg(out, &input, &clean) < msae_deg_of(&input, &clean));
}

#[test]
fn a_shape_of_planes_reads_clean_only_where_some_vertices_stand_exactly_on_planes() {
    // The lens's rim makes its offsets agree (0.31 clean), and faint noise on its caps hardly
    // changes that (0.31 under σ = 0.005), but it leaves no vertex exactly on a plane: that
    // input is filtered, the clean one left as it is.
    let clean = generate::lens(1.0 / 24.0);
    let opts = tvdenoise::DenoiseOptions::default();
    let e = estimate(&clean);
    assert!(e.flatness >= 0.5 && e.reads_clean(), "{e:?}");
    let left = run_on(&clean, &opts);
    assert_eq!(left.positions, clean.positions);
    let faint = noisy(&clean, 0.005, NoiseMode::Normal, 1);
    let e = estimate(&faint);
    assert!(e.flatness >= 0.5 && e.reads_clean(), "{e:?}");
    let out = run_on(&faint, &opts);
    assert!(out.report.reads_clean.is_none());
    assert_ne!(out.positions, faint.positions);
}

#[test]
fn a_coarse_shape_whose_faces_all_meet_at_creases_has_no_planes_to_flatten() {
    // One cell a side: every face of the cube touches a crease, so none of its area is off
    // the crease bands, and a shape of planes reads clean by its offsets alone there (README
    // "Nearly clean inputs": the 486-vertex ant). Finer, its faces are mostly plane.
    let has = |mesh: &Mesh| {
        tvdenoise::denoise::has_planes_to_flatten(&Problem::new(mesh, "test").expect("problem"))
    };
    assert!(!has(&generate::cube(1)));
    assert!(has(&generate::cube(8)));
    assert!(has(&generate::lens(1.0 / 24.0)));
}

#[test]
fn a_noisy_coarse_torus_that_reads_clean_is_filtered_where_its_output_reads_far_more_alike() {
    // A 12 × 12 torus of tube 0.4 under σ = 0.1: its curvature outweighs the noise in its
    // offsets, which read clean, but the noise tilts its normals by about 15°. The filter's
    // output reads far more alike than the input: it took away noise, and its output stays
    // (README "Nearly clean inputs": 14.8° → 4.8°).
    let clean = generate::torus(12, 12, 0.4);
    let input = noisy(&clean, 0.1, NoiseMode::Normal, 5);
    let e = estimate(&input);
    assert!(e.reads_clean(), "{}", e.offset_coherence);
    let out = run_on(&input, &tvdenoise::DenoiseOptions::default());
    assert!(out.report.reads_clean.is_none());
    let after = out.report.filtered_coherence.expect("read on the output");
    assert!(
        params::agreement_gain(e.offset_coherence, after) >= params::CLEAN_AGREEMENT_GAIN,
        "{} -> {after}",
        e.offset_coherence
    );
    let (before, now) = (msae_deg_of(&input, &clean), msae_deg(out, &input, &clean));
    assert!(now < 0.5 * before, "{before} deg -> {now} deg");
}

#[test]
fn a_shape_with_no_planes_to_flatten_reads_clean_from_the_lower_bound() {
    // A 98-vertex bumpy sphere, bumps a few edges wide: every face meets its neighbours at a
    // crease. With 5% of its vertices moved it reads between the two bounds, and the filter
    // wears its bumps down: 3.0° → 9.9° (README "Nearly clean inputs"). It is left as it is.
    let clean = generate::bumpy_sphere(4, 0.3, 2.0);
    let input = impulsive(&clean, 0.05, 1);
    let problem = Problem::new(&input, "test").expect("problem");
    let c = problem.estimate.offset_coherence;
    assert!(
        c > params::CLEAN_COHERENCE_CREASED && !problem.estimate.reads_clean(),
        "{c}"
    );
    assert!(!tvdenoise::denoise::has_planes_to_flatten(&problem));
    let opts = tvdenoise::DenoiseOptions::default();
    let left = run_on(&input, &opts);
    assert_eq!(left.positions, input.positions, "the output is the input");
    assert_eq!(left.report.reads_clean, Some(c));
    let filtered = run_on(
        &input,
        &tvdenoise::DenoiseOptions {
            leave_clean: false,
            ..opts.clone()
        },
    );
    let (before, after) = (
        msae_deg_of(&input, &clean),
        msae_deg(filtered, &input, &clean),
    );
    assert!(after > before, "filtered: {before} deg -> {after} deg");
    // Under the issue's Gaussian noise the same shape reads under the lower bound: filtered.
    let heavy = noisy(&clean, 0.2, NoiseMode::Normal, 1);
    let out = run_on(&heavy, &opts);
    assert!(out.report.reads_clean.is_none());
    assert!(msae_deg(out, &heavy, &clean) < msae_deg_of(&heavy, &clean));
}
