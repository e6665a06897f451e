//! The parameter oracle (`tvdenoise tune`) on a generated noisy cube.

use tvdenoise::generate;
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::tune::{tune, TuneMetric};
use tvdenoise::DenoiseOptions;

/// A generated cube of `n` cells per side and its copy under Gaussian noise along the normals.
fn noisy_cube(n: usize, sigma: f64, seed: u64) -> (tvdenoise::Mesh, tvdenoise::Mesh) {
    let clean = generate::cube(n);
    let noise = NoiseOptions {
        sigma,
        mode: NoiseMode::Normal,
        fraction: 1.0,
        seed,
    };
    let noisy = add_noise(&clean, &noise).unwrap();
    (clean, noisy)
}

#[test]
fn the_oracle_is_never_worse_than_the_default_and_searches_a_grid() {
    let (clean, noisy) = noisy_cube(10, 0.3, 7);
    let base = DenoiseOptions::default();
    let mut lines = Vec::new();
    let res = tune(&noisy, &clean, &base, TuneMetric::Msae, 1, &mut |l| {
        lines.push(l.to_string())
    })
    .unwrap();
    // The default is the first sample; the best is a sample and no sample beats it (E_v2 is
    // NaN, not computed, for the msae metric, so samples are compared by α, r and MSAE).
    let key = |s: &tvdenoise::tune::Sample| (s.alpha, s.r, s.msae_deg);
    assert_eq!(key(&res.samples[0]), key(&res.default));
    assert!(res.samples.iter().any(|s| key(s) == key(&res.best)));
    assert!(res.best.msae_deg <= res.default.msae_deg);
    for s in &res.samples {
        assert!(
            s.msae_deg.is_finite() && s.msae_deg >= res.best.msae_deg,
            "{s:?}"
        );
    }
    // Every sample runs the pipeline the default ran (its ε and passes).
    for s in &res.samples {
        assert!(
            s.eps == res.default.eps && s.passes == res.default.passes,
            "{s:?}"
        );
    }
    // A 3 × 3 coarse grid, then the √2 and ⁴√2 refinements: at least 4 rounds, no repeats.
    assert!(lines.len() >= 3, "{lines:?}");
    assert!(res.samples.len() >= 1 + 8 + 8, "{}", res.samples.len());
    for (i, a) in res.samples.iter().enumerate() {
        for b in &res.samples[i + 1..] {
            assert!(a.alpha != b.alpha || a.r != b.r, "repeated sample {a:?}");
        }
    }
    // Parameters were spread over factors of 2 around the default.
    let spread = res
        .samples
        .iter()
        .map(|s| s.alpha / res.default.alpha)
        .fold(1.0, f64::max);
    assert!(spread > 1.9, "{spread}");
}

#[test]
fn a_bad_radius_is_refused() {
    let clean = generate::cube(4);
    let err = tune(
        &clean,
        &clean,
        &DenoiseOptions::default(),
        TuneMetric::Msae,
        0,
        &mut |_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("radius"), "{err}");
}

/// On a shape of planes the default ends with a planar restart (its own ε and an extra
/// pass); the search runs that same pipeline at every sample.
#[test]
fn the_oracle_of_a_shape_of_planes_runs_the_restarted_pipeline() {
    let (clean, noisy) = noisy_cube(20, 0.2, 42);
    let res = tune(
        &noisy,
        &clean,
        &DenoiseOptions::default(),
        TuneMetric::Msae,
        1,
        &mut |_| {},
    )
    .unwrap();
    let d = DenoiseOptions::default();
    let planar_passes = tvdenoise::denoise::PASSES + tvdenoise::params::PLANAR_EXTRA_PASSES;
    assert_eq!(res.default.passes, planar_passes, "{:?}", res.default);
    assert!(res.default.eps < d.eps, "{:?}", res.default);
    for s in &res.samples {
        assert!(
            s.eps == res.default.eps && s.passes == planar_passes,
            "{s:?}"
        );
    }
    assert!(res.best.msae_deg <= res.default.msae_deg);
}

#[test]
fn the_oracle_runs_the_stop_it_is_given() {
    // Held to iteration 20 with the weights fixed after 20 (`tune --min-iters 20
    // --reweight-iters 20`), the default differs from the ε stop's on this input; the
    // oracle's default sample is that stop's run, and the result says which stop it was.
    let (clean, noisy) = noisy_cube(8, 0.3, 5);
    let held = DenoiseOptions {
        min_iterations: 20,
        reweight_iterations: 20,
        ..Default::default()
    };
    let msae = |opts: &DenoiseOptions| {
        let out = tvdenoise::denoise(&noisy, opts).unwrap();
        tvdenoise::metrics::compare(&out, &clean).unwrap().msae_deg
    };
    let (at_eps, at_held) = (msae(&DenoiseOptions::default()), msae(&held));
    assert!((at_eps - at_held).abs() > 1e-6, "{at_eps} {at_held}");
    let res = tune(&noisy, &clean, &held, TuneMetric::Msae, 1, &mut |_| {}).unwrap();
    assert_eq!((res.min_iterations, res.reweight_iterations), (20, 20));
    assert!(
        (res.default.msae_deg - at_held).abs() < 1e-9,
        "{} {at_held}",
        res.default.msae_deg
    );
    assert!(res.best.msae_deg <= at_held);
}

#[test]
fn a_degenerate_face_is_left_out_of_the_oracle_s_mean_angle() {
    let (mut clean, mut noisy) = noisy_cube(6, 0.2, 3);
    // A face with a repeated vertex has no normal in either mesh.
    clean.faces.push([0, 0, 1]);
    noisy.faces.push([0, 0, 1]);
    let res = tune(
        &noisy,
        &clean,
        &DenoiseOptions::default(),
        TuneMetric::Msae,
        1,
        &mut |_| {},
    )
    .unwrap();
    for s in &res.samples {
        assert!(s.msae_deg.is_finite() && s.msae_deg > 0.0, "{s:?}");
    }
    // The default's figure is the metrics' own mean angle, which leaves such faces out.
    let out = tvdenoise::denoise(&noisy, &DenoiseOptions::default()).unwrap();
    let m = tvdenoise::metrics::compare(&out, &clean).unwrap();
    assert_eq!(m.n_degenerate_faces, 1);
    assert!((res.default.msae_deg - m.msae_deg).abs() < 1e-9 * m.msae_deg);
}
