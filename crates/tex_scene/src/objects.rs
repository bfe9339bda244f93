//! Scene format v1: the objects of section 5 (docs/ARCHITECTURE.md section 17.6), their
//! JSON types, their checks (every message names the JSON path) and the build into
//! `tex_objects`' solids, properties and texture objects.
//!
//! A texture object is "an object that modifies the properties of another object and is
//! not itself displayed": it names an array (a 2-D texture of `textures` or a 3-D one of
//! `volumes`), a mapping and the properties it modifies. In the hardware it is one entry
//! of the plane table with zero linear forms (an edge-on plane's entry, 10.2): only its
//! descriptor and level bases are read, by the coordinate fragments (15.10) its object's
//! hits send. The loader appends one such plane per texture object after the scene's own
//! planes ([`ObjectScene::first_slot`]).

use crate::error::{ErrorKind, SceneError};
use crate::format::Wrap;
use serde::{Deserialize, Serialize};
use std::path::Path;
use tex_mapping::reference::Mapping;
use tex_objects::{Aabb, Affine, Bump, FreeForm, Light, Properties, Quadric, Solid, Terrain, TextureObject, View};

/// Largest number of objects a scene holds.
pub const MAX_OBJECTS: usize = 256;

/// Largest number of perturbations of one free form.
pub const MAX_PERTURBATIONS: usize = 1024;

/// Largest side of a height grid, in samples.
pub const MAX_GRID_SIDE: usize = 4097;

/// Largest absolute model coordinate, scale or coefficient an object may give.
pub const MAX_OBJECT_VALUE: f64 = 1e6;

/// An object: its shape in model space, where it is (`transform`), how it looks
/// (`properties`) and, optionally, the texture object that modifies those.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Free text for reports. Default empty.
    #[serde(default)]
    pub name: String,
    pub shape: ShapeSpec,
    /// Model to world (viewer) coordinates. Default: the identity.
    #[serde(default)]
    pub transform: TransformSpec,
    /// Model-space box `[lo, hi]` that cuts an analytic shape (its faces are surface where
    /// they cut the solid). Default: the shape's own box for an ellipsoid or a free form
    /// on one; required for the unbounded quadrics; not allowed on a height grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip: Option<[[f64; 3]; 2]>,
    #[serde(default)]
    pub properties: PropertiesSpec,
    /// Name of an entry of `texture_objects`. Default: none (the object answers its
    /// properties).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture: Option<String>,
}

/// The shape, in model space. Exactly one key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// `sum x_a^2 / r_a^2 <= 1`.
    Ellipsoid { radii: [f64; 3] },
    /// Along z: `x^2/rx^2 + y^2/ry^2 <= 1`.
    Cylinder { radii: [f64; 2] },
    /// Double cone `x^2 + y^2 <= k^2 z^2`.
    Cone { slope: f64 },
    /// `x^2 + y^2 <= a z`.
    Paraboloid { a: f64 },
    /// `x^2 + y^2 - z^2 -+ 1 <= 0` with 1 or 2 sheets.
    Hyperboloid { sheets: u8 },
    /// `a x^2 + b y^2 + c z^2 + d xy + e yz + f xz + g x + h y + i z + j <= 0`.
    Quadric { coefficients: [f64; 10] },
    /// A quadric plus perturbations of compact support (17.1).
    FreeForm(FreeFormSpec),
    /// An array object: a height grid rendered as terrain (17.1).
    HeightGrid(HeightGridSpec),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeFormSpec {
    /// A quadric shape (not a free form or a height grid).
    pub base: Box<ShapeSpec>,
    pub perturbations: Vec<PerturbationSpec>,
}

/// `strength * max(0, 1 - sum ((x_a - c_a) / r_a)^2)^3` added to the quadric: negative
/// strengths raise a bump, positive ones a dent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbationSpec {
    pub centre: [f64; 3],
    pub radius: [f64; 3],
    pub strength: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightGridSpec {
    pub heights: HeightSource,
    /// Depth of the solid below its lowest sample, > 0. Default 1.
    #[serde(default = "one")]
    pub thickness: f64,
}

fn one() -> f64 {
    1.0
}

/// Where the heights come from (sample `(i, j)` sits at model `(i, j, h)`). Exactly one key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum HeightSource {
    /// `nx * ny` heights, row-major (`nx` per row).
    Values { nx: usize, ny: usize, values: Vec<f64> },
    /// `count` Gaussian hills of peak `height` placed by a seeded generator (SplitMix64):
    /// for hill k, centre `(r0 (nx-1), r1 (ny-1))`, width `(0.05 + 0.15 r2) (nx-1)`, peak
    /// `height (0.3 + 0.7 r3)`, `r` the generator's next four numbers in `[0, 1)`.
    Hills { nx: usize, ny: usize, count: u32, seed: u64, height: f64 },
}

/// Scale per axis, then rotations about x, y, z (degrees, in that order), then translation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformSpec {
    #[serde(default = "ones")]
    pub scale: [f64; 3],
    #[serde(default)]
    pub rotate_deg: [f64; 3],
    #[serde(default)]
    pub translate: [f64; 3],
}

fn ones() -> [f64; 3] {
    [1.0; 3]
}

impl Default for TransformSpec {
    fn default() -> Self {
        TransformSpec { scale: ones(), rotate_deg: [0.0; 3], translate: [0.0; 3] }
    }
}

/// The paper's properties; each field defaults to `tex_objects::Properties::default()`'s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropertiesSpec {
    /// RGB in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shininess: Option<f64>,
    /// 0 opaque .. 1 invisible.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translucency: Option<f64>,
}

impl PropertiesSpec {
    pub fn resolve(&self) -> Properties {
        let d = Properties::default();
        Properties {
            color: self.color.unwrap_or(d.color),
            ambient: self.ambient.unwrap_or(d.ambient),
            diffuse: self.diffuse.unwrap_or(d.diffuse),
            specular: self.specular.unwrap_or(d.specular),
            shininess: self.shininess.unwrap_or(d.shininess),
            translucency: self.translucency.unwrap_or(d.translucency),
        }
    }
}

/// The mapping of a texture object (section 16).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MappingSpec {
    Linear,
    Cylindrical,
    Spherical,
}

impl MappingSpec {
    pub fn mapping(self) -> Mapping {
        match self {
            MappingSpec::Linear => Mapping::Linear,
            MappingSpec::Cylindrical => Mapping::Cylindrical,
            MappingSpec::Spherical => Mapping::Spherical,
        }
    }
}

/// A property a texture object sets from the filtered texel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Modifies {
    /// `color = RGB / 255`.
    Color,
    /// `translucency = 1 - T / 255` (T is coverage, as on a blend plane).
    Opacity,
    /// `specular *= T / 255` (a gloss map).
    Specular,
}

/// How a texture object's LOD is chosen (17.5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LodRule {
    /// The ray-differential footprint on the tangent plane.
    #[default]
    Exact,
    /// The pixel's voxel times the map's largest stretch.
    Voxel,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureObjectSpec {
    /// A name of `textures` (2-D) or `volumes` (3-D).
    pub array: String,
    pub mapping: MappingSpec,
    /// The texture's frame in the textured object's model space: a model point `p` is
    /// mapped at `frame^-1 p`. Default: the identity.
    #[serde(default)]
    pub frame: TransformSpec,
    /// Default `["color"]`.
    #[serde(default = "default_modifies")]
    pub modifies: Vec<Modifies>,
    /// Wrap along u, v. Default `["repeat", "repeat"]` for a linear map, `["repeat",
    /// "clamp"]` otherwise (U goes round, V runs pole to pole or along the axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap: Option<[Wrap; 2]>,
    /// Wrap along r, a 3-D array only. Default `"repeat"` (linear) or `"clamp"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap_r: Option<Wrap>,
    /// Contour texture (eq. 5-7), a 2-D array only. Default false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub contour: bool,
    /// Added to the LOD, in levels, within +-32. Default 0.
    #[serde(default)]
    pub lod_bias: f64,
}

fn default_modifies() -> Vec<Modifies> {
    vec![Modifies::Color]
}

impl TextureObjectSpec {
    pub fn wraps(&self) -> [Wrap; 3] {
        let linear = self.mapping == MappingSpec::Linear;
        let d = if linear { Wrap::Repeat } else { Wrap::Clamp };
        let [wu, wv] = self.wrap.unwrap_or([Wrap::Repeat, d]);
        [wu, wv, self.wrap_r.unwrap_or(d)]
    }
}

/// How the renderer subdivides (17.3) and picks LODs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSpec {
    /// A leaf's depth in pixel widths at its depth, in (0, 64]. Default 1 (cubic voxels).
    #[serde(default = "one")]
    pub voxel: f64,
    /// Nothing nearer than this is drawn, > 0. Default 1e-3.
    #[serde(default = "default_near")]
    pub near: f64,
    /// Steps of false position refining each hit along its ray (`tex_objects::View::refine`),
    /// 0..=64 (0: the leaf's middle). Default 4 (`tmu tradeoffs`, docs 17.8).
    #[serde(default = "default_refine")]
    pub refine: u32,
    #[serde(default)]
    pub lod_rule: LodRule,
    /// Towards the light, world coordinates (normalised). Default `[-0.4, 0.6, -0.7]`.
    #[serde(default = "default_light")]
    pub light: [f64; 3],
}

fn default_refine() -> u32 {
    4
}

fn default_near() -> f64 {
    1e-3
}

fn default_light() -> [f64; 3] {
    [-0.4, 0.6, -0.7]
}

impl Default for RenderSpec {
    fn default() -> Self {
        RenderSpec {
            voxel: 1.0,
            near: default_near(),
            refine: default_refine(),
            lod_rule: LodRule::Exact,
            light: default_light(),
        }
    }
}

/// A texture object, built: what the mapping needs and which plane-table entry it uses.
#[derive(Clone, Debug)]
pub struct BuiltTextureObject {
    pub name: String,
    pub object: TextureObject,
    /// Its plane-table entry (index into the scene's planes).
    pub plane: usize,
    /// `Some(volume index)` for a 3-D array, else the 2-D texture's index.
    pub volume: Option<usize>,
    pub texture: usize,
    pub modifies: Vec<Modifies>,
    pub wraps: [Wrap; 3],
    pub contour: bool,
    pub lod_bias: f64,
    /// log2 of the array's sides (level 0; `[w, h, 0]` for a 2-D one).
    pub log2: [u32; 3],
}

/// The objects of a v1 scene, built.
#[derive(Clone, Debug)]
pub struct ObjectScene {
    pub names: Vec<String>,
    pub solids: Vec<Solid>,
    pub properties: Vec<Properties>,
    /// Index into `textures` of each object's texture object.
    pub texture_of: Vec<Option<usize>>,
    pub textures: Vec<BuiltTextureObject>,
    /// The first plane that is a texture object's entry.
    pub first_slot: usize,
    pub view: View,
    pub light: Light,
    pub lod_rule: LodRule,
}

pub(crate) struct Ck<'a> {
    pub file: &'a Path,
}

impl Ck<'_> {
    pub fn err(&self, path: impl Into<String>, msg: impl Into<String>) -> SceneError {
        SceneError::new(self.file, path, ErrorKind::Invalid, msg)
    }

    fn num(&self, path: &str, x: f64) -> Result<f64, SceneError> {
        if !x.is_finite() {
            return Err(self.err(path, format!("not a finite number ({x})")));
        }
        if x.abs() > MAX_OBJECT_VALUE {
            return Err(self.err(path, format!("{x} out of range (|x| <= {MAX_OBJECT_VALUE:e})")));
        }
        Ok(x)
    }

    fn nums(&self, path: &str, v: &[f64]) -> Result<(), SceneError> {
        for (k, &x) in v.iter().enumerate() {
            self.num(&format!("{path}[{k}]"), x)?;
        }
        Ok(())
    }

    fn positive(&self, path: &str, x: f64) -> Result<f64, SceneError> {
        self.num(path, x)?;
        if x <= 0.0 {
            return Err(self.err(path, format!("{x} must be > 0")));
        }
        Ok(x)
    }

    pub fn transform(&self, path: &str, t: &TransformSpec) -> Result<Affine, SceneError> {
        self.nums(&format!("{path}.scale"), &t.scale)?;
        self.nums(&format!("{path}.rotate_deg"), &t.rotate_deg)?;
        self.nums(&format!("{path}.translate"), &t.translate)?;
        for (k, &s) in t.scale.iter().enumerate() {
            if s.abs() < 1e-6 {
                return Err(
                    self.err(format!("{path}.scale[{k}]"), format!("{s}: a scale must be at least 1e-6 in size"))
                );
            }
        }
        Affine::from_parts(t.scale, t.rotate_deg, t.translate).map_err(|e| self.err(path, e.to_string()))
    }

    fn unit(&self, path: &str, x: Option<f64>) -> Result<(), SceneError> {
        if let Some(x) = x {
            self.num(path, x)?;
            if !(0.0..=1.0).contains(&x) {
                return Err(self.err(path, format!("{x} must be in [0, 1]")));
            }
        }
        Ok(())
    }

    pub fn properties(&self, path: &str, p: &PropertiesSpec) -> Result<Properties, SceneError> {
        if let Some(c) = p.color {
            for (k, &x) in c.iter().enumerate() {
                self.unit(&format!("{path}.color[{k}]"), Some(x))?;
            }
        }
        self.unit(&format!("{path}.ambient"), p.ambient)?;
        self.unit(&format!("{path}.diffuse"), p.diffuse)?;
        self.unit(&format!("{path}.specular"), p.specular)?;
        self.unit(&format!("{path}.translucency"), p.translucency)?;
        if let Some(s) = p.shininess {
            self.num(&format!("{path}.shininess"), s)?;
            if !(1.0..=1024.0).contains(&s) {
                return Err(self.err(format!("{path}.shininess"), format!("{s} must be in [1, 1024]")));
            }
        }
        Ok(p.resolve())
    }

    /// A quadric shape; `None` for a free form or height grid.
    fn quadric(&self, path: &str, s: &ShapeSpec) -> Result<Option<(Quadric, Option<Aabb>)>, SceneError> {
        let e = |r: Result<Quadric, tex_objects::ObjectError>| r.map_err(|e| self.err(path, e.to_string()));
        Ok(Some(match s {
            ShapeSpec::Ellipsoid { radii } => {
                for (k, &r) in radii.iter().enumerate() {
                    self.positive(&format!("{path}.ellipsoid.radii[{k}]"), r)?;
                }
                // Its own box, a hair larger so that no face touches the surface.
                let b = radii.map(|r| r * (1.0 + 1e-6));
                (e(Quadric::ellipsoid(*radii))?, Some(Aabb { lo: b.map(|x| -x), hi: b }))
            }
            ShapeSpec::Cylinder { radii } => {
                for (k, &r) in radii.iter().enumerate() {
                    self.positive(&format!("{path}.cylinder.radii[{k}]"), r)?;
                }
                (e(Quadric::cylinder(radii[0], radii[1]))?, None)
            }
            ShapeSpec::Cone { slope } => {
                (e(Quadric::cone(self.positive(&format!("{path}.cone.slope"), *slope)?))?, None)
            }
            ShapeSpec::Paraboloid { a } => {
                (e(Quadric::paraboloid(self.positive(&format!("{path}.paraboloid.a"), *a)?))?, None)
            }
            ShapeSpec::Hyperboloid { sheets } => {
                if !(1..=2).contains(sheets) {
                    return Err(self.err(format!("{path}.hyperboloid.sheets"), format!("{sheets}: 1 or 2")));
                }
                (e(Quadric::hyperboloid(*sheets))?, None)
            }
            ShapeSpec::Quadric { coefficients } => {
                self.nums(&format!("{path}.quadric.coefficients"), coefficients)?;
                (
                    Quadric::from_coefficients(*coefficients)
                        .map_err(|e| self.err(format!("{path}.quadric.coefficients"), e.to_string()))?,
                    None,
                )
            }
            ShapeSpec::FreeForm(_) | ShapeSpec::HeightGrid(_) => return Ok(None),
        }))
    }

    fn clip(&self, path: &str, c: &[[f64; 3]; 2]) -> Result<Aabb, SceneError> {
        self.nums(&format!("{path}[0]"), &c[0])?;
        self.nums(&format!("{path}[1]"), &c[1])?;
        for (a, (lo, hi)) in c[0].iter().zip(&c[1]).enumerate() {
            if lo >= hi {
                return Err(self
                    .err(path, format!("empty on axis {a}: lo {lo} >= hi {hi} (give [[lo x, y, z], [hi x, y, z]])")));
            }
        }
        Ok(Aabb { lo: c[0], hi: c[1] })
    }

    pub fn object(&self, k: usize, o: &ObjectSpec) -> Result<Solid, SceneError> {
        let path = format!("objects[{k}]");
        let t = self.transform(&format!("{path}.transform"), &o.transform)?;
        let shape_path = format!("{path}.shape");
        if let ShapeSpec::HeightGrid(g) = &o.shape {
            if o.clip.is_some() {
                return Err(self.err(format!("{path}.clip"), "a height grid is not clipped (it is its own box)"));
            }
            let hp = format!("{shape_path}.height_grid");
            let thickness = self.positive(&format!("{hp}.thickness"), g.thickness)?;
            let (nx, ny, h) = heights(self, &format!("{hp}.heights"), &g.heights)?;
            let grid = Terrain::new(nx, ny, h, thickness).map_err(|e| self.err(&hp, e.to_string()))?;
            return Ok(Solid::terrain(grid, t));
        }
        let (form, own_box) = match &o.shape {
            ShapeSpec::FreeForm(f) => {
                let fp = format!("{shape_path}.free_form");
                let Some((q, b)) = self.quadric(&format!("{fp}.base"), &f.base)? else {
                    return Err(self.err(format!("{fp}.base"), "a free form's base is a quadric"));
                };
                if f.perturbations.len() > MAX_PERTURBATIONS {
                    return Err(self.err(
                        format!("{fp}.perturbations"),
                        format!("{} perturbations, at most {MAX_PERTURBATIONS}", f.perturbations.len()),
                    ));
                }
                let mut bumps = Vec::with_capacity(f.perturbations.len());
                let mut own = b;
                for (i, p) in f.perturbations.iter().enumerate() {
                    let pp = format!("{fp}.perturbations[{i}]");
                    self.nums(&format!("{pp}.centre"), &p.centre)?;
                    for (a, &r) in p.radius.iter().enumerate() {
                        self.positive(&format!("{pp}.radius[{a}]"), r)?;
                    }
                    self.num(&format!("{pp}.strength"), p.strength)?;
                    bumps.push(Bump::new(p.centre, p.radius, p.strength).map_err(|e| self.err(&pp, e.to_string()))?);
                    // A bump may carry the surface out of the base's box: the default clip
                    // grows by every support box.
                    if let Some(b) = own.as_mut() {
                        for a in 0..3 {
                            b.lo[a] = b.lo[a].min(p.centre[a] - p.radius[a]);
                            b.hi[a] = b.hi[a].max(p.centre[a] + p.radius[a]);
                        }
                    }
                }
                (FreeForm::new(&q, &bumps, &t), own)
            }
            s => {
                let (q, b) = self.quadric(&shape_path, s)?.expect("a quadric shape");
                (FreeForm::new(&q, &[], &t), b)
            }
        };
        let clip = match (&o.clip, own_box) {
            (Some(c), _) => self.clip(&format!("{path}.clip"), c)?,
            (None, Some(b)) => b,
            (None, None) => {
                return Err(self.err(
                    format!("{path}.clip"),
                    "missing: an unbounded quadric needs a clip box [[lo x, y, z], [hi x, y, z]]",
                ))
            }
        };
        Solid::analytic(form, t, clip).map_err(|e| self.err(format!("{path}.clip"), e.to_string()))
    }

    pub fn render(&self, r: &RenderSpec, camera: &crate::Camera) -> Result<(View, Light), SceneError> {
        let mut v = View::new(camera.width, camera.height, camera.fov_y_deg);
        self.num("render.voxel", r.voxel)?;
        if !(r.voxel > 0.0 && r.voxel <= 64.0) {
            return Err(self.err("render.voxel", format!("{} must be in (0, 64]", r.voxel)));
        }
        self.positive("render.near", r.near)?;
        self.nums("render.light", &r.light)?;
        let len = (r.light[0] * r.light[0] + r.light[1] * r.light[1] + r.light[2] * r.light[2]).sqrt();
        if len < 1e-9 {
            return Err(self.err("render.light", "a zero direction"));
        }
        if r.refine > 64 {
            return Err(self.err("render.refine", format!("{}: at most 64 steps", r.refine)));
        }
        (v.voxel, v.near, v.refine) = (r.voxel, r.near, r.refine);
        Ok((v, Light { direction: r.light.map(|x| x / len) }))
    }
}

/// A small deterministic generator (SplitMix64) for `hills`.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn heights(c: &Ck, path: &str, h: &HeightSource) -> Result<(usize, usize, Vec<f64>), SceneError> {
    let (nx, ny) = match h {
        HeightSource::Values { nx, ny, .. } => (*nx, *ny),
        HeightSource::Hills { nx, ny, .. } => (*nx, *ny),
    };
    if !(2..=MAX_GRID_SIDE).contains(&nx) || !(2..=MAX_GRID_SIDE).contains(&ny) {
        return Err(c.err(path, format!("{nx}x{ny} samples: each side in 2..={MAX_GRID_SIDE}")));
    }
    match h {
        HeightSource::Values { values, .. } => {
            if values.len() != nx * ny {
                return Err(c.err(
                    format!("{path}.values.values"),
                    format!("{} heights for {nx}x{ny} samples (need {})", values.len(), nx * ny),
                ));
            }
            c.nums(&format!("{path}.values.values"), values)?;
            Ok((nx, ny, values.clone()))
        }
        HeightSource::Hills { count, seed, height, .. } => {
            c.num(&format!("{path}.hills.height"), *height)?;
            if *count > 4096 {
                return Err(c.err(format!("{path}.hills.count"), format!("{count}: at most 4096")));
            }
            let mut g = Mix(*seed);
            let (sx, sy) = ((nx - 1) as f64, (ny - 1) as f64);
            let hills: Vec<[f64; 4]> = (0..*count)
                .map(|_| {
                    let r = [g.next(), g.next(), g.next(), g.next()];
                    [r[0] * sx, r[1] * sy, (0.05 + 0.15 * r[2]) * sx, height * (0.3 + 0.7 * r[3])]
                })
                .collect();
            let mut v = Vec::with_capacity(nx * ny);
            for j in 0..ny {
                for i in 0..nx {
                    let s: f64 = hills
                        .iter()
                        .map(|k| {
                            let (dx, dy) = (i as f64 - k[0], j as f64 - k[1]);
                            k[3] * (-(dx * dx + dy * dy) / (2.0 * k[2] * k[2])).exp()
                        })
                        .sum();
                    v.push(s);
                }
            }
            Ok((nx, ny, v))
        }
    }
}
