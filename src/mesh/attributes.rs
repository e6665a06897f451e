//! Attributes other than positions, carried from input to output unchanged.
//!
//! Denoising moves positions only, so everything here stays valid after it: colours and
//! texture coordinates belong to vertices (or to face corners) whose identity and order the
//! readers and writers keep. Normals are not carried: they describe the noisy surface and are
//! wrong once the vertices move.

/// Texture coordinates attached to face corners rather than to vertices, as OBJ stores them
/// (`vt` records referenced by `f v/vt`) and as PLY "wedge" texture coordinates do.
///
/// Kept so that an OBJ written back has the same `vt` list and the same `f v/vt` references,
/// which a per-vertex table cannot express when a vertex lies on a texture seam.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CornerTexcoords {
    /// The texture coordinates, in file order (the OBJ `vt` list).
    pub uvs: Vec<[f32; 2]>,
    /// For each triangle of [`crate::Mesh::faces`] (same index), the `uvs` index of each of its
    /// three corners, or [`CornerTexcoords::NONE`] for a corner without one.
    pub corners: Vec<[u32; 3]>,
}

impl CornerTexcoords {
    /// Marks a face corner that has no texture coordinate (an OBJ `f v` or `f v//vn` corner).
    pub const NONE: u32 = u32::MAX;
}

/// Attributes other than positions. Denoising never changes them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Attributes {
    /// Per-vertex colours, RGBA in 0..=1 (alpha 1 where the file has none).
    pub colors: Option<Vec<[f32; 4]>>,
    /// Per-vertex texture coordinates. Set where the file stores them per vertex (PLY, OFF
    /// `ST`) or where an OBJ's corner texture coordinates map one-to-one onto vertices.
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// Per-corner texture coordinates (OBJ `vt`, PLY face `texcoord`), see [`CornerTexcoords`].
    pub corner_texcoords: Option<CornerTexcoords>,
}
