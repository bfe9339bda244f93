//! v1 `meshes`: textured triangle meshes, each triangle a plane (docs/ARCHITECTURE.md,
//! "Mesh triangles as planes").
//!
//! A mesh file (OBJ + MTL or glTF 2.0, loaded by `tex_mesh`) gives model-space triangles
//! with UVs. Placing them in viewer space: the model's coordinates are right-handed
//! (OpenGL, glTF: +Y up, the viewer looking down -Z) and the viewer's are left-handed (+Z
//! forward), so a model point `(x, y, z)` is first mirrored to `(x, y, -z)`, then the
//! mesh's `transform` (scale, rotate x, y, z, translate) applies. With the identity
//! transform the model is seen as an OpenGL camera at its origin looking down -Z sees
//! it (then move it in front of the eye with `translate`).
//!
//! Every triangle becomes a plane: polygon = its three vertices, `u_axis` along its first
//! edge, `v_axis = N x u_axis` (`N` its unit normal), and the **affine UV map of the
//! triangle** as `texel_map`: the unique in-plane vectors `a_u`, `a_v` and anchor `A` with
//! `u = a_u.(P - A)`, `v = a_v.(P - A)` equal to the vertices' UVs in level-0 texels
//! (image-convention UV times the texture's width and height). On a repeat (mirror) axis
//! the UVs are first shifted by a whole number of periods (`size`, `2*size`) so that
//! vertex 0's coordinate lies in the first period, which changes no texel and keeps `A`
//! near the triangle. The driver turns that map into eq. 1's matrix and the LOD
//! constants ([`crate::driver`], "General affine maps").
//!
//! Triangles that cannot be planes are skipped and counted ([`MeshReport`]):
//! - `degenerate`: zero area (coincident or collinear vertices) or a non-finite position;
//! - `sliver`: `2 * area < SLIVER * longest_edge^2` (nearly collinear: its plane is
//!   numerically ill-defined);
//! - `uv_degenerate`: the same test on the UV triangle in texels (a zero-area UV map
//!   squeezes the texture to a line), or a map so ill-conditioned that its anchor lies
//!   beyond the coordinate range (+-1e6);
//! - `back_facing` (with `cull_back_faces`, the default): the front (counter-clockwise in
//!   the model's right-handed frame) side faces away from the eye, or the triangle's
//!   plane passes through the eye. In a closed mesh these are hidden anyway.
//!
//! A vertex outside +-1e6 after the transform, a texture whose sides are not powers of two
//! and more planes than the plane table holds (65535, with the scene's own planes) are
//! errors naming the mesh.

use crate::driver::{cross, dot, norm, sub};
use crate::error::{ErrorKind, SceneError};
use crate::format::{MeshSpec, PlaneSpec, Scene, TexelMap, Wrap};
use crate::load::{MAX_COORD, MAX_PLANES};
use std::collections::BTreeMap;
use std::path::Path;
use tex_texture::MipPyramid;

/// The relative area below which a triangle (in viewer space) or its UV triangle (in
/// texels) is a sliver: `2 * area < SLIVER * longest_edge^2`.
pub const SLIVER: f64 = 1e-6;

/// What loading one mesh did.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct MeshReport {
    pub name: String,
    pub file: String,
    /// Triangles in the file.
    pub triangles: usize,
    /// Planes made (appended to the scene's planes from `first_plane` on).
    pub planes: usize,
    pub first_plane: usize,
    pub degenerate: usize,
    pub sliver: usize,
    pub uv_degenerate: usize,
    pub back_facing: usize,
    /// Texture names (in [`crate::LoadedScene::texture_names`]) of the mesh's materials.
    pub textures: Vec<String>,
}

impl MeshReport {
    /// Triangles skipped for any reason.
    pub fn skipped(&self) -> usize {
        self.degenerate + self.sliver + self.uv_degenerate + self.back_facing
    }
}

fn wrap_of(w: tex_mesh::MeshWrap) -> Wrap {
    match w {
        tex_mesh::MeshWrap::Repeat => Wrap::Repeat,
        tex_mesh::MeshWrap::Mirror => Wrap::Mirror,
        tex_mesh::MeshWrap::Clamp => Wrap::Clamp,
    }
}

fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Checks the `meshes` entries that need no file (exactly one source, the transform).
pub(crate) fn validate(scene: &Scene, file: &Path) -> Result<(), SceneError> {
    let c = crate::objects::Ck { file };
    if !scene.meshes.is_empty() && !scene.objects.is_empty() {
        return Err(c.err("meshes", "a scene holds either meshes and planes or objects, not both"));
    }
    for (k, m) in scene.meshes.iter().enumerate() {
        let p = format!("meshes[{k}]");
        match (&m.obj, &m.gltf) {
            (Some(s), None) | (None, Some(s)) if !s.is_empty() => {}
            (Some(_), None) | (None, Some(_)) => return Err(c.err(p, "empty path")),
            _ => return Err(c.err(p, "exactly one of \"obj\" and \"gltf\" must name the mesh file")),
        }
        c.transform(&format!("{p}.transform"), &m.transform)?;
    }
    Ok(())
}

/// Loads every mesh of `scene`, appends its triangles' planes to `scene.planes` and its
/// textures to `extra` (named `meshes[k].materials[m]`). Paths relative to `file`'s
/// directory.
pub(crate) fn expand(
    scene: &mut Scene,
    file: &Path,
    extra: &mut BTreeMap<String, MipPyramid>,
) -> Result<Vec<MeshReport>, SceneError> {
    validate(scene, file)?;
    let base_dir = file.parent().unwrap_or(Path::new(""));
    let meshes = std::mem::take(&mut scene.meshes);
    let mut reports = Vec::new();
    for (k, spec) in meshes.iter().enumerate() {
        let r = expand_one(scene, file, base_dir, k, spec, extra);
        match r {
            Ok(rep) => reports.push(rep),
            Err(e) => {
                scene.meshes = meshes;
                return Err(e);
            }
        }
    }
    scene.meshes = meshes;
    Ok(reports)
}

fn expand_one(
    scene: &mut Scene,
    file: &Path,
    base_dir: &Path,
    k: usize,
    spec: &MeshSpec,
    extra: &mut BTreeMap<String, MipPyramid>,
) -> Result<MeshReport, SceneError> {
    let c = crate::objects::Ck { file };
    let p = format!("meshes[{k}]");
    let (field, rel) = match (&spec.obj, &spec.gltf) {
        (Some(s), _) => ("obj", s),
        (_, Some(s)) => ("gltf", s),
        _ => unreachable!("validated"),
    };
    let path = base_dir.join(rel);
    let mesh = tex_mesh::load(&path).map_err(|e| {
        let mut m = e.to_string();
        if rel.contains("data/meshes/") && !path.exists() {
            m.push_str(" (bash tools/fetch_meshes.sh fetches it)");
        }
        SceneError::new(file, format!("{p}.{field}"), ErrorKind::Read, m)
    })?;
    let name = if spec.name.is_empty() { p.clone() } else { spec.name.clone() };
    let mut rep = MeshReport {
        name: name.clone(),
        file: rel.clone(),
        triangles: mesh.triangles.len(),
        first_plane: scene.planes.len(),
        ..MeshReport::default()
    };
    // Textures.
    let mut sizes = Vec::new();
    for (mi, mat) in mesh.materials.iter().enumerate() {
        let tname = format!("{p}.materials[{mi}]");
        if scene.textures.contains_key(&tname) || extra.contains_key(&tname) {
            return Err(c.err(p, format!("texture name {tname:?} is taken")));
        }
        let t = &mat.texture;
        if !t.width.is_power_of_two() || !t.height.is_power_of_two() {
            return Err(c.err(
                format!("{p}.{field}"),
                format!(
                    "{}: material {:?}: texture {} is {}x{}: both sides must be powers of two \
                     (resample it; no automatic resampling)",
                    path.display(),
                    mat.name,
                    mat.texture_source,
                    t.width,
                    t.height
                ),
            ));
        }
        let pyr = MipPyramid::build(t.clone()).map_err(|e| {
            SceneError::new(file, format!("{p}.{field}"), ErrorKind::Texture, format!("{}: {e}", path.display()))
        })?;
        sizes.push([t.width as f64, t.height as f64]);
        extra.insert(tname.clone(), pyr);
        rep.textures.push(tname);
    }
    // The model transform, after the z mirror (module docs).
    let aff = c.transform(&format!("{p}.transform"), &spec.transform)?;
    let place = |q: [f64; 3]| -> [f64; 3] {
        let q = [q[0], q[1], -q[2]];
        [0, 1, 2].map(|r| aff.m[r][0] * q[0] + aff.m[r][1] * q[1] + aff.m[r][2] * q[2] + aff.t[r])
    };
    // Orientation of the whole map: the mirror flips it once, the transform maybe again.
    let flip = -det3(&aff.m).signum();
    for (ti, tri) in mesh.triangles.iter().enumerate() {
        let pts = tri.p.map(place);
        if pts.iter().flatten().any(|x| !x.is_finite()) {
            rep.degenerate += 1;
            continue;
        }
        if let Some(x) = pts.iter().flatten().find(|x| x.abs() > MAX_COORD) {
            return Err(c.err(
                format!("{p}.transform"),
                format!(
                    "triangle {ti} of {} has a viewer coordinate {x} out of range (|x| <= {MAX_COORD:e})",
                    path.display()
                ),
            ));
        }
        let e1 = sub(pts[1], pts[0]);
        let e2 = sub(pts[2], pts[0]);
        let e3 = sub(pts[2], pts[1]);
        let nv = cross(e1, e2);
        let area2 = norm(nv);
        let longest = norm(e1).max(norm(e2)).max(norm(e3));
        if area2 == 0.0 || !area2.is_finite() {
            rep.degenerate += 1;
            continue;
        }
        if area2 < SLIVER * longest * longest {
            rep.sliver += 1;
            continue;
        }
        if spec.cull_back_faces && flip * dot(nv, pts[0]) >= 0.0 {
            rep.back_facing += 1;
            continue;
        }
        let mat = &mesh.materials[tri.material];
        let [w, h] = sizes[tri.material];
        let wrap = spec.wrap.unwrap_or([wrap_of(mat.wrap[0]), wrap_of(mat.wrap[1])]);
        let mut t = tri.uv.map(|q| [q[0] * w, q[1] * h]);
        for (a, size) in [w, h].into_iter().enumerate() {
            let period = match wrap[a] {
                Wrap::Repeat => size,
                Wrap::Mirror => 2.0 * size,
                Wrap::Clamp => continue,
            };
            let shift = (t[0][a] / period).floor() * period;
            if shift.is_finite() {
                for q in t.iter_mut() {
                    q[a] -= shift;
                }
            }
        }
        let d1 = [t[1][0] - t[0][0], t[1][1] - t[0][1]];
        let d2 = [t[2][0] - t[0][0], t[2][1] - t[0][1]];
        let d3 = [t[2][0] - t[1][0], t[2][1] - t[1][1]];
        let uv_area2 = (d1[0] * d2[1] - d1[1] * d2[0]).abs();
        let uv_long = d1[0].hypot(d1[1]).max(d2[0].hypot(d2[1])).max(d3[0].hypot(d3[1]));
        if uv_area2.is_nan() || uv_area2 == 0.0 || uv_area2 < SLIVER * uv_long * uv_long {
            rep.uv_degenerate += 1;
            continue;
        }
        // In-plane frame and the map (module docs).
        let l1 = norm(e1);
        let uax = e1.map(|x| x / l1);
        let nn = nv.map(|x| x / area2);
        let vax = cross(nn, uax);
        let (ex, ey) = (dot(e2, uax), dot(e2, vax)); // e1 is (l1, 0)
                                                     // Solve [l1 0; ex ey] g = [d1, d2] for the u and v gradients g in (U, V).
        let grad = |a: usize| {
            let gx = d1[a] / l1;
            let gy = (d2[a] - ex * gx) / ey;
            [gx, gy]
        };
        let (gu, gv) = (grad(0), grad(1));
        // Anchor A = P0 - (al U + be V) with [gu; gv] [al, be] = t0.
        let gd = gu[0] * gv[1] - gu[1] * gv[0];
        let al = (t[0][0] * gv[1] - gu[1] * t[0][1]) / gd;
        let be = (gu[0] * t[0][1] - t[0][0] * gv[0]) / gd;
        let anchor = [0, 1, 2].map(|r| pts[0][r] - (al * uax[r] + be * vax[r]));
        if anchor.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORD) {
            rep.uv_degenerate += 1;
            continue;
        }
        let au = [0, 1, 2].map(|r| gu[0] * uax[r] + gu[1] * vax[r]);
        let av = [0, 1, 2].map(|r| gv[0] * uax[r] + gv[1] * vax[r]);
        scene.planes.push(PlaneSpec {
            name: format!("{name} triangle {ti}"),
            polygon: pts.to_vec(),
            u_axis: uax,
            v_axis: vax,
            anchor,
            texels_per_unit: 1.0,
            texture: rep.textures[tri.material].clone(),
            wrap,
            contour: false,
            blend: false,
            wrap_r: None,
            texel_map: Some(TexelMap { u: au, v: av }),
        });
        rep.planes += 1;
        if scene.planes.len() > MAX_PLANES {
            return Err(c.err(
                p,
                format!(
                    "{}: more planes than the plane table holds: the scene's planes and the meshes' \
                     triangles pass {MAX_PLANES} at triangle {ti} of {}",
                    path.display(),
                    mesh.triangles.len()
                ),
            ));
        }
    }
    Ok(rep)
}
