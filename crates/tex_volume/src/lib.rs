//! 3-D textures (docs/ARCHITECTURE.md section 15): the data a volume-mode plane samples.
//!
//! - [`volume`]: [`Volume`], its voxel formats (RGBT8, or 8-bit scalars classified after
//!   filtering by a 256-entry RGBT table), the power-of-two padding rule and size limits.
//! - [`phantom`]: the 3-D Shepp-Logan phantom, procedural (no download).
//! - [`nifti`], [`vti`]: readers of the two real volumes `tools/fetch_volumes.sh` fetches
//!   (NIfTI-1, VTK XML ImageData).
//! - [`brick`]: the bricked texel-memory layout and its bank function.
//! - [`reference`]: the f64 trilinear volume sampler the fixed-point path is measured
//!   against.

pub mod brick;
pub mod data;
pub mod nifti;
pub mod phantom;
pub mod reference;
pub mod traffic;
pub mod volume;
pub mod vti;

pub use volume::{ClassTable, Volume, VolumeError, Voxels};
