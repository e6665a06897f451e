//! Connectivity of a triangle mesh, kept apart from its geometry (Sec. 3 of the paper).
//!
//! The paper's jump operator (eq. 2) lives on edges shared by two faces. This module finds the
//! unique edges, decides which of them carry a jump (the rows of the signed incidence matrix
//! `D`), and builds the vertex→face adjacency used by the vertex update.
//!
//! # What happens with imperfect meshes
//! - **Boundary edges** (one face) carry no jump (eq. 2: `[u]_e = 0`).
//! - **Consistently oriented interior edges** (two faces running along the edge in opposite
//!   directions): `[u]_e = u_τ1 − u_τ2`, i.e. `sgn(e,τ1) = +1`, `sgn(e,τ2) = −1`.
//! - **Inconsistently oriented interior edges** (both faces run the same way, e.g. one face
//!   flipped, or a Möbius strip): the two normals point to opposite sides, so the jump compares
//!   `u_τ1` with `−u_τ2`: `[u]_e = u_τ1 + u_τ2`. Each face keeps its own orientation; no
//!   global re-orientation is needed, and the output keeps the input's faces unchanged.
//!   In general a jump is `u_τ1 − σ_e u_τ2` with `σ_e = ±1` ([`JumpEdge::sign`]).
//! - **Non-manifold edges** (three or more faces): the faces are chained in index order,
//!   `τ0–τ1, τ1–τ2, …`, so no face is cut off from its neighbours (duplicated faces included).
//!   Orientation is meaningless across a fin, so `σ_e` is taken from geometry at set-up: `+1`
//!   when the two input normals point into the same half-space, `−1` otherwise
//!   (see [`Topology::orient_nonmanifold`]).
//! - **Duplicated faces** (the same three vertices) are coincident, so they are compared
//!   directly: `σ_e = +1` when they wind the same way, `−1` when opposite.
//! - **Faces with a repeated vertex index** produce no edge between the repeated vertices.
//! - **Unreferenced vertices** have no faces; the vertex update leaves them where they are.
//! - **Several components** need nothing special: the operators never couple them.

use rayon::slice::ParallelSliceMut;

/// One row of the signed incidence matrix `D`: the jump `u[faces[0]] − sign · u[faces[1]]`
/// across the mesh edge `edge`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumpEdge {
    /// Index into [`Topology::edges`] (its length is `l_e`).
    pub edge: u32,
    /// The two faces `τ1`, `τ2`.
    pub faces: [u32; 2],
    /// `σ_e`: `+1.0` for consistently oriented neighbours, `−1.0` otherwise.
    pub sign: f64,
    /// True when the edge is non-manifold, so `sign` comes from geometry.
    pub nonmanifold: bool,
}

/// Connectivity of a triangle mesh.
#[derive(Debug, Clone)]
pub struct Topology {
    pub n_vertices: usize,
    pub n_faces: usize,
    /// Unique undirected edges `[a, b]` with `a < b`.
    pub edges: Vec<[u32; 2]>,
    /// Edges that carry a jump: the rows of `D`.
    pub jump_edges: Vec<JumpEdge>,
    /// Number of edges with exactly one face.
    pub n_boundary_edges: usize,
    /// Number of edges with three or more faces.
    pub n_nonmanifold_edges: usize,
    /// Number of two-face edges whose faces are oriented inconsistently.
    pub n_inconsistent_edges: usize,
    /// Number of faces that repeat a vertex index.
    pub n_collapsed_faces: usize,
    /// Vertex→face adjacency in CSR form: faces of vertex `i` are
    /// `vertex_faces[vertex_face_offsets[i]..vertex_face_offsets[i + 1]]`.
    pub vertex_face_offsets: Vec<u32>,
    pub vertex_faces: Vec<u32>,
    /// Face→jump-edge adjacency in CSR form (indices into `jump_edges`).
    pub face_jump_offsets: Vec<u32>,
    pub face_jumps: Vec<u32>,
    /// Number of connected components (through jump edges), unreferenced vertices not counted.
    pub n_components: usize,
}

impl Topology {
    /// Builds the connectivity of `faces` over `n_vertices` vertices. Face indices must be in
    /// range (the readers guarantee it).
    pub fn new(n_vertices: usize, faces: &[[u32; 3]]) -> Self {
        let n_faces = faces.len();
        // Directed half-edges (a, b) keyed by their undirected edge, sorted so that each
        // edge's incident faces are adjacent: O(F log F), no hash map, 16 bytes per half-edge.
        let mut n_collapsed_faces = 0;
        let mut half: Vec<(u64, u32, bool)> = Vec::with_capacity(faces.len() * 3);
        for (fi, f) in faces.iter().enumerate() {
            if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
                n_collapsed_faces += 1;
            }
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                if a != b {
                    let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                    half.push((key, fi as u32, a < b));
                }
            }
        }
        half.par_sort_unstable();

        let mut edges: Vec<[u32; 2]> = Vec::with_capacity(faces.len() * 3 / 2 + 4);
        let mut jump_edges = Vec::with_capacity(faces.len() * 3 / 2 + 4);
        let (mut n_boundary_edges, mut n_nonmanifold_edges, mut n_inconsistent_edges) = (0, 0, 0);
        let mut list: Vec<(u32, bool)> = Vec::with_capacity(4);
        let mut start = 0;
        while start < half.len() {
            let key = half[start].0;
            let mut end = start;
            list.clear();
            while end < half.len() && half[end].0 == key {
                let (_, f, dir) = half[end];
                // A face listing the same edge twice (a degenerate face) counts once.
                if !list.iter().any(|&(g, _)| g == f) {
                    list.push((f, dir));
                }
                end += 1;
            }
            start = end;
            let ei = edges.len() as u32;
            edges.push([(key >> 32) as u32, key as u32]);
            match list.len() {
                0 => {}
                1 => n_boundary_edges += 1,
                2 => {
                    let consistent =
                        (list[0].1 != list[1].1) != coincident(faces, list[0].0, list[1].0);
                    if !consistent {
                        n_inconsistent_edges += 1;
                    }
                    jump_edges.push(JumpEdge {
                        edge: ei,
                        faces: [list[0].0, list[1].0],
                        sign: if consistent { 1.0 } else { -1.0 },
                        nonmanifold: false,
                    });
                }
                _ => {
                    n_nonmanifold_edges += 1;
                    for w in list.windows(2) {
                        jump_edges.push(JumpEdge {
                            edge: ei,
                            faces: [w[0].0, w[1].0],
                            sign: if (w[0].1 != w[1].1) != coincident(faces, w[0].0, w[1].0) {
                                1.0
                            } else {
                                -1.0
                            },
                            nonmanifold: true,
                        });
                    }
                }
            }
        }
        drop(half);

        let (vertex_face_offsets, vertex_faces) = csr(
            n_vertices,
            faces.iter().enumerate().flat_map(|(fi, f)| {
                let mut vs = *f;
                // A repeated vertex index lists the face once for that vertex.
                if vs[1] == vs[0] {
                    vs[1] = u32::MAX;
                }
                if vs[2] == vs[0] || vs[2] == vs[1] {
                    vs[2] = u32::MAX;
                }
                vs.into_iter()
                    .filter(|&v| v != u32::MAX)
                    .map(move |v| (v as usize, fi as u32))
            }),
        );
        let (face_jump_offsets, face_jumps) = csr(
            n_faces,
            jump_edges
                .iter()
                .enumerate()
                .flat_map(|(j, e)| e.faces.map(|f| (f as usize, j as u32))),
        );
        let n_components = count_components(n_faces, &jump_edges);
        Topology {
            n_vertices,
            n_faces,
            edges,
            jump_edges,
            n_boundary_edges,
            n_nonmanifold_edges,
            n_inconsistent_edges,
            n_collapsed_faces,
            vertex_face_offsets,
            vertex_faces,
            face_jump_offsets,
            face_jumps,
            n_components,
        }
    }

    /// Faces incident to vertex `v`.
    pub fn faces_of_vertex(&self, v: usize) -> &[u32] {
        &self.vertex_faces
            [self.vertex_face_offsets[v] as usize..self.vertex_face_offsets[v + 1] as usize]
    }

    /// Jump edges incident to face `f`.
    pub fn jumps_of_face(&self, f: usize) -> &[u32] {
        &self.face_jumps[self.face_jump_offsets[f] as usize..self.face_jump_offsets[f + 1] as usize]
    }

    /// Sets `σ_e` of non-manifold jump edges from the input face normals: `+1` when the two
    /// normals point into the same half-space. Called once at set-up.
    pub fn orient_nonmanifold(&mut self, normals: &[[f64; 3]]) {
        for e in self.jump_edges.iter_mut().filter(|e| e.nonmanifold) {
            let (a, b) = (normals[e.faces[0] as usize], normals[e.faces[1] as usize]);
            let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            e.sign = if d >= 0.0 { 1.0 } else { -1.0 };
        }
    }

    /// Number of vertices referenced by no face.
    pub fn n_unreferenced_vertices(&self) -> usize {
        self.vertex_face_offsets
            .windows(2)
            .filter(|w| w[0] == w[1])
            .count()
    }
}

/// True when faces `a` and `b` use the same three vertices (a duplicated face, in either
/// winding). Coincident faces lie on top of each other, so the edge-direction rule for
/// orientation is inverted for them: same winding means the same normal.
fn coincident(faces: &[[u32; 3]], a: u32, b: u32) -> bool {
    let mut x = faces[a as usize];
    let mut y = faces[b as usize];
    x.sort_unstable();
    y.sort_unstable();
    x == y
}

/// Builds a CSR adjacency from `(row, value)` pairs, keeping the pairs' order within a row.
fn csr(n_rows: usize, pairs: impl Iterator<Item = (usize, u32)> + Clone) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; n_rows + 1];
    for (r, _) in pairs.clone() {
        offsets[r + 1] += 1;
    }
    for i in 0..n_rows {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut values = vec![0u32; offsets[n_rows] as usize];
    for (r, v) in pairs {
        values[fill[r] as usize] = v;
        fill[r] += 1;
    }
    (offsets, values)
}

/// The root of `x` in the union-find forest `p`, halving the path on the way.
fn find(p: &mut [u32], mut x: u32) -> u32 {
    while p[x as usize] != x {
        p[x as usize] = p[p[x as usize] as usize];
        x = p[x as usize];
    }
    x
}

/// Connected components of the face graph whose links are the jump edges.
fn count_components(n_faces: usize, jumps: &[JumpEdge]) -> usize {
    let mut parent: Vec<u32> = (0..n_faces as u32).collect();
    for e in jumps {
        let (a, b) = (find(&mut parent, e.faces[0]), find(&mut parent, e.faces[1]));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    (0..n_faces as u32)
        .filter(|&f| find(&mut parent, f) == f)
        .count()
}

/// The parts of a mesh: its faces grouped by shared vertices (two faces are in one part when
/// a chain of faces, each sharing a vertex with the next, joins them). Returns each face's
/// part, numbered in the order of the parts' first faces, and the number of parts.
///
/// Parts share nothing that the method couples: no edge (the TV term), no vertex (the vertex
/// update), so each can be denoised alone ([`crate::parts`]). Faces joined only through a
/// vertex, which [`Topology::n_components`] counts apart, are one part here.
pub fn vertex_parts(n_vertices: usize, faces: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..n_vertices as u32).collect();
    for f in faces {
        let a = find(&mut parent, f[0]);
        for &v in &f[1..] {
            let b = find(&mut parent, v);
            if a != b {
                // Keep `a` a root: it is the face's first vertex's.
                parent[b as usize] = a;
            }
        }
    }
    let mut label = vec![u32::MAX; n_vertices];
    let mut n_parts = 0u32;
    let parts = faces
        .iter()
        .map(|f| {
            let root = find(&mut parent, f[0]) as usize;
            if label[root] == u32::MAX {
                label[root] = n_parts;
                n_parts += 1;
            }
            label[root]
        })
        .collect();
    (parts, n_parts as usize)
}
