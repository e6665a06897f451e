//! # tvdenoise
//!
//! Feature-preserving mesh denoising after Zhang, Wu, Zhang and Deng, "Variational Mesh
//! Denoising Using Total Variation and Piecewise Constant Function Space", IEEE TVCG 2015.
//!
//! Two stages:
//! 1. [`filter`]: the face normals are filtered by minimising a weighted vectorial total
//!    variation (eq. 8) with an augmented Lagrangian method (Algorithm 1);
//! 2. [`vertex_update`]: the vertices are moved to fit the filtered normals (Sun et al. 2007).
//!
//! By default both stages run twice, the second time on the first output at 4 α
//! ([`denoise::PASSES`]), and a shape of planes only is recognised on the first output and
//! run again with planar parameters and one more pass ([`params::curved_share_off_creases`],
//! [`params::PLANAR_EXTRA_PASSES`]), as is noise with a strong tangential part
//! ([`params::TANGENTIAL_EXTRA_PASSES`]); none of this is in the paper, and
//! `passes: 1` with α and r given is its method.
//!
//! The vertex update weighs each face by how well it fits its filtered normal along the
//! creases of piecewise-flat shapes and everywhere under impulsive noise
//! ([`vertex_update::trust_floors`]; not in the paper, `trust_faces: false` is Sun et al.'s).
//!
//! A mesh of several separate parts is denoised part by part when α and r are left to the
//! rule, each part with the parameters read on it alone ([`parts`]).
//!
//! With α and r left to the rule, its choice is then tested against neighbours on a grid by
//! how well each predicts vertices held out of the input, and a clearly better one is taken
//! ([`holdout`]; not in the paper, `holdout: false` turns it off).
//!
//! How far the output moves when α or r moves by a small step (the robustness of the paper's
//! Theorem 1) is measured by [`stability`]: the default's run again at its own parameters and
//! at α, r × (1 ± step).
//!
//! The CPU path (f64) is the reference; [`gpu`] runs the same iteration in WGSL compute
//! shaders through `wgpu`.
pub mod denoise;
pub mod error;
pub mod filter;
pub mod generate;
pub mod gpu;
pub mod holdout;
pub mod mesh;
pub mod metrics;
pub mod noise;
pub mod operators;
pub mod params;
pub mod parts;
pub mod render;
pub mod report;
pub mod resources;
pub mod solver;
pub mod stability;
pub mod testdata;
pub mod topology;
pub mod tune;
pub mod vertex_update;

pub use denoise::{denoise, Backend, DenoiseOptions, DenoiseReport};
pub use error::{Error, Result};
pub use mesh::Mesh;
