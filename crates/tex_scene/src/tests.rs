//! Unit tests of the format, validation, driver, rasteriser and compositor.

use crate::driver::{cross, dot, norm, sub};
use crate::*;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const FILE: &str = "scenes/test.json";

/// A small valid scene as JSON: a fronto-parallel wall at z = 10.
fn base() -> Value {
    json!({
        "version": 0,
        "camera": {"width": 64, "height": 48, "fov_y_deg": 60},
        "lod_mode": "exact",
        "lod_bias": 0.0,
        "background": [1, 2, 3, 255],
        "textures": {
            "checker": {"checkerboard": {"log2_width": 4, "log2_height": 4, "cell": 4,
                                          "a": [255, 255, 255, 255], "b": [0, 0, 0, 255]}}
        },
        "planes": [
            {"name": "wall",
             "polygon": [[-100, -100, 10], [100, -100, 10], [100, 100, 10], [-100, 100, 10]],
             "u_axis": [1, 0, 0], "v_axis": [0, -1, 0], "anchor": [0, 0, 10],
             "texels_per_unit": 4.0, "texture": "checker",
             "wrap": ["repeat", "repeat"], "contour": false, "blend": false}
        ]
    })
}

fn parse(v: &Value) -> Result<Scene, SceneError> {
    Scene::from_json_str(&v.to_string(), Path::new(FILE))
}

fn load(v: &Value) -> Result<LoadedScene, SceneError> {
    let s = parse(v)?;
    LoadedScene::from_scene(s, Path::new(FILE), BTreeMap::new())
}

#[track_caller]
fn expect_err(v: &Value, kind: ErrorKind, path: &str, needle: &str) -> SceneError {
    let e = match load(v) {
        Ok(_) => panic!("expected an error for {path}: {needle}"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert_eq!(e.kind, kind, "{msg}");
    assert!(msg.starts_with(FILE), "message does not name the file: {msg}");
    assert_eq!(e.path, path, "{msg}");
    assert!(msg.contains(needle), "{msg:?} does not contain {needle:?}");
    e
}

#[test]
fn base_scene_loads() {
    let s = load(&base()).unwrap();
    assert_eq!(s.width(), 64);
    assert_eq!(s.pyramids.len(), 1);
    assert_eq!(s.pyramids[0].levels.len(), 5);
    assert_eq!(s.plane_texture, vec![0]);
    assert!(!s.setups[0].edge_on);
}

#[test]
fn optional_fields_default() {
    let mut v = base();
    for k in ["lod_mode", "lod_bias", "background"] {
        v.as_object_mut().unwrap().remove(k);
    }
    for k in ["name", "wrap", "contour", "blend"] {
        v["planes"][0].as_object_mut().unwrap().remove(k);
    }
    let s = parse(&v).unwrap();
    assert_eq!(s.lod_mode, LodMode::Exact);
    assert_eq!(s.lod_bias, 0.0);
    assert_eq!(s.background, [0, 0, 0, 255]);
    assert_eq!(s.planes[0].wrap, [Wrap::Repeat, Wrap::Repeat]);
    assert!(!s.planes[0].blend && !s.planes[0].contour);
}

#[test]
fn serde_round_trip() {
    let s = parse(&base()).unwrap();
    let text = serde_json::to_string_pretty(&s).unwrap();
    assert_eq!(Scene::from_json_str(&text, Path::new(FILE)).unwrap(), s);
}

#[test]
fn malformed_and_truncated_json() {
    let text = base().to_string();
    let e = Scene::from_json_str(&text[..text.len() / 2], Path::new(FILE)).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Syntax);
    assert!(e.to_string().contains("truncated JSON"), "{e}");
    assert!(e.to_string().contains("line 1 column"), "{e}");
    let e = Scene::from_json_str("{\"version\": 0,\n  \"camera\": ]", Path::new(FILE)).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Syntax);
    assert!(e.to_string().contains("line 2 column"), "{e}");
    let e = Scene::from_json_str("", Path::new(FILE)).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Syntax);
    let e = Scene::from_json_str("[1, 2]", Path::new(FILE)).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Schema, "{e}");
    let e = Scene::from_json_str(&format!("{text} x"), Path::new(FILE)).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Syntax, "{e}");
}

#[test]
fn version_errors() {
    let mut v = base();
    v["version"] = json!(2);
    expect_err(&v, ErrorKind::Version, "version", "unknown version 2 (this build reads versions 0 to 1)");
    // A v0 scene may not use the fields of v1.
    v["version"] = json!(0);
    v["render"] = json!({});
    expect_err(&v, ErrorKind::Invalid, "render", "scene format v1");
    v.as_object_mut().unwrap().remove("render");
    v["version"] = json!("0");
    expect_err(&v, ErrorKind::Version, "version", "unknown version \"0\"");
    v.as_object_mut().unwrap().remove("version");
    expect_err(&v, ErrorKind::Version, "version", "missing");
}

#[test]
fn schema_errors_name_the_path() {
    let mut v = base();
    v["planes"][0]["u_axis"] = json!([1, 0]);
    let e = expect_err(&v, ErrorKind::Schema, "planes[0].u_axis", "line 1 column");
    assert!(e.message.contains("expected an array of length 3"), "{e}");

    let mut v = base();
    v["planes"][0]["wrap"] = json!(["repeat", "wrap_around"]);
    expect_err(&v, ErrorKind::Schema, "planes[0].wrap[1]", "unknown variant `wrap_around`");

    let mut v = base();
    v["planes"][0]["colour"] = json!(1);
    expect_err(&v, ErrorKind::Schema, "planes[0].colour", "unknown field `colour`");

    let mut v = base();
    v["camera"]["fov"] = json!(1);
    expect_err(&v, ErrorKind::Schema, "camera.fov", "unknown field `fov`");

    let mut v = base();
    v["textures"]["checker"] = json!({"marble": {}});
    expect_err(&v, ErrorKind::Schema, "textures.checker", "unknown variant `marble`");

    let mut v = base();
    v["background"] = json!([1, 2, 300, 4]);
    expect_err(&v, ErrorKind::Schema, "background[2]", "300");

    let mut v = base();
    v["planes"][0].as_object_mut().unwrap().remove("texture");
    expect_err(&v, ErrorKind::Schema, "planes[0]", "missing field `texture`");
}

#[test]
fn huge_number_is_an_error_not_infinity() {
    let text = base().to_string().replace("\"texels_per_unit\":4.0", "\"texels_per_unit\":1e999");
    assert!(text.contains("1e999"));
    let e = Scene::from_json_str(&text, Path::new(FILE)).unwrap_err();
    assert!(e.path.starts_with("planes[0].texels_per_unit"), "{e}");
    assert!(e.to_string().contains("out of range"), "{e}");
    let text = base().to_string().replace("\"lod_bias\":0.0", "\"lod_bias\":-1e400");
    let e = Scene::from_json_str(&text, Path::new(FILE)).unwrap_err();
    assert_eq!(e.path, "lod_bias", "{e}");
    let mut v = base();
    v["lod_bias"] = json!(-40.0);
    expect_err(&v, ErrorKind::Invalid, "lod_bias", "out of range");
}

#[test]
fn non_finite_values_built_in_code_are_rejected() {
    let mut s = parse(&base()).unwrap();
    s.planes[0].anchor[1] = f64::INFINITY;
    let e = LoadedScene::from_scene(s, Path::new(FILE), BTreeMap::new()).unwrap_err();
    assert_eq!(e.path, "planes[0].anchor[1]");
    assert!(e.message.contains("not a finite number"), "{e}");
    let mut s = parse(&base()).unwrap();
    s.lod_bias = f64::NAN;
    let e = LoadedScene::from_scene(s, Path::new(FILE), BTreeMap::new()).unwrap_err();
    assert_eq!(e.path, "lod_bias");
}

#[test]
fn camera_errors() {
    let mut v = base();
    v["camera"]["width"] = json!(0);
    expect_err(&v, ErrorKind::Invalid, "camera.width", "0 out of range 1..=16384");
    let mut v = base();
    v["camera"]["height"] = json!(16385);
    expect_err(&v, ErrorKind::Invalid, "camera.height", "out of range");
    let mut v = base();
    v["camera"]["width"] = json!(-5);
    expect_err(&v, ErrorKind::Schema, "camera.width", "-5");
    for fov in [0.0, 180.0, -10.0, 200.0] {
        let mut v = base();
        v["camera"]["fov_y_deg"] = json!(fov);
        expect_err(&v, ErrorKind::Invalid, "camera.fov_y_deg", "outside the open interval (0, 180)");
    }
}

#[test]
fn axis_errors() {
    let mut v = base();
    v["planes"][0]["u_axis"] = json!([1.7, 0, 0]);
    let e = expect_err(&v, ErrorKind::Invalid, "planes[0].u_axis", "not a unit vector (length 1.7");
    assert!(e.message.contains("1e-6 relative"), "{e}");
    assert_eq!(
        e.to_string(),
        "scenes/test.json: planes[0].u_axis: not a unit vector (length 1.7; tolerance 1e-6 relative)"
    );
    let mut v = base();
    v["planes"][0]["v_axis"] = json!([0.6, -0.8, 0]);
    expect_err(&v, ErrorKind::Invalid, "planes[0].v_axis", "not orthogonal to u_axis");
    // Within tolerance: accepted.
    let mut v = base();
    v["planes"][0]["u_axis"] = json!([1.0 + 5e-7, 0, 0]);
    load(&v).unwrap();
}

#[test]
fn polygon_errors() {
    let mut v = base();
    v["planes"][0]["polygon"] = json!([[0, 0, 10], [1, 0, 10]]);
    expect_err(&v, ErrorKind::Invalid, "planes[0].polygon", "2 vertices");
    let mut v = base();
    v["planes"][0]["polygon"][2] = json!([100, 100, 10.01]);
    expect_err(&v, ErrorKind::Invalid, "planes[0].polygon[2]", "from the plane");
    // 1e-6 relative: 1e-7 * scale off is fine.
    let mut v = base();
    v["planes"][0]["polygon"][2] = json!([100, 100, 10.00001]);
    load(&v).unwrap();
    let mut v = base();
    v["planes"][0]["polygon"] = json!([[0, 0, 10], [1, 0, 10], [2, 0, 10]]);
    expect_err(&v, ErrorKind::Invalid, "planes[0].polygon", "degenerate");
    let mut v = base();
    v["planes"][0]["polygon"] = json!([[0, 0, 10], [4, 0, 10], [1, 1, 10], [0, 4, 10]]);
    expect_err(&v, ErrorKind::Invalid, "planes[0].polygon", "not convex");
    // A pentagram turns the same way at every vertex but winds twice.
    let star: Vec<[f64; 3]> = (0..5)
        .map(|k| {
            let a = (k as f64) * 4.0 * std::f64::consts::PI / 5.0;
            [a.cos(), a.sin(), 10.0]
        })
        .collect();
    let mut v = base();
    v["planes"][0]["polygon"] = json!(star);
    expect_err(&v, ErrorKind::Invalid, "planes[0].polygon", "winds more than once");
    let mut v = base();
    v["planes"][0]["polygon"][0] = json!([2e6, 0, 10]);
    expect_err(&v, ErrorKind::Invalid, "planes[0].polygon[0][0]", "out of range");
}

#[test]
fn other_plane_errors() {
    for tpu in [0.0, -1.0] {
        let mut v = base();
        v["planes"][0]["texels_per_unit"] = json!(tpu);
        expect_err(&v, ErrorKind::Invalid, "planes[0].texels_per_unit", "must be > 0");
    }
    let mut v = base();
    v["planes"][0]["texture"] = json!("nope");
    expect_err(&v, ErrorKind::Invalid, "planes[0].texture", "unknown texture \"nope\" (defined: checker)");
}

#[test]
fn compressed_texture_list_is_checked() {
    let mut v = base();
    v["compressed"] = json!(["nope"]);
    expect_err(&v, ErrorKind::Invalid, "compressed[0]", "unknown texture \"nope\"");
    let mut v = base();
    v["compressed"] = json!(["checker", "checker"]);
    expect_err(&v, ErrorKind::Invalid, "compressed[1]", "listed twice");
    let mut v = base();
    v["textures"]["sdf"] =
        json!({ "contour_text": { "text": "A", "scale": 4, "downsample": 4, "spread": 2.0, "fill": [0, 0, 0] } });
    v["compressed"] = json!(["sdf"]);
    expect_err(&v, ErrorKind::Invalid, "compressed[0]", "contour texture");
}

fn tmp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tex_scene_test_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn png_textures() {
    let dir = tmp_dir("png");
    let ok = tex_texture::procedural::solid(8, 4, [10, 20, 30, 40]).unwrap();
    ok.save_png(dir.join("ok.png")).unwrap();
    let bad = tex_texture::procedural::solid(6, 4, [10, 20, 30, 40]).unwrap();
    bad.save_png(dir.join("bad.png")).unwrap();
    let file = dir.join("scene.json");
    let run = |png: &str| {
        let mut v = base();
        v["textures"]["checker"] = json!({ "png": png });
        std::fs::write(&file, v.to_string()).unwrap();
        Scene::load(&file)
    };
    let s = run("ok.png").unwrap();
    assert_eq!(s.pyramids[0].levels[0], ok);
    let e = run("missing.png").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Texture);
    assert_eq!(e.path, "textures.checker.png");
    assert!(e.to_string().contains(&dir.join("missing.png").display().to_string()), "{e}");
    let e = run("bad.png").unwrap_err();
    assert!(e.to_string().contains("6x4, not a power of two"), "{e}");
    assert!(e.to_string().contains("bad.png"), "{e}");
    let e = Scene::load(dir.join("no_scene.json")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Read);
    assert!(e.to_string().contains("no_scene.json"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn procedural_and_contour_textures() {
    let mut v = base();
    v["textures"] = json!({
        "checker": {"solid": {"log2_width": 1, "log2_height": 2, "color": [9, 8, 7, 6]}},
        "grid": {"labelled_grid": {"log2_width": 7, "log2_height": 7, "cell": 32,
                 "background": [200, 200, 200, 255], "line": [0, 0, 0, 255], "text": [200, 0, 0, 255]}},
        "text": {"contour_text": {"text": "TMU", "scale": 4, "downsample": 4, "spread": 2.0,
                 "fill": [255, 0, 0]}}
    });
    let s = load(&v).unwrap();
    let base0 = |name: &str| {
        let k = s.texture_names.iter().position(|n| n == name).unwrap();
        &s.pyramids[k].levels[0]
    };
    assert_eq!((base0("checker").width, base0("checker").height), (2, 4));
    assert!(base0("checker").texels.iter().all(|&t| t == [9, 8, 7, 6]));
    assert_eq!(base0("grid").width, 128);
    let t = base0("text");
    assert!(t.is_pow2());
    // "TMU" mask: (3+2)*6*4 = 120 x (1+2)*8*4 = 96 -> padded 128 x 128 -> /4 = 32 x 32.
    assert_eq!((t.width, t.height), (32, 32));
    assert!(t.texels.iter().any(|p| p[3] >= 128) && t.texels.iter().any(|p| p[3] <= 127));
    assert!(t.texels.iter().all(|p| p[..3] == [255, 0, 0]));

    let mut v = base();
    v["textures"]["checker"] = json!({"contour_text": {"text": "A", "scale": 1, "downsample": 3,
                                      "spread": 2.0, "fill": [0, 0, 0]}});
    expect_err(&v, ErrorKind::Invalid, "textures.checker.contour_text.downsample", "not a power of two");
    v["textures"]["checker"]["contour_text"]["downsample"] = json!(2);
    v["textures"]["checker"]["contour_text"]["spread"] = json!(0.0);
    expect_err(&v, ErrorKind::Invalid, "textures.checker.contour_text.spread", "must be > 0");
    let mut v = base();
    v["textures"]["checker"]["checkerboard"]["log2_width"] = json!(13);
    expect_err(&v, ErrorKind::Invalid, "textures.checker.checkerboard.log2_width", "too large");
    let mut v = base();
    v["textures"]["checker"]["checkerboard"]["cell"] = json!(0);
    expect_err(&v, ErrorKind::Invalid, "textures.checker.checkerboard.cell", "at least 1");
}

#[test]
fn extra_pyramids() {
    let mut v = base();
    v["textures"] = json!({});
    v["planes"][0]["texture"] = json!("mine");
    let s = Scene::parse_json(&v.to_string(), Path::new(FILE)).unwrap();
    let tex = tex_texture::procedural::solid(2, 2, [1, 2, 3, 4]).unwrap();
    let mut extra = BTreeMap::new();
    extra.insert("mine".to_string(), tex_texture::MipPyramid::build(tex).unwrap());
    let ls = LoadedScene::from_scene(s.clone(), Path::new(FILE), extra).unwrap();
    assert_eq!(ls.pyramid_of(0).levels.len(), 2);
    let e = LoadedScene::from_scene(s, Path::new(FILE), BTreeMap::new()).unwrap_err();
    assert_eq!(e.path, "planes[0].texture");
}

// ---------------------------------------------------------------- driver

/// Direct ray-plane intersection: (u, v, W) at pixel (i, j) without the matrix.
fn direct(cam: &Camera, p: &PlaneSpec, i: f64, j: f64) -> [f64; 3] {
    let f = cam.focal();
    let d = [i + 0.5 - cam.width as f64 / 2.0, cam.height as f64 / 2.0 - (j + 0.5), f];
    let n = cross(p.u_axis, p.v_axis);
    let t = dot(n, p.anchor) / dot(n, d);
    let hit = [t * d[0], t * d[1], t * d[2]];
    let r = sub(hit, p.anchor);
    let s = p.texels_per_unit;
    [s * dot(p.u_axis, r), s * dot(p.v_axis, r), f / hit[2]]
}

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = norm(v);
    [v[0] / n, v[1] / n, v[2] / n]
}

#[test]
fn matrix_matches_direct_intersection() {
    let cam = Camera { width: 640, height: 480, fov_y_deg: 60.0 };
    // Several tilted planes, both normal orientations.
    let planes = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.3, -1.0, 2.0], 16.0),
        ([0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.5, 0.0], 3.0),
        (unit([1.0, 0.2, 0.5]), [0.0, 0.0, 0.0], [-2.0, 1.0, 8.0], 64.0),
        ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-3.0, 0.0, 5.0], 8.0),
    ];
    for (k, &(u, v0, a, s)) in planes.iter().enumerate() {
        let v = if k == 2 { unit(cross(unit([0.1, 1.0, -0.3]), u)) } else { v0 };
        let p = PlaneSpec {
            name: String::new(),
            polygon: vec![a, a, a],
            u_axis: u,
            v_axis: v,
            anchor: a,
            texels_per_unit: s,
            texture: String::new(),
            wrap: [Wrap::Repeat; 2],
            contour: false,
            blend: false,
            wrap_r: None,
            texel_map: None,
        };
        let setup = PlaneSetup::new(&cam, LodMode::Z2, 0.0, &p);
        for &(i, j) in &[(0, 0), (639, 479), (320, 240), (17, 400), (600, 300), (100, 479)] {
            let [uw, vw, w] = setup.uvw(i as f64, j as f64);
            let [du, dv, dw] = direct(&cam, &p, i as f64, j as f64);
            if dw <= 0.0 {
                assert!(w <= 0.0 || !w.is_finite());
                continue;
            }
            assert!(rel_close(w, dw, 1e-12), "plane {k} ({i},{j}): W {w} vs {dw}");
            assert!(rel_close(uw / w, du, 1e-9), "plane {k} ({i},{j}): u {} vs {du}", uw / w);
            assert!(rel_close(vw / w, dv, 1e-9), "plane {k} ({i},{j}): v {} vs {dv}", vw / w);
        }
    }
}

#[test]
fn fronto_parallel_matrix_and_lod() {
    let s = load(&base()).unwrap();
    let st = &s.setups[0];
    let f = s.scene.camera.focal();
    assert!((f - 24.0 / (30f64.to_radians()).tan()).abs() < 1e-12);
    // W = f/Z is constant, u linear in i with slope s*Z/f.
    assert!(st.m[0][2].abs() < 1e-15 && st.m[1][2].abs() < 1e-15);
    assert!((st.m[2][2] - f / 10.0).abs() < 1e-12);
    assert!((st.m[0][0] / st.m[2][2] - 4.0 * 10.0 / f).abs() < 1e-12);
    assert_eq!(st.d_plane, 10.0);
    assert!((st.l0 - (4.0 * f / 10.0).log2()).abs() < 1e-12);
    // At the principal point (between the four central pixels) lod = log2(s*Z/f).
    let [_, _, w] = st.uvw(31.5, 23.5);
    assert!((st.lod_exact(31.5, 23.5, w) - (40.0 / f).log2()).abs() < 1e-12);
    assert!((st.lod_z2(w) - (40.0 / f).log2()).abs() < 1e-12);
    // At a corner the forms differ by log2(|d|^2/f^2).
    let d = st.ray(0.0, 0.0);
    let corr = (dot(d, d) / (f * f)).log2();
    assert!((st.lod_exact(0.0, 0.0, w) - st.lod_z2(w) - corr).abs() < 1e-12);
    assert!(corr > 0.1);
}

#[test]
fn lod_exact_matches_footprint_definition() {
    // lod_exact = log2(s * D^2 / (f * d_plane)) on a tilted plane.
    let s = load(&base()).unwrap();
    let cam = s.scene.camera;
    let p = PlaneSpec {
        u_axis: [1.0, 0.0, 0.0],
        v_axis: [0.0, 0.0, 1.0],
        anchor: [0.0, -1.0, 0.0],
        polygon: vec![[0.0, -1.0, 0.0]; 3],
        ..s.scene.planes[0].clone()
    };
    let st = PlaneSetup::new(&cam, LodMode::Exact, 0.25, &p);
    for &(i, j) in &[(3, 47), (60, 30), (32, 25)] {
        let (i, j) = (i as f64, j as f64);
        let [_, _, w] = st.uvw(i, j);
        let d = st.ray(i, j);
        let t = 1.0 / w;
        let dist2 = t * t * dot(d, d);
        let want = (4.0 * dist2 / (cam.focal() * 1.0)).log2();
        assert!((st.lod(i, j, w) - 0.25 - want).abs() < 1e-12);
    }
}

// ------------------------------------------------------------ rasteriser

#[test]
fn fragments_of_fronto_wall_cover_every_pixel() {
    let s = load(&base()).unwrap();
    let fr = fragments(&s);
    assert_eq!(fr.len(), 64 * 48);
    for (k, f) in fr.iter().enumerate() {
        assert_eq!((f.x as usize, f.y as usize), (k % 64, k / 64));
        assert_eq!((f.plane, f.layer), (0, 0));
        assert!((f.depth - 10.0).abs() < 1e-12);
    }
}

/// An axis-aligned rectangle `[x0, x1] x [y0, y1]` at depth `z`.
fn quad_at(z: f64, x0: f64, x1: f64, y0: f64, y1: f64, ccw: bool, blend: bool) -> Value {
    let mut poly = vec![[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]];
    if !ccw {
        poly.reverse();
    }
    json!({"polygon": poly, "u_axis": [1, 0, 0], "v_axis": [0, 1, 0], "anchor": [0, 0, z],
           "texels_per_unit": 1.0, "texture": "checker", "blend": blend})
}

#[test]
fn winding_sorting_and_opaque_cutoff() {
    let mut v = base();
    // Plane 0: far opaque wall (z = 10). Plane 1: near blend quad covering the left half,
    // clockwise. Plane 2: middle opaque quad on the top half. Plane 3: behind the eye.
    v["planes"].as_array_mut().unwrap().extend([
        quad_at(5.0, -100.0, 0.0, -100.0, 100.0, false, true),
        quad_at(7.0, -100.0, 100.0, 0.0, 100.0, true, false),
        quad_at(-3.0, -100.0, 100.0, -100.0, 100.0, true, false),
    ]);
    let s = load(&v).unwrap();
    let fr = fragments(&s);
    let at = |x: u32, y: u32| -> Vec<(u16, u8)> {
        fr.iter().filter(|f| f.x == x && f.y == y).map(|f| (f.plane, f.layer)).collect()
    };
    assert_eq!(at(0, 0), vec![(1, 0), (2, 1)]); // top left: blend, then opaque middle
    assert_eq!(at(63, 0), vec![(2, 0)]); // top right
    assert_eq!(at(0, 47), vec![(1, 0), (0, 1)]); // bottom left: blend, then far wall
    assert_eq!(at(63, 47), vec![(0, 0)]);
    // Raster order, nearest first within a pixel.
    for w in fr.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        assert!((a.y, a.x, a.layer) < (b.y, b.x, b.layer));
        if (a.x, a.y) == (b.x, b.y) {
            assert!(a.depth <= b.depth);
        }
    }
}

#[test]
fn edge_on_plane_and_plane_behind_give_no_fragments() {
    let mut v = base();
    v["planes"] = json!([
        // The plane y = 0 passes through the eye.
        {"polygon": [[-10, 0, 1], [10, 0, 1], [10, 0, 50], [-10, 0, 50]],
         "u_axis": [1, 0, 0], "v_axis": [0, 0, 1], "anchor": [0, 0, 0],
         "texels_per_unit": 1.0, "texture": "checker"},
        quad_at(-10.0, -100.0, 100.0, -100.0, 100.0, true, false),
    ]);
    let s = load(&v).unwrap();
    assert!(s.setups[0].edge_on);
    assert!(!s.setups[1].edge_on);
    assert!(fragments(&s).is_empty());
}

#[test]
fn compose_rule() {
    let fr = |x, y, plane, layer| Fragment { x, y, plane, layer, depth: 1.0 + layer as f64 };
    let frags = [fr(0, 0, 1, 0), fr(0, 0, 0, 1), fr(1, 0, 1, 0), fr(1, 1, 0, 0)];
    let samples = [
        [200.0, 100.0, 0.0, 51.0], // blend, coverage 0.2
        [50.0, 50.0, 50.0, 0.0],   // opaque: its T is ignored
        [255.0, 255.0, 255.0, 127.5],
        [9.0, 8.0, 7.0, 6.0],
    ];
    let bg = [10.0, 20.0, 30.0, 0.0];
    let img = compose(2, 2, bg, &[false, true], &frags, &samples);
    let close = |a: [f64; 4], b: [f64; 4]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
    assert!(close(img[0], [0.2 * 200.0 + 0.8 * 50.0, 0.2 * 100.0 + 0.8 * 50.0, 0.8 * 50.0, 255.0]));
    assert!(close(img[1], [0.5 * 255.0 + 5.0, 0.5 * 255.0 + 10.0, 0.5 * 255.0 + 15.0, 127.5]));
    assert!(close(img[2], bg));
    assert!(close(img[3], [9.0, 8.0, 7.0, 255.0]));
}

#[test]
fn quantize_and_png() {
    assert_eq!(quantize_code(0.5), 1);
    assert_eq!(quantize_code(0.4999), 0);
    assert_eq!(quantize_code(254.5), 255);
    assert_eq!(quantize_code(1000.0), 255);
    assert_eq!(quantize_code(-3.0), 0);
    assert_eq!(quantize_code(f64::NAN), 0);
    assert_eq!(quantize_code(127.5), 128);
    let img: Vec<[f64; 4]> = (0..12).map(|k| [k as f64 * 20.0, 3.5, 300.0, -1.0]).collect();
    let bytes = quantize(&img);
    assert_eq!(&bytes[4..8], &[20, 4, 255, 0]);
    let png1 = encode_png(4, 3, &bytes).unwrap();
    let png2 = encode_png(4, 3, &bytes).unwrap();
    assert_eq!(png1, png2);
    let back = tex_texture::Texture::from_png_bytes(&png1).unwrap();
    assert_eq!(back.texels.iter().flatten().copied().collect::<Vec<u8>>(), bytes);
    assert!(encode_png(4, 4, &bytes).is_err());
}

#[test]
fn shipped_scenes_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    tex_volume::data::fetched(&dir.join(".."), "example4d.nii.gz").unwrap_or_else(|e| panic!("{e}"));
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let text = std::fs::read_to_string(&path).unwrap();
            tex_volume::data::fetch_for_scene(&dir.join(".."), &text).unwrap_or_else(|e| panic!("{e}"));
            Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 1);
}

#[test]
fn readme_example_parses() {
    // The README's full example, with its PNG textures replaced by procedural ones.
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/README.md")).unwrap();
    let start = readme.find("```json").expect("README has a json block") + 7;
    let end = start + readme[start..].find("```").unwrap();
    let mut v: Value = serde_json::from_str(&readme[start..end]).unwrap();
    let s = parse(&v).unwrap();
    assert_eq!(s.version, 0);
    for (_, t) in v["textures"].as_object_mut().unwrap().iter_mut() {
        if t.get("png").is_some() || t.get("contour_png").is_some() {
            *t = json!({"solid": {"log2_width": 0, "log2_height": 0, "color": [0, 0, 0, 0]}});
        }
    }
    load(&v).unwrap();
}

/// The objects example of scenes/README.md (format v1) loads, with every field it shows.
#[test]
fn readme_objects_example_loads() {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/README.md")).unwrap();
    let at = readme.find("## Objects (format v1)").expect("the objects section");
    let start = at + readme[at..].find("```json").expect("a json block") + 7;
    let end = start + readme[start..].find("```").unwrap();
    let v: Value = serde_json::from_str(&readme[start..end]).unwrap();
    assert_eq!(v["version"], 1);
    let s = load(&v).unwrap();
    let o = s.objects.as_ref().expect("objects");
    assert_eq!((o.solids.len(), o.textures.len(), o.view.refine), (1, 1, 4));
    // The texture object's plane entry follows the scene's (no) planes and draws nothing.
    assert_eq!(o.textures[0].plane, 0);
    assert!(s.setups[0].edge_on);
}

/// Every leaf of the base scene replaced by hostile values, and every truncation of its
/// text: loading gives a result or an error, never a panic.
#[test]
fn hostile_inputs_never_panic() {
    use crate::hostile::{at, leaves};
    let paths = leaves(&base());
    let hostile = crate::hostile::values();
    let mut n = 0;
    for p in &paths {
        for h in &hostile {
            let mut v = base();
            *at(&mut v, p) = h.clone();
            if let Ok(s) = load(&v) {
                n += 1;
                let _ = fragments(&s);
            }
        }
    }
    assert!(n > 0);
    let text = base().to_string();
    for k in 0..text.len() {
        assert!(Scene::from_json_str(&text[..k], Path::new(FILE)).is_err());
    }
}

/// A scene with a 16x8x4 phantom two units wide, centred at (0, 0, 10), turned 30 degrees
/// about y, and one plane through it with an empty polygon.
fn volume_scene() -> Value {
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let axes = [[c, 0.0, -s], [0.0, -1.0, 0.0], [s, 0.0, c]];
    let vpu = [8.0, 8.0, 8.0];
    let dims = [16.0, 8.0, 4.0];
    let mut origin = [0.0, 0.0, 10.0];
    for a in 0..3 {
        for k in 0..3 {
            origin[k] -= 0.5 * dims[a] / vpu[a] * axes[a][k];
        }
    }
    let mut v = base();
    v["volumes"] = json!({"head": {"source": {"shepp_logan": {"dims": [16, 8, 4]}},
        "origin": origin, "axes": axes, "voxels_per_unit": vpu}});
    v["planes"] = json!([{"name": "slice", "polygon": [], "u_axis": [1, 0, 0], "v_axis": [0, -1, 0],
        "anchor": [0, 0, 10.1], "texels_per_unit": 1.0, "texture": "head", "wrap": ["clamp", "mirror"],
        "wrap_r": "clamp"}]);
    v
}

#[test]
fn a_volume_plane_gets_its_section_of_the_data_box() {
    let s = load(&volume_scene()).unwrap();
    assert_eq!(s.volumes.len(), 1);
    assert_eq!(s.plane_volume, vec![Some(0)]);
    assert_eq!(s.plane_texture, vec![usize::MAX]);
    assert_eq!(s.volumes[0].dims(), [16, 8, 4]);
    assert!(!s.volumes[0].is_scalar(), "the texel memory holds the pre-classified form");
    let poly = &s.scene.planes[0].polygon;
    // The plane z = 10.1 cuts the turned box in a quadrilateral (4 of the 12 edges).
    assert_eq!(poly.len(), 4, "{poly:?}");
    let spec = &s.scene.volumes["head"];
    for p in poly {
        assert!((p[2] - 10.1).abs() < 1e-12, "vertex {p:?} is off the plane");
        // In voxel coordinates the vertex lies on the box: every coordinate in [0, dims],
        // one of them on a face.
        let c: Vec<f64> = (0..3).map(|a| spec.voxels_per_unit[a] * dot(spec.axes[a], sub(*p, spec.origin))).collect();
        let dims = [16.0, 8.0, 4.0];
        assert!((0..3).all(|a| c[a] > -1e-9 && c[a] < dims[a] + 1e-9), "{c:?}");
        assert!((0..3).any(|a| c[a].abs() < 1e-9 || (c[a] - dims[a]).abs() < 1e-9), "{c:?}");
    }
    // The plane's 3x4 matrix gives the voxel coordinates of the ray's hit point.
    let st = &s.setups[0];
    let cam = s.scene.camera;
    let f = cam.focal();
    for (i, j) in [(0.0, 0.0), (31.0, 20.0), (63.0, 47.0)] {
        let [uw, vw, rw, w] = st.uvrw(i, j);
        let d = [i + 0.5 - 32.0, 24.0 - (j + 0.5), f];
        let t = 10.1 / d[2];
        let hit = d.map(|x| x * t);
        for (a, got) in [uw / w, vw / w, rw / w].into_iter().enumerate() {
            let want = spec.voxels_per_unit[a] * dot(spec.axes[a], sub(hit, spec.origin));
            assert!((got - want).abs() < 1e-9 * want.abs().max(1.0), "axis {a}: {got} vs {want}");
        }
    }
}

#[test]
fn volume_errors_name_the_field() {
    let mut v = volume_scene();
    v["planes"][0]["contour"] = json!(true);
    expect_err(&v, ErrorKind::Invalid, "planes[0].contour", "cannot be a contour plane");
    let mut v = base();
    v["planes"][0]["wrap_r"] = json!("clamp");
    expect_err(&v, ErrorKind::Invalid, "planes[0].wrap_r", "2-D texture");
    let mut v = volume_scene();
    v["volumes"]["checker"] = v["volumes"]["head"].clone();
    expect_err(&v, ErrorKind::Invalid, "volumes.checker", "both a texture and a volume");
    let mut v = volume_scene();
    v["volumes"]["head"]["axes"][1] = json!([0.5, -0.8660254037844386, 0.0]);
    expect_err(&v, ErrorKind::Invalid, "volumes.head.axes[1]", "not orthogonal to axes[0]");
    let mut v = volume_scene();
    v["volumes"]["head"]["voxels_per_unit"][2] = json!(0.0);
    expect_err(&v, ErrorKind::Invalid, "volumes.head.voxels_per_unit[2]", "must be > 0");
    let mut v = volume_scene();
    v["volumes"]["head"]["source"] = json!({"shepp_logan": {"dims": [16, 0, 4]}});
    expect_err(&v, ErrorKind::Invalid, "volumes.head.source.shepp_logan.dims[1]", "out of range");
    let mut v = volume_scene();
    v["volumes"]["head"]["classify"] = json!({"low": 50, "high": 50, "color": [1, 2, 3], "opacity": 0.5});
    expect_err(&v, ErrorKind::Invalid, "volumes.head.classify.high", "must be > low");
    v["volumes"]["head"]["classify"] = json!({"low": 5, "high": 50, "color": [1, 2, 3], "opacity": 1.5});
    expect_err(&v, ErrorKind::Invalid, "volumes.head.classify.opacity", "outside [0, 1]");
    let mut v = volume_scene();
    v["compressed"] = json!(["head"]);
    expect_err(&v, ErrorKind::Invalid, "compressed[0]", "is a volume");
    let mut v = volume_scene();
    v["planes"][0]["anchor"] = json!([0, 0, 30]);
    expect_err(&v, ErrorKind::Invalid, "planes[0].polygon", "does not cut volume \"head\"'s data box");
    let mut v = volume_scene();
    v["volumes"]["head"]["source"] = json!({"nifti": "../data/volumes/absent.nii.gz"});
    let e = expect_err(&v, ErrorKind::Texture, "volumes.head.source.nifti", "absent.nii.gz");
    assert!(e.to_string().contains("tools/fetch_volumes.sh"), "{e}");
    // A 2-D plane has no wrap_r in what it serialises.
    let s = parse(&base()).unwrap();
    assert!(!serde_json::to_string(&s).unwrap().contains("wrap_r"));
}

#[test]
fn the_ramp_table_is_the_documented_one() {
    let t = load::class_table(&ClassifySpec { low: 10, high: 20, color: [200, 100, 50], opacity: 0.5 });
    assert_eq!(t.get(0), [0, 0, 0, 0]);
    assert_eq!(t.get(10), [0, 0, 0, 0]);
    assert_eq!(t.get(15), [100, 50, 25, 64]);
    assert_eq!(t.get(20), [200, 100, 50, 128]);
    assert_eq!(t.get(255), [200, 100, 50, 128]);
}
