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
//! Vertices with no faces stay where they are; a zero normal (degenerate face with no
//! neighbours) contributes nothing.

use crate::operators::{centroids_into, dot, sub, V3};
use crate::topology::Topology;
use rayon::prelude::*;

/// One Sun et al. step: reads `positions`, writes the updated positions to `out`.
pub fn step(topo: &Topology, faces: &[[u32; 3]], normals: &[V3], positions: &[V3], out: &mut [V3]) {
    let mut c = vec![[0.0; 3]; faces.len()];
    step_with(topo, faces, normals, positions, out, &mut c);
}

/// [`step`] with a caller-owned centroid buffer (one per face), reused across iterations.
fn step_with(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    positions: &[V3],
    out: &mut [V3],
    c: &mut [V3],
) {
    centroids_into(positions, faces, c);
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
            for &f in fs {
                let n = normals[f as usize];
                let d = dot(n, sub(c[f as usize], v));
                acc[0] += n[0] * d;
                acc[1] += n[1] * d;
                acc[2] += n[2] * d;
            }
            let k = 1.0 / fs.len() as f64;
            *o = [v[0] + k * acc[0], v[1] + k * acc[1], v[2] + k * acc[2]];
        });
}

/// Runs `iterations` Sun et al. steps in place.
pub fn update_vertices(
    topo: &Topology,
    faces: &[[u32; 3]],
    normals: &[V3],
    positions: &mut Vec<V3>,
    iterations: usize,
) {
    let mut scratch = positions.clone();
    let mut c = vec![[0.0; 3]; faces.len()];
    for _ in 0..iterations {
        step_with(topo, faces, normals, positions, &mut scratch, &mut c);
        std::mem::swap(positions, &mut scratch);
    }
}
