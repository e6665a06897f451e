//! Synthetic noise for experiments, after the paper's Sec. 5 ("Noise and metrics" in the notes).
//!
//! The paper corrupts its test meshes with zero-mean Gaussian noise whose standard deviation is
//! σ × (mean edge length), σ in [0.1, 0.3], and with impulsive noise (a fraction of the vertices
//! displaced). It does not say in which direction; peers use either the vertex normal or all
//! three axes, so both are offered ([`NoiseMode`]).
//!
//! Determinism: the same mesh, options and seed give bit-identical output on every platform.
//! The generator is xoshiro256\*\* seeded through splitmix64, the Gaussian deviates come from
//! Marsaglia's polar method with a logarithm written here in plain IEEE arithmetic (the
//! platform's `ln` may differ in the last bit between C libraries), and everything runs
//! serially in vertex order.

use crate::error::{Error, Result};
use crate::mesh::Mesh;

/// Where the Gaussian displacement goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NoiseMode {
    /// Every vertex moves along its area-weighted vertex normal by N(0, (σl)²).
    #[default]
    Normal,
    /// Every vertex moves by a 3-D N(0, (σl)² I): σl is the standard deviation per axis.
    Isotropic,
    /// A random `fraction` of the vertices (exactly `round(fraction × n)`, at least one) moves
    /// along its vertex normal by N(0, (σl)²); the others stay put.
    Impulsive,
}

/// Parameters of [`add_noise`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseOptions {
    /// Standard deviation in units of the mean edge length l: the noise has std σ·l.
    pub sigma: f64,
    /// Direction of the displacement.
    pub mode: NoiseMode,
    /// Share of the vertices moved in [`NoiseMode::Impulsive`], in (0, 1]. Validated in every
    /// mode, used only by that one.
    pub fraction: f64,
    /// Seed of the generator: same seed, same output.
    pub seed: u64,
}

impl Default for NoiseOptions {
    /// σ = 0.2 along the normals, seed 0; fraction 0.3 as in the paper's impulsive tests.
    fn default() -> Self {
        NoiseOptions {
            sigma: 0.2,
            mode: NoiseMode::Normal,
            fraction: 0.3,
            seed: 0,
        }
    }
}

/// Returns a copy of `mesh` with Gaussian noise of std `sigma × mean_edge_length(mesh)` added
/// to its positions (Sec. 5 of the paper). Faces, vertex order and attributes are kept.
///
/// Vertices that no face references have no normal and no edge; in the normal and impulsive
/// modes they do not move (their normal is zero), in the isotropic mode they move like the
/// others. Errors on σ < 0 or non-finite, on `fraction` outside (0, 1], on a mesh without
/// faces, with an out-of-range index or non-finite positions.
pub fn add_noise(mesh: &Mesh, opts: &NoiseOptions) -> Result<Mesh> {
    if !(opts.sigma.is_finite() && opts.sigma >= 0.0) {
        return Err(Error::param(
            "sigma",
            format!("must be finite and >= 0, got {}", opts.sigma),
        ));
    }
    if !(opts.fraction > 0.0 && opts.fraction <= 1.0) {
        return Err(Error::param(
            "fraction",
            format!("must be in (0, 1], got {}", opts.fraction),
        ));
    }
    if let Some(i) = mesh
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(Error::invalid_mesh(
            "noise",
            format!("vertex {i} has a non-finite coordinate"),
        ));
    }
    let std = opts.sigma * mean_edge_length(mesh)?;
    let mut rng = Rng::new(opts.seed);
    let mut out = mesh.clone();
    match opts.mode {
        NoiseMode::Normal => {
            let normals = vertex_normals(mesh)?;
            for (p, n) in out.positions.iter_mut().zip(&normals) {
                let d = std * rng.gaussian();
                for k in 0..3 {
                    p[k] += d * n[k];
                }
            }
        }
        NoiseMode::Isotropic => {
            for p in out.positions.iter_mut() {
                for c in p.iter_mut() {
                    *c += std * rng.gaussian();
                }
            }
        }
        NoiseMode::Impulsive => {
            let normals = vertex_normals(mesh)?;
            let n = mesh.positions.len();
            // round(fraction × n), at least one; n >= 1 because a face references a vertex.
            let k = ((opts.fraction * n as f64).round() as usize).clamp(1, n);
            // Partial Fisher-Yates: the first k entries become a uniform random k-subset.
            let mut order: Vec<usize> = (0..n).collect();
            for i in 0..k {
                let j = i + rng.below((n - i) as u64) as usize;
                order.swap(i, j);
            }
            let mut chosen = order[..k].to_vec();
            // Displace in vertex order so that the draws do not depend on the shuffle's layout.
            chosen.sort_unstable();
            for i in chosen {
                let d = std * rng.gaussian();
                let nrm = normals[i];
                for (c, nc) in out.positions[i].iter_mut().zip(nrm) {
                    *c += d * nc;
                }
            }
        }
    }
    Ok(out)
}

/// Checks that every face index is in range and that there is at least one face.
fn check_faces(mesh: &Mesh, what: &str) -> Result<()> {
    if mesh.faces.is_empty() {
        return Err(Error::invalid_mesh(what, "the mesh has no faces"));
    }
    let n = mesh.positions.len();
    for (fi, f) in mesh.faces.iter().enumerate() {
        if let Some(&v) = f.iter().find(|&&v| v as usize >= n) {
            return Err(Error::invalid_mesh(
                what,
                format!("face {fi} references vertex {v}, but the mesh has {n} vertices"),
            ));
        }
    }
    Ok(())
}

/// Mean length of the mesh's unique (undirected) edges: the paper's unit for the noise level
/// (Sec. 5). An edge shared by two faces counts once.
///
/// Errors when the mesh has no faces or a face index is out of range.
pub fn mean_edge_length(mesh: &Mesh) -> Result<f64> {
    check_faces(mesh, "mean edge length")?;
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(mesh.faces.len() * 3);
    for f in &mesh.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if a != b {
                edges.push((a.min(b), a.max(b)));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    if edges.is_empty() {
        return Err(Error::invalid_mesh(
            "mean edge length",
            "every face is degenerate (no edge joins two distinct vertices)",
        ));
    }
    let p = &mesh.positions;
    let sum: f64 = edges
        .iter()
        .map(|&(a, b)| dist(p[a as usize], p[b as usize]))
        .sum();
    Ok(sum / edges.len() as f64)
}

/// Area-weighted unit vertex normals: the normalised sum of the cross products
/// `(v1 − v0) × (v2 − v0)` (twice the area times the unit normal) of the faces around each
/// vertex. Counter-clockwise faces give outward normals. A vertex with no face, or whose
/// faces cancel out, gets `[0, 0, 0]`.
///
/// Errors when the mesh has no faces or a face index is out of range.
pub fn vertex_normals(mesh: &Mesh) -> Result<Vec<[f64; 3]>> {
    check_faces(mesh, "vertex normals")?;
    let p = &mesh.positions;
    let mut acc = vec![[0.0f64; 3]; p.len()];
    for f in &mesh.faces {
        let c = face_cross(p[f[0] as usize], p[f[1] as usize], p[f[2] as usize]);
        for &v in f {
            for k in 0..3 {
                acc[v as usize][k] += c[k];
            }
        }
    }
    for n in acc.iter_mut() {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if len > 0.0 && len.is_finite() {
            for c in n.iter_mut() {
                *c /= len;
            }
        } else {
            *n = [0.0; 3];
        }
    }
    Ok(acc)
}

/// `(b − a) × (c − a)`: twice the triangle's area times its unit normal.
pub(crate) fn face_cross(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// xoshiro256\*\* (Blackman and Vigna 2018), seeded by splitmix64. Fixed algorithm, so the
/// stream is the same everywhere.
pub(crate) struct Rng {
    s: [u64; 4],
    /// The second deviate of the last polar-method pair.
    spare: Option<f64>,
}

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in [0, n), n > 0, without modulo bias (rejection).
    pub(crate) fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let x = self.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }

    /// Standard normal deviate by Marsaglia's polar method.
    pub(crate) fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * portable_ln(s) / s).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }
}

/// Natural logarithm of a positive, finite, normal `x` using only correctly rounded IEEE
/// operations, so that the result is the same on every platform. `x = m · 2^e` with
/// m in [√½, √2), then `ln m = 2 atanh(s)`, `s = (m − 1)/(m + 1)`, |s| ≤ 0.172, summed to
/// s²¹ (relative error below 1e-16).
fn portable_ln(x: f64) -> f64 {
    const LN2: f64 = std::f64::consts::LN_2;
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | (1023u64 << 52));
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    // Horner form of 1 + s²/3 + s⁴/5 + ... + s²⁰/21.
    let mut poly = 0.0;
    let mut k = 21.0;
    while k > 0.0 {
        poly = poly * s2 + 1.0 / k;
        k -= 2.0;
    }
    2.0 * s * poly + e as f64 * LN2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn portable_ln_matches_std() {
        let mut x = 1e-300;
        while x < 1.0 {
            let a = portable_ln(x);
            let b = x.ln();
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0),
                "{x}: {a} vs {b}"
            );
            x *= 1.37;
        }
        assert_eq!(portable_ln(1.0), 0.0);
    }

    #[test]
    fn gaussian_moments() {
        let mut rng = Rng::new(7);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| rng.gaussian()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }

    #[test]
    fn below_is_in_range() {
        let mut rng = Rng::new(1);
        for n in 1..50u64 {
            for _ in 0..20 {
                assert!(rng.below(n) < n);
            }
        }
    }
}
