//! Vertex updating (Sec. 4.1.2), after Sun et al. 2007: move the vertices so that the faces
//! fit the filtered normals.
//!
//! Each iteration, for every vertex `i` with incident faces `F_i`, face centroids `c_f`
//! (recomputed from the current positions every iteration) and filtered normals `n_f`
//! (fixed):
//!
//! ```text
//! v_i ← v_i + (1/|F_i|) Σ_{f ∈ F_i} n_f (n_f · (c_f − v_i))
//! ```
//!
//! The update does not depend on the sign of `n_f`, so each face's own orientation is fine.
//!
//! By default (not in the paper) the faces are weighted by how well their current geometry
//! fits their filtered normal, `v_i ← v_i + Σ w_f n_f (n_f · (c_f − v_i)) / Σ w_f` with `w_f`
//! from [`face_weight`], on the faces [`trust_floors`] picks: see there for why.
//! Vertices with no faces stay where they are; a zero normal (degenerate face with no
//! neighbours) contributes nothing.

use crate::operators::{centroids_into, cross, dot, norm, sub, V3};
use crate::topology::Topology;
use rayon::prelude::*;

/// The trust angle θ₀ of [`face_weight`] (15°). Keep in sync with `TRUST_ANGLE` in
/// `shaders/common.wgsl`.
pub const TRUST_ANGLE_DEG: f64 = 15.0;
/// The least weight a distrusted face keeps ([`trust_floors`]): at 0 a vertex whose faces
/// all disagree with their normals is left to drift (fandisk σ = 0.3: 4.2°); 0.1–0.3 kept
/// the gain, 0.1 the most of it.
pub const TRUST_FLOOR: f64 = 0.1;

/// A face's weight in the vertex update (not in the paper): `max(floor, exp(−(θ/θ₀)²))`, θ
/// the angle between its filtered normal `n` and its current geometric normal `g` (either
/// sign: the update is blind to it), θ₀ = [`TRUST_ANGLE_DEG`]; 1 where `floor ≥ 1`.
#[inline]
pub fn face_weight(n: V3, g: V3, floor: f64) -> f64 {
    if floor >= 1.0 {
        return 1.0;
    }
    let (ln, lg) = (norm(n), norm(g));
    let cos = if ln > 0.0 && lg > 0.0 {
        (dot(n, g).abs() / (ln * lg)).min(1.0)
    } else {
        1.0
    };
    let t = cos.acos() / TRUST_ANGLE_DEG.to_radians();
    (-(t * t)).exp().max(floor)
}

/// Which faces the vertex update trusts less when they disagree with their filtered normal
/// (not in the paper): each face's floor for [`face_weight`], or `None` for Sun et al.'s
/// update as published (every face weight 1).
///
/// Where two planes meet, the noisiest faces along the crease can take the other plane's
/// normal: on fandisk under σ = 0.3 along the normals 0.25% of the faces end 40–150° off and
/// hold 9% of the MSAE. Their vertices are shared with faces of their true plane; Sun et al.'s
/// update averages both and bends the crease into slivers. Weighting each face by how well its
/// current geometry fits its normal lets the faces that agree place the vertices, and a
/// mislabelled face then lies on the plane of its neighbours (a robust, iteratively reweighted
/// fit). On smooth regions a face's disagreement is noise, not a wrong label, and trusting
/// some faces less only makes the fit noisier (with the weights on every face of the CAD
/// shapes: the disc under σ = 0.3 +15%, a jittered cylinder +11%), so under Gaussian noise
/// the weights apply to the crease band of the filtered normals
/// ([`crate::params::crease_band`]) and fade with the shape's [`crate::params::flatness`]:
/// `1 − flatness (1 − TRUST_FLOOR)`. Under impulsive noise the
/// faces around a moved vertex disagree everywhere and every face is weighted: the few
/// moved vertices no longer drag their neighbours.
pub fn trust_floors(
    topo: &Topology,
    normals: &[V3],
    flatness: f64,
    impulsive: bool,
) -> Option<Vec<f64>> {
    if impulsive {
        return Some(vec![TRUST_FLOOR; normals.len()]);
    }
    let flat = flatness.clamp(0.0, 1.0);
    if flat <= 0.0 {
        return None;
    }
    let floor = 1.0 - flat * (1.0 - TRUST_FLOOR);
    let band = crate::params::crease_band(topo, &crate::operators::jump(topo, normals));
    Some(
        band.into_iter()
            .map(|b| if b { floor } else { 1.0 })
            .collect(),
    )
}

/// One Sun et al. step: reads `positions`, writes the updated positions to `out`.
pub fn step(topo: &Topology, faces: &[[u32; 3]], normals: &[V3], positions: &[V3], out: &mut [V3]) {
    let mut c = vec![[0.0; 3]; faces.len()];
    step_with(topo, faces, normals, None, positions, out, &mut c, &mut []);
}

/// One step of the weighted update ([`face_weight`] with each face's floor in `floors`):
/// `v_i ← v_i + Σ_f w_f n_f (n_f · (c_f − v_i)) / Σ_f w_f`.
pub fn step_weighted(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    floors: &[f64],
    positions: &[V3],
    out: &mut [V3],
) {
    let mut c = vec![[0.0; 3]; faces.len()];
    let mut w = vec![1.0; faces.len()];
    step_with(
        topo,
        faces,
        normals,
        Some(floors),
        positions,
        out,
        &mut c,
        &mut w,
    );
}

/// [`step`] (`floors` `None`) or [`step_weighted`] with caller-owned centroid and weight
/// buffers (one entry per face; `w` unused without floors), reused across iterations.
#[allow(clippy::too_many_arguments)]
fn step_with(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    floors: Option<&[f64]>,
    positions: &[V3],
    out: &mut [V3],
    c: &mut [V3],
    w: &mut [f64],
) {
    centroids_into(positions, faces, c);
    // Each face's weight at the current positions (in the caller's buffer `w`).
    if let Some(fl) = floors {
        w.par_iter_mut()
            .zip(faces)
            .zip(normals)
            .zip(fl)
            .for_each(|(((w, f), &n), &floor)| {
                *w = if floor >= 1.0 {
                    1.0
                } else {
                    let [a, b, cc] = f.map(|v| positions[v as usize]);
                    face_weight(n, cross(sub(b, a), sub(cc, a)), floor)
                };
            });
    }
    let weights = floors.map(|_| &*w);
    out.par_iter_mut()
        .with_min_len(1024)
        .enumerate()
        .for_each(|(i, o)| {
            let v = positions[i];
            let fs = topo.faces_of_vertex(i);
            if fs.is_empty() {
                *o = v;
                return;
            }
            let mut acc = [0.0; 3];
            match weights {
                None => {
                    for &f in fs {
                        let n = normals[f as usize];
                        let d = dot(n, sub(c[f as usize], v));
                        acc[0] += n[0] * d;
                        acc[1] += n[1] * d;
                        acc[2] += n[2] * d;
                    }
                    let k = 1.0 / fs.len() as f64;
                    *o = [v[0] + k * acc[0], v[1] + k * acc[1], v[2] + k * acc[2]];
                }
                Some(w) => {
                    let mut total = 0.0;
                    for &f in fs {
                        let (n, wf) = (normals[f as usize], w[f as usize]);
                        let d = wf * dot(n, sub(c[f as usize], v));
                        acc[0] += n[0] * d;
                        acc[1] += n[1] * d;
                        acc[2] += n[2] * d;
                        total += wf;
                    }
                    let k = if total > 0.0 { 1.0 / total } else { 0.0 };
                    *o = [v[0] + k * acc[0], v[1] + k * acc[1], v[2] + k * acc[2]];
                }
            }
        });
}

/// Runs `iterations` vertex-update steps in place: Sun et al.'s with `floors` `None`, the
/// weighted one ([`step_weighted`], [`trust_floors`]) otherwise.
pub fn update_vertices(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    floors: Option<&[f64]>,
    positions: &mut Vec<V3>,
    iterations: usize,
) {
    let mut scratch = positions.clone();
    let mut c = vec![[0.0; 3]; faces.len()];
    let mut w = vec![1.0; if floors.is_some() { faces.len() } else { 0 }];
    for _ in 0..iterations {
        step_with(
            topo,
            faces,
            normals,
            floors,
            positions,
            &mut scratch,
            &mut c,
            &mut w,
        );
        std::mem::swap(positions, &mut scratch);
    }
}

/// The Sun et al. update of one vertex, centroids computed from `positions`.
fn sun_position(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    positions: &[V3],
    v: usize,
) -> V3 {
    let p = positions[v];
    let fs = topo.faces_of_vertex(v);
    if fs.is_empty() {
        return p;
    }
    let mut acc = [0.0; 3];
    for &f in fs {
        let [a, b, c] = faces[f as usize].map(|w| positions[w as usize]);
        let cf = [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ];
        let n = normals[f as usize];
        let d = dot(n, sub(cf, p));
        for i in 0..3 {
            acc[i] += n[i] * d;
        }
    }
    let k = 1.0 / fs.len() as f64;
    [p[0] + k * acc[0], p[1] + k * acc[1], p[2] + k * acc[2]]
}

/// What [`repair_folds`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct FoldRepair {
    /// Faces whose orientation opposed their filtered normal after the vertex update.
    pub folded_before: usize,
    /// Such faces left after the repair.
    pub folded_after: usize,
    /// Repair rounds run.
    pub rounds: usize,
}

/// Faces whose current geometric normal points against their filtered normal.
fn folded_faces(faces: &[[u32; 3]], normals: &[V3], positions: &[V3]) -> Vec<usize> {
    faces
        .par_iter()
        .zip(normals)
        .enumerate()
        .filter_map(|(i, (f, n))| {
            let [a, b, c] = f.map(|v| positions[v as usize]);
            let g = crate::operators::cross(sub(b, a), sub(c, a));
            (dot(g, *n) < 0.0).then_some(i)
        })
        .collect()
}

/// Unfolds triangles that the vertex update left folded over (not in the paper).
///
/// Strong noise with a tangential part (isotropic noise of σ ≥ 0.2 mean edge lengths) folds
/// a few per cent of the triangles over. The normal filter can give such a face the right
/// normal, but Sun et al.'s update is blind to the sign of `n_f` (it only makes faces
/// perpendicular to it), so the fold survives and costs a 180° normal error. Each round moves
/// the vertices of folded faces to the centroid of their one-ring *within the tangent plane*
/// of their mean filtered normal (so the surface does not move along the normal), then runs
/// `sun_iterations` vertex-update steps on those vertices and their one-ring (the rest of the
/// mesh is untouched); it stops when no fold is left, when two rounds in a row remove none, or after
/// `max_rounds`.
pub fn repair_folds(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    positions: &mut [V3],
    max_rounds: usize,
    sun_iterations: usize,
) -> FoldRepair {
    let mut folded = folded_faces(faces, normals, positions);
    let mut report = FoldRepair {
        folded_before: folded.len(),
        ..Default::default()
    };
    let mut mark = vec![false; positions.len()];
    let mut stalls = 0;
    while !folded.is_empty() && report.rounds < max_rounds {
        report.rounds += 1;
        let mut verts: Vec<usize> = Vec::with_capacity(folded.len() * 3);
        for &f in &folded {
            for &v in &faces[f] {
                if !mark[v as usize] {
                    mark[v as usize] = true;
                    verts.push(v as usize);
                }
            }
        }
        let moves: Vec<(usize, V3)> = verts
            .par_iter()
            .map(|&v| {
                let p = positions[v];
                let (mut c, mut k) = ([0.0; 3], 0.0);
                let mut n = [0.0; 3];
                for &f in topo.faces_of_vertex(v) {
                    let nf = normals[f as usize];
                    for i in 0..3 {
                        n[i] += nf[i];
                    }
                    for &w in &faces[f as usize] {
                        if w as usize != v {
                            let q = positions[w as usize];
                            for i in 0..3 {
                                c[i] += q[i];
                            }
                            k += 1.0;
                        }
                    }
                }
                if k == 0.0 {
                    return (v, p);
                }
                let d = [c[0] / k - p[0], c[1] / k - p[1], c[2] / k - p[2]];
                let ln = dot(n, n).sqrt();
                let t = if ln > 0.0 {
                    let n = [n[0] / ln, n[1] / ln, n[2] / ln];
                    let s = dot(d, n);
                    [d[0] - s * n[0], d[1] - s * n[1], d[2] - s * n[2]]
                } else {
                    d
                };
                (v, [p[0] + t[0], p[1] + t[1], p[2] + t[2]])
            })
            .collect();
        for (v, p) in moves {
            positions[v] = p;
        }
        // Sun et al. steps on the moved vertices and their one-ring only, so the rest of the
        // mesh keeps exactly the result of the vertex update.
        let mut region = verts.clone();
        for &v in &verts {
            for &f in topo.faces_of_vertex(v) {
                for &w in &faces[f as usize] {
                    if !mark[w as usize] {
                        mark[w as usize] = true;
                        region.push(w as usize);
                    }
                }
            }
        }
        for &v in &region {
            mark[v] = false;
        }
        for _ in 0..sun_iterations {
            let updated: Vec<V3> = region
                .par_iter()
                .map(|&v| sun_position(topo, faces, normals, positions, v))
                .collect();
            for (&v, p) in region.iter().zip(updated) {
                positions[v] = p;
            }
        }
        let before = folded.len();
        folded = folded_faces(faces, normals, positions);
        stalls = if folded.len() >= before {
            stalls + 1
        } else {
            0
        };
        if stalls >= 2 {
            break;
        }
    }
    report.folded_after = folded.len();
    report
}
