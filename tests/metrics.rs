//! Metrics of Sec. 5 (eqs. 18–20): exact values on constructed cases, and the noisy fandisk
//! against the reference figure of the notes.

use tvdenoise::metrics::{compare, face_normal_angles};
use tvdenoise::testdata::shared_data;
use tvdenoise::{Error, Mesh};

/// A planar grid in z = 0 with irregular spacing, so the faces have different areas and the
/// area weights of eq. 19 are exercised.
fn irregular_grid(n: u32) -> Mesh {
    let coord = |i: u32| i as f64 + 0.35 * (1.7 * i as f64).sin();
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            positions.push([coord(i), 0.8 * coord(j) + 0.1 * i as f64, 0.0]);
        }
    }
    let id = |i: u32, j: u32| i * (n + 1) + j;
    let mut faces = Vec::new();
    for i in 0..n {
        for j in 0..n {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh::new(positions, faces)
}

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(f64::MIN_POSITIVE)
}

#[test]
fn identical_meshes_give_zero() {
    let m = irregular_grid(8);
    let r = compare(&m, &m).unwrap();
    assert_eq!(r.msae_deg, 0.0);
    assert_eq!(r.msae_sq_rad2, 0.0);
    assert_eq!(r.ev2, 0.0);
    assert_eq!(r.evinf, 0.0);
    assert_eq!(r.n_faces, m.n_faces());
    assert_eq!(r.n_degenerate_faces, 0);
}

#[test]
fn plane_moved_along_its_normal() {
    let clean = irregular_grid(10);
    let delta = 0.0123;
    let mut moved = clean.clone();
    for p in &mut moved.positions {
        p[2] += delta;
    }
    let diag = clean.bbox_diagonal();
    let r = compare(&moved, &clean).unwrap();
    assert!(rel_close(r.evinf, delta / diag, 1e-9), "{r:?}");
    // The weights sum to 3 Σ s_τ, so a constant distance comes out exactly.
    assert!(rel_close(r.ev2, delta / diag, 1e-9), "{r:?}");
    assert!(r.msae_deg.abs() < 1e-12);
}

#[test]
fn one_vertex_moved_is_weighted_by_its_clean_area() {
    let clean = irregular_grid(6);
    let v = 3 * 7 + 3; // an interior vertex
    let delta = 0.05;
    let mut moved = clean.clone();
    moved.positions[v][2] += delta;
    let (mut area_v, mut total) = (0.0, 0.0);
    for f in &clean.faces {
        let p = |k: usize| clean.positions[f[k] as usize];
        let (a, b, c) = (p(0), p(1), p(2));
        let cross_z = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        let s = 0.5 * cross_z.abs();
        total += s;
        if f.contains(&(v as u32)) {
            area_v += s;
        }
    }
    let diag = clean.bbox_diagonal();
    let expect = (area_v * (delta / diag).powi(2) / (3.0 * total)).sqrt();
    let r = compare(&moved, &clean).unwrap();
    assert!(rel_close(r.ev2, expect, 1e-9), "{} vs {expect}", r.ev2);
    assert!(rel_close(r.evinf, delta / diag, 1e-9));
}

#[test]
fn plane_rotated_gives_the_angle() {
    let clean = irregular_grid(8);
    let theta: f64 = 7.5f64.to_radians();
    let (s, c) = theta.sin_cos();
    let mut rotated = clean.clone();
    for p in &mut rotated.positions {
        let (y, z) = (p[1], p[2]);
        *p = [p[0], c * y - s * z, s * y + c * z];
    }
    let r = compare(&rotated, &clean).unwrap();
    assert!(rel_close(r.msae_deg, 7.5, 1e-9), "{r:?}");
    assert!(rel_close(r.msae_sq_rad2, theta * theta, 1e-9), "{r:?}");
    let angles = face_normal_angles(&rotated, &clean).unwrap();
    assert_eq!(angles.len(), clean.n_faces());
    assert!(angles.iter().all(|a| rel_close(*a, 7.5, 1e-9)));
}

#[test]
fn degenerate_faces_are_skipped_in_the_angle_mean() {
    let mut clean = irregular_grid(4);
    // A face with a repeated corner has a zero normal.
    let f = clean.faces[5];
    clean.faces.push([f[0], f[1], f[0]]);
    let mut tilted = clean.clone();
    for p in &mut tilted.positions {
        p[2] += 0.1 * p[0];
    }
    let r = compare(&tilted, &clean).unwrap();
    assert_eq!(r.n_degenerate_faces, 1);
    assert!(
        rel_close(r.msae_deg, 0.1f64.atan().to_degrees(), 1e-9),
        "{r:?}"
    );
    let angles = face_normal_angles(&tilted, &clean).unwrap();
    assert!(angles.last().unwrap().is_nan());
}

#[test]
fn mismatches_are_errors() {
    let clean = irregular_grid(4);
    let is_mismatch = |r: tvdenoise::Result<_>| matches!(r, Err(Error::Mismatch { .. }));

    let mut fewer_faces = clean.clone();
    fewer_faces.faces.pop();
    assert!(is_mismatch(compare(&fewer_faces, &clean)));

    let mut other_faces = clean.clone();
    other_faces.faces[3].swap(0, 1);
    let err = compare(&other_faces, &clean).unwrap_err();
    assert!(matches!(err, Error::Mismatch { .. }));
    assert!(err.to_string().contains("face 3"), "{err}");

    let mut more_vertices = clean.clone();
    more_vertices.positions.push([0.0; 3]);
    assert!(is_mismatch(compare(&more_vertices, &clean)));
    assert!(face_normal_angles(&more_vertices, &clean).is_err());

    let mut nan = clean.clone();
    nan.positions[0][1] = f64::NAN;
    assert!(matches!(
        compare(&nan, &clean),
        Err(Error::InvalidMesh { .. })
    ));

    let empty = Mesh::new(vec![], vec![]);
    assert!(compare(&empty, &empty).is_err());
}

#[test]
fn metrics_serialise_to_json() {
    let m = irregular_grid(3);
    let j = serde_json::to_value(compare(&m, &m).unwrap()).unwrap();
    for k in ["msae_deg", "msae_sq_rad2", "ev2", "evinf", "n_faces"] {
        assert!(j.get(k).is_some(), "{k} missing in {j}");
    }
}

#[test]
fn noisy_fandisk_matches_the_reference_msae() {
    let test = "noisy_fandisk_matches_the_reference_msae";
    let (Some(clean), Some(noisy)) = (
        shared_data(test, "clean/fandisk.obj"),
        shared_data(test, "noisy/fandisk_normal_s0.2.obj"),
    ) else {
        return;
    };
    let clean = tvdenoise::mesh::io::read_mesh(&clean).unwrap();
    let noisy = tvdenoise::mesh::io::read_mesh(&noisy).unwrap();
    let r = compare(&noisy, &clean).unwrap();
    eprintln!("fandisk_normal_s0.2 vs clean: {r:?}");
    // NOTES.md, table "noisy input" column: 20.33°.
    assert!((r.msae_deg - 20.33).abs() < 0.05, "{r:?}");
    assert!(r.ev2 > 0.0 && r.evinf >= r.ev2);
}

/// Bunny and igea, σ = 0.2 along the normals, against the notes' "noisy input" column
/// (21.38° and 21.62°); prints the time `compare` takes on igea (134k vertices, 269k faces).
#[test]
fn noisy_bunny_and_igea_match_the_reference_msae() {
    let test = "noisy_bunny_and_igea_match_the_reference_msae";
    for (name, expect) in [("bunny", 21.38), ("igea", 21.62)] {
        let (Some(clean), Some(noisy)) = (
            shared_data(test, &format!("clean/{name}.obj")),
            shared_data(test, &format!("noisy/{name}_normal_s0.2.obj")),
        ) else {
            continue;
        };
        let clean = tvdenoise::mesh::io::read_mesh(&clean).unwrap();
        let noisy = tvdenoise::mesh::io::read_mesh(&noisy).unwrap();
        let t = std::time::Instant::now();
        let r = compare(&noisy, &clean).unwrap();
        eprintln!(
            "{name}_normal_s0.2 vs clean: {r:?}, compare took {:.3} s",
            t.elapsed().as_secs_f64()
        );
        assert!((r.msae_deg - expect).abs() < 0.05, "{name}: {r:?}");
    }
}
