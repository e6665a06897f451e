//! The α, r ± step check (`tvdenoise stability`) on generated noisy shapes.

use tvdenoise::generate;
use tvdenoise::metrics::face_normal_angles;
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::stability::{stability, STEP};
use tvdenoise::{DenoiseOptions, Error};

fn noisy(clean: &tvdenoise::Mesh, sigma: f64, seed: u64) -> tvdenoise::Mesh {
    let noise = NoiseOptions {
        sigma,
        mode: NoiseMode::Normal,
        fraction: 1.0,
        seed,
    };
    add_noise(clean, &noise).unwrap()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn the_perturbed_runs_are_the_base_times_the_step_and_scored_against_it() {
    let clean = generate::sphere(12);
    let input = noisy(&clean, 0.2, 5);
    let res = stability(
        &input,
        Some(&clean),
        &DenoiseOptions::default(),
        STEP,
        "noisy",
    )
    .unwrap();
    assert!(res.estimated);
    // The base is the default's α and r given explicitly.
    assert_eq!(
        (res.base.alpha, res.base.r),
        (res.default.alpha, res.default.r)
    );
    assert_eq!(res.base.angle_to_base_deg, 0.0);
    assert_eq!(res.base.msae_change, Some(0.0));
    // α − 5%, α + 5%, r − 5%, r + 5%, each the other parameter unchanged.
    let expected = [
        ("alpha", 0.95, res.base.alpha * 0.95, res.base.r),
        ("alpha", 1.05, res.base.alpha * 1.05, res.base.r),
        ("r", 0.95, res.base.alpha, res.base.r * 0.95),
        ("r", 1.05, res.base.alpha, res.base.r * 1.05),
    ];
    assert_eq!(res.perturbed.len(), 4);
    let base_msae = res.base.msae_deg.unwrap();
    for (p, (name, factor, alpha, r)) in res.perturbed.iter().zip(expected) {
        assert_eq!(p.parameter, name);
        assert!((p.factor - factor).abs() < 1e-12, "{p:?}");
        assert!((p.alpha / alpha - 1.0).abs() < 1e-12, "{p:?}");
        assert!((p.r / r - 1.0).abs() < 1e-12, "{p:?}");
        let m = p.msae_deg.unwrap();
        assert!((p.msae_change.unwrap() - (m / base_msae - 1.0)).abs() < 1e-12);
        // A changed parameter moves the output, if only a little.
        assert!(
            p.angle_to_base_deg > 0.0 && p.angle_to_base_deg.is_finite(),
            "{p:?}"
        );
    }
    // The worst run is the one whose MSAE moved most.
    let worst = res.worst().unwrap();
    for p in &res.perturbed {
        assert!(p.msae_change.unwrap().abs() <= worst.msae_change.unwrap().abs());
    }
    assert_eq!(
        res.stable(),
        Some(worst.msae_change.unwrap().abs() < 0.05),
        "{res:?}"
    );
    // The input's MSAE is the noisy mesh's mean angle against the clean one.
    let input_msae = mean(&face_normal_angles(&input, &clean).unwrap());
    assert!((res.input_msae_deg.unwrap() - input_msae).abs() < 1e-9);
    assert_eq!(res.better_than_input(), Some(true), "{res:?}");
}

#[test]
fn given_parameters_are_the_default_and_no_clean_mesh_gives_angles_only() {
    let clean = generate::cube(8);
    let input = noisy(&clean, 0.2, 9);
    let opts = DenoiseOptions {
        alpha: Some(80.0),
        r: Some(0.5),
        ..DenoiseOptions::default()
    };
    let res = stability(&input, None, &opts, 0.1, "noisy").unwrap();
    assert!(!res.estimated);
    assert_eq!((res.default.alpha, res.default.r), (80.0, 0.5));
    assert_eq!(res.step, 0.1);
    assert!((res.perturbed[1].alpha - 88.0).abs() < 1e-9);
    // With the options' α and r the default is the base: the same run.
    assert_eq!(res.default.angle_to_base_deg, 0.0);
    assert!(res.input_msae_deg.is_none() && res.stable().is_none());
    assert!(res.better_than_input().is_none());
    assert!(res.perturbed.iter().all(|p| p.msae_deg.is_none()));
    let worst = res.worst().unwrap();
    assert!(res
        .perturbed
        .iter()
        .all(|p| p.angle_to_base_deg <= worst.angle_to_base_deg));
}

#[test]
fn a_bad_step_or_a_clean_mesh_of_other_faces_is_an_error() {
    let clean = generate::cube(4);
    let input = noisy(&clean, 0.1, 3);
    for step in [0.0, -0.05, 0.5, f64::NAN] {
        match stability(&input, None, &DenoiseOptions::default(), step, "noisy") {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "step"),
            other => panic!("step {step}: {other:?}"),
        }
    }
    let other = generate::cube(5);
    let err = stability(
        &input,
        Some(&other),
        &DenoiseOptions::default(),
        STEP,
        "noisy",
    )
    .unwrap_err();
    assert!(matches!(err, Error::Mismatch { .. }), "{err:?}");
}

#[test]
fn an_input_left_clean_has_nothing_to_perturb() {
    let clean = generate::sphere(24);
    let res = stability(
        &clean,
        Some(&clean),
        &DenoiseOptions::default(),
        STEP,
        "clean",
    )
    .unwrap();
    assert!(res.left_clean && res.perturbed.is_empty());
    assert_eq!(res.default.msae_deg, Some(0.0));
    assert_eq!(res.stable(), Some(true));
    // Filtered anyway, it is perturbed as any other input.
    let opts = DenoiseOptions {
        leave_clean: false,
        ..DenoiseOptions::default()
    };
    let res = stability(&clean, Some(&clean), &opts, STEP, "clean").unwrap();
    assert!(!res.left_clean && res.perturbed.len() == 4);
    assert!(res.default.msae_deg.unwrap() > 0.0);
}
