//! Meshes the project makes itself: test shapes with known clean geometry, the default input
//! in `data/`, and large meshes for the benchmarks.
//!
//! All shapes start from the surface of a box lattice `[0,nx]×[0,ny]×[0,nz]` (each side a grid
//! of squares split into two triangles, diagonals alternating), which gives a closed,
//! consistently oriented (outward) manifold with near-uniform triangles. Positions are then
//! mapped onto the target shape.

use crate::mesh::Mesh;
use std::collections::HashMap;

/// The closed surface of the lattice box `[0,nx]×[0,ny]×[0,nz]`, outward oriented; positions
/// are the integer lattice coordinates.
pub fn lattice_box(nx: usize, ny: usize, nz: usize) -> Mesh {
    let n = [nx.max(1), ny.max(1), nz.max(1)];
    let mut index: HashMap<[usize; 3], u32> = HashMap::new();
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut vid = |p: [usize; 3], positions: &mut Vec<[f64; 3]>| -> u32 {
        *index.entry(p).or_insert_with(|| {
            positions.push([p[0] as f64, p[1] as f64, p[2] as f64]);
            (positions.len() - 1) as u32
        })
    };
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for side in [0, n[a]] {
            for u in 0..n[b] {
                for v in 0..n[c] {
                    let corner = |du: usize, dv: usize| {
                        let mut p = [0usize; 3];
                        p[a] = side;
                        p[b] = u + du;
                        p[c] = v + dv;
                        p
                    };
                    let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    let mut ids = q.map(|p| vid(p, &mut positions));
                    // e_b × e_c = e_a: counter-clockwise in (b, c) faces +a.
                    if side == 0 {
                        ids.reverse();
                    }
                    if (u + v) % 2 == 0 {
                        faces.push([ids[0], ids[1], ids[2]]);
                        faces.push([ids[0], ids[2], ids[3]]);
                    } else {
                        faces.push([ids[0], ids[1], ids[3]]);
                        faces.push([ids[1], ids[2], ids[3]]);
                    }
                }
            }
        }
    }
    Mesh::new(positions, faces)
}

/// A 2 × 1 × 0.6 block of planes only (the [`cad_part`] without its step and bulge); `n`
/// grid cells per unit length.
pub fn block(n: usize) -> Mesh {
    let n = n.max(2);
    let (nx, ny, nz) = (2 * n, n, (3 * n).div_ceil(5));
    let mut m = lattice_box(nx, ny, nz);
    let s = 1.0 / n as f64;
    for p in &mut m.positions {
        *p = [p[0] * s, p[1] * s, p[2] * s];
    }
    m
}

/// A cube of side 1 with `n × n` squares per side (`12 n²` faces, `6 n² + 2` vertices).
pub fn cube(n: usize) -> Mesh {
    let mut m = lattice_box(n, n, n);
    let s = 1.0 / n.max(1) as f64;
    for p in &mut m.positions {
        *p = [p[0] * s, p[1] * s, p[2] * s];
    }
    m
}

/// A unit sphere: the cube lattice projected radially (smooth, no features).
pub fn sphere(n: usize) -> Mesh {
    let mut m = lattice_box(n, n, n);
    let h = n.max(1) as f64 / 2.0;
    for p in &mut m.positions {
        let q = [p[0] - h, p[1] - h, p[2] - h];
        let l = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        *p = [q[0] / l, q[1] / l, q[2] / l];
    }
    m
}

/// A unit sphere as a latitude-longitude ("UV") mesh: `2n` vertices around each of `n − 1`
/// rings between two poles, each quad of the grid split into two triangles and a fan at each
/// pole; outward oriented. The sphere most modelling tools make: its triangles are long and
/// thin near the poles, unlike [`sphere`]'s near-uniform ones.
pub fn uv_sphere(n: usize) -> Mesh {
    use std::f64::consts::PI;
    let (around, rings) = (2 * n.max(2), n.max(2) - 1);
    let mut positions = vec![[0.0, 0.0, 1.0]];
    for i in 1..=rings {
        let phi = PI * i as f64 / (rings + 1) as f64;
        for j in 0..around {
            let theta = 2.0 * PI * j as f64 / around as f64;
            positions.push([phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos()]);
        }
    }
    positions.push([0.0, 0.0, -1.0]);
    let south = (positions.len() - 1) as u32;
    let at = |i: usize, j: usize| (1 + i * around + j % around) as u32;
    let mut faces = Vec::with_capacity(2 * around * rings);
    for j in 0..around {
        faces.push([0, at(0, j), at(0, j + 1)]);
    }
    for i in 0..rings - 1 {
        for j in 0..around {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    for j in 0..around {
        faces.push([south, at(rings - 1, j + 1), at(rings - 1, j)]);
    }
    Mesh::new(positions, faces)
}

/// A smooth shape with detail: the unit [`sphere`] with its radius modulated by
/// `1 + h (sin f x sin f y sin f z + ½ sin(2.3 f y + 1) cos(1.7 f z))`, bumps about `π / f`
/// wide and `h` high. Stands for organic, scanned-like surfaces whose detail must survive.
pub fn bumpy_sphere(n: usize, height: f64, frequency: f64) -> Mesh {
    let mut m = sphere(n);
    let (h, f) = (height, frequency);
    for p in &mut m.positions {
        let b = 1.0
            + h * ((f * p[0]).sin() * (f * p[1]).sin() * (f * p[2]).sin()
                + 0.5 * (2.3 * f * p[1] + 1.0).sin() * (1.7 * f * p[2]).cos());
        *p = [p[0] * b, p[1] * b, p[2] * b];
    }
    m
}

/// The faces of `mesh` whose vertices all satisfy `keep`, alone ([`Mesh::sub_mesh`]).
pub fn faces_where(mesh: &Mesh, keep: impl Fn(&[f64; 3]) -> bool) -> Mesh {
    let faces: Vec<u32> = (0..mesh.faces.len() as u32)
        .filter(|&f| {
            mesh.faces[f as usize]
                .iter()
                .all(|&v| keep(&mesh.positions[v as usize]))
        })
        .collect();
    mesh.sub_mesh(&faces).0
}

/// A single-view scan's kind of surface: the front half (z ≥ 0) of a [`bumpy_sphere`], open
/// along its rim. Its normals fill one hemisphere of directions only, as a scanned face's or
/// relief's do (see [`crate::params::facing`]).
pub fn scan(n: usize, height: f64, frequency: f64) -> Mesh {
    faces_where(&bumpy_sphere(n, height, frequency), |p| p[2] >= -1e-12)
}

/// A torus of radii 1 (centre to tube centre) and `tube`, as `n` × `m` quads split in two
/// (`n` around the axis, `m` around the tube): a plain surface whose curvature varies, and is
/// negative on the inner side, where a sphere's is one constant. Faces = 2 n m.
pub fn torus(n: usize, m: usize, tube: f64) -> Mesh {
    let (n, m) = (n.max(3), m.max(3));
    let mut positions = Vec::with_capacity(n * m);
    for i in 0..n {
        let u = std::f64::consts::TAU * i as f64 / n as f64;
        for j in 0..m {
            let v = std::f64::consts::TAU * j as f64 / m as f64;
            let w = 1.0 + tube * v.cos();
            positions.push([w * u.cos(), w * u.sin(), tube * v.sin()]);
        }
    }
    let id = |i: usize, j: usize| ((i % n) * m + j % m) as u32;
    let mut faces = Vec::with_capacity(2 * n * m);
    for i in 0..n {
        for j in 0..m {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh::new(positions, faces)
}

/// A closed capped cylinder of `radius` and `height` about the z axis: `n` vertices around,
/// `m` quads up the side (split in two), and flat caps of concentric rings whose vertex counts
/// fall in proportion to their radius (about equilateral triangles, no slivers at the centre).
/// A CAD shape whose smooth curved side is most of it: two sharp rims, no other feature.
pub fn cylinder(n: usize, m: usize, radius: f64, height: f64) -> Mesh {
    use std::f64::consts::TAU;
    let (n, m) = (n.max(6), m.max(1));
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let rings: Vec<Vec<u32>> = (0..=m)
        .map(|j| {
            ring(
                &mut positions,
                radius,
                n,
                height * (j as f64 / m as f64 - 0.5),
                0.0,
            )
        })
        .collect();
    for j in 0..m {
        band(&mut faces, &rings[j], &rings[j + 1], true, [0.0; 2]);
    }
    let edge = TAU * radius / n as f64;
    let steps = ((radius / edge).round() as usize).max(1);
    for top in [false, true] {
        let z = if top { 0.5 * height } else { -0.5 * height };
        let mut outer = if top {
            rings[m].clone()
        } else {
            rings[0].clone()
        };
        for k in (1..steps).rev() {
            let count = ((n * k) as f64 / steps as f64).round().max(6.0) as usize;
            let inner = ring(
                &mut positions,
                radius * k as f64 / steps as f64,
                count,
                z,
                0.5 * (k % 2) as f64,
            );
            band(&mut faces, &outer, &inner, top, [0.0; 2]);
            outer = inner;
        }
        let centre = positions.len() as u32;
        positions.push([0.0, 0.0, z]);
        for i in 0..outer.len() {
            let (a, b) = (outer[i], outer[(i + 1) % outer.len()]);
            faces.push(if top { [a, b, centre] } else { [a, centre, b] });
        }
    }
    Mesh::new(positions, faces)
}

/// Appends a closed ring of `count` vertices of radius `r` about the z axis at height `z`,
/// turned by `phase` of a step, and returns their indices.
fn ring(positions: &mut Vec<[f64; 3]>, r: f64, count: usize, z: f64, phase: f64) -> Vec<u32> {
    use std::f64::consts::TAU;
    let first = positions.len() as u32;
    for i in 0..count {
        let a = TAU * (i as f64 + phase) / count as f64;
        positions.push([r * a.cos(), r * a.sin(), z]);
    }
    (first..first + count as u32).collect()
}

/// Triangulates the band between two closed rings, advancing on whichever is behind; `up`
/// orients it outwards when `b` lies above (a side) or inside (a cap, seen from outside) `a`.
/// `phases` are the rings' turns in steps (as given to [`ring`]) that the advance allows for;
/// the cylinder passes zeros whatever its rings' turns (its meshes stay as they were).
fn band(faces: &mut Vec<[u32; 3]>, a: &[u32], b: &[u32], up: bool, phases: [f64; 2]) {
    let (na, nb) = (a.len(), b.len());
    let (mut i, mut j) = (0, 0);
    // Where the next vertex of each ring lies, in turns.
    let next_a = |i: usize| (i as f64 + 1.0 + phases[0]) / na as f64;
    let next_b = |j: usize| (j as f64 + 1.0 + phases[1]) / nb as f64;
    while i < na || j < nb {
        let t = if j >= nb || (i < na && next_a(i) <= next_b(j)) {
            i += 1;
            [a[(i - 1) % na], a[i % na], b[j % nb]]
        } else {
            j += 1;
            [a[i % na], b[j % nb], b[(j - 1) % nb]]
        };
        faces.push(if up { t } else { [t[0], t[2], t[1]] });
    }
}

/// One piece of the profile of a [`revolution`]: a point `[ρ, z]` is at distance ρ from the
/// z axis, at height z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProfilePiece {
    /// A straight segment from the first point to the second.
    Line([f64; 2], [f64; 2]),
    /// A circular arc about `centre` of `radius`, from angle `from` to angle `to` (radians,
    /// measured from the +ρ direction towards +z).
    Arc {
        centre: [f64; 2],
        radius: f64,
        from: f64,
        to: f64,
    },
}

impl ProfilePiece {
    fn length(&self) -> f64 {
        match *self {
            ProfilePiece::Line(a, b) => (b[0] - a[0]).hypot(b[1] - a[1]),
            ProfilePiece::Arc {
                radius, from, to, ..
            } => radius * (to - from).abs(),
        }
    }

    /// The point at arc-length fraction `t` in [0, 1].
    fn at(&self, t: f64) -> [f64; 2] {
        match *self {
            ProfilePiece::Line(a, b) => [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t],
            ProfilePiece::Arc {
                centre,
                radius,
                from,
                to,
            } => {
                let a = from + (to - from) * t;
                [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
            }
        }
    }
}

/// The closed surface made by turning a profile about the z axis, with edges of about `edge`:
/// the profile (connected pieces from one pole, ρ = 0, to the other, ρ > 0 between) is sampled
/// evenly by arc length within each piece, keeping the corners between pieces, which become
/// the shape's sharp rims; each sample is a ring of vertices about as far apart as the samples
/// (at least 6), each pole one vertex. Outward oriented. The rings' counts fall with the
/// radius, so the triangles stay near equilateral except the fans at the poles.
pub fn revolution(profile: &[ProfilePiece], edge: f64) -> Mesh {
    use std::f64::consts::TAU;
    let edge = edge.max(1e-6);
    let mut samples: Vec<[f64; 2]> = Vec::new();
    for piece in profile {
        let steps = ((piece.length() / edge).round() as usize).max(1);
        samples.extend((0..steps).map(|k| piece.at(k as f64 / steps as f64)));
    }
    if let Some(last) = profile.last() {
        samples.push(last.at(1.0));
    }
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut previous: Vec<u32> = Vec::new();
    let mut previous_phase = 0.0;
    for (k, &[rho, z]) in samples.iter().enumerate() {
        let phase = 0.5 * (k % 2) as f64;
        let current = if rho <= 1e-12 {
            positions.push([0.0, 0.0, z]);
            vec![positions.len() as u32 - 1]
        } else {
            let count = ((TAU * rho / edge).round() as usize).max(6);
            ring(&mut positions, rho, count, z, phase)
        };
        match (previous.len(), current.len()) {
            (0, _) => {}
            (1, _) | (_, 1) => {
                // A pole: a fan from its vertex to the ring.
                let (pole, ring, first) = if previous.len() == 1 {
                    (previous[0], &current, true)
                } else {
                    (current[0], &previous, false)
                };
                for i in 0..ring.len() {
                    let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                    faces.push(if first { [pole, b, a] } else { [a, b, pole] });
                }
            }
            _ => band(
                &mut faces,
                &previous,
                &current,
                true,
                [previous_phase, phase],
            ),
        }
        previous = current;
        previous_phase = phase;
    }
    let mut mesh = Mesh::new(positions, faces);
    // A profile run the other way round gives an inward surface: turn it outwards.
    let volume: f64 = mesh
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| mesh.positions[v as usize]);
            a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0])
        })
        .sum();
    if volume < 0.0 {
        for f in &mut mesh.faces {
            f.swap(1, 2);
        }
    }
    mesh
}

/// A cone of base radius 1 and height 1 on a flat base: a curved side whose curvature grows
/// towards the apex (a point where it is not smooth), a sharp 45°/90° rim, and a plane.
pub fn cone(edge: f64) -> Mesh {
    use ProfilePiece::Line;
    revolution(
        &[Line([0.0, 1.0], [1.0, 0.0]), Line([1.0, 0.0], [0.0, 0.0])],
        edge,
    )
}

/// A lens: two spherical caps of radius 1.5 meeting at a sharp rim of radius 1 (a 96° crease).
/// Smooth but for that one crease.
pub fn lens(edge: f64) -> Mesh {
    let radius = 1.5f64;
    let d = (radius * radius - 1.0).sqrt();
    let rim = d.atan2(1.0);
    let half_pi = std::f64::consts::FRAC_PI_2;
    revolution(
        &[
            ProfilePiece::Arc {
                centre: [0.0, -d],
                radius,
                from: half_pi,
                to: rim,
            },
            ProfilePiece::Arc {
                centre: [0.0, d],
                radius,
                from: -rim,
                to: -half_pi,
            },
        ],
        edge,
    )
}

/// A bullet: a hemisphere of radius 1 on a cylinder of height 1 (joined smoothly), on a flat
/// base (a sharp 90° rim).
pub fn bullet(edge: f64) -> Mesh {
    use ProfilePiece::{Arc, Line};
    revolution(
        &[
            Arc {
                centre: [0.0, 1.0],
                radius: 1.0,
                from: std::f64::consts::FRAC_PI_2,
                to: 0.0,
            },
            Line([1.0, 1.0], [1.0, 0.0]),
            Line([1.0, 0.0], [0.0, 0.0]),
        ],
        edge,
    )
}

/// A stepped shaft: a cylinder of radius 1 and height 0.8 under one of radius 0.6 and height
/// 0.8, with flat ends and a flat shoulder: two curved sides, three planes, four sharp rims
/// (one of them concave).
pub fn shaft(edge: f64) -> Mesh {
    use ProfilePiece::Line;
    revolution(
        &[
            Line([0.0, 1.6], [0.6, 1.6]),
            Line([0.6, 1.6], [0.6, 0.8]),
            Line([0.6, 0.8], [1.0, 0.8]),
            Line([1.0, 0.8], [1.0, 0.0]),
            Line([1.0, 0.0], [0.0, 0.0]),
        ],
        edge,
    )
}

/// A CAD-like part: a 2 × 1 × 0.6 block with sharp 90° creases, a shallow step across the top
/// (a rise of half a grid cell over one cell, two ~27° creases) and a smooth bulge on the
/// front side. `n` is the number of grid cells per unit length (faces ≈ 2·(2·1 + 2·0.6 +
/// 1·0.6)·n²·2 ≈ 15.2 n²).
pub fn cad_part(n: usize) -> Mesh {
    let n = n.max(4);
    let (nx, ny, nz) = (2 * n, n, (3 * n).div_ceil(5));
    let mut m = lattice_box(nx, ny, nz);
    let cell = 1.0 / n as f64;
    let (lx, ly, lz) = (nx as f64 * cell, ny as f64 * cell, nz as f64 * cell);
    let step_at = (nx / 2) as f64; // lattice x where the step starts
    for p in &mut m.positions {
        let (i, j, k) = (p[0], p[1], p[2]);
        let mut x = i * cell;
        let y = j * cell;
        let mut z = k * cell;
        // Shallow step on the top: the right half is raised by half a cell, over one cell.
        if k as usize == nz {
            let t = (i - step_at).clamp(0.0, 1.0);
            z += 0.5 * cell * t;
        }
        // The side walls under the raised half follow the top edge so the part stays closed.
        if (k as usize) < nz && k > 0.0 && i > step_at {
            let t = (i - step_at).clamp(0.0, 1.0);
            z += 0.5 * cell * t * (k / nz as f64);
        }
        // Smooth bulge on the front side (y = 0), vanishing at its border.
        if j == 0.0 {
            let (u, v) = (x / lx, z / lz.max(1e-12));
            let b =
                (std::f64::consts::PI * u).sin() * (std::f64::consts::PI * v.clamp(0.0, 1.0)).sin();
            *p = [x, -0.15 * b, z];
            continue;
        }
        x = x.min(lx);
        z = z.max(0.0);
        *p = [x, y.min(ly), z];
    }
    m
}

/// The CAD-like part sized to about `target_faces` faces (for benchmarks).
pub fn cad_part_with_faces(target_faces: usize) -> Mesh {
    let n = ((target_faces as f64 / 15.2).sqrt().round() as usize).max(4);
    cad_part(n)
}

/// Moves the vertices of `mesh` along its surface by a Gaussian of `amount` × the mean edge
/// length (seeded: the same mesh everywhere), which turns the lattice's near-uniform triangles
/// into irregular ones (edge lengths vary by ±28% at 0.35) while keeping every plane a plane
/// and every crease where it was: a vertex inside a plane moves within it, one on a smooth
/// region (incident normals within 8° of their mean) moves in its tangent plane, and crease
/// and corner vertices stay. Moves that would tilt a face by more than 8° (only faces on a
/// smooth region can tilt at all) or make it thin
/// (quality `4√3 A / Σ l²` below 0.2, or below the face's own) are halved, then taken back. The result is a new clean shape (its
/// smooth regions are resampled, not exactly the old surface).
pub fn jitter(mesh: &Mesh, amount: f64, seed: u64) -> Mesh {
    use crate::noise::face_cross;
    use crate::operators::{dot, norm, sub};
    let unit = |v: [f64; 3]| {
        let l = norm(v);
        if l > 0.0 {
            [v[0] / l, v[1] / l, v[2] / l]
        } else {
            [0.0; 3]
        }
    };
    let normal_of = |p: &[[f64; 3]], f: &[u32; 3]| {
        unit(face_cross(
            p[f[0] as usize],
            p[f[1] as usize],
            p[f[2] as usize],
        ))
    };
    let p0 = &mesh.positions;
    let normals: Vec<[f64; 3]> = mesh.faces.iter().map(|f| normal_of(p0, f)).collect();
    let mut incident: Vec<Vec<usize>> = vec![Vec::new(); p0.len()];
    let mut edge_sum = 0.0;
    for (i, f) in mesh.faces.iter().enumerate() {
        for k in 0..3 {
            incident[f[k] as usize].push(i);
            edge_sum += norm(sub(p0[f[k] as usize], p0[f[(k + 1) % 3] as usize]));
        }
    }
    let step = amount * edge_sum / (3 * mesh.faces.len()).max(1) as f64;
    let smooth = 8f64.to_radians().cos();
    let tilt = 8f64.to_radians().cos();
    let mut rng = crate::noise::Rng::new(seed);
    let mut moves = vec![[0.0; 3]; p0.len()];
    for (v, faces) in incident.iter().enumerate() {
        // Three deviates per vertex whether it moves or not, so the stream does not depend
        // on the classification.
        let g = [rng.gaussian(), rng.gaussian(), rng.gaussian()];
        let Some(&first) = faces.first() else {
            continue;
        };
        let n0 = normals[first];
        let planar = faces.iter().all(|&f| dot(normals[f], n0) > 1.0 - 1e-9);
        let mean = unit(faces.iter().fold([0.0; 3], |s, &f| {
            [
                s[0] + normals[f][0],
                s[1] + normals[f][1],
                s[2] + normals[f][2],
            ]
        }));
        let tangent_to = if planar {
            n0
        } else if faces.iter().all(|&f| dot(normals[f], mean) > smooth) {
            mean
        } else {
            continue;
        };
        let t = [g[0] * step, g[1] * step, g[2] * step];
        let d = dot(t, tangent_to);
        moves[v] = [
            t[0] - d * tangent_to[0],
            t[1] - d * tangent_to[1],
            t[2] - d * tangent_to[2],
        ];
    }
    let quality = |p: &[[f64; 3]], f: &[u32; 3]| {
        let [a, b, c] = f.map(|i| p[i as usize]);
        let cr = face_cross(a, b, c);
        let area2 = norm(cr);
        let l2 = |x: [f64; 3], y: [f64; 3]| {
            let d = sub(x, y);
            dot(d, d)
        };
        let sum = l2(a, b) + l2(b, c) + l2(c, a);
        if sum > 0.0 {
            2.0 * 3f64.sqrt() * area2 / sum
        } else {
            0.0
        }
    };
    // A bad face halves the moves of its vertices (then, after a few halvings, takes them
    // back), so one bad neighbour does not undo a vertex's whole move.
    let mut scale = vec![1.0f64; p0.len()];
    let place = |scale: &[f64]| -> Vec<[f64; 3]> {
        p0.iter()
            .zip(&moves)
            .zip(scale)
            .map(|((q, m), &s)| [q[0] + s * m[0], q[1] + s * m[1], q[2] + s * m[2]])
            .collect()
    };
    let mut p = place(&scale);
    for round in 0..8 {
        let bad: Vec<usize> = mesh
            .faces
            .iter()
            .enumerate()
            .filter(|(i, f)| {
                dot(normal_of(&p, f), normals[*i]) < tilt
                    || quality(&p, f) < quality(p0, f).min(0.2)
            })
            .map(|(i, _)| i)
            .collect();
        if bad.is_empty() {
            break;
        }
        for i in bad {
            for &v in &mesh.faces[i] {
                scale[v as usize] = if round < 5 {
                    scale[v as usize] * 0.5
                } else {
                    0.0
                };
            }
        }
        p = place(&scale);
    }
    Mesh::new(p, mesh.faces.clone())
}

/// `a` and `b` in one mesh, `b` moved by `shift` along x: two separate parts in one file (the
/// test input of [`crate::parts`]). `b`'s vertices follow `a`'s, its faces `a`'s.
pub fn side_by_side(a: &Mesh, b: &Mesh, shift: f64) -> Mesh {
    let mut positions = a.positions.clone();
    positions.extend(b.positions.iter().map(|p| [p[0] + shift, p[1], p[2]]));
    let off = a.n_vertices() as u32;
    let mut faces = a.faces.clone();
    faces.extend(b.faces.iter().map(|f| f.map(|v| v + off)));
    Mesh::new(positions, faces)
}
