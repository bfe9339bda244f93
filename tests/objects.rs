//! Objects through the texture unit (issue 12, docs/ARCHITECTURE.md 17.6): the bundled
//! `scenes/objects.json` and the hard cases of the mappings (the poles, the seam, the
//! axis of a cylinder, the camera inside a textured object, tiny and huge objects), each
//! rendered by the subdivision renderer, mapped by the mapping unit's arithmetic and
//! filtered by the bit-exact pipeline, against the f64 reference of the same hits.
//!
//! Bounds sit just above the values measured at the commit that added them (printed with
//! `cargo test --release -p tex_tests --test objects -- --nocapture`).

use tex_func::objects::{render_objects, ObjectOptions, ObjectRender};
use tex_func::pipeline::PipeConfig;
use tex_scene::{LoadedScene, Scene};

struct Figures {
    rgb_max: f64,
    rgb_mean: f64,
    coord_max: f64,
    samples: usize,
}

/// Renders, checks what must hold for any scene (finite pixels, every texel address inside
/// the texel memory, the mapping unit's cycle model equal to its function, the pipeline's
/// cycle model equal to the functional pipeline on every fragment) and returns the figures.
fn run(name: &str, scene: &LoadedScene) -> (ObjectRender, Figures) {
    let cfg = PipeConfig::default();
    let opt = ObjectOptions::default();
    let r = render_objects(scene, &cfg, &opt).unwrap_or_else(|e| panic!("{name}: {e}"));
    let os = scene.objects.as_ref().unwrap();
    for (k, (a, b)) in r.reference_pixels.iter().zip(&r.fixed_pixels).enumerate() {
        assert!(a.iter().chain(b).all(|x| x.is_finite()), "{name}: pixel {k} not finite: {a:?} {b:?}");
    }
    let mem = r.programmed.memory.len() as u64;
    for s in &r.samples {
        let st = &r.programmed.planes[s.frag.plane as usize].state;
        let a = tex_addr_gen::addr_gen_in(&cfg.addr, st, s.x, s.y, s.frag.coords());
        assert!(
            a.addr.iter().all(|&x| u64::from(x) < mem),
            "{name}: pixel ({}, {}) addresses {:?} beyond {mem}",
            s.x,
            s.y,
            a.addr
        );
        assert!(s.uvr.iter().chain([&s.lod]).all(|x| x.is_finite()), "{name}: ({}, {}) {:?}", s.x, s.y, s.uvr);
    }
    let inputs: Vec<_> = r.samples.iter().map(|s| s.map_in).collect();
    let (outs, _) = tex_func::objects::run_mapping_unit(&opt.map, &inputs).unwrap();
    assert!(outs.iter().zip(&r.samples).all(|(o, s)| *o == s.map_out), "{name}: mapping unit cycle model");
    let frags: Vec<_> = r.samples.iter().map(|s| s.frag).collect();
    let (rgbt, _) = tex_pipe::run(tex_pipe::PipeConfig::default(), &r.programmed, &frags, |_| {}).unwrap();
    assert!(rgbt == r.fixed_rgbt(), "{name}: the pipeline's cycle model differs from the functional pipeline");
    let e = tex_func::error_report_of(&r.reference_image(os), &r.fixed_rgbt(), &r.fixed_pixels);
    let f = Figures {
        rgb_max: e.rgb_max_lsb,
        rgb_mean: e.rgb_mean_lsb,
        coord_max: r.samples.iter().map(|s| s.coord_err).fold(0.0, f64::max),
        samples: r.samples.len(),
    };
    println!(
        "{name}: {} textured fragments, RGB error max {:.5} mean {:.5} LSB, coordinates max {:.3e} texel, PSNR {:?} dB, {} LODs clamped",
        f.samples, f.rgb_max, f.rgb_mean, f.coord_max, e.image_psnr_db, r.lod_clamped
    );
    (r, f)
}

#[test]
fn objects_scene_renders_every_class_within_its_bounds() {
    let scene = Scene::load(tex_tests::repo().join("scenes/objects.json")).unwrap();
    let (r, f) = run("objects.json", &scene);
    let os = scene.objects.as_ref().unwrap();
    for (k, &n) in r.front_pixels.iter().enumerate() {
        assert!(n > 1000, "{}: {n} pixels", os.names[k]);
    }
    assert!(r.translucent_pixels > 1000, "{} pixels through the glass", r.translucent_pixels);
    assert!(r.samples.iter().any(|s| s.layer == 1), "a textured surface seen through the glass");
    assert!(f.rgb_max <= 0.909 && f.rgb_mean <= 0.1047, "RGB error {} / {}", f.rgb_max, f.rgb_mean);
    assert!(f.coord_max <= 3.12e-4, "coordinates {}", f.coord_max);
}

fn sphere_scene(transform: &str, radius: f64, mapping: &str, shape: Option<&str>, clip: &str) -> String {
    let shape =
        shape.map(String::from).unwrap_or(format!(r#"{{"ellipsoid": {{"radii": [{radius}, {radius}, {radius}]}}}}"#));
    format!(
        r#"{{"version": 1, "camera": {{"width": 96, "height": 96, "fov_y_deg": 40}},
          "textures": {{"grid": {{"labelled_grid": {{"log2_width": 8, "log2_height": 7, "cell": 16,
              "background": [230, 200, 120, 255], "line": [30, 30, 120, 255], "text": [150, 30, 30, 255]}}}}}},
          "texture_objects": {{"t": {{"array": "grid", "mapping": "{mapping}", "frame": {{"scale": [{radius}, {radius}, {radius}]}}}}}},
          "objects": [{{"shape": {shape}, {clip} "transform": {transform}, "texture": "t"}}]}}"#
    )
}

fn load(name: &str, text: &str) -> LoadedScene {
    let path = std::path::Path::new(name);
    let s = Scene::from_json_str(text, path).unwrap_or_else(|e| panic!("{e}"));
    LoadedScene::from_scene(s, path, Default::default()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn hard_cases_of_the_maps_stay_defined_and_bounded() {
    let cases = [
        // The +Z pole faces the eye: atan2 at X = Y = 0 in the middle of the image.
        (
            "pole",
            sphere_scene(r#"{"rotate_deg": [0, 180, 0], "translate": [0, 0, 5]}"#, 1.0, "spherical", None, ""),
            [0.648, 0.2683, 2.46e-4],
        ),
        // The seam (+X, Y = 0) faces the eye: U runs to 1 and restarts at 0 mid-image.
        (
            "seam",
            sphere_scene(r#"{"rotate_deg": [0, 90, 0], "translate": [0, 0, 5]}"#, 1.0, "spherical", None, ""),
            [0.724, 0.1976, 1.17e-4],
        ),
        // A cylinder end on: its cap's centre is on the axis, atan2(0, 0).
        (
            "cylinder axis",
            sphere_scene(
                r#"{"rotate_deg": [0, 0, 0], "translate": [0, 0, 6]}"#,
                1.0,
                "cylindrical",
                Some(r#"{"cylinder": {"radii": [1, 1]}}"#),
                r#""clip": [[-1.5, -1.5, -1], [1.5, 1.5, 1]],"#,
            ),
            [0.569, 0.2684, 2.46e-4],
        ),
        // The camera inside a textured sphere: every pixel its inner wall.
        ("inside", sphere_scene(r#"{"translate": [0, 0, 1]}"#, 4.0, "spherical", None, ""), [1.135, 0.1524, 6.62e-4]),
        // Tiny (a few pixels) and huge (a wall: radius 1e5, 10 units away) objects. The huge
        // one is the mapping unit's limit: its input has 2^-20 of the frame (0.095 units
        // here, 1.3 pixels) and the view looks at the pole, where U turns fastest: the
        // coordinates are off by up to 103 texels of U (ARCHITECTURE 17.6).
        ("tiny", sphere_scene(r#"{"translate": [0, 0, 20]}"#, 0.02, "spherical", None, ""), [0.001, 0.001, 6.2e-5]),
        ("huge", sphere_scene(r#"{"translate": [0, 0, 100010]}"#, 1e5, "spherical", None, ""), [139.17, 7.329, 103.1]),
    ];
    for (name, text, [max_bound, mean_bound, coord_bound]) in &cases {
        let scene = load(name, text);
        let (r, f) = run(name, &scene);
        assert!(f.samples > 0, "{name}: nothing drawn");
        assert!(f.rgb_max <= *max_bound && f.rgb_mean <= *mean_bound, "{name}: RGB {} / {}", f.rgb_max, f.rgb_mean);
        assert!(f.coord_max <= *coord_bound, "{name}: coordinates {}", f.coord_max);
        if *name == "inside" {
            assert_eq!(f.samples, 96 * 96, "inside: every pixel sees the wall");
        }
        if *name == "seam" {
            // No crack: across the seam's column the LOD stays that of its neighbours (the
            // Jacobian takes U's difference the short way) and the colours are within the
            // bound above like everywhere else.
            let lod_at = |x: u32, y: u32| r.samples.iter().find(|s| s.x == x && s.y == y).map(|s| s.lod);
            for y in 40..56 {
                for x in 44..52 {
                    let (a, b) = (lod_at(x, y).unwrap(), lod_at(x + 1, y).unwrap());
                    assert!((a - b).abs() < 0.1, "seam: LOD {a} next to {b} at ({x}, {y})");
                }
            }
        }
    }
}

/// A texture object whose frame leaves the object outside the mapping unit's input range
/// is refused with the object's name, not mapped through a saturated input.
#[test]
fn an_object_beyond_the_mapping_units_range_is_an_error() {
    let text = sphere_scene(r#"{"translate": [0, 0, 50]}"#, 9.0, "spherical", None, "")
        .replace(r#""frame": {"scale": [9, 9, 9]}"#, r#""frame": {"scale": [1, 1, 1]}"#);
    let scene = load("far", &text);
    let e = render_objects(&scene, &PipeConfig::default(), &ObjectOptions::default()).err().expect("an error");
    assert!(e.contains("objects[0]") && e.contains("mapping unit") && e.contains("frame"), "{e}");
}

/// `scenes/globe.json`: pyvista's Earth daymap (2048 x 1024, docs 17.7) on a sphere by the
/// spherical texture object, through the mapping unit and the pipeline.
#[test]
fn globe_scene_through_the_pipeline_within_its_bounds() {
    let root = tex_tests::repo();
    let path = root.join("scenes/globe.json");
    let text = std::fs::read_to_string(&path).unwrap();
    tex_volume::data::fetch_for_scene(&root, &text).unwrap_or_else(|e| panic!("{e}"));
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let (_, f) = run("globe.json", &scene);
    assert!(f.samples > 50_000, "{} fragments", f.samples);
    assert!(f.rgb_max <= 0.755 && f.rgb_mean <= 0.1400, "RGB error {} / {}", f.rgb_max, f.rgb_mean);
    assert!(f.coord_max <= 9.7e-4, "coordinates {}", f.coord_max);
}

/// Every leaf of a small objects scene (the example of scenes/README.md at 32 x 24 pixels,
/// plus a free form, a cylinder and a height grid) replaced by hostile values: loading
/// and rendering through the mapping unit and the pipeline give a result or an error,
/// never a panic, and every image they give is finite.
#[test]
fn hostile_object_scenes_never_panic() {
    use serde_json::{json, Value};
    use tex_scene::hostile::{at, leaves};
    let base = || -> Value {
        json!({
            "version": 1,
            "camera": {"width": 32, "height": 24, "fov_y_deg": 50},
            "textures": {"g": {"checkerboard": {"log2_width": 4, "log2_height": 4, "cell": 2,
                                                 "a": [250, 250, 250, 255], "b": [10, 10, 10, 128]}}},
            "volumes": {"p": {"source": {"shepp_logan": {"dims": [8, 8, 8]}}, "origin": [0, 0, 0],
                              "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "voxels_per_unit": [1, 1, 1]}},
            "texture_objects": {
                "s": {"array": "g", "mapping": "spherical", "frame": {"scale": [1, 1, 1]}, "modifies": ["color", "opacity"]},
                "c": {"array": "g", "mapping": "cylindrical", "wrap": ["mirror", "clamp"], "lod_bias": 0.5},
                "v": {"array": "p", "mapping": "linear", "wrap_r": "clamp"}
            },
            "render": {"voxel": 1.0, "refine": 4, "near": 0.001, "lod_rule": "exact", "light": [-0.4, 0.6, -0.7]},
            "objects": [
                {"shape": {"ellipsoid": {"radii": [1, 1, 1]}}, "transform": {"translate": [-1, 0, 5]},
                 "properties": {"translucency": 0.3}, "texture": "s"},
                {"shape": {"cylinder": {"radii": [0.5, 0.5]}}, "clip": [[-1, -1, -1], [1, 1, 1]],
                 "transform": {"rotate_deg": [-90, 0, 0], "translate": [1, 0, 6]}, "texture": "c"},
                {"shape": {"free_form": {"base": {"ellipsoid": {"radii": [1, 1, 1]}},
                  "perturbations": [{"centre": [0.8, 0, 0], "radius": [0.5, 0.5, 0.5], "strength": -0.5}]}},
                 "transform": {"scale": [0.5, 0.5, 0.5], "translate": [0, 1, 6]}, "texture": "v"},
                {"shape": {"height_grid": {"heights": {"values": {"nx": 2, "ny": 2, "values": [0, 1, 1, 0]}}, "thickness": 0.5}},
                 "transform": {"scale": [2, 2, 1], "rotate_deg": [-90, 0, 0], "translate": [-2, -2, 9]}}
            ]
        })
    };
    let paths = leaves(&base());
    let hostile = tex_scene::hostile::values();
    let (mut rendered, mut refused) = (0, 0);
    for p in &paths {
        for h in &hostile {
            let mut v = base();
            *at(&mut v, p) = h.clone();
            let path = std::path::Path::new("hostile.json");
            let Ok(s) = Scene::from_json_str(&v.to_string(), path) else {
                refused += 1;
                continue;
            };
            let Ok(s) = LoadedScene::from_scene(s, path, Default::default()) else {
                refused += 1;
                continue;
            };
            match render_objects(&s, &PipeConfig::default(), &ObjectOptions::default()) {
                Ok(r) => {
                    rendered += 1;
                    assert!(
                        r.fixed_pixels.iter().chain(&r.reference_pixels).flatten().all(|x| x.is_finite()),
                        "{p:?} = {h}: a pixel not finite"
                    );
                }
                Err(_) => refused += 1,
            }
        }
    }
    println!(
        "hostile object scenes: {} leaves x {} values: {rendered} rendered, {refused} refused",
        paths.len(),
        hostile.len()
    );
    assert!(rendered > 100 && refused > 100, "{rendered} rendered, {refused} refused");
}
