//! Error metrics of a denoised mesh against the clean one (Sec. 5, eqs. 18–20).
//!
//! * MSAE (eq. 18). The paper's formula is the *mean* angle between denoised and clean face
//!   normals although its name says "mean square". Both are reported, each under its own
//!   name: [`Metrics::msae_deg`] is the mean angle in degrees (the formula as printed; the
//!   figure peers quote), [`Metrics::msae_sq_rad2`] the mean squared angle in rad².
//!   Faces that are degenerate (zero or non-finite normal) in either mesh have no angle and
//!   are left out of both means; [`Metrics::n_degenerate_faces`] says how many.
//! * E_v2 (eq. 19): `sqrt( 1/(3 Σ_τ s_τ) · Σ_i (Σ_{τ∋i} s_τ) · dist(v'_i, M)² )`, the areas
//!   `s_τ` taken from the clean mesh M, so that each denoised vertex v'_i is weighted by the
//!   clean area around it (the weights sum to one).
//! * E_v∞ (eq. 20): `max_i dist(v'_i, M)`.
//!
//! `dist` is the exact Euclidean distance from a point to the nearest triangle of the clean
//! mesh (not to its nearest vertex), found through parry's bounding-volume hierarchy. Both
//! distances are divided by the clean mesh's bounding-box diagonal, i.e. measured in the
//! clean frame scaled to diagonal 1, as the notes recommend (the paper only says that its
//! meshes are "normalized"). Vertices that no face references lie on no surface and carry no
//! area; they are left out of E_v2 and E_v∞.
//!
//! Every sum is taken serially over per-element values computed in parallel (rayon), so the
//! figures do not change from run to run.

use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::TriMesh;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::noise::face_cross;

/// The paper's metrics of a denoised mesh against a clean mesh with the same faces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// Eq. 18 as printed: mean angle between denoised and clean face normals, in degrees.
    pub msae_deg: f64,
    /// Mean *squared* face-normal angle, in rad² (what the name "MSAE" suggests).
    pub msae_sq_rad2: f64,
    /// Eq. 19: area-weighted RMS vertex-to-surface distance, clean bbox diagonal = 1.
    pub ev2: f64,
    /// Eq. 20: largest vertex-to-surface distance, clean bbox diagonal = 1.
    pub evinf: f64,
    /// Number of faces of either mesh.
    pub n_faces: usize,
    /// Faces degenerate in either mesh, left out of the angle means.
    pub n_degenerate_faces: usize,
}

/// Checks that `denoised` and `clean` have the same vertex count and the same face list, and
/// that the indices are in range; errors with [`Error::Mismatch`] or [`Error::InvalidMesh`].
fn check_same_faces(a: &Mesh, b: &Mesh) -> Result<()> {
    if a.n_vertices() != b.n_vertices() {
        return Err(Error::Mismatch {
            message: format!(
                "the meshes have different vertex counts ({} and {})",
                a.n_vertices(),
                b.n_vertices()
            ),
        });
    }
    if a.n_faces() != b.n_faces() {
        return Err(Error::Mismatch {
            message: format!(
                "the meshes have different face counts ({} and {})",
                a.n_faces(),
                b.n_faces()
            ),
        });
    }
    if let Some(i) = a.faces.iter().zip(&b.faces).position(|(fa, fb)| fa != fb) {
        return Err(Error::Mismatch {
            message: format!(
                "the meshes have different faces: face {i} is {:?} in one and {:?} in the other \
                 (metrics need the same connectivity and vertex order)",
                a.faces[i], b.faces[i]
            ),
        });
    }
    if a.faces.is_empty() {
        return Err(Error::invalid_mesh("metrics", "the meshes have no faces"));
    }
    let n = a.n_vertices();
    if let Some((fi, f)) = a
        .faces
        .iter()
        .enumerate()
        .find(|(_, f)| f.iter().any(|&v| v as usize >= n))
    {
        return Err(Error::invalid_mesh(
            "metrics",
            format!("face {fi} {f:?} references a vertex beyond the {n} vertices"),
        ));
    }
    Ok(())
}

/// Per-face angle between the normals of `a` and `b`, in degrees, face by face; the meshes
/// must have the same vertex count and faces ([`Error::Mismatch`] otherwise).
///
/// A face that is degenerate (zero or non-finite normal) in either mesh has no angle: its
/// entry is NaN. The angle is `atan2(|n_a × n_b|, n_a · n_b)`, accurate for small angles too
/// (unlike `acos`).
pub fn face_normal_angles(a: &Mesh, b: &Mesh) -> Result<Vec<f64>> {
    check_same_faces(a, b)?;
    Ok(angles_rad(a, b).into_iter().map(f64::to_degrees).collect())
}

/// The mean of [`face_normal_angles`] in degrees over the faces that have an angle (eq. 18
/// as printed, between any two meshes with the same faces); 0 where none has.
pub fn mean_face_normal_angle(a: &Mesh, b: &Mesh) -> Result<f64> {
    let (sum, n) = face_normal_angles(a, b)?
        .into_iter()
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    Ok(if n == 0 { 0.0 } else { sum / n as f64 })
}

fn angles_rad(a: &Mesh, b: &Mesh) -> Vec<f64> {
    a.faces
        .par_iter()
        .map(|f| {
            let tri = |m: &Mesh| {
                face_cross(
                    m.positions[f[0] as usize],
                    m.positions[f[1] as usize],
                    m.positions[f[2] as usize],
                )
            };
            let (na, nb) = (tri(a), tri(b));
            let good = |n: &[f64; 3]| {
                let l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
                l2 > 0.0 && l2.is_finite()
            };
            if !good(&na) || !good(&nb) {
                return f64::NAN;
            }
            let c = [
                na[1] * nb[2] - na[2] * nb[1],
                na[2] * nb[0] - na[0] * nb[2],
                na[0] * nb[1] - na[1] * nb[0],
            ];
            let sin = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            let cos = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
            sin.atan2(cos)
        })
        .collect()
}

/// Distances from the given points to the nearest triangle of `clean`, in `clean`'s units.
/// Built once per call: a parry `TriMesh` (BVH over the triangles), queried in parallel.
fn distances_to_surface(clean: &Mesh, points: &[[f64; 3]]) -> Result<Vec<f64>> {
    let verts: Vec<Vector> = clean
        .positions
        .iter()
        .map(|p| Vector::new(p[0], p[1], p[2]))
        .collect();
    let tri = TriMesh::new(verts, clean.faces.clone()).map_err(|e| {
        Error::invalid_mesh("metrics", format!("could not build the clean surface: {e}"))
    })?;
    Ok(points
        .par_iter()
        .map(|p| {
            let q = Vector::new(p[0], p[1], p[2]);
            let proj = tri.project_local_point(q, false);
            (proj.point - q).length()
        })
        .collect())
}

/// The metrics (eqs. 18–20) of `denoised` against `clean`; see the module documentation for
/// the exact definitions, the units and what is left out.
///
/// Errors with [`Error::Mismatch`] when the vertex counts or the face lists (count or
/// indices) differ, and with [`Error::InvalidMesh`] when the meshes have no faces, a
/// coordinate is not finite, or the clean mesh has zero area or zero bounding-box diagonal.
pub fn compare(denoised: &Mesh, clean: &Mesh) -> Result<Metrics> {
    check_same_faces(denoised, clean)?;
    for (name, m) in [("denoised", denoised), ("clean", clean)] {
        if let Some(i) = m
            .positions
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(Error::invalid_mesh(
                "metrics",
                format!("{name} vertex {i} has a non-finite coordinate"),
            ));
        }
    }
    let diag = clean.bbox_diagonal();
    if diag <= 0.0 {
        return Err(Error::invalid_mesh(
            "metrics",
            "the clean mesh has a zero bounding-box diagonal",
        ));
    }

    // Eq. 18 and the mean squared angle.
    let angles = angles_rad(denoised, clean);
    let (mut sum, mut sum_sq, mut used) = (0.0, 0.0, 0usize);
    for &a in angles.iter().filter(|a| !a.is_nan()) {
        sum += a;
        sum_sq += a * a;
        used += 1;
    }
    let n_degenerate_faces = angles.len() - used;
    if used == 0 {
        return Err(Error::invalid_mesh(
            "metrics",
            "every face is degenerate in one of the meshes: no normal angle to measure",
        ));
    }

    // Vertex weights of eq. 19: clean area of the faces around each vertex.
    let mut weight = vec![0.0f64; clean.n_vertices()];
    let mut referenced = vec![false; clean.n_vertices()];
    let mut total_area = 0.0;
    for f in &clean.faces {
        let c = face_cross(
            clean.positions[f[0] as usize],
            clean.positions[f[1] as usize],
            clean.positions[f[2] as usize],
        );
        let area = 0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        total_area += area;
        for &v in f {
            weight[v as usize] += area;
            referenced[v as usize] = true;
        }
    }
    if total_area <= 0.0 {
        return Err(Error::invalid_mesh(
            "metrics",
            "the clean mesh has zero area (eq. 19 is undefined)",
        ));
    }
    let idx: Vec<usize> = (0..clean.n_vertices()).filter(|&i| referenced[i]).collect();
    let points: Vec<[f64; 3]> = idx.iter().map(|&i| denoised.positions[i]).collect();
    let dists = distances_to_surface(clean, &points)?;
    let (mut wsum, mut dmax) = (0.0f64, 0.0f64);
    for (&i, &d) in idx.iter().zip(&dists) {
        let d = d / diag;
        wsum += weight[i] * d * d;
        dmax = dmax.max(d);
    }
    let ev2 = (wsum / (3.0 * total_area)).sqrt();

    Ok(Metrics {
        msae_deg: (sum / used as f64).to_degrees(),
        msae_sq_rad2: sum_sq / used as f64,
        ev2,
        evinf: dmax,
        n_faces: clean.n_faces(),
        n_degenerate_faces,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::shape::Triangle;

    /// The BVH query agrees with a brute-force scan over every triangle.
    #[test]
    fn bvh_distance_matches_brute_force() {
        let n = 6;
        let mut positions = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
                positions.push([x, y, 0.3 * (3.0 * x).sin() * (2.0 * y).cos()]);
            }
        }
        let mut faces = Vec::new();
        let id = |i: u32, j: u32| i * (n + 1) + j;
        for i in 0..n {
            for j in 0..n {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let mesh = Mesh::new(positions, faces);
        let pts: Vec<[f64; 3]> = (0..200)
            .map(|k| {
                let t = k as f64;
                [
                    (t * 0.37).sin() * 1.5,
                    (t * 0.11).cos() * 1.5,
                    (t * 0.23).sin(),
                ]
            })
            .collect();
        let fast = distances_to_surface(&mesh, &pts).unwrap();
        for (p, d) in pts.iter().zip(fast) {
            let q = Vector::new(p[0], p[1], p[2]);
            let brute = mesh
                .faces
                .iter()
                .map(|f| {
                    let v = |k: usize| {
                        let a = mesh.positions[f[k] as usize];
                        Vector::new(a[0], a[1], a[2])
                    };
                    Triangle::new(v(0), v(1), v(2)).distance_to_local_point(q, false)
                })
                .fold(f64::INFINITY, f64::min);
            assert!((brute - d).abs() < 1e-12, "{p:?}: {brute} vs {d}");
        }
    }
}
