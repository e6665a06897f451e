//! The vertex update: Sun et al.'s, and the weighted one that trusts the faces whose geometry
//! fits their filtered normal (`vertex_update::face_weight`, `trust_floors`).

use tvdenoise::denoise::{run, DenoiseOptions, Problem};
use tvdenoise::generate;
use tvdenoise::operators::{cross, norm, sub, V3};
use tvdenoise::topology::Topology;
use tvdenoise::vertex_update::{
    face_weight, step_weighted, trust_floors, update_vertices, TRUST_ANGLE_DEG, TRUST_FLOOR,
};

fn tilted(deg: f64) -> V3 {
    let t = deg.to_radians();
    [t.sin(), 0.0, t.cos()]
}

#[test]
fn a_face_weighs_by_how_well_it_fits_its_normal() {
    let up = [0.0, 0.0, 1.0];
    assert_eq!(face_weight(up, [0.0, 0.0, 2.0], 0.1), 1.0);
    // Either sign: the update is blind to it.
    assert_eq!(face_weight(up, [0.0, 0.0, -3.0], 0.1), 1.0);
    let at = face_weight(up, tilted(TRUST_ANGLE_DEG), 0.1);
    assert!((at - (-1.0f64).exp()).abs() < 1e-12, "{at}");
    assert_eq!(face_weight(up, tilted(60.0), TRUST_FLOOR), TRUST_FLOOR);
    // A floor of 1: Sun et al.'s weight, whatever the fit.
    assert_eq!(face_weight(up, tilted(80.0), 1.0), 1.0);
}

/// A sheet folded at a right angle, a floor (z = 0) and a wall (x = m), both exact, with the
/// filtered normals of their planes but one floor face along the fold, which took the wall's
/// normal (as a noisy crease face may). Sun et al.'s update pulls that face's vertices along
/// the floor to stand it up; the weighted one lets the floor faces, which fit their normals,
/// keep them where they are.
#[test]
fn a_face_with_the_other_planes_normal_cannot_bend_the_crease() {
    let (n, m) = (12usize, 6usize);
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64, j as f64);
            positions.push(if i <= m {
                [x, y, 0.0]
            } else {
                [m as f64, y, x - m as f64]
            });
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut faces = Vec::new();
    let mut normals = Vec::new();
    for j in 0..n {
        for i in 0..n {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            let n_plane = if i < m {
                [0.0, 0.0, 1.0]
            } else {
                [-1.0, 0.0, 0.0]
            };
            normals.push(n_plane);
            normals.push(n_plane);
        }
    }
    // The floor face along the fold at row 6 whose third vertex is off the fold: [(5,6),
    // (6,6), (6,7)] has two fold vertices; take [(5,6), (6,7), (5,7)], which has one, and the
    // other, whose floor vertex (5,6) it shares.
    let wrong = 2 * (6 * n + 5);
    normals[wrong] = [-1.0, 0.0, 0.0];
    let topo = Topology::new(positions.len(), &faces);
    let moved = |p: &[V3]| {
        p.iter()
            .zip(&positions)
            .map(|(a, b)| norm(sub(*a, *b)))
            .fold(0.0, f64::max)
    };
    let mut plain = positions.clone();
    update_vertices(&topo, &faces, &normals, None, &mut plain, 35);
    let floors = vec![TRUST_FLOOR; faces.len()];
    let mut weighted = positions.clone();
    update_vertices(&topo, &faces, &normals, Some(&floors), &mut weighted, 35);
    let (a, b) = (moved(&plain), moved(&weighted));
    assert!(
        b < 0.5 * a,
        "vertices moved off the exact sheet by {a:.4} (Sun et al.) and {b:.4} (weighted)"
    );
    // The weighted step with all floors 1 is Sun et al.'s step, bit for bit.
    let ones = vec![1.0; faces.len()];
    let (mut s1, mut s2) = (positions.clone(), positions.clone());
    tvdenoise::vertex_update::step(&topo, &faces, &normals, &plain, &mut s1);
    step_weighted(&topo, &faces, &normals, &ones, &plain, &mut s2);
    assert!(s1 == s2);
}

#[test]
fn the_weights_go_to_creases_of_flat_shapes_and_everywhere_under_impulsive_noise() {
    let cube = generate::cube(8);
    let topo = Topology::new(cube.n_vertices(), &cube.faces);
    let normals: Vec<V3> = cube
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| cube.positions[v as usize]);
            let g = cross(sub(b, a), sub(c, a));
            let l = norm(g);
            [g[0] / l, g[1] / l, g[2] / l]
        })
        .collect();
    assert!(trust_floors(&topo, &normals, 0.0, false).is_none());
    let all = trust_floors(&topo, &normals, 0.0, true).expect("impulsive");
    assert!(all.iter().all(|&f| f == TRUST_FLOOR));
    let flat = trust_floors(&topo, &normals, 1.0, false).expect("flat");
    let low = 1.0 - (1.0 - TRUST_FLOOR);
    assert!(flat.iter().all(|&f| f == low || f == 1.0));
    // A face touching a cube edge is in the crease band; one two cells or more from every
    // edge is not.
    let (lo, hi) = cube.bounding_box();
    let cell = (hi[0] - lo[0]) / 8.0;
    let from_edge = |p: V3| {
        let d: Vec<f64> = (0..3)
            .map(|k| (p[k] - lo[k]).min(hi[k] - p[k]) / cell)
            .collect();
        // Distance to the nearest edge: the second smallest coordinate distance.
        let mut d = d;
        d.sort_by(f64::total_cmp);
        d[1]
    };
    for (f, &fl) in cube.faces.iter().zip(&flat) {
        let near = f
            .iter()
            .map(|&v| from_edge(cube.positions[v as usize]))
            .fold(f64::INFINITY, f64::min);
        if near < 1e-9 {
            assert_eq!(fl, low, "a face on a cube edge");
        } else if near >= 2.0 - 1e-9 {
            assert_eq!(fl, 1.0, "a face inside a side");
        }
    }
    let half = trust_floors(&topo, &normals, 0.5, false).expect("half");
    assert!(half
        .iter()
        .any(|&f| (f - (1.0 - 0.5 * (1.0 - TRUST_FLOOR))).abs() < 1e-15));
}

/// Fandisk under σ = 0.3 along the normals: the noisiest crease faces take the other plane's
/// normal; with the weighted update the default gets below the best hand-tuned peer the issue
/// measured (L0 minimisation, 2.219°), with Sun et al.'s as published it does not.
#[test]
fn the_weighted_update_keeps_fandisk_creases_under_heavy_noise() {
    let (Some(noisy), Some(clean)) = (
        tvdenoise::testdata::shared_data("vertex_update", "noisy/fandisk_normal_s0.3.obj"),
        tvdenoise::testdata::shared_data("vertex_update", "clean/fandisk.obj"),
    ) else {
        return;
    };
    let noisy = tvdenoise::mesh::io::read_mesh(&noisy).expect("noisy");
    let clean = tvdenoise::mesh::io::read_mesh(&clean).expect("clean");
    let problem = Problem::new(&noisy, "fandisk").expect("problem");
    let msae = |trust_faces| {
        let opts = DenoiseOptions {
            trust_faces,
            ..DenoiseOptions::default()
        };
        let out = run(&problem, &opts, None, &mut |_| {})
            .expect("run")
            .into_mesh(&noisy);
        let a = tvdenoise::metrics::face_normal_angles(&out, &clean).expect("angles");
        a.iter().sum::<f64>() / a.len() as f64
    };
    let (weighted, plain) = (msae(true), msae(false));
    eprintln!("fandisk sigma 0.3: weighted {weighted:.4} deg, Sun et al. {plain:.4} deg");
    assert!(
        weighted < 2.219 && plain > weighted,
        "weighted {weighted} plain {plain}"
    );
}
