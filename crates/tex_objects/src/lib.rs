//! Objects of section 5 of the paper (BRIEF.md, "Free forms and volumes"): quadrics, free
//! forms (a quadric plus perturbations of compact support), their sound enclosures over a
//! cell, Phong properties, and the f64 reference renderer by recursive subdivision of
//! object space (`render`), which finds each pixel's nearest visible voxel.
//!
//! This crate is the f64 reference side of issue 12: it produces, per pixel, the solid,
//! its world and model-space point and its normal. The texture side (a texture object's
//! mapping through the mapping unit, then the pipeline) takes the model point from here.

// Index loops over 3- and 4-vectors read as the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod freeform;
pub mod interval;
/// Triangle meshes: the legacy VTK POLYDATA reader and ray intersection (the globe of 17.7).
pub mod mesh;
pub mod quadric;
pub mod render;
pub mod shade;
pub mod terrain;
pub mod texture;

pub use freeform::{Bump, FreeForm};
pub use interval::{Aabb, Interval};
pub use quadric::{Affine, Quadric};
pub use render::{render, Analytic, Hit, Render, Solid, Stats, View};
pub use shade::{phong, Light, Properties};
pub use terrain::Terrain;
pub use texture::TextureObject;

/// What can be wrong with an object, named for the scene loader's messages.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjectError {
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    #[error("{0} must be positive, got {1}")]
    NotPositive(&'static str, f64),
    #[error("the quadratic coefficients (a..f) are all zero: a plane, not a quadric")]
    NotQuadric,
    #[error("a hyperboloid has 1 or 2 sheets, got {0}")]
    Sheets(u8),
    #[error("the transform is singular (determinant {0:e})")]
    Singular(f64),
    #[error("the clip box is empty (lo >= hi on some axis)")]
    EmptyClip,
    #[error("view size {0}x{1} is outside 1..=16384")]
    ViewSize(u32, u32),
    #[error("view: {0}")]
    View(&'static str),
    #[error("a height grid needs 2..=65536 samples a side, got {0}x{1}")]
    GridSize(usize, usize),
    #[error("a height grid of this size needs {1} heights, got {0}")]
    GridLength(usize, usize),
    #[error("{0} must be in [0, 1], got {1}")]
    Weight(&'static str, f64),
}

#[cfg(test)]
mod tests;
