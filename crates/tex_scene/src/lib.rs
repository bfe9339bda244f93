//! Scenes for the texture unit: the JSON scene format v0, the driver that turns each plane
//! into the per-plane constants of eq. 1 and eq. 3, the rasteriser that lists the
//! fragments of every pixel, and the compositor.
//!
//! # Scene format v0
//!
//! A scene file is one JSON object. Every object rejects unknown fields. A full example
//! (all fields; the ones marked optional below may be left out):
//!
//! ```json
//! {
//!   "version": 0,
//!   "camera": { "width": 640, "height": 480, "fov_y_deg": 60 },
//!   "lod_mode": "exact",
//!   "lod_bias": 0.0,
//!   "background": [40, 60, 90, 255],
//!   "textures": {
//!     "checker": { "checkerboard": { "log2_width": 8, "log2_height": 8, "cell": 16,
//!                                    "a": [230, 230, 230, 255], "b": [30, 30, 30, 255] } },
//!     "grid":    { "labelled_grid": { "log2_width": 8, "log2_height": 8, "cell": 32,
//!                                     "background": [200, 200, 160, 255],
//!                                     "line": [20, 20, 80, 255],
//!                                     "text": [120, 20, 20, 255] } },
//!     "white":   { "solid": { "log2_width": 0, "log2_height": 0, "color": [255, 255, 255, 255] } },
//!     "photo":   { "png": "textures/photo.png" },
//!     "tmu":     { "contour_text": { "text": "TMU", "scale": 8, "downsample": 8,
//!                                    "spread": 2.0, "fill": [200, 20, 20] } },
//!     "logo":    { "contour_png": { "path": "textures/logo.png", "threshold": 128,
//!                                   "downsample": 4, "spread": 2.0, "fill": [0, 0, 0] } }
//!   },
//!   "planes": [
//!     { "name": "floor",
//!       "polygon": [[-50, -1, 1], [50, -1, 1], [50, -1, 400], [-50, -1, 400]],
//!       "u_axis": [1, 0, 0], "v_axis": [0, 0, 1], "anchor": [0, -1, 0],
//!       "texels_per_unit": 16.0, "texture": "checker",
//!       "wrap": ["repeat", "repeat"], "contour": false, "blend": false }
//!   ]
//! }
//! ```
//!
//! Fields:
//! - `version`: 0, or 1 for the objects of [`objects`] (format v1: scenes/README.md,
//!   docs/ARCHITECTURE.md 17.6).
//! - `camera`: `width`, `height` in pixels (1..=16384); `fov_y_deg` the full vertical field
//!   of view in the open interval (0, 180).
//! - `lod_mode` (optional, default `"exact"`): `"exact"` (D^2) or `"z2"` (the paper's
//!   Z^2 form) of eq. 3; see [`driver`].
//! - `lod_bias` (optional, default 0): added to every LOD, in levels, within +-32.
//! - `background` (optional, default `[0, 0, 0, 255]`): RGBT codes where no opaque plane
//!   is hit; its T is its coverage.
//! - `textures`: name -> source, each exactly one of
//!   - `{"png": path}`: a PNG (any colour type; alpha becomes T), path relative to the
//!     scene file's directory; both sides powers of two;
//!   - `{"jpeg": path}`: the same from a JPEG (T = 255);
//!   - `{"checkerboard": {log2_width, log2_height, cell, a, b}}`: squares of `cell` texels,
//!     colour `a` at texel (0, 0);
//!   - `{"labelled_grid": {log2_width, log2_height, cell, background, line, text}}`: grid
//!     lines every `cell` texels in colour `line`, each cell labelled "column,row" in
//!     colour `text`;
//!   - `{"solid": {log2_width, log2_height, color}}`;
//!   - `{"contour_text": {text, scale, downsample, spread, fill}}`: a contour (distance
//!     field) texture of `text` in the built-in 5x7 font, `scale` mask pixels per font
//!     pixel (1..=64), the mask padded (centred) to powers of two, then downsampled by
//!     `downsample` (a power of two, 1..=64) with `spread` (output texels, > 0) and RGB
//!     `fill`;
//!   - `{"contour_png": {path, threshold, downsample, spread, fill}}`: the same from a PNG
//!     mask (inside where luminance * alpha >= threshold).
//!
//!   `log2_*` are at most 12 for procedural textures.
//! - `compressed` (optional): names of textures the texel memory stores in the TC1 format
//!   (`tex_texture::tc1`, docs/ARCHITECTURE.md section 13.8); not contour textures.
//! - `planes`: each a convex polygon in viewer coordinates:
//!   - `name` (optional): free text;
//!   - `polygon`: at least 3 vertices, either winding, convex, non-degenerate, every
//!     vertex within `1e-6 * scale` of the plane (`scale` = the largest distance from the
//!     eye of the anchor or a vertex); coordinates within +-1e6;
//!   - `u_axis`, `v_axis`: unit (within 1e-6 relative) and orthogonal (|U.V| <= 1e-6);
//!     the plane normal is `U x V`;
//!   - `anchor`: the point where (u, v) = (0, 0), on the plane;
//!   - `texels_per_unit`: level-0 texels per unit length, in (0, 1e6];
//!   - `texture`: a name from `textures`;
//!   - `wrap` (optional, default `["repeat", "repeat"]`): per axis u, v: `"repeat"`,
//!     `"mirror"` or `"clamp"`;
//!   - `contour` (optional, default false): the T channel is a contour (eq. 5-7);
//!   - `blend` (optional, default false): T is coverage over what lies behind; otherwise
//!     the plane is opaque.
//!   - `wrap_r` (optional, default `"repeat"`, planes on a volume only): wrap along r.
//! - `volumes` (optional): name -> a 3-D texture placed in viewer space,
//!   `{source, classify?, origin, axes, voxels_per_unit, post_classify?}`
//!   (docs/ARCHITECTURE.md 15.7; `post_classify` stores the scalars and classifies after
//!   the ALU, 15.9):
//!   `source` one of `{"shepp_logan": {"dims": [x, y, z]}}`, `{"nifti": path}`,
//!   `{"vti": path}`; `classify` a ramp table `{low, high, color, opacity}`; `origin` the
//!   corner of voxel (0, 0, 0), `axes` three unit orthogonal directions, `voxels_per_unit`
//!   three scales. A plane whose `texture` names a volume samples it in (u, v, r), and an
//!   empty `polygon` on it means the plane's section of the volume's data box.
//!
//! - `meshes` (optional, v1): textured triangle meshes (OBJ + MTL, glTF 2.0), each
//!   triangle a plane with a general affine `texel_map` ([`mesh`]; scenes/README.md).
//!
//! Every number is checked to be finite after parsing (a literal such as `1e999` is
//! rejected, never turned into infinity). Every error names the scene file and the JSON
//! path of the offending value, e.g.
//! `scenes/x.json: planes[2].u_axis: not a unit vector (length 1.7; tolerance 1e-6 relative)`.
//!
//! # Viewer coordinates
//!
//! Eye at the origin, X right, Y up, looking along +Z. Pixel `(i, j)` (column `i` from the
//! left, row `j` from the top) has the centre ray
//! `d(i, j) = (i + 0.5 - width/2, height/2 - (j + 0.5), f)`, with
//! `f = (height/2) / tan(fov_y/2)` the focal length in pixels.
//!
//! The driver's derivations (eq. 1 matrix, `L0`, the LOD decision) are in [`driver`];
//! fragment generation and composition in [`raster`].

pub mod driver;
pub mod error;
pub mod format;
pub mod hostile;
pub mod load;
pub mod mesh;
pub mod objects;
pub mod raster;

pub use driver::PlaneSetup;
pub use error::{ErrorKind, SceneError};
pub use format::{
    Camera, CheckerboardSpec, ClassifySpec, ContourPngSpec, ContourTextSpec, LabelledGridSpec, LodMode, MeshSpec,
    PlaneSpec, Scene, SolidSpec, TexelMap, TextureSpec, VolumeSource, VolumeSpec, Wrap, FORMAT_VERSION, MAX_RESOLUTION,
};
pub use load::{texture_from_spec, LoadedScene};
pub use raster::{
    compose, compose_rows, encode_png, fragments, fragments_rows, fragments_rows_unbinned, plane_box, quantize,
    quantize_code, write_png, Fragment, PixelBox, PngRows,
};

#[cfg(test)]
mod mesh_tests;
#[cfg(test)]
mod raster_tests;
#[cfg(test)]
mod tests;
