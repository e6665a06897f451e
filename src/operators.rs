//! The piecewise-constant function space of Sec. 3: face geometry and the discrete
//! gradient (jump, eq. 2), divergence (eq. 4), inner products (eq. 3) and vectorial total
//! variation (eq. 6).
//!
//! A field on faces is `&[[f64; 3]]` (one 3-vector per face, `T` of them; scalar fields use
//! one channel); a field on jump edges is `&[[f64; 3]]` with one entry per
//! [`Topology::jump_edges`] row.

use crate::topology::Topology;
use rayon::prelude::*;

/// A 3-vector.
pub type V3 = [f64; 3];

#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// Geometry of a mesh at one set of positions: what `S`, `L` and `N_in` are made of.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Face areas `s_τ`, floored at [`Geometry::area_floor`] so that `S` stays invertible.
    pub areas: Vec<f64>,
    /// Unit face normals; zero for degenerate (zero-area) faces.
    pub normals: Vec<V3>,
    /// Lengths `l_e` of the jump edges (same order as [`Topology::jump_edges`]).
    pub jump_lengths: Vec<f64>,
    /// The floor applied to areas: `1e-12 ×` the mean face area (or 1e-300 on an all-degenerate mesh).
    pub area_floor: f64,
    /// Number of faces whose true area is at or below the floor.
    pub n_degenerate_faces: usize,
}

impl Geometry {
    /// Computes areas, normals and edge lengths of `faces` at `positions`.
    pub fn new(topo: &Topology, positions: &[V3], faces: &[[u32; 3]]) -> Self {
        let raw: Vec<(f64, V3)> = faces
            .par_iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| positions[v as usize]);
                let n = cross(sub(b, a), sub(c, a));
                let len = norm(n);
                (0.5 * len, n)
            })
            .collect();
        let mean_area = raw.iter().map(|r| r.0).sum::<f64>() / raw.len().max(1) as f64;
        let area_floor = if mean_area > 0.0 {
            1e-12 * mean_area
        } else {
            1e-300
        };
        let mut n_degenerate_faces = 0;
        let mut areas = Vec::with_capacity(raw.len());
        let mut normals = Vec::with_capacity(raw.len());
        for (area, n) in raw {
            if area > area_floor && area.is_finite() {
                areas.push(area);
                let l = 2.0 * area;
                normals.push([n[0] / l, n[1] / l, n[2] / l]);
            } else {
                n_degenerate_faces += 1;
                areas.push(area_floor);
                normals.push([0.0; 3]);
            }
        }
        let jump_lengths = topo
            .jump_edges
            .par_iter()
            .map(|e| {
                let [a, b] = topo.edges[e.edge as usize];
                norm(sub(positions[a as usize], positions[b as usize]))
            })
            .collect();
        Geometry {
            areas,
            normals,
            jump_lengths,
            area_floor,
            n_degenerate_faces,
        }
    }
}

/// Face centroids at `positions`.
pub fn centroids(positions: &[V3], faces: &[[u32; 3]]) -> Vec<V3> {
    let mut c = vec![[0.0; 3]; faces.len()];
    centroids_into(positions, faces, &mut c);
    c
}

/// Face centroids at `positions`, written into `out` (one per face).
pub fn centroids_into(positions: &[V3], faces: &[[u32; 3]], out: &mut [V3]) {
    out.par_iter_mut().zip(faces).for_each(|(o, f)| {
        let [a, b, c] = f.map(|v| positions[v as usize]);
        *o = [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ];
    });
}

/// The jump `[u]_e = u_τ1 − σ_e u_τ2` over every jump edge (eq. 2): `D u`, i.e. `∇u`.
pub fn jump(topo: &Topology, u: &[V3]) -> Vec<V3> {
    topo.jump_edges
        .par_iter()
        .map(|e| {
            let (a, b) = (u[e.faces[0] as usize], u[e.faces[1] as usize]);
            [
                a[0] - e.sign * b[0],
                a[1] - e.sign * b[1],
                a[2] - e.sign * b[2],
            ]
        })
        .collect()
}

/// `d_{e,τ}`, the sign of face `f` in the jump `[N]_e`: +1 on the edge's first face `τ1`,
/// `−σ_e` on `τ2`.
#[inline]
fn jump_sign(e: &crate::topology::JumpEdge, f: usize) -> f64 {
    if e.faces[0] as usize == f {
        1.0
    } else {
        -e.sign
    }
}

/// The entries of `Dᵀ L` in the face→jump CSR order of [`Topology::face_jumps`]:
/// `d_{e,τ} l_e` with `d = +1` on `τ1` and `−σ_e` on `τ2`. Both the CPU filter's CSR matrix
/// and the GPU right-hand-side kernel are built from these.
pub fn face_jump_coefficients(topo: &Topology, lengths: &[f64]) -> Vec<f64> {
    let mut coef = Vec::with_capacity(topo.face_jumps.len());
    for f in 0..topo.n_faces {
        for &j in topo.jumps_of_face(f) {
            coef.push(jump_sign(&topo.jump_edges[j as usize], f) * lengths[j as usize]);
        }
    }
    coef
}

/// `Dᵀ L p`: for each face, `Σ_e d_{e,τ} l_e p_e` with `d = +1` on `τ1` and `−σ_e` on `τ2`.
pub fn transpose_jump_weighted(topo: &Topology, lengths: &[f64], p: &[V3]) -> Vec<V3> {
    (0..topo.n_faces)
        .into_par_iter()
        .map(|f| {
            let mut acc = [0.0; 3];
            for &j in topo.jumps_of_face(f) {
                let s = jump_sign(&topo.jump_edges[j as usize], f) * lengths[j as usize];
                let q = p[j as usize];
                acc[0] += s * q[0];
                acc[1] += s * q[1];
                acc[2] += s * q[2];
            }
            acc
        })
        .collect()
}

/// The divergence (eq. 4): `div p = −S⁻¹ Dᵀ L p`, the negative adjoint of [`jump`] in the
/// inner products of eq. (3).
pub fn divergence(topo: &Topology, geom: &Geometry, p: &[V3]) -> Vec<V3> {
    let mut d = transpose_jump_weighted(topo, &geom.jump_lengths, p);
    for (x, &s) in d.iter_mut().zip(&geom.areas) {
        for c in x.iter_mut() {
            *c = -*c / s;
        }
    }
    d
}

/// `(u, v)_V = Σ_τ s_τ u_τ·v_τ` (eq. 3, summed over channels).
pub fn inner_v(geom: &Geometry, u: &[V3], v: &[V3]) -> f64 {
    u.iter()
        .zip(v)
        .zip(&geom.areas)
        .map(|((a, b), s)| s * dot(*a, *b))
        .sum()
}

/// `(p, q)_Q = Σ_e l_e p_e·q_e` (eq. 3, summed over channels).
pub fn inner_q(geom: &Geometry, p: &[V3], q: &[V3]) -> f64 {
    p.iter()
        .zip(q)
        .zip(&geom.jump_lengths)
        .map(|((a, b), l)| l * dot(*a, *b))
        .sum()
}

/// Terms per partial sum of [`par_sum`].
pub const SUM_CHUNK: usize = 4096;

/// `Σ_{i < n} term(i)` in parallel, the same to the last bit whatever the number of threads:
/// partial sums over fixed chunks of [`SUM_CHUNK`] terms, each summed in order, then added
/// in order. (rayon's own `sum` and `reduce` split the work by how the threads steal it, so
/// their rounding changed from run to run: igea's outputs differed in their last digits
/// between two runs of the same binary, and a change near ε could stop one run and not the
/// other.)
pub fn par_sum<T>(
    n: usize,
    zero: T,
    term: impl Fn(usize) -> T + Sync,
    add: impl Fn(T, T) -> T + Sync,
) -> T
where
    T: Copy + Send + Sync,
{
    let partials: Vec<T> = (0..n.div_ceil(SUM_CHUNK))
        .into_par_iter()
        .map(|c| {
            (c * SUM_CHUNK..((c + 1) * SUM_CHUNK).min(n)).fold(zero, |acc, i| add(acc, term(i)))
        })
        .collect();
    partials.into_iter().fold(zero, &add)
}

/// Vectorial total variation (eq. 6): `Σ_e l_e ‖[u]_e‖₂`, the three channels under one norm.
pub fn total_variation(topo: &Topology, geom: &Geometry, u: &[V3]) -> f64 {
    let edges = &topo.jump_edges;
    par_sum(
        edges.len(),
        0.0,
        |k| {
            let e = &edges[k];
            let (a, b) = (u[e.faces[0] as usize], u[e.faces[1] as usize]);
            let j = [
                a[0] - e.sign * b[0],
                a[1] - e.sign * b[1],
                a[2] - e.sign * b[2],
            ];
            geom.jump_lengths[k] * norm(j)
        },
        |x, y| x + y,
    )
}

/// `‖u − v‖²_V`, the stopping quantity of Algorithm 1 ([`par_sum`]: the same on any number
/// of threads).
pub fn dist2_v(geom: &Geometry, u: &[V3], v: &[V3]) -> f64 {
    par_sum(
        u.len().min(v.len()),
        0.0,
        |i| {
            let d = sub(u[i], v[i]);
            geom.areas[i] * dot(d, d)
        },
        |x, y| x + y,
    )
}
