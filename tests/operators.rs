//! Sec. 3 operators: the adjoint identity of eq. (4) and the TV of eq. (6).

use tvdenoise::generate;
use tvdenoise::operators::{divergence, inner_q, inner_v, jump, total_variation, Geometry};
use tvdenoise::topology::Topology;

/// A tiny deterministic generator so the tests need no RNG crate.
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn setup(mesh: &tvdenoise::Mesh) -> (Topology, Geometry) {
    let t = Topology::new(mesh.n_vertices(), &mesh.faces);
    let g = Geometry::new(&t, &mesh.positions, &mesh.faces);
    (t, g)
}

/// Both sides of `(∇u, p)_Q = −(u, div p)_V` for random face and edge fields from `seed`.
fn adjoint_sides(t: &Topology, g: &Geometry, seed: u64) -> (f64, f64) {
    let mut s = seed;
    let u: Vec<[f64; 3]> = (0..t.n_faces)
        .map(|_| [lcg(&mut s), lcg(&mut s), lcg(&mut s)])
        .collect();
    let p: Vec<[f64; 3]> = (0..t.jump_edges.len())
        .map(|_| [lcg(&mut s), lcg(&mut s), lcg(&mut s)])
        .collect();
    let lhs = inner_q(g, &jump(t, &u), &p);
    let rhs = -inner_v(g, &u, &divergence(t, g, &p));
    (lhs, rhs)
}

#[test]
fn gradient_and_divergence_are_adjoint() {
    // (∇u, p)_Q = −(u, div p)_V for random u, p, on a closed and on an open mesh.
    let mut open = generate::sphere(6);
    open.faces.truncate(open.faces.len() - 17);
    for mesh in [generate::cad_part(6), open] {
        let (t, g) = setup(&mesh);
        let (lhs, rhs) = adjoint_sides(&t, &g, 7);
        assert!(
            (lhs - rhs).abs() <= 1e-12 * lhs.abs().max(1.0),
            "{lhs} vs {rhs}"
        );
        assert!(lhs.abs() > 1e-6, "the identity must not hold trivially");
    }
}

#[test]
fn adjoint_holds_with_flipped_faces() {
    // Inconsistent orientation makes σ_e = −1 on some edges; D stays the adjoint of −div.
    let mut mesh = generate::cube(4);
    for f in mesh.faces.iter_mut().step_by(5) {
        f.swap(1, 2);
    }
    let (t, g) = setup(&mesh);
    assert!(t.n_inconsistent_edges > 0);
    let (lhs, rhs) = adjoint_sides(&t, &g, 3);
    assert!((lhs - rhs).abs() <= 1e-12 * lhs.abs().max(1.0));
}

#[test]
fn tv_of_constant_field_is_zero_and_positive_otherwise() {
    let mesh = generate::cad_part(5);
    let (t, g) = setup(&mesh);
    let c = vec![[0.3, -0.2, 0.9]; t.n_faces];
    assert_eq!(total_variation(&t, &g, &c), 0.0);
    // The true normals of a box jump by √2 across each 90° crease: TV = √2 × crease length
    // plus the step's and bulge's contributions, so it is positive.
    assert!(total_variation(&t, &g, &g.normals) > 1.0);
}

#[test]
fn tv_of_cube_normals_is_sqrt2_times_edge_length() {
    // 12 creases of length 1, each a jump of √2 between perpendicular unit normals.
    let mesh = generate::cube(8);
    let (t, g) = setup(&mesh);
    let tv = total_variation(&t, &g, &g.normals);
    assert!((tv - 12.0 * 2f64.sqrt()).abs() < 1e-9, "tv = {tv}");
}
