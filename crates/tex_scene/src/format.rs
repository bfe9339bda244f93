//! Scene formats v0 and v1: the JSON a scene file holds, as serde types. v1 adds the
//! objects of section 5 ([`crate::objects`]); a v0 file is a v1 file without them.
//!
//! Every struct rejects unknown fields (`#[serde(deny_unknown_fields)]`), so a typo in a
//! field name is an error that names the field, never a silently ignored setting. The
//! semantic checks (finite numbers, unit vectors, polygons on their plane, ...) are in
//! [`crate::load`]. See the crate documentation for a complete example.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The newest version this build reads (it reads every version from 0 up).
pub const FORMAT_VERSION: u32 = 1;

/// Largest accepted `camera.width` / `camera.height`.
pub const MAX_RESOLUTION: u32 = 16384;

/// Largest accepted log2 of a procedural texture side (4096 texels).
pub const MAX_LOG2_SIZE: u32 = 12;

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// 0 or 1 ([`FORMAT_VERSION`]); the v1 fields below need 1.
    pub version: u32,
    pub camera: Camera,
    /// Which form of eq. 3 selects the MIP level. Default `"exact"`.
    #[serde(default)]
    pub lod_mode: LodMode,
    /// Added to every pixel's LOD (levels). Default 0.
    #[serde(default)]
    pub lod_bias: f64,
    /// RGBT codes of pixels no opaque plane covers. Default `[0, 0, 0, 255]`.
    #[serde(default = "default_background")]
    pub background: [u8; 4],
    /// Named texture sources; planes refer to them by name. Built in name order (see
    /// [`crate::LoadedScene::texture_names`] for the resulting indices).
    pub textures: BTreeMap<String, TextureSpec>,
    /// Names of textures the texel memory holds in the compressed TC1 format
    /// (`tex_texture::tc1`, docs/ARCHITECTURE.md section 13.8): 8:1, lossy, opaque colour
    /// only, so not contour textures. Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub compressed: Vec<String>,
    /// Named 3-D textures placed in viewer space (docs/ARCHITECTURE.md section 15.7); a
    /// plane whose `texture` names one samples it in (u, v, r). Names are shared with
    /// `textures` (one name cannot be both). Default: none.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub volumes: BTreeMap<String, VolumeSpec>,
    /// Textured convex planar polygons, in viewer coordinates. Default (v1): none.
    #[serde(default)]
    pub planes: Vec<PlaneSpec>,
    /// v1: textured triangle meshes; each triangle becomes a plane appended to `planes`
    /// when the scene is loaded ([`crate::mesh`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub meshes: Vec<MeshSpec>,
    /// v1: analytic and array objects (section 17), rendered by recursive subdivision.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub objects: Vec<crate::objects::ObjectSpec>,
    /// v1: texture objects by name; an object's `texture` names one.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub texture_objects: BTreeMap<String, crate::objects::TextureObjectSpec>,
    /// v1: how the objects are subdivided, lit and their LODs chosen. Default: see
    /// [`crate::objects::RenderSpec`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render: Option<crate::objects::RenderSpec>,
}

fn default_background() -> [u8; 4] {
    [0, 0, 0, 255]
}

/// Pinhole camera at the origin looking along +Z, X right, Y up.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Pixels, 1..=16384.
    pub width: u32,
    /// Pixels, 1..=16384.
    pub height: u32,
    /// Full vertical field of view in degrees, in the open interval (0, 180).
    pub fov_y_deg: f64,
}

impl Camera {
    /// Focal length in pixels: `f = (height/2) / tan(fov_y/2)`.
    pub fn focal(&self) -> f64 {
        (self.height as f64 / 2.0) / (self.fov_y_deg.to_radians() / 2.0).tan()
    }
}

/// Form of the LOD of eq. 3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LodMode {
    /// `D^2` with D the distance from the eye to the hit point.
    #[default]
    Exact,
    /// The paper's `Z^2` approximation (Z the depth of the hit point).
    Z2,
}

/// Wrap mode of one texture axis (`"repeat"`, `"mirror"`, `"clamp"`): one definition for
/// textures and volumes, in the volume crate that both sit on.
pub use tex_volume::brick::Wrap;

fn default_wrap() -> [Wrap; 2] {
    [Wrap::Repeat, Wrap::Repeat]
}

/// One textured plane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Free text for reports. Default empty.
    #[serde(default)]
    pub name: String,
    /// Convex polygon, at least 3 vertices, either winding, all on the plane through
    /// `anchor` spanned by `u_axis`, `v_axis`.
    pub polygon: Vec<[f64; 3]>,
    /// Unit vector of increasing u.
    pub u_axis: [f64; 3],
    /// Unit vector of increasing v, orthogonal to `u_axis`.
    pub v_axis: [f64; 3],
    /// Point of the plane where (u, v) = (0, 0): the corner of texel (0, 0) of level 0.
    pub anchor: [f64; 3],
    /// Level-0 texels per unit of length along U and V, > 0.
    pub texels_per_unit: f64,
    /// Name of an entry of `textures`.
    pub texture: String,
    /// Wrap mode along u, then v. Default `["repeat", "repeat"]`.
    #[serde(default = "default_wrap")]
    pub wrap: [Wrap; 2],
    /// Contour texture: the T channel is a distance field sharpened by eq. 5-7 when the
    /// LOD is negative. Default false.
    #[serde(default)]
    pub contour: bool,
    /// Blend plane: its T is coverage over what lies behind it. Default false (opaque).
    #[serde(default)]
    pub blend: bool,
    /// Wrap mode along r, for a plane on a volume only. Default `"repeat"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap_r: Option<Wrap>,
    /// The general affine texture map (mesh triangles: skewed, anisotropic): when set,
    /// `u = s * texel_map.u . (P - anchor)`, `v = s * texel_map.v . (P - anchor)` with
    /// `s = texels_per_unit`, in place of `u_axis`, `v_axis` (which then only span the
    /// plane). Default: none (`u = s * u_axis . (P - anchor)`, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texel_map: Option<TexelMap>,
}

/// The texture-coordinate gradients of a plane's general affine map ([`PlaneSpec::texel_map`]):
/// any two vectors whose in-plane parts are not parallel (a part along the normal changes
/// nothing on the plane).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TexelMap {
    pub u: [f64; 3],
    pub v: [f64; 3],
}

/// v1: a textured triangle mesh whose every triangle becomes a plane (appended to
/// `planes`). Exactly one of `obj`, `gltf`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Free text for reports; default `meshes[k]`.
    #[serde(default)]
    pub name: String,
    /// An OBJ file (with its MTL), relative to the scene file's directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obj: Option<String>,
    /// A glTF 2.0 file (`.gltf` or `.glb`), relative to the scene file's directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gltf: Option<String>,
    /// Model (right-handed, after the z flip of the docs) to viewer coordinates.
    #[serde(default)]
    pub transform: crate::objects::TransformSpec,
    /// Overrides every material's sampler wrap (default: the file's; OBJ: repeat).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap: Option<[Wrap; 2]>,
    /// Skip triangles whose front (counter-clockwise) side faces away from the eye.
    /// Default true.
    #[serde(default = "yes")]
    pub cull_back_faces: bool,
}

fn yes() -> bool {
    true
}

/// Where a texture's texels come from. Exactly one key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TextureSpec {
    /// A PNG file, path relative to the scene file's directory. Both sides must be powers
    /// of two.
    Png(String),
    /// A JPEG file, the same way (T = 255).
    Jpeg(String),
    Checkerboard(CheckerboardSpec),
    LabelledGrid(LabelledGridSpec),
    Solid(SolidSpec),
    ContourText(ContourTextSpec),
    ContourPng(ContourPngSpec),
}

/// Two-colour checkerboard of `cell x cell` texel squares, `a` at texel (0, 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerboardSpec {
    pub log2_width: u32,
    pub log2_height: u32,
    /// Side of one square in texels, >= 1.
    pub cell: u32,
    pub a: [u8; 4],
    pub b: [u8; 4],
}

/// A grid of lines with each cell labelled by its coordinates (tex_texture's
/// `procedural::labelled_grid`): shows where texels land and which way u, v run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelledGridSpec {
    pub log2_width: u32,
    pub log2_height: u32,
    /// Side of one cell in texels, >= 1.
    pub cell: u32,
    /// Cell background.
    pub background: [u8; 4],
    /// Grid lines.
    pub line: [u8; 4],
    /// Cell labels ("column,row").
    pub text: [u8; 4],
}

/// One colour everywhere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidSpec {
    pub log2_width: u32,
    pub log2_height: u32,
    pub color: [u8; 4],
}

/// A contour texture of a text string drawn with the built-in bitmap font.
///
/// The mask is `font::text_mask(text, scale)`, padded with empty texels (text centred) to
/// the next power of two in each dimension (at least `downsample`), then turned into a
/// distance field downsampled by `downsample` (a power of two >= 1) with the given
/// `spread` (in output texels) and RGB `fill`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContourTextSpec {
    pub text: String,
    /// Mask pixels per font pixel, >= 1.
    pub scale: u32,
    pub downsample: u32,
    pub spread: f64,
    pub fill: [u8; 3],
}

/// A contour texture from a PNG mask (texel inside when its luminance >= `threshold`),
/// padded and downsampled as [`ContourTextSpec`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContourPngSpec {
    /// Relative to the scene file's directory.
    pub path: String,
    pub threshold: u8,
    pub downsample: u32,
    pub spread: f64,
    pub fill: [u8; 3],
}

/// A 3-D texture and where it sits: voxel `(x, y, z)` of the stored volume occupies the
/// box `origin + sum_a (c_a / voxels_per_unit[a]) * axes[a]` for `c_a` in `[x, x+1)` etc.,
/// so stored voxel coordinates `(u, v, r)` of a point `P` are
/// `voxels_per_unit[a] * axes[a] . (P - origin)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VolumeSpec {
    pub source: VolumeSource,
    /// How scalars become RGBT (docs 15.7). Default: the grey table `[s, s, s, s]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub classify: Option<ClassifySpec>,
    /// Viewer-space corner of voxel (0, 0, 0).
    pub origin: [f64; 3],
    /// Unit, pairwise orthogonal directions of increasing x, y, z (either handedness).
    pub axes: [[f64; 3]; 3],
    /// Voxels per unit length along x, y, z, each in (0, 1e6].
    pub voxels_per_unit: [f64; 3],
    /// Store the scalars and classify after filtering, in the pipeline's table (docs 15.9);
    /// default false: classify the voxels before storage (pre-classified RGBT8).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub post_classify: bool,
}

/// Where the voxels come from. Exactly one key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum VolumeSource {
    /// The 3-D Shepp-Logan head phantom sampled on a `dims` grid (`tex_volume::phantom`).
    SheppLogan { dims: [u32; 3] },
    /// The first 3-D volume of a NIfTI-1 file (`.nii` or `.nii.gz`), path relative to the
    /// scene file's directory, windowed to 8 bits (`tex_volume::nifti`).
    Nifti(String),
    /// A VTK XML ImageData file (`.vti`), path relative to the scene file's directory
    /// (`tex_volume::vti`).
    Vti(String),
}

/// A ramp classification table: entry `s` is transparent black for `s <= low`; above, with
/// `t = min(1, (s - low) / (high - low))`, RGB `= round(color * t)` and
/// `T = round(255 * opacity * t)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassifySpec {
    pub low: u8,
    /// `> low`.
    pub high: u8,
    pub color: [u8; 3],
    /// In [0, 1].
    pub opacity: f64,
}
