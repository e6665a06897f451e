//! The `tvdenoise` command end to end: exit codes, messages, nothing clobbered.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tvdenoise"))
}

/// `denoise INPUT -o OUT --force EXTRA…`, which must succeed: its stdout.
fn denoise_stdout(input: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> String {
    let o = bin()
        .arg("denoise")
        .arg(input)
        .arg("-o")
        .arg(out)
        .arg("--force")
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvdenoise-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn denoises_the_default_input_and_reports_json() {
    let out = tmp("part.obj");
    let _ = std::fs::remove_file(&out);
    let o = bin()
        .args(["denoise", "data/part_noisy.obj", "-o"])
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["n_faces"], 8928);
    assert!(v["alpha"].as_f64().unwrap() > 0.0 && v["r"].as_f64().unwrap() > 0.0);
    assert!(v["iterations"].as_u64().unwrap() >= 1);
    let mesh = tvdenoise::mesh::io::read_mesh(&out).unwrap();
    let clean = tvdenoise::mesh::io::read_mesh("data/part_clean.obj".as_ref()).unwrap();
    let noisy = tvdenoise::mesh::io::read_mesh("data/part_noisy.obj".as_ref()).unwrap();
    let after = tvdenoise::metrics::compare(&mesh, &clean).unwrap().msae_deg;
    let before = tvdenoise::metrics::compare(&noisy, &clean)
        .unwrap()
        .msae_deg;
    assert!(after < 2.0 && before > 15.0, "MSAE {before} -> {after}");
    // The estimate says what the surface was taken for and why.
    assert_eq!(v["estimate"]["flatness"], 1.0);
    assert!(v["estimate"]["erosion"].is_null());
    // Two passes; the part's curved patch keeps it off the planar restart.
    assert_eq!(v["passes"], 2);
    assert_eq!(v["planar_restart"], false);
    assert_eq!(v["coarse"], false);
    assert!(v["curved_share"].as_f64().unwrap() > tvdenoise::params::PLANAR_SHARE_CURVED);
    let o = bin()
        .args(["denoise", "data/part_noisy.obj", "--force", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("surface: piecewise-flat (CAD-like)")
            && text.contains("Gaussian noise")
            && text.contains("planes: ")
            && text.contains("normal filter: 2 passes"),
        "{text}"
    );
}

#[test]
fn a_coarse_input_is_flagged_where_its_parameters_were_estimated() {
    use tvdenoise::mesh::io::{write_mesh, WriteOptions};
    use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
    // A torus of n × m vertices under σ along the normals.
    let noisy_torus = |n: usize, m: usize, sigma: f64| {
        let clean = tvdenoise::generate::torus(n, m, 0.4);
        assert!(clean.n_vertices() < tvdenoise::params::COARSE_VERTICES);
        let options = NoiseOptions {
            sigma,
            mode: NoiseMode::Normal,
            fraction: 0.1,
            seed: 5,
        };
        add_noise(&clean, &options).unwrap()
    };
    // σ = 0.3: under σ = 0.2 this torus reads clean (README "Nearly clean inputs").
    let noisy = noisy_torus(8, 8, 0.3);
    let input = tmp("coarse_torus.obj");
    let out = tmp("coarse_torus_out.obj");
    for p in [&input, &out] {
        let _ = std::fs::remove_file(p);
    }
    write_mesh(&input, &noisy, &WriteOptions::default()).unwrap();
    let run = |extra: &[&str], json: bool| {
        let json: &[&str] = if json { &["--json"] } else { &[] };
        denoise_stdout(&input, &out, &[extra, json].concat())
    };
    let text = run(&[], false);
    assert!(
        text.contains("caution: 64 vertices is under 1000"),
        "{text}"
    );
    // 64 vertices are held out by the check: the caution gives the record of its size band.
    assert!(text.contains("11 of the 216 such inputs"), "{text}");
    assert!(!text.contains("cannot test them"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&run(&[], true)).unwrap();
    assert_eq!(v["coarse"], true);
    // Given α and r, nothing was estimated from the few vertices: no caution.
    let given = ["--alpha", "50", "--r", "0.5"];
    assert!(!run(&given, false).contains("caution:"));
    let v: serde_json::Value = serde_json::from_str(&run(&given, true)).unwrap();
    assert_eq!(v["coarse"], false);
    // A torus of 6 × 4 = 24 vertices is under the hold-out check's minimum: the caution says
    // that nothing tested its α and r.
    let noisy = noisy_torus(6, 4, 0.3);
    assert!(noisy.n_vertices() < tvdenoise::holdout::HOLDOUT_MIN_VERTICES);
    std::fs::remove_file(&input).unwrap();
    write_mesh(&input, &noisy, &WriteOptions::default()).unwrap();
    let text = run(&[], false);
    assert!(
        text.contains("caution: 24 vertices is under 1000")
            && text.contains("under 32 the hold-out check cannot test them")
            && !text.contains("hold-out check:"),
        "{text}"
    );
}

#[test]
fn where_the_hold_out_check_takes_another_candidate_the_rules_own_run_is_reported_too() {
    use tvdenoise::mesh::io::{write_mesh, WriteOptions};
    use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
    // A 300-face sphere under σ = 0.2 along the normals: the check takes half the rule's α
    // (`tests/holdout.rs`), and the output is the rerun's at that α and r.
    let options = NoiseOptions {
        sigma: 0.2,
        mode: NoiseMode::Normal,
        fraction: 1.0,
        seed: 11,
    };
    let noisy = add_noise(&tvdenoise::generate::sphere(5), &options).unwrap();
    let input = tmp("rule_report_sphere.obj");
    let out = tmp("rule_report_sphere_out.obj");
    for p in [&input, &out] {
        let _ = std::fs::remove_file(p);
    }
    write_mesh(&input, &noisy, &WriteOptions::default()).unwrap();
    let run = |json: bool| denoise_stdout(&input, &out, if json { &["--json"] } else { &[] });
    let v: serde_json::Value = serde_json::from_str(&run(true)).unwrap();
    let h = &v["holdout"];
    let chosen = h["chosen"].as_u64().expect("the check ran") as usize;
    assert_ne!(chosen, 0, "{h}");
    assert_eq!(h["refused"], false, "{h}");
    // The final α and r are the candidate's; the rule's own run is reported beside them.
    assert_eq!(v["alpha"], h["candidates"][chosen]["alpha"]);
    let rule = &v["rule"];
    assert_eq!(rule["alpha"], h["candidates"][0]["alpha"], "{rule}");
    assert_eq!(rule["r"], h["candidates"][0]["r"], "{rule}");
    assert!(
        rule["rule"].is_null() && rule["holdout"].is_null(),
        "{rule}"
    );
    let text = run(false);
    let alpha = rule["alpha"].as_f64().unwrap();
    assert!(
        text.contains(&format!("the rule's own run: alpha = {alpha:.4}")),
        "{text}"
    );
}

#[test]
fn the_curved_restarts_search_for_r_is_reported() {
    use tvdenoise::mesh::io::{write_mesh, WriteOptions};
    use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
    // `generate-set`'s 28-vertex scan under σ = 0.2 along the normals, seed 11: the curved
    // restart's first try moved the surface too far, and r is searched down
    // (`tests/params.rs`).
    let options = NoiseOptions {
        sigma: 0.2,
        mode: NoiseMode::Normal,
        fraction: 1.0,
        seed: 11,
    };
    let noisy = add_noise(&tvdenoise::generate::scan(3, 0.03, 12.0), &options).unwrap();
    let input = tmp("curved_search_scan.obj");
    let out = tmp("curved_search_scan_out.obj");
    for p in [&input, &out] {
        let _ = std::fs::remove_file(p);
    }
    write_mesh(&input, &noisy, &WriteOptions::default()).unwrap();
    let run = |json: bool| {
        let mut extra = vec!["--no-holdout"];
        if json {
            extra.push("--json");
        }
        denoise_stdout(&input, &out, &extra)
    };
    let v: serde_json::Value = serde_json::from_str(&run(true)).unwrap();
    let tries = v["curved_search"].as_array().expect("curved_search");
    assert!(tries.len() >= 2, "{v}");
    let last = &tries[tries.len() - 1];
    assert_eq!(last["kept"], true, "{v}");
    assert_eq!(v["r"], last["r"], "{v}");
    let text = run(false);
    let first = tries[0]["displacement_ratio"].as_f64().unwrap();
    let r = last["r"].as_f64().unwrap();
    assert!(
        text.contains(&format!(
            "the first try moved the surface {first:.2}x as far as the noise did, so r was searched down in {} runs: kept at r = {r:.4}",
            tries.len() - 1
        )),
        "{text}"
    );
}

#[test]
fn a_pass_that_drifted_past_its_settled_iterate_says_so() {
    use tvdenoise::mesh::io::{write_mesh, WriteOptions};
    let (_, noisy) = tvdenoise::testdata::drifting_torus();
    let input = tmp("drifting_torus.obj");
    let out = tmp("drifting_torus_out.obj");
    for p in [&input, &out] {
        let _ = std::fs::remove_file(p);
    }
    write_mesh(&input, &noisy, &WriteOptions::default()).unwrap();
    let fixed = [
        "--alpha",
        "10",
        "--r",
        "0.05",
        "--passes",
        "1",
        "--no-holdout",
    ];
    let run = |extra: &[&str]| denoise_stdout(&input, &out, &[&fixed[..], extra].concat());
    let v: serde_json::Value = serde_json::from_str(&run(&["--json"])).unwrap();
    assert_eq!(v["settled_at"], serde_json::json!([17]), "{v}");
    assert_eq!(v["converged"], false, "{v}");
    assert_eq!(v["drift_factor"], tvdenoise::filter::DRIFT_FACTOR, "{v}");
    let text = run(&[]);
    assert!(
        text.contains(&format!(
            "a pass drifted over {}x past its most settled iterate, whose normals it took (iteration 17)",
            tvdenoise::filter::DRIFT_FACTOR
        )),
        "{text}"
    );
    let paper: serde_json::Value =
        serde_json::from_str(&run(&["--json", "--drift-factor", "inf"])).unwrap();
    assert_eq!(paper["settled_at"], serde_json::json!([]), "{paper}");
    assert!(!run(&["--drift-factor", "inf"]).contains("most settled"));
}

#[test]
fn errors_name_the_file_exit_non_zero_and_write_nothing() {
    let out = tmp("never.obj");
    let _ = std::fs::remove_file(&out);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["denoise", "no/such/file.obj"], "no/such/file.obj"),
        (
            vec!["denoise", "data/part_noisy.obj", "--alpha", "-1"],
            "alpha",
        ),
        (
            vec!["denoise", "data/part_noisy.obj", "--r", "0"],
            "invalid r",
        ),
        (
            vec!["denoise", "data/part_noisy.obj", "--max-iters", "0"],
            "max-iters",
        ),
        (
            vec!["denoise", "data/part_noisy.obj", "--eps", "nan"],
            "eps",
        ),
        (
            vec!["denoise", "data/part_noisy.obj", "--reweight-iters", "0"],
            "reweight-iters",
        ),
        (
            vec!["denoise", "data/part_noisy.obj", "--passes", "0"],
            "passes",
        ),
        (
            vec!["denoise", "data/part_noisy.obj", "--drift-factor", "0.5"],
            "drift-factor",
        ),
    ];
    for (args, needle) in cases {
        let o = bin().args(&args).arg("-o").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(!out.exists(), "{args:?} wrote an output");
    }
}

#[test]
fn generate_aims_a_surface_of_revolution_and_the_scan_at_the_faces_asked_for() {
    for (shape, faces) in [("cone", 3000usize), ("shaft", 20000), ("scan", 10000)] {
        let out = tmp(&format!("{shape}_{faces}.obj"));
        let _ = std::fs::remove_file(&out);
        let o = bin()
            .args(["generate", shape, "--faces", &faces.to_string(), "-o"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let m = tvdenoise::mesh::io::read_mesh(&out).unwrap();
        let got = m.n_faces() as f64 / faces as f64;
        assert!(
            (0.85..1.15).contains(&got),
            "{shape}: {} faces",
            m.n_faces()
        );
    }
}

#[test]
fn generate_refuses_impossible_bumps() {
    let out = tmp("bumps.obj");
    let _ = std::fs::remove_file(&out);
    let o = bin()
        .args(["generate", "bumpy-sphere", "--bump-height", "0.7", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bump-height"), "{e}");
    assert!(!out.exists());
    let o = bin()
        .args(["generate", "bumpy-sphere", "--n", "8", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = tvdenoise::mesh::io::read_mesh(&out).unwrap();
    let radius = |p: &[f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let (lo, hi) = m
        .positions
        .iter()
        .map(radius)
        .fold((f64::MAX, 0.0f64), |(a, b), r| (a.min(r), b.max(r)));
    assert!(
        lo < 0.999 && hi > 1.001 && lo > 0.95 && hi < 1.05,
        "{lo} {hi}"
    );
}

#[test]
fn existing_outputs_and_the_input_are_never_clobbered() {
    let out = tmp("precious.obj");
    std::fs::write(&out, "precious").unwrap();
    let o = bin()
        .args(["denoise", "data/part_noisy.obj", "-q", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious");

    let input = tmp("input.obj");
    std::fs::copy("data/part_noisy.obj", &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let o = bin()
        .args(["denoise"])
        .arg(&input)
        .arg("-o")
        .arg(&input)
        .arg("--force")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("input"));
    assert_eq!(std::fs::read(&input).unwrap(), before);

    let o = bin()
        .args(["denoise", "data/part_noisy.obj", "-q", "--force", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(tvdenoise::mesh::io::read_mesh(&out).is_ok());
}

#[test]
fn bad_mesh_files_give_one_line_errors() {
    let empty = tmp("empty.off");
    std::fs::write(&empty, "").unwrap();
    let flat = tmp("flat.obj");
    std::fs::write(&flat, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    for (path, needle) in [(&empty, "empty"), (&flat, "degenerate")] {
        let o = bin()
            .arg("denoise")
            .arg(path)
            .arg("-o")
            .arg(tmp("x.obj"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            err.contains(path.file_name().unwrap().to_str().unwrap()) && err.contains(needle),
            "{err}"
        );
    }
}

#[test]
fn jitter_writes_an_irregular_copy_and_refuses_bad_requests() {
    let out = tmp("jittered.obj");
    let _ = std::fs::remove_file(&out);
    let o = bin()
        .args([
            "jitter",
            "data/part_clean.obj",
            "--amount",
            "0.3",
            "--seed",
            "4",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = tvdenoise::mesh::io::read_mesh("data/part_clean.obj".as_ref()).unwrap();
    let b = tvdenoise::mesh::io::read_mesh(&out).unwrap();
    assert_eq!(a.faces, b.faces);
    assert_eq!(
        b.positions,
        tvdenoise::generate::jitter(&a, 0.3, 4).positions
    );
    assert_ne!(a.positions, b.positions);
    // No overwrite without --force; the file is left as it was.
    let before = std::fs::read(&out).unwrap();
    let o = bin()
        .args(["jitter", "data/part_clean.obj", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(std::fs::read(&out).unwrap(), before);
    // An amount outside 0..1 and a missing input are one-line errors naming the problem.
    let o = bin()
        .args([
            "jitter",
            "data/part_clean.obj",
            "--amount",
            "3",
            "--force",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("amount"));
    let missing = tmp("no-such-input.obj");
    let o = bin()
        .arg("jitter")
        .arg(&missing)
        .args(["--force", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-input.obj"));
    assert_eq!(std::fs::read(&out).unwrap(), before);
}

#[test]
fn a_file_of_two_objects_is_denoised_part_by_part_and_says_so() {
    use tvdenoise::mesh::io::{write_mesh, WriteOptions};
    let (sphere, cube) = (
        tvdenoise::generate::sphere(12),
        tvdenoise::generate::cube(10),
    );
    let clean = tvdenoise::generate::side_by_side(&sphere, &cube, 3.0);
    let noisy = tvdenoise::noise::add_noise(
        &clean,
        &tvdenoise::noise::NoiseOptions {
            sigma: 0.2,
            mode: tvdenoise::noise::NoiseMode::Normal,
            fraction: 0.1,
            seed: 3,
        },
    )
    .unwrap();
    let (input, out) = (tmp("two_noisy.obj"), tmp("two_out.obj"));
    write_mesh(
        &input,
        &noisy,
        &WriteOptions {
            force: true,
            ..Default::default()
        },
    )
    .unwrap();
    let _ = std::fs::remove_file(&out);
    let o = bin()
        .args(["denoise", "--json", "-o"])
        .arg(&out)
        .arg(&input)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let parts = v["parts"].as_array().unwrap();
    assert_eq!(parts.len(), 2);
    assert_eq!(parts[0]["n_faces"], sphere.faces.len());
    assert_eq!(parts[1]["n_faces"], cube.faces.len());
    assert_eq!(v["n_faces"], noisy.faces.len());
    assert_eq!(v["n_components"], 2);
    let o = bin()
        .args(["denoise", "--force", "-o"])
        .arg(&out)
        .arg(&input)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("parts: 2 denoised apart")
            && text.contains("part 1: 1728 faces, smooth")
            && text.contains("part 2: 1200 faces, piecewise-flat"),
        "{text}"
    );
}

#[test]
fn generate_set_writes_a_data_folder_that_eval_scores_and_keeps_it() {
    let dir = tmp("set");
    let _ = std::fs::remove_dir_all(&dir);
    let o = bin()
        .args(["generate-set", "--n", "2", "--seed", "5", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = dir.join("noisy").join("manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let entries: Vec<tvdenoise::report::ManifestEntry> = serde_json::from_str(&text).unwrap();
    // Every shape of `generate` under the eight noises, each file where the manifest says.
    assert_eq!(entries.len() % 8, 0, "{}", entries.len());
    assert!(entries.len() >= 8 * 11, "{}", entries.len());
    for e in &entries {
        assert!(
            dir.join(&e.clean).is_file() && dir.join(&e.noisy).is_file(),
            "{e:?}"
        );
        assert_eq!(e.seed, Some(5));
    }
    let cube: Vec<_> = entries.iter().filter(|e| e.mesh == "cube_2").collect();
    assert_eq!(cube.len(), 8);
    assert_eq!(cube.iter().filter(|e| e.mode == "impulsive").count(), 4);
    // The noisy cube is the clean one moved, as `tvdenoise noise` makes it.
    let clean = tvdenoise::mesh::io::read_mesh(&dir.join(&cube[0].clean)).unwrap();
    let noisy = tvdenoise::mesh::io::read_mesh(&dir.join(&cube[0].noisy)).unwrap();
    assert_eq!(clean.faces, noisy.faces);
    assert!(
        tvdenoise::metrics::compare(&noisy, &clean)
            .unwrap()
            .msae_deg
            > 1.0
    );
    // Written again without --force: refused, the folder as it was.
    let o = bin()
        .args(["generate-set", "--n", "3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("manifest.json"));
    assert_eq!(std::fs::read_to_string(&manifest).unwrap(), text);
    // `eval` reads it as it reads ../shared/data.
    let report = tmp("set-eval");
    let o = bin()
        .args([
            "eval",
            "--only",
            "cube_2_normal_s0.2",
            "--no-images",
            "--data",
        ])
        .arg(&dir)
        .arg("--out")
        .arg(&report)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains("cube_2_normal_s0.2"), "{md}");
    // The cube of `--n 2` is coarse: the report counts it, and says so.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("report.json")).unwrap())
            .unwrap();
    let entry = &json["entries"][0];
    assert!(
        entry["denoise"]["n_vertices"].as_u64().unwrap()
            < tvdenoise::params::COARSE_VERTICES as u64
    );
    assert_eq!(entry["denoise"]["coarse"], true);
    assert_eq!(json["summary"]["coarse"], 1);
    let better = json["summary"]["better_than_noisy"].as_u64().unwrap();
    assert_eq!(json["summary"]["coarse_better_than_noisy"], better);
    assert!(
        md.contains("of the 1 flagged coarse, under 1000 vertices"),
        "{md}"
    );
}

#[test]
fn generate_set_from_meshes_given_makes_the_noises_of_noise_and_refuses_bad_ones_before_writing() {
    let dir = tmp("set-from");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let (cube, sphere) = (dir.join("cube-a.obj"), dir.join("ball_b.off"));
    for (shape, path) in [("cube", &cube), ("sphere", &sphere)] {
        let o = bin()
            .args(["generate", shape, "--n", "4", "-o"])
            .arg(path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let set = dir.join("set");
    let o = bin()
        .args(["generate-set", "--seed", "7", "--out"])
        .arg(&set)
        .arg("--from")
        .args([&cube, &sphere])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(set.join("noisy").join("manifest.json")).unwrap();
    let entries: Vec<tvdenoise::report::ManifestEntry> = serde_json::from_str(&text).unwrap();
    assert_eq!(entries.len(), 16);
    assert_eq!(entries.iter().filter(|e| e.mesh == "cube-a").count(), 8);
    assert_eq!(entries.iter().filter(|e| e.mesh == "ball_b").count(), 8);
    // Each noisy input is the one `tvdenoise noise` makes of the clean mesh given.
    let e = entries
        .iter()
        .find(|e| e.id == "ball_b_impulsive_p0.1_s0.5")
        .expect("the sphere with 10% moved");
    let by_noise = dir.join("by-noise.obj");
    let o = bin()
        .arg("noise")
        .arg(&sphere)
        .args(["--mode", "impulsive", "--fraction", "0.1", "--sigma", "0.5"])
        .args(["--seed", "7", "-o"])
        .arg(&by_noise)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(set.join(&e.noisy)).unwrap(),
        std::fs::read(&by_noise).unwrap()
    );
    // A missing mesh, or two of one name, is an error naming it, and nothing is written.
    let same_stem = dir.join("sub").join("cube-a.ply");
    std::fs::copy(dir.join("set").join("clean").join("cube-a.obj"), &same_stem).unwrap();
    let missing = dir.join("missing.obj");
    for (bad, says) in [
        (&missing, "missing.obj".to_string()),
        (&same_stem, "\"cube-a\"".to_string()),
    ] {
        let out = dir.join("refused");
        let o = bin()
            .args(["generate-set", "--out"])
            .arg(&out)
            .arg("--from")
            .args([&cube, bad])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&says), "{err}");
        assert!(!out.exists(), "{err}");
    }
}

#[test]
fn stability_reports_the_runs_at_alpha_and_r_plus_minus_five_percent() {
    let clean = tmp("stab_clean.obj");
    let noisy = tmp("stab_noisy.obj");
    let ok = bin()
        .args(["generate", "cube", "--n", "8", "-o"])
        .arg(&clean)
        .arg("--force")
        .status()
        .unwrap();
    assert!(ok.success());
    let ok = bin()
        .arg("noise")
        .arg(&clean)
        .arg("-o")
        .arg(&noisy)
        .args(["--sigma", "0.2", "--seed", "4", "--force"])
        .status()
        .unwrap();
    assert!(ok.success());
    let o = bin()
        .arg("stability")
        .arg(&noisy)
        .arg("--clean")
        .arg(&clean)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for l in [
        "input:",
        "default:",
        "base:",
        "alpha -5%:",
        "alpha +5%:",
        "r -5%:",
        "r +5%:",
    ] {
        assert!(text.contains(l), "no '{l}' line: {text}");
    }
    assert!(
        text.contains("stable: every MSAE within 5%") || text.contains("not stable: "),
        "{text}"
    );
    assert!(text.contains("better than its input"), "{text}");
    let o = bin()
        .arg("stability")
        .arg(&noisy)
        .args(["--json", "--step", "0.1"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["step"], 0.1);
    assert_eq!(v["perturbed"].as_array().unwrap().len(), 4);
    assert!(v["input_msae_deg"].is_null());
    // A missing input and a bad step: one line naming the problem, exit 1.
    let missing = tmp("stab_missing.obj");
    let o = bin().arg("stability").arg(&missing).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("stab_missing.obj"));
    let o = bin()
        .arg("stability")
        .arg(&noisy)
        .args(["--step", "0.7"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("step"));
}

#[test]
fn a_clean_input_is_written_back_as_it_is_and_the_summary_says_why() {
    use tvdenoise::mesh::io::{read_mesh, write_mesh, WriteOptions};
    let clean = tvdenoise::generate::sphere(24);
    let input = tmp("clean_sphere.obj");
    let out = tmp("clean_sphere_out.obj");
    let _ = std::fs::remove_file(&input);
    write_mesh(&input, &clean, &WriteOptions::default()).unwrap();
    let written = read_mesh(&input).unwrap();
    let text = denoise_stdout(&input, &out, &[]);
    assert!(
        text.contains("clean: ")
            && text.contains("the output is the input, nothing filtered")
            && !text.contains("normal filter:"),
        "{text}"
    );
    assert_eq!(read_mesh(&out).unwrap().positions, written.positions);
    let v: serde_json::Value =
        serde_json::from_str(&denoise_stdout(&input, &out, &["--json"])).unwrap();
    assert!(v["reads_clean"].as_f64().unwrap() > tvdenoise::params::CLEAN_COHERENCE);
    assert_eq!(v["iterations"], 0);
    // `--denoise-clean` filters it as any other input.
    let text = denoise_stdout(&input, &out, &["--denoise-clean"]);
    assert!(
        !text.contains("clean: ") && text.contains("normal filter:"),
        "{text}"
    );
    assert_ne!(read_mesh(&out).unwrap().positions, written.positions);
}
