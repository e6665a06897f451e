//! Meshes of several parts: each large part denoised with its own default parameters.

use tvdenoise::denoise::{run, DenoiseOptions, Problem};
use tvdenoise::generate;
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::parts::{Prepared, MIN_PART_FACES};
use tvdenoise::Mesh;

/// `a` then `b` moved by `shift` along x, in one mesh; one more vertex in no face at the end.
fn side_by_side(a: &Mesh, b: &Mesh, shift: f64) -> Mesh {
    let mut m = generate::side_by_side(a, b, shift);
    m.positions.push([0.5, 7.0, -3.0]);
    m
}

/// Vertices `[v0, v1)` and faces `[f0, f1)` of `m` as a mesh of their own.
fn piece(m: &Mesh, v0: usize, v1: usize, f0: usize, f1: usize) -> Mesh {
    Mesh::new(
        m.positions[v0..v1].to_vec(),
        m.faces[f0..f1]
            .iter()
            .map(|f| f.map(|v| v - v0 as u32))
            .collect(),
    )
}

fn msae(out: &[[f64; 3]], faces: &[[u32; 3]], clean: &Mesh) -> f64 {
    let m = Mesh::new(out.to_vec(), faces.to_vec());
    let c = Mesh::new(clean.positions.clone(), faces.to_vec());
    let a = tvdenoise::metrics::face_normal_angles(&m, &c).expect("angles");
    a.iter().sum::<f64>() / a.len() as f64
}

#[test]
fn a_sphere_beside_a_cube_gets_the_parameters_of_each() {
    let (sphere, cube) = (generate::sphere(12), generate::cube(10));
    assert!(sphere.faces.len() >= MIN_PART_FACES && cube.faces.len() >= MIN_PART_FACES);
    let clean = side_by_side(&sphere, &cube, 3.0);
    let mut noisy = add_noise(
        &clean,
        &NoiseOptions {
            sigma: 0.2,
            mode: NoiseMode::Normal,
            fraction: 0.1,
            seed: 2,
        },
    )
    .expect("noise");
    let loose = noisy.n_vertices() - 1;
    noisy.positions[loose] = clean.positions[loose];
    let opts = DenoiseOptions::default();
    let prepared = Prepared::new(&noisy, "combined", &opts).expect("prepare");
    assert_eq!(prepared.n_parts(), 2);
    let out = prepared.run(&opts, None, &mut |_| {}).expect("run");
    let parts = &out.report.parts;
    assert_eq!(parts.len(), 2);
    assert_eq!(parts[0].n_faces, sphere.faces.len());
    assert_eq!(parts[1].n_faces, cube.faces.len());
    assert!(parts[0].surface.starts_with("smooth"), "{:?}", parts[0]);
    assert!(
        parts[1].surface.starts_with("piecewise-flat"),
        "{:?}",
        parts[1]
    );
    assert_eq!(out.report.n_faces, noisy.faces.len());
    assert_eq!(out.report.n_vertices, noisy.n_vertices());
    assert_eq!(out.report.n_unreferenced_vertices, 1);
    assert_eq!(out.positions[loose], noisy.positions[loose]);

    // Each part as it comes out of a file of its own, bit for bit.
    let (nv, nf) = (sphere.n_vertices(), sphere.faces.len());
    let alone = |m: Mesh| {
        let p = Problem::new(&m, "part").expect("problem");
        run(&p, &opts, None, &mut |_| {}).expect("run").positions
    };
    let s = alone(piece(&noisy, 0, nv, 0, nf));
    let c = alone(piece(&noisy, nv, loose, nf, noisy.faces.len()));
    assert!(
        s == out.positions[..nv],
        "the sphere differs from its own run"
    );
    assert!(
        c == out.positions[nv..loose],
        "the cube differs from its own run"
    );

    // The whole mesh read as one: the sphere's smooth statistics led, the cube lost its
    // creases.
    let whole = Problem::new(&noisy, "whole").expect("problem");
    let one = run(&whole, &opts, None, &mut |_| {}).expect("run");
    let cube_faces = &noisy.faces[nf..];
    let cube_clean = Mesh::new(clean.positions.clone(), noisy.faces.clone());
    let (apart, together) = (
        msae(&out.positions, cube_faces, &cube_clean),
        msae(&one.positions, cube_faces, &cube_clean),
    );
    assert!(
        apart < 0.5 * together,
        "cube MSAE {apart:.3} deg apart, {together:.3} deg with the sphere"
    );
}

#[test]
fn small_parts_and_given_parameters_keep_the_mesh_whole() {
    let sphere = generate::sphere(12);
    let tiny = generate::cube(2);
    assert!(tiny.faces.len() < MIN_PART_FACES);
    let m = side_by_side(&sphere, &tiny, 3.0);
    let opts = DenoiseOptions::default();
    let p = Prepared::new(&m, "m", &opts).expect("prepare");
    assert!(matches!(p, Prepared::Whole(_)));
    let out = p.run(&opts, None, &mut |_| {}).expect("run");
    assert!(out.report.parts.is_empty());
    // Two large parts, α and r given: the paper's one problem.
    let two = side_by_side(&sphere, &generate::cube(10), 3.0);
    let given = DenoiseOptions {
        alpha: Some(100.0),
        r: Some(0.5),
        ..DenoiseOptions::default()
    };
    assert!(matches!(
        Prepared::new(&two, "m", &given).expect("prepare"),
        Prepared::Whole(_)
    ));
    assert_eq!(
        Prepared::new(&two, "m", &opts).expect("prepare").n_parts(),
        2
    );
}

#[test]
fn a_bad_mesh_is_refused_before_it_is_split() {
    let mut m = side_by_side(&generate::sphere(12), &generate::cube(10), 3.0);
    m.positions[5][1] = f64::NAN;
    let e = Prepared::new(&m, "bad.obj", &DenoiseOptions::default()).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("bad.obj") && text.contains("vertex 5"),
        "{text}"
    );
}
