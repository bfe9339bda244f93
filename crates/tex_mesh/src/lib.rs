//! Textured triangle meshes: one job, loading a mesh file into model-space triangles with
//! texture coordinates and the textures they sample.
//!
//! - **OBJ + MTL** through `tobj` (faces triangulated, positions and texture coordinates
//!   indexed separately): a material's texture is its `map_Kd` (diffuse map), a PNG or a
//!   JPEG path relative to the MTL file. OBJ has no sampler: wrap is repeat, repeat.
//! - **glTF 2.0** through the `gltf` crate, `.gltf` (external or data-URI buffers and
//!   images) and `.glb` (binary chunk): every triangle primitive of every mesh node of the
//!   default scene (or the first), its node's world transform applied; positions,
//!   `TEXCOORD_0`, and the material's `baseColorTexture` with its sampler's wrap modes.
//!
//! UVs are returned in **image convention**: `(0, 0)` at the top-left texel corner of
//! the image, `v` growing downwards, `(1, 1)` the bottom-right corner; so an OBJ `vt`
//! (origin bottom-left) becomes `(s, 1 - t)` and a glTF UV is taken as it is.
//!
//! Positions are returned in the file's own right-handed model coordinates; placing them
//! in viewer space (and the handedness change that needs) is the scene's job
//! (`tex_scene`'s `meshes` field). Nothing here panics on a bad file: every error names the
//! file.

use std::path::{Path, PathBuf};
use tex_texture::Texture;

/// Wrap mode of one texture axis, as a mesh's sampler states it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshWrap {
    Repeat,
    Mirror,
    Clamp,
}

/// One triangle: model-space positions, image-convention UVs (see the crate docs), the
/// index of its material in [`Mesh::materials`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [[f64; 3]; 3],
    pub uv: [[f64; 2]; 3],
    pub material: usize,
}

/// A material: its name and the texture its triangles sample, with the sampler's wraps.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub texture: Texture,
    /// Where the texture came from (a file path, or "embedded image N").
    pub texture_source: String,
    pub wrap: [MeshWrap; 2],
}

/// A loaded mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub file: PathBuf,
    pub triangles: Vec<Triangle>,
    pub materials: Vec<Material>,
}

/// A mesh file that cannot be used; the message names the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {msg}", file.display())]
pub struct MeshError {
    pub file: PathBuf,
    pub msg: String,
}

fn err(file: &Path, msg: impl Into<String>) -> MeshError {
    MeshError { file: file.to_path_buf(), msg: msg.into() }
}

/// Most triangles one mesh file may hold (far above the plane table's 65535: the scene
/// reports that limit; this one only bounds the memory a hostile file can ask for).
pub const MAX_TRIANGLES: usize = 1 << 22;

/// Loads a mesh by extension: `.obj` ([`load_obj`]), `.gltf` or `.glb` ([`load_gltf`]).
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => load_obj(path),
        Some("gltf" | "glb") => load_gltf(path),
        _ => Err(err(path, "unknown mesh file type (expected .obj, .gltf or .glb)")),
    }
}

fn read_texture(path: &Path) -> Result<Texture, String> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let r = match ext.as_deref() {
        Some("png") => Texture::from_png(path),
        Some("jpg" | "jpeg") => Texture::from_jpeg(path),
        _ => return Err(format!("{}: texture is neither a PNG nor a JPEG", path.display())),
    };
    r.map_err(|e| e.to_string())
}

/// OBJ + MTL (see the crate docs). A face without texture coordinates, a material without
/// a `map_Kd`, a missing MTL or texture file are errors.
pub fn load_obj(path: &Path) -> Result<Mesh, MeshError> {
    let opts = tobj::LoadOptions { triangulate: true, single_index: false, ..Default::default() };
    let (models, mats) = tobj::load_obj(path, &opts).map_err(|e| err(path, format!("cannot load OBJ: {e}")))?;
    let mats = mats.map_err(|e| err(path, format!("cannot load its MTL: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut materials = Vec::new();
    let mut mat_index = vec![usize::MAX; mats.len()];
    let mut triangles = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let Some(mi) = m.material_id else {
            return Err(err(path, format!("object {:?} has no material (usemtl): no texture to sample", model.name)));
        };
        let Some(mat) = mats.get(mi) else {
            return Err(err(path, format!("object {:?}: material {mi} not in the MTL file", model.name)));
        };
        if mat_index[mi] == usize::MAX {
            let Some(tex) = mat.diffuse_texture.as_ref().filter(|t| !t.is_empty()) else {
                return Err(err(path, format!("material {:?} has no diffuse texture (map_Kd)", mat.name)));
            };
            let tex_path = dir.join(tex.replace('\\', "/"));
            let texture = read_texture(&tex_path).map_err(|e| err(path, format!("material {:?}: {e}", mat.name)))?;
            mat_index[mi] = materials.len();
            materials.push(Material {
                name: mat.name.clone(),
                texture,
                texture_source: tex_path.display().to_string(),
                wrap: [MeshWrap::Repeat; 2],
            });
        }
        if m.texcoord_indices.len() != m.indices.len() || m.texcoords.is_empty() {
            return Err(err(path, format!("object {:?} has faces without texture coordinates (vt)", model.name)));
        }
        let pos = |k: u32| -> Option<[f64; 3]> {
            let k = k as usize * 3;
            m.positions.get(k..k + 3).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        };
        let tc = |k: u32| -> Option<[f64; 2]> {
            let k = k as usize * 2;
            m.texcoords.get(k..k + 2).map(|t| [t[0] as f64, 1.0 - t[1] as f64])
        };
        for (f, (pi, ti)) in m.indices.chunks_exact(3).zip(m.texcoord_indices.chunks_exact(3)).enumerate() {
            let bad = || err(path, format!("object {:?}, face {f}: index out of range", model.name));
            let p = [pos(pi[0]).ok_or_else(bad)?, pos(pi[1]).ok_or_else(bad)?, pos(pi[2]).ok_or_else(bad)?];
            let uv = [tc(ti[0]).ok_or_else(bad)?, tc(ti[1]).ok_or_else(bad)?, tc(ti[2]).ok_or_else(bad)?];
            triangles.push(Triangle { p, uv, material: mat_index[mi] });
            if triangles.len() > MAX_TRIANGLES {
                return Err(err(path, format!("more than {MAX_TRIANGLES} triangles")));
            }
        }
    }
    if triangles.is_empty() {
        return Err(err(path, "no triangles"));
    }
    Ok(Mesh { file: path.to_path_buf(), triangles, materials })
}

fn gltf_texture(data: &gltf::image::Data) -> Result<Texture, String> {
    use gltf::image::Format;
    let (w, h) = (data.width, data.height);
    let n = w as usize * h as usize;
    let px = &data.pixels;
    let texels: Vec<[u8; 4]> = match data.format {
        Format::R8G8B8A8 => px.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
        Format::R8G8B8 => px.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect(),
        Format::R8G8 => px.chunks_exact(2).map(|c| [c[0], c[0], c[0], c[1]]).collect(),
        Format::R8 => px.iter().map(|&c| [c, c, c, 255]).collect(),
        f => return Err(format!("image format {f:?} is not 8-bit (only 8-bit images are supported)")),
    };
    if texels.len() != n {
        return Err(format!("image data holds {} texels for {w}x{h}", texels.len()));
    }
    let mut t = Texture::new(w, h, [0; 4]).map_err(|e| e.to_string())?;
    t.texels = texels;
    Ok(t)
}

fn gltf_wrap(w: gltf::texture::WrappingMode) -> MeshWrap {
    match w {
        gltf::texture::WrappingMode::ClampToEdge => MeshWrap::Clamp,
        gltf::texture::WrappingMode::MirroredRepeat => MeshWrap::Mirror,
        gltf::texture::WrappingMode::Repeat => MeshWrap::Repeat,
    }
}

fn mat4_mul(a: &[[f32; 4]; 4], b: &[[f32; 4]; 4]) -> [[f32; 4]; 4] {
    // Column-major, as glTF stores them: (a*b)[c][r] = sum_k a[k][r] * b[c][k].
    let mut o = [[0.0f32; 4]; 4];
    for (c, col) in o.iter_mut().enumerate() {
        for (r, x) in col.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    o
}

/// glTF 2.0 (see the crate docs). A primitive that is not a triangle list, has no
/// `TEXCOORD_0` or whose material has no base-colour texture is an error.
pub fn load_gltf(path: &Path) -> Result<Mesh, MeshError> {
    let (doc, buffers, images) = gltf::import(path).map_err(|e| err(path, format!("cannot load glTF: {e}")))?;
    let scene = doc.default_scene().or_else(|| doc.scenes().next()).ok_or_else(|| err(path, "no scene"))?;
    let mut materials: Vec<Material> = Vec::new();
    let mut mat_of: Vec<(Option<usize>, usize)> = Vec::new();
    let mut triangles = Vec::new();
    let id = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let mut stack: Vec<(gltf::Node, [[f32; 4]; 4])> = scene.nodes().map(|n| (n, id)).collect();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1 << 20 {
            return Err(err(path, "node hierarchy too large"));
        }
        let m = mat4_mul(&parent, &node.transform().matrix());
        for c in node.children() {
            stack.push((c, m));
        }
        let Some(mesh) = node.mesh() else { continue };
        for (pk, prim) in mesh.primitives().enumerate() {
            let what = format!("mesh {:?} primitive {pk}", mesh.name().unwrap_or(""));
            if prim.mode() != gltf::mesh::Mode::Triangles {
                return Err(err(path, format!("{what}: mode {:?}, only triangle lists are supported", prim.mode())));
            }
            let mat = prim.material();
            let key = mat.index();
            let mi = match mat_of.iter().find(|(k, _)| *k == key) {
                Some(&(_, i)) => i,
                None => {
                    let Some(info) = mat.pbr_metallic_roughness().base_color_texture() else {
                        return Err(err(path, format!("{what}: its material has no base-colour texture")));
                    };
                    if info.tex_coord() != 0 {
                        return Err(err(path, format!("{what}: the texture uses TEXCOORD_{}", info.tex_coord())));
                    }
                    let tex = info.texture();
                    let img = tex.source().index();
                    let data = images.get(img).ok_or_else(|| err(path, format!("{what}: image {img} missing")))?;
                    let texture = gltf_texture(data).map_err(|e| err(path, format!("{what}: image {img}: {e}")))?;
                    let s = tex.sampler();
                    materials.push(Material {
                        name: mat.name().unwrap_or("").to_string(),
                        texture,
                        texture_source: format!("image {img}"),
                        wrap: [gltf_wrap(s.wrap_s()), gltf_wrap(s.wrap_t())],
                    });
                    mat_of.push((key, materials.len() - 1));
                    materials.len() - 1
                }
            };
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let pos: Vec<[f32; 3]> =
                reader.read_positions().ok_or_else(|| err(path, format!("{what}: no POSITION")))?.collect();
            let uvs: Vec<[f32; 2]> = reader
                .read_tex_coords(0)
                .ok_or_else(|| err(path, format!("{what}: no TEXCOORD_0")))?
                .into_f32()
                .collect();
            if uvs.len() != pos.len() {
                return Err(err(path, format!("{what}: {} UVs for {} positions", uvs.len(), pos.len())));
            }
            let idx: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..pos.len() as u32).collect(),
            };
            let world = |p: [f32; 3]| -> [f64; 3] {
                [0, 1, 2].map(|r| (m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r]) as f64)
            };
            for (f, t) in idx.chunks_exact(3).enumerate() {
                let get = |k: u32| {
                    let k = k as usize;
                    match (pos.get(k), uvs.get(k)) {
                        (Some(&p), Some(&uv)) => Ok((world(p), [uv[0] as f64, uv[1] as f64])),
                        _ => Err(err(path, format!("{what}, triangle {f}: index {k} out of range"))),
                    }
                };
                let (a, b, c) = (get(t[0])?, get(t[1])?, get(t[2])?);
                triangles.push(Triangle { p: [a.0, b.0, c.0], uv: [a.1, b.1, c.1], material: mi });
                if triangles.len() > MAX_TRIANGLES {
                    return Err(err(path, format!("more than {MAX_TRIANGLES} triangles")));
                }
            }
        }
    }
    if triangles.is_empty() {
        return Err(err(path, "no triangles"));
    }
    Ok(Mesh { file: path.to_path_buf(), triangles, materials })
}

/// `data/meshes/<rel>` under the repository `root`, fetched by `tools/fetch_meshes.sh` if
/// it is not there yet. A test of a real asset must fail, not skip, when the file cannot
/// be had: the error says why (no pip, no network, a hash mismatch).
pub fn fetched(root: &Path, rel: &str) -> Result<PathBuf, String> {
    let path = root.join("data/meshes").join(rel);
    if path.exists() {
        return Ok(path);
    }
    let out = std::process::Command::new("bash")
        .arg("tools/fetch_meshes.sh")
        .current_dir(root)
        .output()
        .map_err(|e| format!("{rel} is missing and `bash tools/fetch_meshes.sh` could not start: {e}"))?;
    if out.status.success() && path.exists() {
        return Ok(path);
    }
    Err(format!(
        "{rel} is missing and `bash tools/fetch_meshes.sh` failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    ))
}

#[cfg(test)]
mod tests;
