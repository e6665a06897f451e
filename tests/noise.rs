//! Synthetic noise (Sec. 5): statistics, directions, determinism, validation, and agreement
//! with the evaluation harness's own noisy meshes.

use std::collections::HashMap;

use tvdenoise::noise::{add_noise, mean_edge_length, vertex_normals, NoiseMode, NoiseOptions};
use tvdenoise::testdata::shared_data;
use tvdenoise::{Error, Mesh};

/// The surface of the cube [-1, 1]³, each side an n × n grid of squares split in two,
/// counter-clockwise seen from outside: 6n² + 2 vertices, 12n² faces.
fn cube(n: u32) -> Mesh {
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    let n_i = n as i64;
    let mut vid = |p: [i64; 3], positions: &mut Vec<[f64; 3]>| {
        *index.entry(p).or_insert_with(|| {
            positions.push(p.map(|c| 2.0 * c as f64 / n_i as f64 - 1.0));
            (positions.len() - 1) as u32
        })
    };
    // For each axis and sign: the two in-plane axes ordered so that u × v points outward.
    for axis in 0..3 {
        for side in [0, n_i] {
            let (mut u, mut v) = ((axis + 1) % 3, (axis + 2) % 3);
            if side == 0 {
                std::mem::swap(&mut u, &mut v);
            }
            for i in 0..n_i {
                for j in 0..n_i {
                    let corner = |di: i64, dj: i64| {
                        let mut p = [0i64; 3];
                        p[axis] = side;
                        p[u] = i + di;
                        p[v] = j + dj;
                        p
                    };
                    let a = vid(corner(0, 0), &mut positions);
                    let b = vid(corner(1, 0), &mut positions);
                    let c = vid(corner(1, 1), &mut positions);
                    let d = vid(corner(0, 1), &mut positions);
                    faces.push([a, b, c]);
                    faces.push([a, c, d]);
                }
            }
        }
    }
    Mesh::new(positions, faces)
}

/// The cube projected onto the unit sphere.
fn sphere(n: u32) -> Mesh {
    let mut m = cube(n);
    for p in &mut m.positions {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        *p = p.map(|c| c / l);
    }
    m
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn opts(sigma: f64, mode: NoiseMode, seed: u64) -> NoiseOptions {
    NoiseOptions {
        sigma,
        mode,
        fraction: 0.3,
        seed,
    }
}

#[test]
fn cube_generator_is_consistent() {
    let m = cube(20);
    // The size of the generated cube in NOTES.md.
    assert_eq!((m.n_vertices(), m.n_faces()), (2402, 4800));
    // Outward normals: every vertex normal points away from the centre.
    for (p, n) in m.positions.iter().zip(vertex_normals(&m).unwrap()) {
        assert!(p[0] * n[0] + p[1] * n[1] + p[2] * n[2] > 0.0);
    }
}

#[test]
fn mean_edge_length_counts_each_edge_once() {
    // One unit square, two triangles: four sides of 1 and a diagonal of √2, the diagonal
    // shared by both faces.
    let m = Mesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    let expect = (4.0 + 2f64.sqrt()) / 5.0;
    assert!((mean_edge_length(&m).unwrap() - expect).abs() < 1e-15);
    assert!(mean_edge_length(&Mesh::new(vec![], vec![])).is_err());
    let bad = Mesh::new(vec![[0.0; 3]], vec![[0, 0, 7]]);
    assert!(matches!(
        mean_edge_length(&bad),
        Err(Error::InvalidMesh { .. })
    ));
}

#[test]
fn vertex_normals_are_area_weighted() {
    // A vertex shared by a big face in z = 0 and a small face in x = 0: the normal leans
    // towards the big face's by the area ratio.
    let m = Mesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
            [0.0, 3.0, 0.0],
            [0.0, 0.0, -1.0],
            [0.0, 1.0, 0.0],
        ],
        vec![[0, 1, 2], [0, 3, 4]],
    );
    let n = vertex_normals(&m).unwrap();
    // Areas 4.5 (normal +z) and 0.5 (normal (v3 − v0) × (v4 − v0) = +x).
    let expect = {
        let v = [0.5, 0.0, 4.5];
        let l = norm(v);
        v.map(|x| x / l)
    };
    assert!(norm(sub(n[0], expect)) < 1e-12, "{:?} vs {expect:?}", n[0]);
    // Vertex 1 is in the big face only.
    assert!(norm(sub(n[1], [0.0, 0.0, 1.0])) < 1e-12);
}

#[test]
fn same_seed_same_output_other_seed_other_output() {
    let m = sphere(10);
    for mode in [
        NoiseMode::Normal,
        NoiseMode::Isotropic,
        NoiseMode::Impulsive,
    ] {
        let a = add_noise(&m, &opts(0.2, mode, 42)).unwrap();
        let b = add_noise(&m, &opts(0.2, mode, 42)).unwrap();
        let c = add_noise(&m, &opts(0.2, mode, 43)).unwrap();
        assert_eq!(a.positions, b.positions, "{mode:?}");
        assert_ne!(a.positions, c.positions, "{mode:?}");
        assert_eq!(a.faces, m.faces);
        assert_eq!(a.attributes, m.attributes);
    }
}

/// Pins the generator: these bits must come out on every platform and in every release
/// (a change here changes every noisy mesh made with a given seed).
#[test]
fn output_is_pinned() {
    let m = cube(2);
    let a = add_noise(&m, &opts(0.2, NoiseMode::Isotropic, 12345)).unwrap();
    let bits: Vec<u64> = a.positions[0].iter().map(|c| c.to_bits()).collect();
    let got: Vec<f64> = a.positions[0].to_vec();
    eprintln!("pinned: {got:?} {bits:x?}");
    assert_eq!(bits, PINNED_ISO_V0.to_vec(), "{got:?}");
}

const PINNED_ISO_V0: [u64; 3] = [0xbfed36834cdf72c8, 0xbff21d529677d138, 0xbfefcc5c3dd2e752];

#[test]
fn zero_sigma_changes_nothing() {
    let m = sphere(5);
    for mode in [
        NoiseMode::Normal,
        NoiseMode::Isotropic,
        NoiseMode::Impulsive,
    ] {
        assert_eq!(
            add_noise(&m, &opts(0.0, mode, 1)).unwrap().positions,
            m.positions
        );
    }
}

#[test]
fn normal_noise_follows_the_normals_with_the_right_std() {
    let m = sphere(40); // 9,602 vertices
    let l = mean_edge_length(&m).unwrap();
    let normals = vertex_normals(&m).unwrap();
    let sigma = 0.2;
    let out = add_noise(&m, &opts(sigma, NoiseMode::Normal, 7)).unwrap();
    let mut sum = 0.0;
    let mut sum_sq = 0.0;
    for ((p, q), n) in m.positions.iter().zip(&out.positions).zip(&normals) {
        let d = sub(*q, *p);
        let along = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
        let across = sub(d, n.map(|c| c * along));
        assert!(norm(across) <= 1e-12 * l, "displacement leaves the normal");
        sum += along;
        sum_sq += along * along;
    }
    let k = m.n_vertices() as f64;
    let mean = sum / k;
    let std = (sum_sq / k - mean * mean).sqrt();
    assert!(mean.abs() < 0.05 * sigma * l, "mean {mean}");
    assert!(
        (std / (sigma * l) - 1.0).abs() < 0.03,
        "std {std} vs {}",
        sigma * l
    );
}

#[test]
fn isotropic_noise_has_the_right_std_per_axis() {
    let m = sphere(40);
    let l = mean_edge_length(&m).unwrap();
    let sigma = 0.3;
    let out = add_noise(&m, &opts(sigma, NoiseMode::Isotropic, 9)).unwrap();
    let k = m.n_vertices() as f64;
    for axis in 0..3 {
        let d: Vec<f64> = m
            .positions
            .iter()
            .zip(&out.positions)
            .map(|(p, q)| q[axis] - p[axis])
            .collect();
        let mean = d.iter().sum::<f64>() / k;
        let std = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / k).sqrt();
        assert!(mean.abs() < 0.05 * sigma * l, "axis {axis}: mean {mean}");
        assert!(
            (std / (sigma * l) - 1.0).abs() < 0.03,
            "axis {axis}: std {std}"
        );
    }
}

#[test]
fn impulsive_noise_moves_the_requested_fraction_along_normals() {
    let m = sphere(20); // 2,402 vertices
    let normals = vertex_normals(&m).unwrap();
    for fraction in [0.1, 0.3, 1.0] {
        let o = NoiseOptions {
            sigma: 0.5,
            mode: NoiseMode::Impulsive,
            fraction,
            seed: 3,
        };
        let out = add_noise(&m, &o).unwrap();
        let mut moved = 0;
        for ((p, q), n) in m.positions.iter().zip(&out.positions).zip(&normals) {
            let d = sub(*q, *p);
            if d != [0.0; 3] {
                moved += 1;
                let along = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
                assert!(norm(sub(d, n.map(|c| c * along))) < 1e-12);
            }
        }
        let expect = (fraction * m.n_vertices() as f64).round() as usize;
        assert_eq!(moved, expect, "fraction {fraction}");
    }
}

#[test]
fn invalid_parameters_are_refused() {
    let m = cube(2);
    for sigma in [-0.1, f64::NAN, f64::INFINITY] {
        let e = add_noise(&m, &opts(sigma, NoiseMode::Normal, 0)).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "sigma"),
            "{e}"
        );
    }
    for fraction in [0.0, -0.5, 1.5, f64::NAN] {
        let o = NoiseOptions {
            fraction,
            ..opts(0.1, NoiseMode::Impulsive, 0)
        };
        let e = add_noise(&m, &o).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { name, .. } if name == "fraction"),
            "{e}"
        );
    }
    let mut nan = m.clone();
    nan.positions[3][0] = f64::NAN;
    assert!(add_noise(&nan, &opts(0.1, NoiseMode::Normal, 0)).is_err());
    assert!(add_noise(&Mesh::new(vec![], vec![]), &opts(0.1, NoiseMode::Normal, 0)).is_err());
}

/// Our noise, at the harness's settings, corrupts fandisk as much as the harness's noise did
/// (same definition, other generator): the MSAE of the noisy inputs agree within 1°. And the
/// mean edge length agrees with the harness manifest's.
#[test]
fn fandisk_noise_matches_the_harness() {
    let test = "fandisk_noise_matches_the_harness";
    let Some(clean) = shared_data(test, "clean/fandisk.obj") else {
        return;
    };
    let clean = tvdenoise::mesh::io::read_mesh(&clean).unwrap();
    let l = mean_edge_length(&clean).unwrap();
    // noisy/manifest.json: "mean_edge_length": 0.1083660123786046.
    assert!((l / 0.1083660123786046 - 1.0).abs() < 1e-9, "{l}");
    for (mode, sigma, fraction, msae) in [
        (NoiseMode::Normal, 0.2, 0.3, 20.33),
        (NoiseMode::Isotropic, 0.2, 0.3, 25.07),
        (NoiseMode::Impulsive, 0.5, 0.1, 6.48),
    ] {
        let o = NoiseOptions {
            sigma,
            mode,
            fraction,
            seed: 1,
        };
        let noisy = add_noise(&clean, &o).unwrap();
        let r = tvdenoise::metrics::compare(&noisy, &clean).unwrap();
        eprintln!(
            "fandisk {mode:?} σ={sigma}: MSAE {:.3}° (harness {msae}°)",
            r.msae_deg
        );
        assert!((r.msae_deg - msae).abs() < 1.0, "{mode:?}: {r:?}");
    }
}
