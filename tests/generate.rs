//! The project's own shapes: the planar block, the torus, the capped cylinder, the surfaces of
//! revolution (cone, lens, bullet, shaft), the one-sided scan and the jitter that makes
//! irregular meshes.

use tvdenoise::generate;
use tvdenoise::operators::Geometry;
use tvdenoise::topology::Topology;
use tvdenoise::Mesh;

fn geometry(m: &Mesh) -> (Topology, Geometry) {
    let t = Topology::new(m.n_vertices(), &m.faces);
    let g = Geometry::new(&t, &m.positions, &m.faces);
    (t, g)
}

/// The squared lengths of face `f`'s three edges.
fn squared_edge_lengths(m: &Mesh, f: &[u32; 3]) -> [f64; 3] {
    let p = f.map(|v| m.positions[v as usize]);
    [0, 1, 2].map(|k| {
        let (u, w) = (p[k], p[(k + 1) % 3]);
        (u[0] - w[0]).powi(2) + (u[1] - w[1]).powi(2) + (u[2] - w[2]).powi(2)
    })
}

fn edge_length_cv(m: &Mesh) -> f64 {
    let mut l = Vec::new();
    for f in &m.faces {
        for k in 0..3 {
            let (a, b) = (
                m.positions[f[k] as usize],
                m.positions[f[(k + 1) % 3] as usize],
            );
            l.push(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt());
        }
    }
    let mean = l.iter().sum::<f64>() / l.len() as f64;
    let var = l.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / l.len() as f64;
    var.sqrt() / mean
}

#[test]
fn the_block_is_a_closed_box_of_planes() {
    let m = generate::block(10);
    // 20 × 10 × 6 squares, two triangles each.
    assert_eq!(m.n_faces(), 2 * 2 * (20 * 10 + 20 * 6 + 10 * 6));
    let (t, g) = geometry(&m);
    assert_eq!(t.n_boundary_edges, 0);
    assert_eq!(t.n_nonmanifold_edges, 0);
    assert!(tvdenoise::params::curved_share(&g.areas, &g.normals) < 1e-12);
    let (lo, hi) = m
        .positions
        .iter()
        .fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
            )
        });
    for (c, want) in [2.0, 1.0, 0.6].iter().enumerate() {
        assert!(
            (hi[c] - lo[c] - want).abs() < 1e-12,
            "side {c}: {}",
            hi[c] - lo[c]
        );
    }
}

#[test]
fn the_torus_is_closed_oriented_and_on_its_radii() {
    let (n, m, tube) = (30, 12, 0.4);
    let mesh = generate::torus(n, m, tube);
    assert_eq!(mesh.n_faces(), 2 * n * m);
    assert_eq!(mesh.n_vertices(), n * m);
    let (t, g) = geometry(&mesh);
    assert_eq!(t.n_boundary_edges, 0);
    assert_eq!(t.n_nonmanifold_edges, 0);
    // Euler characteristic 0 (genus 1): V − E + F.
    assert_eq!(
        mesh.n_vertices() as i64 - t.edges.len() as i64 + mesh.n_faces() as i64,
        0
    );
    for p in &mesh.positions {
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let d = ((rho - 1.0).powi(2) + p[2] * p[2]).sqrt();
        assert!((d - tube).abs() < 1e-12, "off the tube: {d}");
    }
    // Outward normals: every face normal points away from the tube's centre circle.
    for (f, nrm) in mesh.faces.iter().zip(&g.normals) {
        let c = f.iter().fold([0.0; 3], |a, &v| {
            let q = mesh.positions[v as usize];
            [a[0] + q[0] / 3.0, a[1] + q[1] / 3.0, a[2] + q[2] / 3.0]
        });
        let rho = (c[0] * c[0] + c[1] * c[1]).sqrt();
        let axis = [c[0] / rho, c[1] / rho, 0.0];
        let out = [c[0] - axis[0], c[1] - axis[1], c[2]];
        assert!(out[0] * nrm[0] + out[1] * nrm[1] + out[2] * nrm[2] > 0.0);
    }
}

#[test]
fn the_scan_is_the_bumpy_spheres_front_half_open_and_facing_one_way() {
    let (n, h, f) = (24, 0.03, 12.0);
    let whole = generate::bumpy_sphere(n, h, f);
    let scan = generate::scan(n, h, f);
    // Every vertex used, all in front, each one of the whole's.
    let (t, g) = geometry(&scan);
    let mut used = vec![false; scan.n_vertices()];
    for face in &scan.faces {
        for &v in face {
            used[v as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u), "unreferenced vertices");
    assert!(scan.positions.iter().all(|p| p[2] >= -1e-12));
    assert!(scan.positions.iter().all(|p| whole.positions.contains(p)));
    // About half the faces, open along one rim, manifold.
    let half = whole.n_faces() as f64 / 2.0;
    assert!(
        (scan.n_faces() as f64 - half).abs() < 0.1 * half,
        "{}",
        scan.n_faces()
    );
    assert!(t.n_boundary_edges > 0);
    assert_eq!(t.n_nonmanifold_edges, 0);
    assert_eq!(
        scan.n_vertices() as i64 - t.edges.len() as i64 + scan.n_faces() as i64,
        1
    );
    // It faces one way (a hemisphere reads 0.5), where the whole sphere reads 0.
    let facing = tvdenoise::params::facing(&g.areas, &g.normals);
    assert!((facing - 0.5).abs() < 0.05, "{facing}");
    let (_, gw) = geometry(&whole);
    assert!(tvdenoise::params::facing(&gw.areas, &gw.normals) < 1e-9);
}

#[test]
fn the_cylinder_is_closed_oriented_and_free_of_slivers() {
    let mesh = generate::cylinder(48, 12, 1.0, 2.0);
    let (t, g) = geometry(&mesh);
    assert_eq!(t.n_boundary_edges, 0);
    assert_eq!(t.n_nonmanifold_edges, 0);
    assert_eq!(t.n_inconsistent_edges, 0);
    // Euler characteristic 2 (a sphere's topology).
    assert_eq!(
        mesh.n_vertices() as i64 - t.edges.len() as i64 + mesh.n_faces() as i64,
        2
    );
    for (f, n) in mesh.faces.iter().zip(&g.normals) {
        let c = f.iter().fold([0.0; 3], |a, &v| {
            let q = mesh.positions[v as usize];
            [a[0] + q[0] / 3.0, a[1] + q[1] / 3.0, a[2] + q[2] / 3.0]
        });
        let out = if n[2].abs() > 0.5 {
            [0.0, 0.0, c[2]]
        } else {
            [c[0], c[1], 0.0]
        };
        assert!(
            out[0] * n[0] + out[1] * n[1] + out[2] * n[2] > 0.0,
            "inward face at {c:?}"
        );
        let rho = (c[0] * c[0] + c[1] * c[1]).sqrt();
        assert!(rho <= 1.0 + 1e-12 && c[2].abs() <= 1.0 + 1e-12);
    }
    // The caps' rings thin out with the radius: no triangle much worse than the side's.
    let worst = mesh
        .faces
        .iter()
        .zip(&g.areas)
        .map(|(f, a)| {
            let l = squared_edge_lengths(&mesh, f)
                .into_iter()
                .fold(0.0, f64::max);
            l / (a * 4.0 / 3f64.sqrt())
        })
        .fold(0.0, f64::max);
    assert!(worst < 5.0, "aspect {worst}");
}

#[test]
fn jitter_makes_irregular_triangles_and_keeps_planes_and_creases() {
    let cube = generate::cube(14);
    let j = generate::jitter(&cube, 0.35, 5);
    assert_eq!(j.faces, cube.faces);
    let (cv0, cv1) = (edge_length_cv(&cube), edge_length_cv(&j));
    eprintln!("edge length variation: lattice {cv0:.3}, jittered {cv1:.3}");
    assert!(cv1 > cv0 + 0.08, "{cv0} -> {cv1}");
    let (_, g0) = geometry(&cube);
    let (_, g1) = geometry(&j);
    // Planes stay planes: every face keeps its normal (within the 2.6° the jitter allows, in
    // fact exactly, as the moves are in-plane), and the cube stays all planes.
    for (a, b) in g0.normals.iter().zip(&g1.normals) {
        let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        assert!(d > 1.0 - 1e-9, "a face turned: cos {d}");
    }
    assert!(tvdenoise::params::curved_share(&g1.areas, &g1.normals) < 1e-12);
    assert_eq!(g1.n_degenerate_faces, 0);
    // Crease and corner vertices (on two or three faces of the cube) stay where they were.
    for (p, q) in cube.positions.iter().zip(&j.positions) {
        let on_side = p
            .iter()
            .filter(|c| **c < 1e-12 || (**c - 1.0).abs() < 1e-12)
            .count();
        if on_side >= 2 {
            assert_eq!(p, q, "a crease vertex moved");
        }
    }
    // Seeded: the same seed gives the same mesh, another seed another one.
    assert_eq!(generate::jitter(&cube, 0.35, 5).positions, j.positions);
    assert_ne!(generate::jitter(&cube, 0.35, 6).positions, j.positions);
    // No jitter, no change.
    assert_eq!(generate::jitter(&cube, 0.0, 5).positions, cube.positions);
}

#[test]
fn jitter_moves_smooth_regions_in_their_tangent_plane() {
    let sphere = generate::sphere(32);
    let j = generate::jitter(&sphere, 0.35, 3);
    // Radial distance changes only to second order (tangent moves of ~0.35 edge lengths).
    let h = 2.0 / 32.0;
    let mut moved = 0;
    for (p, q) in sphere.positions.iter().zip(&j.positions) {
        let r = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((r(q) - r(p)).abs() < 0.1 * h, "{} vs {}", r(q), r(p));
        if p != q {
            moved += 1;
        }
    }
    assert!(
        moved * 2 > sphere.n_vertices(),
        "{moved} of {}",
        sphere.n_vertices()
    );
}

/// Volume enclosed by a closed mesh (positive when it is oriented outwards).
fn volume(m: &Mesh) -> f64 {
    m.faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| m.positions[v as usize]);
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0
        })
        .sum()
}

#[test]
fn the_uv_sphere_is_a_closed_outward_latitude_longitude_grid_on_the_unit_sphere() {
    let n = 12;
    let mesh = generate::uv_sphere(n);
    let (t, g) = geometry(&mesh);
    // 2n around each of n − 1 rings, and the two poles; 4n(n − 1) faces.
    assert_eq!(mesh.n_vertices(), 2 * n * (n - 1) + 2);
    assert_eq!(mesh.n_faces(), 4 * n * (n - 1));
    assert_eq!(t.n_boundary_edges, 0);
    assert_eq!(t.n_nonmanifold_edges, 0);
    assert_eq!(t.n_inconsistent_edges, 0);
    assert_eq!(
        mesh.n_vertices() as i64 - t.edges.len() as i64 + mesh.n_faces() as i64,
        2
    );
    for p in &mesh.positions {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((r - 1.0).abs() < 1e-12, "{p:?}");
    }
    for (f, nrm) in mesh.faces.iter().zip(&g.normals) {
        let c = f.iter().fold([0.0; 3], |a, &v| {
            let q = mesh.positions[v as usize];
            [a[0] + q[0], a[1] + q[1], a[2] + q[2]]
        });
        assert!(
            c[0] * nrm[0] + c[1] * nrm[1] + c[2] * nrm[2] > 0.0,
            "inward face {f:?}"
        );
    }
    // A unit sphere's volume, from below (the inscribed polyhedron).
    let v = volume(&mesh);
    let ball = 4.0 / 3.0 * std::f64::consts::PI;
    assert!(v < ball && v > 0.9 * ball, "{v}");
}

#[test]
fn the_surfaces_of_revolution_are_closed_outward_and_well_shaped() {
    use std::f64::consts::PI;
    // Lens: two caps of a sphere of radius 1.5, each of height 1.5 − √1.25.
    let cap = 1.5 - 1.25f64.sqrt();
    let shapes = [
        ("cone", generate::cone(0.04), PI / 3.0),
        (
            "lens",
            generate::lens(0.04),
            2.0 * PI * cap * cap * (4.5 - cap) / 3.0,
        ),
        ("bullet", generate::bullet(0.04), 2.0 * PI / 3.0 + PI),
        ("shaft", generate::shaft(0.04), PI * 0.8 * (1.0 + 0.36)),
    ];
    for (name, mesh, exact) in shapes {
        let (t, g) = geometry(&mesh);
        assert_eq!(t.n_boundary_edges, 0, "{name}");
        assert_eq!(t.n_nonmanifold_edges, 0, "{name}");
        assert_eq!(t.n_inconsistent_edges, 0, "{name}");
        assert_eq!(
            mesh.n_vertices() as i64 - t.edges.len() as i64 + mesh.n_faces() as i64,
            2,
            "{name}: not a sphere's topology"
        );
        // Outward, and the polyhedron is within 1% of the solid it samples (inscribed rings).
        let v = volume(&mesh);
        assert!(v > 0.0, "{name}: inward");
        assert!((v / exact - 1.0).abs() < 0.01, "{name}: {v} vs {exact}");
        // Triangles about the edge length asked for, none thin: rings whose counts follow the
        // radius, and no slivers at the poles.
        let quality = mesh
            .faces
            .iter()
            .zip(&g.areas)
            .map(|(f, a)| {
                let l2: f64 = squared_edge_lengths(&mesh, f).iter().sum();
                4.0 * 3f64.sqrt() * a / l2
            })
            .fold(f64::INFINITY, f64::min);
        assert!(quality > 0.45, "{name}: a triangle of quality {quality}");
        assert!(edge_length_cv(&mesh) < 0.25, "{name}: uneven edges");
    }
    // Finer edges, more faces (about 1/h²).
    let (coarse, fine) = (generate::cone(0.08), generate::cone(0.04));
    let ratio = fine.n_faces() as f64 / coarse.n_faces() as f64;
    assert!((3.5..4.5).contains(&ratio), "{ratio}");
}

#[test]
fn a_profile_run_either_way_gives_the_same_outward_surface() {
    use generate::ProfilePiece::Line;
    let down = [Line([0.0, 1.0], [1.0, 0.0]), Line([1.0, 0.0], [0.0, 0.0])];
    let up = [Line([0.0, 0.0], [1.0, 0.0]), Line([1.0, 0.0], [0.0, 1.0])];
    let (a, b) = (
        generate::revolution(&down, 0.05),
        generate::revolution(&up, 0.05),
    );
    assert!(volume(&a) > 0.0 && volume(&b) > 0.0);
    assert!((volume(&a) / volume(&b) - 1.0).abs() < 0.02);
    // The sharp rim is kept: a ring of vertices lies exactly on it.
    let on_rim = |m: &Mesh| {
        m.positions
            .iter()
            .filter(|p| p[2].abs() < 1e-12 && ((p[0].hypot(p[1])) - 1.0).abs() < 1e-12)
            .count()
    };
    assert!(on_rim(&a) >= 100 && on_rim(&b) >= 100);
}
