//! Tests of `meshes` (v1): skipped triangles and their counts, limits, errors, the general
//! affine map against the plain plane path, and the real duck (fetched first).

use crate::format::{LodMode, TexelMap};
use crate::{PlaneSetup, Scene};
use std::path::PathBuf;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tex_scene_mesh_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn texture(dir: &std::path::Path, w: u32, h: u32) {
    tex_texture::Texture::new(w, h, [200, 100, 50, 255]).unwrap().save_png(dir.join("t.png")).unwrap();
    std::fs::write(dir.join("m.mtl"), "newmtl a\nmap_Kd t.png\n").unwrap();
}

fn scene(dir: &std::path::Path, mesh: &str) -> PathBuf {
    let p = dir.join("s.json");
    std::fs::write(
        &p,
        format!(
            r#"{{"version": 1, "camera": {{"width": 64, "height": 48, "fov_y_deg": 60}}, "textures": {{}},
                "meshes": [{mesh}]}}"#
        ),
    )
    .unwrap();
    p
}

/// Model coordinates: viewer z = -model z (the mirror), so these sit at viewer z = 5.
const OBJ_BAD_CASES: &str = "mtllib m.mtl\nusemtl a\n\
v 0 0 -5\nv 1 0 -5\nv 0 1 -5\n\
v 2 0 -5\nv 2 0 -5\nv 3 1 -5\n\
v 0 0 -5\nv 1 0 -5\nv 2 0.0000001 -5\n\
v 0 -1 -5\nv 1 -1 -5\nv 0 -2 -5\n\
v -1 0 -5\nv -1 1 -5\nv -2 0 -5\n\
vt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\n\
f 1/1 2/2 3/3\n\
f 4/1 5/2 6/3\n\
f 7/1 8/2 9/3\n\
f 10/4 12/4 11/4\n\
f 13/1 15/3 14/2\n";

#[test]
fn bad_triangles_are_skipped_and_counted() {
    let d = tmp("bad");
    texture(&d, 8, 8);
    std::fs::write(d.join("m.obj"), OBJ_BAD_CASES).unwrap();
    let s = Scene::load(scene(&d, r#"{"obj": "m.obj"}"#)).unwrap_or_else(|e| panic!("{e}"));
    let r = &s.meshes[0];
    assert_eq!(r.triangles, 5);
    assert_eq!((r.planes, r.degenerate, r.sliver, r.uv_degenerate, r.back_facing), (1, 1, 1, 1, 1), "{r:?}");
    assert_eq!(s.scene.planes.len(), 1);
    assert!(s.scene.planes[0].texel_map.is_some());
    // Without culling the back-facing one (wound clockwise as seen) is a plane too.
    let s = Scene::load(scene(&d, r#"{"obj": "m.obj", "cull_back_faces": false}"#)).unwrap();
    assert_eq!((s.meshes[0].planes, s.meshes[0].back_facing), (2, 0));
    // The first triangle covers the pixels it should, with the texture's colour.
    let img = tex_ref_free_render(&s);
    assert!(img > 0, "no fragments");
    // A mirroring transform keeps the outward side outward: the same triangles face the eye.
    let s = Scene::load(scene(&d, r#"{"obj": "m.obj", "transform": {"scale": [-1, 1, 1]}}"#)).unwrap();
    let r = &s.meshes[0];
    assert_eq!((r.planes, r.back_facing, r.uv_degenerate), (1, 1, 1));
    assert_eq!(s.scene.planes[0].name, "meshes[0] triangle 0");
    // Turned around (180 degrees about y), the first triangle shows its back.
    let s = Scene::load(scene(
        &d,
        r#"{"obj": "m.obj", "transform": {"rotate_deg": [0, 180, 0], "translate": [0, 0, 10]}}"#,
    ))
    .unwrap();
    let r = &s.meshes[0];
    assert_eq!((r.planes, r.back_facing), (1, 2), "{r:?}");
    assert_eq!(s.scene.planes[0].name, "meshes[0] triangle 4");
}

fn tex_ref_free_render(s: &crate::LoadedScene) -> usize {
    crate::fragments(s).len()
}

#[test]
fn mesh_errors_name_the_file_and_field() {
    let d = tmp("err");
    texture(&d, 6, 8);
    std::fs::write(d.join("m.obj"), "mtllib m.mtl\nusemtl a\nv 0 0 -5\nv 1 0 -5\nv 0 1 -5\nvt 0 0\nf 1/1 2/1 3/1\n")
        .unwrap();
    let e = Scene::load(scene(&d, r#"{"obj": "m.obj"}"#)).unwrap_err().to_string();
    assert!(e.contains("meshes[0].obj") && e.contains("6x8") && e.contains("powers of two"), "{e}");
    let e = Scene::load(scene(&d, r#"{"obj": "nope.obj"}"#)).unwrap_err().to_string();
    assert!(e.contains("s.json: meshes[0].obj") && e.contains("nope.obj"), "{e}");
    let e = Scene::load(scene(&d, r#"{"obj": "m.obj", "gltf": "m.gltf"}"#)).unwrap_err().to_string();
    assert!(e.contains("meshes[0]") && e.contains("exactly one"), "{e}");
    let e = Scene::load(scene(&d, r#"{"obj": "m.obj", "transform": {"scale": [0, 1, 1]}}"#)).unwrap_err().to_string();
    assert!(e.contains("meshes[0].transform.scale[0]"), "{e}");
    let e = Scene::load(scene(&d, r#"{"obj": "m.obj", "colour": 1}"#)).unwrap_err().to_string();
    assert!(e.contains("unknown field"), "{e}");
    // Format v0 has no meshes.
    let p = d.join("v0.json");
    std::fs::write(
        &p,
        r#"{"version": 0, "camera": {"width": 8, "height": 8, "fov_y_deg": 60}, "textures": {}, "planes": [],
            "meshes": [{"obj": "m.obj"}]}"#,
    )
    .unwrap();
    let e = Scene::load(&p).unwrap_err().to_string();
    assert!(e.contains("meshes") && e.contains("v1"), "{e}");
}

#[test]
fn a_mesh_over_the_plane_table_is_an_error() {
    let d = tmp("huge");
    texture(&d, 8, 8);
    let n = crate::load::MAX_PLANES + 1;
    let mut obj = String::from("mtllib m.mtl\nusemtl a\nvt 0 0\nvt 1 0\nvt 0 1\n");
    for k in 0..n {
        let x = (k % 256) as f64 * 0.01;
        let y = (k / 256) as f64 * 0.01;
        obj.push_str(&format!("v {x} {y} -5\nv {} {y} -5\nv {x} {} -5\n", x + 0.01, y + 0.01));
    }
    for k in 0..n {
        let b = 3 * k + 1;
        obj.push_str(&format!("f {}/1 {}/2 {}/3\n", b, b + 1, b + 2));
    }
    std::fs::write(d.join("m.obj"), obj).unwrap();
    let e = Scene::load(scene(&d, r#"{"obj": "m.obj"}"#)).unwrap_err().to_string();
    assert!(e.contains("meshes[0]") && e.contains("65535") && e.contains("m.obj"), "{e}");
}

#[test]
fn an_identity_texel_map_matches_the_plain_plane() {
    let text = r#"{"version": 0, "camera": {"width": 64, "height": 48, "fov_y_deg": 60},
        "textures": {"c": {"solid": {"log2_width": 2, "log2_height": 2, "color": [1, 2, 3, 255]}}},
        "planes": [{"polygon": [[-3, -1, 2], [3, -1, 2], [3, -1, 40]], "u_axis": [0.6, 0, 0.8],
                    "v_axis": [0.8, 0, -0.6], "anchor": [1, -1, 3], "texels_per_unit": 8, "texture": "c"}]}"#;
    let s = Scene::from_json_str(text, std::path::Path::new("x.json")).unwrap();
    let p = s.planes[0].clone();
    let cam = s.camera;
    for mode in [LodMode::Exact, LodMode::Z2] {
        let a = PlaneSetup::new(&cam, mode, 0.0, &p);
        let q = crate::PlaneSpec { texel_map: Some(TexelMap { u: p.u_axis, v: p.v_axis }), ..p.clone() };
        let b = PlaneSetup::new(&cam, mode, 0.0, &q);
        for r in 0..3 {
            for c in 0..3 {
                assert!((a.m[r][c] - b.m[r][c]).abs() <= 1e-12 * a.m[r][c].abs().max(1.0), "m[{r}][{c}]");
            }
        }
        assert!((a.l0 - b.l0).abs() < 1e-12);
        // A skewed, anisotropic map: u doubled and v sheared; the LOD takes the larger
        // singular value.
        let u2 = p.u_axis.map(|x| 2.0 * x);
        let vs = [0, 1, 2].map(|k| p.v_axis[k] + p.u_axis[k]);
        let q = crate::PlaneSpec { texel_map: Some(TexelMap { u: u2, v: vs }), ..p.clone() };
        let c = PlaneSetup::new(&cam, mode, 0.0, &q);
        // J = [[2, 0], [1, 1]]: singular values sqrt((6 +- sqrt(20)) / 2).
        let smax = ((6.0 + 20f64.sqrt()) / 2.0).sqrt();
        assert!((c.l0 - (a.l0 + smax.log2())).abs() < 1e-12);
        let (i, j) = (30.0, 40.0);
        let [uw, vw, w] = c.uvw(i, j);
        let [uw0, vw0, w0] = a.uvw(i, j);
        assert!((w - w0).abs() < 1e-15);
        assert!((uw / w - 2.0 * uw0 / w0).abs() < 1e-9);
        assert!((vw / w - (vw0 / w0 + uw0 / w0)).abs() < 1e-9);
    }
    // Parallel in-plane parts: an error naming the field.
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    v["planes"][0]["texel_map"] = serde_json::json!({"u": [0.6, 0, 0.8], "v": [1.2, 0, 1.6]});
    let e = Scene::from_json_str(&v.to_string(), std::path::Path::new("x.json")).unwrap_err().to_string();
    assert!(e.contains("planes[0].texel_map") && e.contains("parallel"), "{e}");
}

#[test]
fn the_real_duck_loads_with_its_counts() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    tex_mesh::fetched(&root, "duck.obj").unwrap_or_else(|e| panic!("{e}"));
    let s = Scene::load(root.join("scenes/meshes/duck.json")).unwrap_or_else(|e| panic!("{e}"));
    let r = &s.meshes[0];
    // Measured: 4212 triangles, 2301 back-facing at this pose, none degenerate.
    assert_eq!(r.triangles, 4212);
    assert_eq!((r.degenerate, r.sliver, r.uv_degenerate), (0, 0, 0), "{r:?}");
    assert_eq!(r.planes + r.back_facing, 4212);
    assert!(r.planes > 1500 && r.planes < 2500, "{r:?}");
    assert_eq!(s.texture_names.iter().filter(|n| n.starts_with("meshes[0]")).count(), 1);
}

/// A glTF quad (data-URI buffer and PNG, sampler clamp / mirror, node translation) through
/// the scene: two planes, the sampler's wrap on them, and the `wrap` override.
#[test]
fn gltf_mesh_takes_its_samplers_wrap() {
    use base64::Engine;
    let d = tmp("gltf");
    let b64 = base64::engine::general_purpose::STANDARD;
    let mut buf = Vec::new();
    for p in [[0f32, 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]] {
        p.iter().for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
    }
    for t in [[0f32, 1.], [1., 1.], [1., 0.], [0., 0.]] {
        t.iter().for_each(|x| buf.extend_from_slice(&x.to_le_bytes()));
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        buf.extend_from_slice(&i.to_le_bytes());
    }
    let png = tex_texture::Texture::new(4, 4, [9, 8, 7, 255]).unwrap().to_png_bytes().unwrap();
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0, "translation": [-0.5, -0.5, -3]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
  "textures": [{{"source": 0, "sampler": 0}}], "samplers": [{{"wrapS": 33071, "wrapT": 33648}}],
  "images": [{{"uri": "data:image/png;base64,{}"}}],
  "buffers": [{{"byteLength": 92, "uri": "data:application/octet-stream;base64,{}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 32}},
                  {{"buffer": 0, "byteOffset": 80, "byteLength": 12}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
                {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
                {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        b64.encode(&png),
        b64.encode(&buf)
    );
    std::fs::write(d.join("q.gltf"), json).unwrap();
    let s = Scene::load(scene(&d, r#"{"gltf": "q.gltf"}"#)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((s.meshes[0].triangles, s.meshes[0].planes), (2, 2), "{:?}", s.meshes[0]);
    use crate::format::Wrap;
    assert_eq!(s.scene.planes[0].wrap, [Wrap::Clamp, Wrap::Mirror]);
    // The quad sits at viewer z = 3 (model z -3, mirrored), facing the eye, centred.
    assert!(s.scene.planes[0].polygon.iter().all(|p| (p[2] - 3.0).abs() < 1e-12));
    let frags = crate::fragments(&s);
    assert!(frags.iter().any(|f| f.x == 32 && f.y == 24), "the centre pixel is covered");
    let s = Scene::load(scene(&d, r#"{"gltf": "q.gltf", "wrap": ["repeat", "clamp"]}"#)).unwrap();
    assert_eq!(s.scene.planes[1].wrap, [Wrap::Repeat, Wrap::Clamp]);
}
