//! `tvdenoise eval` end to end on a tiny data folder made from the project's own generated
//! meshes: the report files exist, list every input, and denoising beats the noisy input; a
//! missing data folder is a clear error.

use std::path::{Path, PathBuf};
use std::process::Command;

use tvdenoise::generate::cube;
use tvdenoise::mesh::io::{write_mesh, WriteOptions};
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};

/// A fresh, empty folder under the system temp dir, unique to this test and process.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tvdenoise-test-eval-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// clean/cube.obj, noisy/cube_{normal_s0.2,iso_s0.1}.obj and noisy/manifest.json in the
/// shared data folder's schema.
fn make_data(dir: &Path) {
    std::fs::create_dir_all(dir.join("clean")).unwrap();
    std::fs::create_dir_all(dir.join("noisy")).unwrap();
    let clean = cube(8);
    let opts = WriteOptions::default();
    write_mesh(&dir.join("clean/cube.obj"), &clean, &opts).unwrap();
    let mut manifest = Vec::new();
    for (id, mode, mode_name, sigma, seed) in [
        ("cube_normal_s0.2", NoiseMode::Normal, "normal", 0.2, 7u64),
        ("cube_iso_s0.1", NoiseMode::Isotropic, "iso", 0.1, 8u64),
    ] {
        let noisy = add_noise(
            &clean,
            &NoiseOptions {
                sigma,
                mode,
                fraction: 0.3,
                seed,
            },
        )
        .unwrap();
        let rel = format!("noisy/{id}.obj");
        write_mesh(&dir.join(&rel), &noisy, &opts).unwrap();
        manifest.push(serde_json::json!({
            "id": id, "mesh": "cube", "clean": "clean/cube.obj", "noisy": rel,
            "mode": mode_name, "sigma": sigma, "fraction": null, "seed": seed,
        }));
    }
    std::fs::write(
        dir.join("noisy/manifest.json"),
        serde_json::to_string_pretty(&manifest).unwrap(),
    )
    .unwrap();
}

#[test]
fn eval_writes_reports_and_improves_on_the_noise() {
    let dir = temp_dir("ok");
    make_data(&dir);
    let report = dir.join("report");
    let out = Command::new(env!("CARGO_BIN_EXE_tvdenoise"))
        .args(["eval", "--data"])
        .arg(&dir)
        .arg("--out")
        .arg(&report)
        .arg("--no-images")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "eval failed: {stderr}");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("report.json")).unwrap())
            .unwrap();
    let entries = json["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 2);
    for id in ["cube_normal_s0.2", "cube_iso_s0.1"] {
        assert!(md.contains(id), "report.md does not list {id}");
        let e = entries.iter().find(|e| e["id"] == id).unwrap();
        assert!(e["error"].is_null(), "{id}: {}", e["error"]);
        let ours = e["metrics"]["msae_deg"].as_f64().unwrap();
        let noisy = e["noisy_metrics"]["msae_deg"].as_f64().unwrap();
        assert!(
            ours < noisy,
            "{id}: denoised MSAE {ours} is not below the noisy {noisy}"
        );
        assert!(e["denoise"]["total_seconds"].as_f64().unwrap() > 0.0);
        // Not in the notes' table: no peer, no ratio.
        assert!(e["peer"].is_null() && e["ratio_to_peer"].is_null());
    }
    // Without peers the summary says so rather than "beats the peer on 0/2"; the two cubes
    // are coarse, and it counts them.
    assert!(
        md.contains(
            "better than the noisy input on 2/2 (of the 2 flagged coarse, under 1000 vertices: 2); no input has a tuned peer."
        ),
        "{md}"
    );
    assert_eq!(json["summary"]["coarse"], 2);
    // Noisy cubes do not read clean: none was left as it is.
    assert_eq!(json["summary"]["left_clean"], 0);
    assert_eq!(json["summary"]["with_peer"], 0);
    // Without --stability the report has no such figures.
    assert!(json["summary"]["stability_checked"].is_null());
    assert!(!md.contains("α, r ± 5%"));
    // The temporary outputs are gone: nothing but the report is left beside the data.
    assert!(!report.join("img").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_with_stability_gives_each_input_its_largest_change() {
    let dir = temp_dir("stability");
    make_data(&dir);
    let report = dir.join("report");
    let out = Command::new(env!("CARGO_BIN_EXE_tvdenoise"))
        .args([
            "eval",
            "--no-images",
            "--stability",
            "--only",
            "normal",
            "--data",
        ])
        .arg(&dir)
        .arg("--out")
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("report.json")).unwrap())
            .unwrap();
    let e = &json["entries"][0];
    let st = &e["stability"]["Ok"];
    assert!(st.is_object(), "{e}");
    let change = st["worst_msae_change"].as_f64().unwrap();
    assert!(change.is_finite());
    assert!(["alpha", "r"].contains(&st["worst_parameter"].as_str().unwrap()));
    assert_eq!(st["stable"].as_bool().unwrap(), change.abs() < 0.05);
    // The base is the default's α and r given again: the same output, the same MSAE.
    let base = st["base_msae_deg"].as_f64().unwrap();
    let ours = e["metrics"]["msae_deg"].as_f64().unwrap();
    assert!((base - ours).abs() < 1e-4 * ours, "{base} vs {ours}");
    assert_eq!(json["summary"]["stability_checked"], 1);
    let stable = json["summary"]["stable"].as_u64().unwrap();
    assert_eq!(stable == 1, change.abs() < 0.05);
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(
        md.contains(&format!("the MSAE moved by under 5% on {stable}/1")),
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_on_a_missing_folder_names_it() {
    let dir = temp_dir("missing").join("no-such-data");
    let out = Command::new(env!("CARGO_BIN_EXE_tvdenoise"))
        .args(["eval", "--no-images", "--data"])
        .arg(&dir)
        .arg("--out")
        .arg(dir.with_file_name("report"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no-such-data"),
        "message does not name the folder: {stderr}"
    );
    // A folder without a manifest names the manifest.
    let empty = dir.with_file_name("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tvdenoise"))
        .args(["eval", "--no-images", "--data"])
        .arg(&empty)
        .arg("--out")
        .arg(empty.join("report"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("manifest.json"),
        "message does not name the manifest: {stderr}"
    );
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}
