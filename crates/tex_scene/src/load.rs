//! Parsing, validation and texture building.

use crate::driver::{cross, dot, norm, signed_area2, sub, PlaneSetup};
use crate::error::{ErrorKind, SceneError};
use crate::format::*;
use crate::objects::ObjectScene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tex_texture::{MipPyramid, Texture};

/// Relative tolerance of the unit-length and orthogonality checks of `u_axis`, `v_axis`.
pub const AXIS_TOLERANCE: f64 = 1e-6;

/// Relative tolerance of the polygon-on-plane check: a vertex may be at most
/// `PLANE_TOLERANCE * scale` from the plane, `scale` the largest distance from the eye of
/// the anchor or any vertex.
pub const PLANE_TOLERANCE: f64 = 1e-6;

/// Largest accepted absolute value of a coordinate (anchor, polygon vertices) and of
/// `texels_per_unit`: keeps every texel coordinate well inside i64 and f64's integers.
pub const MAX_COORD: f64 = 1e6;

/// Largest accepted `|lod_bias|`, in levels (the hardware LOD has 5 integer bits).
pub const MAX_LOD_BIAS: f64 = 32.0;

/// Largest number of planes (plane indices are `u16`).
pub const MAX_PLANES: usize = u16::MAX as usize;

/// Largest `downsample` factor of a contour texture.
pub const MAX_DOWNSAMPLE: u32 = 64;

/// A validated scene with its textures built into MIP pyramids and each plane's driver
/// setup computed.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The scene file (used in messages; relative texture paths were resolved against its
    /// directory).
    pub file: PathBuf,
    pub scene: Scene,
    /// Texture names, index = texture index.
    pub texture_names: Vec<String>,
    /// One pyramid per texture, same index as `texture_names`.
    pub pyramids: Vec<MipPyramid>,
    /// Texture index of each plane (`usize::MAX` for a plane on a volume: see
    /// `plane_volume`).
    pub plane_texture: Vec<usize>,
    /// Volume names, index = volume index.
    pub volume_names: Vec<String>,
    /// One volume per name: RGBT8 pre-classified (a scalar source went through its
    /// classification table, docs/ARCHITECTURE.md 15.7), or, with `post_classify`, the
    /// 8-bit scalars and their table (15.9).
    pub volumes: Vec<tex_volume::Volume>,
    /// Volume index of each plane on a volume, `None` for a 2-D plane.
    pub plane_volume: Vec<Option<usize>>,
    /// Driver setup of each plane.
    pub setups: Vec<PlaneSetup>,
    /// The v1 objects, built; `None` when the scene has none. Their texture objects' plane
    /// entries are `scene.planes[objects.first_slot..]` (edge-on: they draw nothing).
    pub objects: Option<crate::objects::ObjectScene>,
    /// What loading each v1 mesh did (planes made, triangles skipped and why); its planes
    /// are `scene.planes[r.first_plane..r.first_plane + r.planes]`.
    pub meshes: Vec<crate::mesh::MeshReport>,
}

impl LoadedScene {
    pub fn width(&self) -> u32 {
        self.scene.camera.width
    }

    pub fn height(&self) -> u32 {
        self.scene.camera.height
    }

    /// The spec of plane `k`.
    pub fn plane(&self, k: usize) -> &PlaneSpec {
        &self.scene.planes[k]
    }

    /// The volume plane `k` samples, if it samples one.
    pub fn volume_of(&self, k: usize) -> Option<&tex_volume::Volume> {
        self.plane_volume[k].map(|v| &self.volumes[v])
    }

    /// The MIP pyramid plane `k` samples (a 2-D plane: panics on a volume plane).
    pub fn pyramid_of(&self, k: usize) -> &MipPyramid {
        &self.pyramids[self.plane_texture[k]]
    }

    /// `blend` flag of every plane, for [`crate::compose`].
    pub fn blend_flags(&self) -> Vec<bool> {
        self.scene.planes.iter().map(|p| p.blend).collect()
    }

    /// Builds from an already parsed scene: validates it, builds its textures (relative
    /// paths against `file`'s directory) and the plane setups. `extra` supplies
    /// ready-made pyramids by name (tests, generated data); a name in `extra` need not be
    /// in `scene.textures`, and wins over it if it is.
    pub fn from_scene(
        scene: Scene,
        file: &Path,
        extra: BTreeMap<String, MipPyramid>,
    ) -> Result<LoadedScene, SceneError> {
        // The meshes first: their triangles become planes, their textures extra pyramids.
        let (mut scene, mut extra) = (scene, extra);
        let meshes = crate::mesh::expand(&mut scene, file, &mut extra)?;
        validate(&scene, file, &extra)?;
        let base_dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut texture_names = Vec::new();
        let mut pyramids = Vec::new();
        for (name, spec) in &scene.textures {
            if extra.contains_key(name) {
                continue;
            }
            let path = format!("textures.{name}");
            let tex = build_texture(spec, &base_dir)
                .map_err(|(sub, msg)| SceneError::new(file, path.clone() + sub, ErrorKind::Texture, msg))?;
            let pyr = MipPyramid::build(tex)
                .map_err(|e| SceneError::new(file, path.clone(), ErrorKind::Texture, e.to_string()))?;
            texture_names.push(name.clone());
            pyramids.push(pyr);
        }
        for (name, pyr) in std::mem::take(&mut extra) {
            texture_names.push(name);
            pyramids.push(pyr);
        }
        let mut volume_names = Vec::new();
        let mut volumes = Vec::new();
        for (name, spec) in &scene.volumes {
            let path = format!("volumes.{name}");
            let vol = build_volume(spec, &base_dir)
                .map_err(|(sub, msg)| SceneError::new(file, path.clone() + sub, ErrorKind::Texture, msg))?;
            volume_names.push(name.clone());
            volumes.push(vol);
        }
        // The objects (v1), then one edge-on plane per texture object: its plane-table
        // entry (the module docs of `objects`).
        let mut sizes: Vec<(String, [u32; 3])> = texture_names
            .iter()
            .zip(&pyramids)
            .map(|(n, p)| (n.clone(), [p.base().width.trailing_zeros(), p.base().height.trailing_zeros(), 0]))
            .collect();
        sizes.extend(volume_names.iter().zip(&volumes).map(|(n, v)| (n.clone(), v.log2())));
        let mut objects = build_objects(&scene, file, &BTreeMap::new(), &sizes)?;
        if let Some(o) = objects.as_mut() {
            for t in o.textures.iter_mut() {
                let spec = &scene.texture_objects[&t.name];
                t.texture = texture_names.iter().position(|n| *n == spec.array).unwrap_or(usize::MAX);
                scene.planes.push(PlaneSpec {
                    name: format!("texture object {}", t.name),
                    polygon: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                    u_axis: [1.0, 0.0, 0.0],
                    v_axis: [0.0, 1.0, 0.0],
                    anchor: [0.0, 0.0, 0.0],
                    texels_per_unit: 1.0,
                    texture: spec.array.clone(),
                    wrap: [t.wraps[0], t.wraps[1]],
                    contour: t.contour,
                    blend: false,
                    wrap_r: t.volume.map(|_| t.wraps[2]),
                    texel_map: None,
                });
            }
            if scene.planes.len() > MAX_PLANES {
                return Err(SceneError::new(
                    file,
                    "texture_objects",
                    ErrorKind::Invalid,
                    format!("{} planes and texture objects, at most {MAX_PLANES}", scene.planes.len()),
                ));
            }
        }
        let plane_volume: Vec<Option<usize>> =
            scene.planes.iter().map(|p| volume_names.iter().position(|n| *n == p.texture)).collect();
        // A volume plane given no polygon gets the plane's section of the volume's data box.
        let c = Checker { file };
        for (k, vi) in plane_volume.iter().enumerate() {
            let Some(vi) = *vi else { continue };
            if scene.planes[k].polygon.is_empty() {
                let spec = &scene.volumes[&volume_names[vi]];
                let poly = clip_to_box(&scene.planes[k], spec, volumes[vi].dims());
                if poly.len() < 3 {
                    return Err(c.err(
                        format!("planes[{k}].polygon"),
                        format!("empty, and the plane does not cut volume {:?}'s data box", volume_names[vi]),
                    ));
                }
                scene.planes[k].polygon = poly;
                validate_plane(&c, &format!("planes[{k}]"), &scene.planes[k], &scene, &extra)?;
            }
        }
        let plane_texture = scene
            .planes
            .iter()
            .zip(&plane_volume)
            .map(|(p, v)| match v {
                Some(_) => usize::MAX,
                None => texture_names.iter().position(|n| *n == p.texture).expect("validated texture name"),
            })
            .collect();
        let setups = scene
            .planes
            .iter()
            .zip(&plane_volume)
            .map(|(p, v)| {
                let mut st = PlaneSetup::new(&scene.camera, scene.lod_mode, scene.lod_bias, p);
                if let Some(v) = v {
                    st.set_volume(p, &scene.volumes[&volume_names[*v]]);
                }
                st
            })
            .collect();
        Ok(LoadedScene {
            file: file.to_path_buf(),
            scene,
            texture_names,
            pyramids,
            plane_texture,
            volume_names,
            volumes,
            plane_volume,
            setups,
            objects,
            meshes,
        })
    }
}

impl Scene {
    /// Reads, parses, validates a scene file and builds its textures.
    pub fn load(path: impl AsRef<Path>) -> Result<LoadedScene, SceneError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::new(path, "", ErrorKind::Read, format!("cannot read scene file: {e}")))?;
        let scene = Scene::from_json_str(&text, path)?;
        LoadedScene::from_scene(scene, path, BTreeMap::new())
    }

    /// Parses and validates scene JSON (textures are not built: see
    /// [`LoadedScene::from_scene`]). `file` is used in messages only.
    pub fn from_json_str(text: &str, file: &Path) -> Result<Scene, SceneError> {
        let scene = Scene::parse_json(text, file)?;
        validate(&scene, file, &BTreeMap::new())?;
        Ok(scene)
    }

    /// Parses scene JSON: syntax, version and schema only, no semantic checks (those run
    /// in [`Scene::from_json_str`] and [`LoadedScene::from_scene`]).
    pub fn parse_json(text: &str, file: &Path) -> Result<Scene, SceneError> {
        // Step 1: well-formedness and version, before the schema, so that a file of
        // another version gets "unknown version" rather than a confusing field error.
        let value: serde_json::Value = parse_tracked(text, file)?;
        let Some(obj) = value.as_object() else {
            return Err(SceneError::new(file, "", ErrorKind::Schema, "a scene must be a JSON object"));
        };
        match obj.get("version") {
            None => {
                return Err(SceneError::new(
                    file,
                    "version",
                    ErrorKind::Version,
                    format!("missing (this build reads versions 0 to {FORMAT_VERSION})"),
                ))
            }
            Some(v) if v.as_u64().is_some_and(|v| v <= FORMAT_VERSION as u64) => {}
            Some(v) => {
                return Err(SceneError::new(
                    file,
                    "version",
                    ErrorKind::Version,
                    format!("unknown version {v} (this build reads versions 0 to {FORMAT_VERSION})"),
                ))
            }
        }
        // Step 2: the schema, with the JSON path of any error.
        parse_tracked(text, file)
    }
}

/// Deserialises `text` recording the JSON path of an error.
fn parse_tracked<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T, SceneError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        json_error(file, &path, e.into_inner())
    })?;
    de.end().map_err(|e| json_error(file, "", e))?;
    Ok(value)
}

fn json_error(file: &Path, path: &str, e: serde_json::Error) -> SceneError {
    use serde_json::error::Category;
    let (kind, prefix) = match e.classify() {
        Category::Io => (ErrorKind::Read, ""),
        Category::Syntax => (ErrorKind::Syntax, "malformed JSON: "),
        Category::Eof => (ErrorKind::Syntax, "truncated JSON: "),
        Category::Data => (ErrorKind::Schema, ""),
    };
    SceneError::new(file, path, kind, format!("{prefix}{e}"))
}

/// Collects the first validation error.
struct Checker<'a> {
    file: &'a Path,
}

impl Checker<'_> {
    fn err(&self, path: impl Into<String>, msg: impl Into<String>) -> SceneError {
        SceneError::new(self.file, path, ErrorKind::Invalid, msg)
    }

    fn finite(&self, path: &str, x: f64) -> Result<f64, SceneError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(path, format!("not a finite number ({x})")))
        }
    }

    fn vec3(&self, path: &str, v: [f64; 3]) -> Result<[f64; 3], SceneError> {
        for (k, &x) in v.iter().enumerate() {
            self.finite(&format!("{path}[{k}]"), x)?;
        }
        Ok(v)
    }

    fn coord3(&self, path: &str, v: [f64; 3]) -> Result<[f64; 3], SceneError> {
        self.vec3(path, v)?;
        for (k, &x) in v.iter().enumerate() {
            if x.abs() > MAX_COORD {
                return Err(
                    self.err(format!("{path}[{k}]"), format!("coordinate {x} out of range (|x| <= {MAX_COORD:e})"))
                );
            }
        }
        Ok(v)
    }

    fn log2_size(&self, path: &str, x: u32) -> Result<(), SceneError> {
        if x > MAX_LOG2_SIZE {
            return Err(self.err(path, format!("{x} too large (a side of at most 2^{MAX_LOG2_SIZE} texels)")));
        }
        Ok(())
    }

    fn cell(&self, path: &str, x: u32) -> Result<(), SceneError> {
        if x == 0 {
            return Err(self.err(path, "must be at least 1"));
        }
        Ok(())
    }

    fn contour_common(&self, path: &str, downsample: u32, spread: f64) -> Result<(), SceneError> {
        if !downsample.is_power_of_two() || downsample > MAX_DOWNSAMPLE {
            return Err(self.err(
                format!("{path}.downsample"),
                format!("{downsample} is not a power of two in 1..={MAX_DOWNSAMPLE}"),
            ));
        }
        let spread = self.finite(&format!("{path}.spread"), spread)?;
        if spread <= 0.0 {
            return Err(self.err(format!("{path}.spread"), format!("{spread} must be > 0")));
        }
        Ok(())
    }
}

fn validate(scene: &Scene, file: &Path, extra: &BTreeMap<String, MipPyramid>) -> Result<(), SceneError> {
    let c = Checker { file };
    if scene.version > FORMAT_VERSION {
        return Err(SceneError::new(
            file,
            "version",
            ErrorKind::Version,
            format!("unknown version {} (this build reads versions 0 to {FORMAT_VERSION})", scene.version),
        ));
    }
    if scene.version < 1 {
        for (field, used) in [
            ("objects", !scene.objects.is_empty()),
            ("texture_objects", !scene.texture_objects.is_empty()),
            ("render", scene.render.is_some()),
            ("meshes", !scene.meshes.is_empty()),
        ] {
            if used {
                return Err(c.err(field, "a field of scene format v1: the scene says \"version\": 0"));
            }
        }
    }
    let cam = &scene.camera;
    for (name, v) in [("width", cam.width), ("height", cam.height)] {
        if v == 0 || v > MAX_RESOLUTION {
            return Err(c.err(format!("camera.{name}"), format!("{v} out of range 1..={MAX_RESOLUTION}")));
        }
    }
    let fov = c.finite("camera.fov_y_deg", cam.fov_y_deg)?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(c.err("camera.fov_y_deg", format!("{fov} outside the open interval (0, 180) degrees")));
    }
    let bias = c.finite("lod_bias", scene.lod_bias)?;
    if bias.abs() > MAX_LOD_BIAS {
        return Err(c.err("lod_bias", format!("{bias} out of range (at most {MAX_LOD_BIAS} levels either way)")));
    }

    for (name, spec) in &scene.textures {
        let p = format!("textures.{name}");
        match spec {
            TextureSpec::Png(path) => {
                if path.is_empty() {
                    return Err(c.err(format!("{p}.png"), "empty path"));
                }
            }
            TextureSpec::Jpeg(path) => {
                if path.is_empty() {
                    return Err(c.err(format!("{p}.jpeg"), "empty path"));
                }
            }
            TextureSpec::Checkerboard(s) => {
                c.log2_size(&format!("{p}.checkerboard.log2_width"), s.log2_width)?;
                c.log2_size(&format!("{p}.checkerboard.log2_height"), s.log2_height)?;
                c.cell(&format!("{p}.checkerboard.cell"), s.cell)?;
            }
            TextureSpec::LabelledGrid(s) => {
                c.log2_size(&format!("{p}.labelled_grid.log2_width"), s.log2_width)?;
                c.log2_size(&format!("{p}.labelled_grid.log2_height"), s.log2_height)?;
                c.cell(&format!("{p}.labelled_grid.cell"), s.cell)?;
            }
            TextureSpec::Solid(s) => {
                c.log2_size(&format!("{p}.solid.log2_width"), s.log2_width)?;
                c.log2_size(&format!("{p}.solid.log2_height"), s.log2_height)?;
            }
            TextureSpec::ContourText(s) => {
                let q = format!("{p}.contour_text");
                if s.scale == 0 || s.scale > 64 {
                    return Err(c.err(format!("{q}.scale"), format!("{} out of range 1..=64", s.scale)));
                }
                if s.text.chars().count() > 256 {
                    return Err(c.err(format!("{q}.text"), "longer than 256 characters"));
                }
                c.contour_common(&q, s.downsample, s.spread)?;
            }
            TextureSpec::ContourPng(s) => {
                let q = format!("{p}.contour_png");
                if s.path.is_empty() {
                    return Err(c.err(format!("{q}.path"), "empty path"));
                }
                c.contour_common(&q, s.downsample, s.spread)?;
            }
        }
    }

    for (k, name) in scene.compressed.iter().enumerate() {
        let p = format!("compressed[{k}]");
        if scene.volumes.contains_key(name) {
            continue;
        }
        match scene.textures.get(name) {
            None => return Err(c.err(p, format!("unknown texture {name:?}"))),
            Some(TextureSpec::ContourText(_) | TextureSpec::ContourPng(_)) => {
                return Err(c.err(p, format!("{name:?} is a contour texture: TC1 keeps no T channel")))
            }
            Some(_) if scene.compressed[..k].contains(name) => return Err(c.err(p, format!("{name:?} listed twice"))),
            Some(_) => {}
        }
    }
    for (name, v) in &scene.volumes {
        validate_volume(&c, &format!("volumes.{name}"), v)?;
        if scene.textures.contains_key(name) || extra.contains_key(name) {
            return Err(c.err(format!("volumes.{name}"), format!("{name:?} names both a texture and a volume")));
        }
    }
    for (k, name) in scene.compressed.iter().enumerate() {
        if scene.volumes.contains_key(name) {
            return Err(c.err(format!("compressed[{k}]"), format!("{name:?} is a volume: TC1 is a 2-D format")));
        }
    }
    if scene.planes.len() > MAX_PLANES {
        return Err(c.err("planes", format!("{} planes, at most {MAX_PLANES}", scene.planes.len())));
    }
    for (k, pl) in scene.planes.iter().enumerate() {
        validate_plane(&c, &format!("planes[{k}]"), pl, scene, extra)?;
    }
    crate::mesh::validate(scene, file)?;
    build_objects(scene, file, extra, &[])?;
    Ok(())
}

/// Checks and builds the v1 objects and texture objects. `pyramids` (by `textures` name
/// order plus `extra`, as [`LoadedScene::texture_names`]) give the 2-D arrays' sizes when
/// built; during validation (empty) the sizes come from the specs where they say them.
fn build_objects(
    scene: &Scene,
    file: &Path,
    extra: &BTreeMap<String, MipPyramid>,
    sizes: &[(String, [u32; 3])],
) -> Result<Option<ObjectScene>, SceneError> {
    use crate::objects::*;
    if scene.objects.is_empty() && scene.texture_objects.is_empty() {
        if scene.render.is_some() {
            return Err(SceneError::new(file, "render", ErrorKind::Invalid, "a render section without objects"));
        }
        return Ok(None);
    }
    let c = Ck { file };
    if scene.objects.len() > MAX_OBJECTS {
        return Err(c.err("objects", format!("{} objects, at most {MAX_OBJECTS}", scene.objects.len())));
    }
    let r = scene.render.unwrap_or_default();
    let (view, light) = c.render(&r, &scene.camera)?;
    let volume_names: Vec<&String> = scene.volumes.keys().collect();
    let mut textures = Vec::new();
    let first_slot = scene.planes.len();
    for (k, (name, t)) in scene.texture_objects.iter().enumerate() {
        let p = format!("texture_objects.{name}");
        let volume = volume_names.iter().position(|n| **n == t.array);
        let in_2d = scene.textures.contains_key(&t.array) || extra.contains_key(&t.array);
        if volume.is_none() && !in_2d {
            return Err(
                c.err(format!("{p}.array"), format!("unknown array {:?} (not in textures or volumes)", t.array))
            );
        }
        if volume.is_some() && t.contour {
            return Err(c.err(format!("{p}.contour"), "a contour texture is 2-D; the array is a volume"));
        }
        if volume.is_none() && t.wrap_r.is_some() {
            return Err(c.err(format!("{p}.wrap_r"), "wrap along r is for a 3-D array; the array is 2-D"));
        }
        if t.modifies.is_empty() {
            return Err(c.err(format!("{p}.modifies"), "empty: a texture object modifies at least one property"));
        }
        for (i, m) in t.modifies.iter().enumerate() {
            if t.modifies[..i].contains(m) {
                return Err(c.err(format!("{p}.modifies[{i}]"), format!("{m:?} listed twice").to_lowercase()));
            }
        }
        let bias = c_finite(&c, &format!("{p}.lod_bias"), t.lod_bias)?;
        if bias.abs() > MAX_LOD_BIAS {
            return Err(c.err(format!("{p}.lod_bias"), format!("{bias} out of range (at most {MAX_LOD_BIAS} levels)")));
        }
        let frame = c.transform(&format!("{p}.frame"), &t.frame)?;
        let log2 = sizes.iter().find(|(n, _)| *n == t.array).map(|s| s.1).unwrap_or([0; 3]);
        let texels = log2.map(|l| (1u64 << l) as f64);
        textures.push(BuiltTextureObject {
            name: name.clone(),
            object: tex_objects::TextureObject { frame, mapping: t.mapping.mapping(), texels },
            plane: first_slot + k,
            volume,
            texture: usize::MAX,
            modifies: t.modifies.clone(),
            wraps: t.wraps(),
            contour: t.contour,
            lod_bias: bias,
            log2,
        });
    }
    let names_to: Vec<&String> = scene.texture_objects.keys().collect();
    let mut out = ObjectScene {
        names: Vec::new(),
        solids: Vec::new(),
        properties: Vec::new(),
        texture_of: Vec::new(),
        textures,
        first_slot,
        view,
        light,
        lod_rule: r.lod_rule,
    };
    for (k, o) in scene.objects.iter().enumerate() {
        let solid = c.object(k, o)?;
        let props = c.properties(&format!("objects[{k}].properties"), &o.properties)?;
        let tex = match &o.texture {
            None => None,
            Some(n) => Some(names_to.iter().position(|m| *m == n).ok_or_else(|| {
                c.err(format!("objects[{k}].texture"), format!("unknown texture object {n:?} (not in texture_objects)"))
            })?),
        };
        out.names.push(if o.name.is_empty() { format!("objects[{k}]") } else { o.name.clone() });
        out.solids.push(solid);
        out.properties.push(props);
        out.texture_of.push(tex);
    }
    Ok(Some(out))
}

fn c_finite(c: &crate::objects::Ck, path: &str, x: f64) -> Result<f64, SceneError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(c.err(path, format!("not a finite number ({x})")))
    }
}

fn validate_plane(
    c: &Checker,
    p: &str,
    pl: &PlaneSpec,
    scene: &Scene,
    extra: &BTreeMap<String, MipPyramid>,
) -> Result<(), SceneError> {
    let u = c.vec3(&format!("{p}.u_axis"), pl.u_axis)?;
    let v = c.vec3(&format!("{p}.v_axis"), pl.v_axis)?;
    let a = c.coord3(&format!("{p}.anchor"), pl.anchor)?;
    for (name, ax) in [("u_axis", u), ("v_axis", v)] {
        let len = norm(ax);
        if (len - 1.0).abs() > AXIS_TOLERANCE {
            return Err(c.err(
                format!("{p}.{name}"),
                format!("not a unit vector (length {len}; tolerance {AXIS_TOLERANCE:e} relative)"),
            ));
        }
    }
    let uv = dot(u, v);
    if uv.abs() > AXIS_TOLERANCE {
        return Err(c.err(
            format!("{p}.v_axis"),
            format!("not orthogonal to u_axis (u_axis . v_axis = {uv}; tolerance {AXIS_TOLERANCE:e} relative)"),
        ));
    }
    let s = c.finite(&format!("{p}.texels_per_unit"), pl.texels_per_unit)?;
    if !(s > 0.0 && s <= MAX_COORD) {
        return Err(c.err(format!("{p}.texels_per_unit"), format!("{s} must be > 0 and <= {MAX_COORD:e}")));
    }
    if let Some(map) = pl.texel_map {
        let au = c.vec3(&format!("{p}.texel_map.u"), map.u)?;
        let av = c.vec3(&format!("{p}.texel_map.v"), map.v)?;
        // The in-plane Jacobian must be invertible: in-plane parts not parallel.
        let j = [dot(au, u), dot(au, v), dot(av, u), dot(av, v)];
        let det = j[0] * j[3] - j[1] * j[2];
        let size = j.iter().map(|x| x * x).sum::<f64>();
        if det.abs() <= 1e-12 * size {
            return Err(c.err(
                format!("{p}.texel_map"),
                "u and v are parallel (or zero) in the plane: the map squeezes the texture to a line",
            ));
        }
        let big = crate::driver::lod_scale(u, v, au, av) * s;
        if !big.is_finite() || big > MAX_COORD {
            return Err(c.err(format!("{p}.texel_map"), format!("{big} texels per unit, at most {MAX_COORD:e}")));
        }
    }
    let on_volume = scene.volumes.contains_key(&pl.texture);
    if !on_volume && !scene.textures.contains_key(&pl.texture) && !extra.contains_key(&pl.texture) {
        let known: Vec<&str> =
            scene.textures.keys().chain(extra.keys()).chain(scene.volumes.keys()).map(String::as_str).collect();
        return Err(
            c.err(format!("{p}.texture"), format!("unknown texture {:?} (defined: {})", pl.texture, known.join(", ")))
        );
    }
    if on_volume && pl.contour {
        return Err(c.err(format!("{p}.contour"), "a plane on a volume cannot be a contour plane"));
    }
    if !on_volume && pl.wrap_r.is_some() {
        return Err(c.err(format!("{p}.wrap_r"), format!("set, but {:?} is a 2-D texture, not a volume", pl.texture)));
    }
    let poly = &pl.polygon;
    if on_volume && poly.is_empty() {
        // Filled in with the plane's section of the volume's box when the volume is built.
        return Ok(());
    }
    if poly.len() < 3 {
        return Err(c.err(format!("{p}.polygon"), format!("{} vertices, a polygon needs at least 3", poly.len())));
    }
    for (k, &q) in poly.iter().enumerate() {
        c.coord3(&format!("{p}.polygon[{k}]"), q)?;
    }
    let n = cross(u, v);
    let scale = poly.iter().map(|&q| norm(q)).fold(norm(a), f64::max);
    let tol = PLANE_TOLERANCE * scale;
    for (k, &q) in poly.iter().enumerate() {
        let dist = dot(n, sub(q, a)).abs();
        if dist > tol {
            return Err(c.err(
                format!("{p}.polygon[{k}]"),
                format!(
                    "vertex is {dist:e} from the plane through anchor spanned by u_axis, v_axis \
                     (tolerance {PLANE_TOLERANCE:e} * {scale} = {tol:e})"
                ),
            ));
        }
    }
    // Convexity and non-degeneracy in the plane's own 2-D coordinates (world units).
    let p2: Vec<[f64; 2]> = poly
        .iter()
        .map(|&q| {
            let r = sub(q, a);
            [dot(u, r), dot(v, r)]
        })
        .collect();
    let area2 = signed_area2(&p2);
    let extent = p2.iter().flat_map(|q| q.iter()).fold(0.0f64, |m, &x| m.max(x.abs())).max(f64::MIN_POSITIVE);
    if area2.is_nan() || area2.abs() <= 1e-12 * extent * extent {
        return Err(c.err(format!("{p}.polygon"), "degenerate polygon (zero area)"));
    }
    let sign = area2.signum();
    let nv = p2.len();
    let mut turning = 0.0;
    for k in 0..nv {
        let p0 = p2[k];
        let p1 = p2[(k + 1) % nv];
        let p2k = p2[(k + 2) % nv];
        let e0 = [p1[0] - p0[0], p1[1] - p0[1]];
        let e1 = [p2k[0] - p1[0], p2k[1] - p1[1]];
        let cr = e0[0] * e1[1] - e0[1] * e1[0];
        let len = (e0[0].hypot(e0[1])) * (e1[0].hypot(e1[1]));
        if cr * sign < -1e-12 * len {
            return Err(
                c.err(format!("{p}.polygon"), format!("not convex (turns the other way at vertex {})", (k + 1) % nv))
            );
        }
        if len > 0.0 {
            turning += cr.atan2(e0[0] * e1[0] + e0[1] * e1[1]);
        }
    }
    if (turning.abs() - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(c.err(format!("{p}.polygon"), "not convex (self-intersecting: winds more than once)"));
    }
    Ok(())
}

fn validate_volume(c: &Checker, p: &str, v: &VolumeSpec) -> Result<(), SceneError> {
    c.coord3(&format!("{p}.origin"), v.origin)?;
    for a in 0..3 {
        let q = format!("{p}.axes[{a}]");
        let e = c.vec3(&q, v.axes[a])?;
        let len = norm(e);
        if (len - 1.0).abs() > AXIS_TOLERANCE {
            return Err(c.err(q, format!("not a unit vector (length {len}; tolerance {AXIS_TOLERANCE:e} relative)")));
        }
        for b in 0..a {
            let d = dot(e, v.axes[b]);
            if d.abs() > AXIS_TOLERANCE {
                return Err(c.err(q, format!("not orthogonal to axes[{b}] (dot {d}; tolerance {AXIS_TOLERANCE:e})")));
            }
        }
        let s = c.finite(&format!("{p}.voxels_per_unit[{a}]"), v.voxels_per_unit[a])?;
        if !(s > 0.0 && s <= MAX_COORD) {
            return Err(c.err(format!("{p}.voxels_per_unit[{a}]"), format!("{s} must be > 0 and <= {MAX_COORD:e}")));
        }
    }
    match &v.source {
        VolumeSource::SheppLogan { dims } => {
            for (a, &n) in dims.iter().enumerate() {
                if n == 0 || n > tex_volume::volume::MAX_SIDE {
                    return Err(c.err(
                        format!("{p}.source.shepp_logan.dims[{a}]"),
                        format!("{n} out of range 1..={}", tex_volume::volume::MAX_SIDE),
                    ));
                }
            }
        }
        VolumeSource::Nifti(path) | VolumeSource::Vti(path) if path.is_empty() => {
            return Err(c.err(format!("{p}.source"), "empty path"));
        }
        _ => {}
    }
    if let Some(t) = &v.classify {
        if t.high <= t.low {
            return Err(c.err(format!("{p}.classify.high"), format!("{} must be > low ({})", t.high, t.low)));
        }
        let o = c.finite(&format!("{p}.classify.opacity"), t.opacity)?;
        if !(0.0..=1.0).contains(&o) {
            return Err(c.err(format!("{p}.classify.opacity"), format!("{o} outside [0, 1]")));
        }
    }
    Ok(())
}

/// The ramp table of a [`ClassifySpec`] (format docs).
pub fn class_table(t: &ClassifySpec) -> tex_volume::volume::ClassTable {
    let mut e = Box::new([[0u8; 4]; 256]);
    let code = |x: f64| x.round().clamp(0.0, 255.0) as u8;
    for (s, out) in e.iter_mut().enumerate() {
        if s as u32 <= t.low as u32 {
            continue;
        }
        let f = ((s as f64 - t.low as f64) / (t.high as f64 - t.low as f64)).min(1.0);
        *out = [
            code(t.color[0] as f64 * f),
            code(t.color[1] as f64 * f),
            code(t.color[2] as f64 * f),
            code(255.0 * t.opacity * f),
        ];
    }
    tex_volume::volume::ClassTable(e)
}

/// Builds a volume from its spec: classified into RGBT8 (the pre-classified form), or with
/// `post_classify` kept as scalars with their table (15.9). Errors: (path suffix after
/// `volumes.<name>`, message).
fn build_volume(spec: &VolumeSpec, base_dir: &Path) -> Result<tex_volume::Volume, (&'static str, String)> {
    use tex_volume::{nifti, phantom, vti};
    let hint = |e: tex_volume::volume::VolumeError| {
        let m = e.to_string();
        if m.contains("data/volumes/") && m.contains("cannot open") {
            format!("{m} (tools/fetch_volumes.sh fetches it)")
        } else {
            m
        }
    };
    let vol = match &spec.source {
        VolumeSource::SheppLogan { dims } => phantom::shepp_logan(*dims).map_err(|e| (".source", hint(e)))?,
        VolumeSource::Nifti(rel) => nifti::read(&base_dir.join(rel)).map_err(|e| (".source.nifti", hint(e)))?,
        VolumeSource::Vti(rel) => vti::read(&base_dir.join(rel)).map_err(|e| (".source.vti", hint(e)))?,
    };
    let vol = match &spec.classify {
        Some(t) => vol
            .with_table(class_table(t))
            .ok_or((".classify", "the source has RGBT voxels: nothing to classify".to_string()))?,
        None => vol,
    };
    if spec.post_classify {
        if !vol.is_scalar() {
            return Err((
                ".post_classify",
                "the source has RGBT voxels: no scalars to classify after filtering".into(),
            ));
        }
        return Ok(vol);
    }
    Ok(vol.pre_classified())
}

/// The convex polygon where `plane` cuts the data box of a volume placed by `spec` with
/// data size `dims` (vertices in order around the plane; fewer than 3 if it misses).
fn clip_to_box(plane: &PlaneSpec, spec: &VolumeSpec, dims: [u32; 3]) -> Vec<[f64; 3]> {
    let n = cross(plane.u_axis, plane.v_axis);
    let na = dot(n, plane.anchor);
    let corner = |k: usize| -> [f64; 3] {
        let mut p = spec.origin;
        for (a, &n) in dims.iter().enumerate() {
            let t = if k >> a & 1 == 1 { n as f64 / spec.voxels_per_unit[a] } else { 0.0 };
            for (pc, e) in p.iter_mut().zip(spec.axes[a]) {
                *pc += t * e;
            }
        }
        p
    };
    let mut pts: Vec<[f64; 3]> = Vec::new();
    let scale = (0..8).map(|k| norm(corner(k))).fold(1.0, f64::max);
    for k in 0..8usize {
        for a in 0..3 {
            if k >> a & 1 == 1 {
                continue;
            }
            let (p0, p1) = (corner(k), corner(k | 1 << a));
            let (d0, d1) = (dot(n, p0) - na, dot(n, p1) - na);
            if (d0 > 0.0 && d1 > 0.0) || (d0 < 0.0 && d1 < 0.0) || d0 == d1 {
                continue;
            }
            let t = d0 / (d0 - d1);
            let q = [p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1]), p0[2] + t * (p1[2] - p0[2])];
            if !pts.iter().any(|p| norm(sub(*p, q)) <= 1e-9 * scale) {
                pts.push(q);
            }
        }
    }
    if pts.len() < 3 {
        return pts;
    }
    let m = pts.iter().fold([0.0; 3], |s, p| [s[0] + p[0], s[1] + p[1], s[2] + p[2]]);
    let m = m.map(|x| x / pts.len() as f64);
    let angle = |p: &[f64; 3]| {
        let r = sub(*p, m);
        dot(plane.v_axis, r).atan2(dot(plane.u_axis, r))
    };
    pts.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
    pts
}

/// Builds the level-0 texture of a spec. Errors: (path suffix after `textures.<name>`,
/// message).
fn build_texture(spec: &TextureSpec, base_dir: &Path) -> Result<Texture, (&'static str, String)> {
    use tex_texture::{contour, font, procedural};
    let check_pow2 = |t: &Texture, what: &str| -> Result<(), String> {
        if t.is_pow2() {
            Ok(())
        } else {
            Err(format!("{what}texture is {}x{}, not a power of two in each dimension", t.width, t.height))
        }
    };
    match spec {
        TextureSpec::Png(rel) => {
            let path = base_dir.join(rel);
            let t = Texture::from_png(&path).map_err(|e| (".png", e.to_string()))?;
            check_pow2(&t, &format!("{}: ", path.display())).map_err(|m| (".png", m))?;
            Ok(t)
        }
        TextureSpec::Jpeg(rel) => {
            let path = base_dir.join(rel);
            let t = Texture::from_jpeg(&path).map_err(|e| (".jpeg", e.to_string()))?;
            check_pow2(&t, &format!("{}: ", path.display())).map_err(|m| (".jpeg", m))?;
            Ok(t)
        }
        TextureSpec::Checkerboard(s) => procedural::try_checkerboard(s.log2_width, s.log2_height, s.cell, s.a, s.b)
            .map_err(|e| (".checkerboard", e.to_string())),
        TextureSpec::LabelledGrid(s) => {
            procedural::try_labelled_grid(s.log2_width, s.log2_height, s.cell, s.background, s.line, s.text)
                .map_err(|e| (".labelled_grid", e.to_string()))
        }
        TextureSpec::Solid(s) => {
            procedural::solid(1 << s.log2_width, 1 << s.log2_height, s.color).map_err(|e| (".solid", e.to_string()))
        }
        TextureSpec::ContourText(s) => {
            let mask = font::try_text_mask(&s.text, s.scale).map_err(|e| (".contour_text", e.to_string()))?;
            let mask = pad_pow2(&mask, s.downsample).map_err(|e| (".contour_text", e))?;
            contour::distance_field_downsampled(&mask, s.downsample, s.spread, rgb(s.fill))
                .map_err(|e| (".contour_text", e.to_string()))
        }
        TextureSpec::ContourPng(s) => {
            let path = base_dir.join(&s.path);
            let mask = contour::Mask::from_png(&path, s.threshold).map_err(|e| (".contour_png.path", e.to_string()))?;
            let mask = pad_pow2(&mask, s.downsample).map_err(|e| (".contour_png", e))?;
            contour::distance_field_downsampled(&mask, s.downsample, s.spread, rgb(s.fill))
                .map_err(|e| (".contour_png", e.to_string()))
        }
    }
}

/// Pads a mask with empty texels, content centred, to the next power of two in each
/// dimension and at least `min` (so the downsampled texture is a power of two too).
fn pad_pow2(mask: &tex_texture::contour::Mask, min: u32) -> Result<tex_texture::contour::Mask, String> {
    let w = mask.width.max(min).next_power_of_two();
    let h = mask.height.max(min).next_power_of_two();
    if w == mask.width && h == mask.height {
        return Ok(mask.clone());
    }
    let mut out = tex_texture::contour::Mask::new(w, h).map_err(|e| e.to_string())?;
    let ox = ((w - mask.width) / 2) as usize;
    let oy = ((h - mask.height) / 2) as usize;
    let (mw, ow) = (mask.width as usize, w as usize);
    for y in 0..mask.height as usize {
        for x in 0..mw {
            out.bits[(y + oy) * ow + x + ox] = mask.bits[y * mw + x];
        }
    }
    Ok(out)
}

fn rgb(c: [u8; 3]) -> tex_texture::Rgbt {
    [c[0], c[1], c[2], 255]
}

/// Builds one texture from its spec, outside a scene (the `tmu contour` tool uses it so
/// the tool and scenes make identical contour textures). `base_dir` resolves PNG paths.
pub fn texture_from_spec(spec: &TextureSpec, base_dir: &Path) -> Result<Texture, String> {
    build_texture(spec, base_dir).map_err(|(_, msg)| msg)
}
