//! The triangle mesh: positions, faces and the per-vertex attributes carried through I/O.
//!
//! Denoising moves positions only; faces, vertex order and attributes are kept as read.
//! Connectivity derived from the faces lives in [`crate::topology`], geometry derived from
//! positions in [`crate::operators`].

mod attributes;
pub mod io;

pub use attributes::{Attributes, CornerTexcoords};

/// A triangle mesh. Vertex `i` is `positions[i]`; faces index into it, counter-clockwise
/// seen from outside (the OBJ/OFF/PLY convention).
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// Vertex positions, in the input's frame and units.
    pub positions: Vec<[f64; 3]>,
    /// Triangles (polygons are fan-triangulated on input).
    pub faces: Vec<[u32; 3]>,
    /// What the input carried besides positions (texture coordinates, colours, ...).
    pub attributes: Attributes,
}

impl Mesh {
    /// A mesh with positions and faces only.
    pub fn new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Self {
        Mesh {
            positions,
            faces,
            attributes: Attributes::default(),
        }
    }

    /// The mesh of the faces `faces` (indices into [`Mesh::faces`]) alone: the vertices they
    /// use, in the order of their indices here, renumbered from 0 (none left unreferenced).
    /// Returns it with those vertices' indices here, to map its results back.
    pub fn sub_mesh(&self, faces: &[u32]) -> (Mesh, Vec<u32>) {
        let mut vertices: Vec<u32> = faces.iter().flat_map(|&f| self.faces[f as usize]).collect();
        vertices.sort_unstable();
        vertices.dedup();
        let mut local = vec![u32::MAX; self.positions.len()];
        for (i, &v) in vertices.iter().enumerate() {
            local[v as usize] = i as u32;
        }
        let mesh = Mesh::new(
            vertices
                .iter()
                .map(|&v| self.positions[v as usize])
                .collect(),
            faces
                .iter()
                .map(|&f| self.faces[f as usize].map(|v| local[v as usize]))
                .collect(),
        );
        (mesh, vertices)
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// Axis-aligned bounding box `(min, max)` of the vertices that faces reference.
    /// Unreferenced vertices are left out so that stray points do not distort the scale.
    pub fn bounding_box(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for f in &self.faces {
            for &v in f {
                let p = self.positions[v as usize];
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        if self.faces.is_empty() {
            return ([0.0; 3], [0.0; 3]);
        }
        (lo, hi)
    }

    /// Length of the bounding-box diagonal (see [`Mesh::bounding_box`]).
    pub fn bbox_diagonal(&self) -> f64 {
        let (lo, hi) = self.bounding_box();
        ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
    }
}
