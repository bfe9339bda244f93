//! Hard cases of the volume path (issue 11, docs/ARCHITECTURE.md 15.8): scenes built here,
//! each through the f64 reference, the bit-exact functional pipeline and the cycle model.
//!
//! Every case: the cycle model's colours equal the functional pipeline's; the unit's
//! (u, v, r) within 2^-8 voxel of the f64 ones (the 2-D coordinate target of issue 3);
//! the colour error (section 2's metric) under a bound just above today's measured value.

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;
use tex_func::pipeline::{self, PipeConfig};
use tex_ref::RefOptions;
use tex_scene::{LoadedScene, Scene};

const COORD_TARGET: f64 = 1.0 / 256.0;

/// A 64x48 camera with a 90-degree field of view (f = 24 pixels) and volume `vol`
/// (a Shepp-Logan phantom of `dims`, one voxel a unit, x right, y down, z away from the
/// eye, voxel (0, 0, 0) at `origin`), seen through `planes`.
fn scene(dims: [u32; 3], origin: [f64; 3], planes: Value) -> LoadedScene {
    let v = json!({
        "version": 0, "camera": {"width": 64, "height": 48, "fov_y_deg": 90}, "textures": {},
        "background": [0, 0, 0, 255],
        "volumes": {"p": {"source": {"shepp_logan": {"dims": dims}}, "origin": origin,
                          "axes": [[1, 0, 0], [0, -1, 0], [0, 0, 1]], "voxels_per_unit": [1, 1, 1],
                          "classify": {"low": 0, "high": 255, "color": [255, 200, 100], "opacity": 1.0}}},
        "planes": planes
    });
    let file = Path::new("volume_hard_case.json");
    let s = Scene::from_json_str(&v.to_string(), file).unwrap_or_else(|e| panic!("{e}"));
    LoadedScene::from_scene(s, file, BTreeMap::new()).unwrap_or_else(|e| panic!("{e}"))
}

/// A plane `{name, polygon, u_axis, v_axis, anchor}` on the volume with `wrap` u, v, r.
fn plane(name: &str, poly: Value, u: [f64; 3], v: [f64; 3], anchor: [f64; 3], wrap: [&str; 3]) -> Value {
    json!({"name": name, "polygon": poly, "u_axis": u, "v_axis": v, "anchor": anchor, "texels_per_unit": 1.0,
           "texture": "p", "wrap": [wrap[0], wrap[1]], "wrap_r": wrap[2]})
}

/// A fronto-parallel plane at depth `z` (its section of the box).
fn fronto(z: f64, wrap: [&str; 3]) -> Value {
    plane("fronto", json!([]), [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, z], wrap)
}

struct Figures {
    fragments: usize,
    coord_max: f64,
    rgb_max: f64,
    rgb_mean: f64,
}

/// The scene through the reference, the functional pipeline and the cycle model.
fn run(name: &str, s: &LoadedScene) -> Figures {
    let reference = tex_ref::render(s, &RefOptions::default());
    let cfg = PipeConfig::default();
    let pipe = pipeline::render(s, &cfg).unwrap_or_else(|e| panic!("{name}: {e}"));
    let order = pipeline::tile_order(&pipe.fragments, 16);
    let frags = pipeline::addr_gen_fragments(&pipe.fragments, &order);
    let (rgbt, _) = tex_pipe::run(tex_pipe::PipeConfig::default(), &pipe.programmed, &frags, |_| {}).unwrap();
    for (k, &o) in order.iter().enumerate() {
        assert_eq!(rgbt[k], pipe.rgbt[o], "{name}: cycle model and functional pipeline differ at fragment {o}");
    }
    for s in &reference.samples {
        assert!(s.rgbt.iter().all(|c| c.is_finite() && (0.0..=255.0).contains(c)), "{name}: reference {s:?}");
    }
    let e = tex_func::error_report_of(&reference, &pipe.rgbt, &pipe.pixels);
    let c = pipeline::coord_report(&cfg, &reference, &pipe);
    let f = Figures {
        fragments: reference.fragments.len(),
        coord_max: c.coord_max_texels,
        rgb_max: e.rgb_max_lsb,
        rgb_mean: e.rgb_mean_lsb,
    };
    println!(
        "{name}: {} fragments, coordinates max {:.6} voxel, RGB max {:.6} mean {:.5} LSB",
        f.fragments, f.coord_max, f.rgb_max, f.rgb_mean
    );
    f
}

/// Today's measured colour figures plus the margins of the headline bounds (max 0.002,
/// mean 0.0005 LSB); coordinates against the 2^-8 target.
#[track_caller]
fn holds(name: &str, f: &Figures, min_fragments: usize, rgb_max: f64, rgb_mean: f64) {
    assert!(f.fragments >= min_fragments, "{name}: {} fragments, expected at least {min_fragments}", f.fragments);
    assert!(f.coord_max <= COORD_TARGET, "{name}: coordinate error {} voxel over 2^-8", f.coord_max);
    assert!(f.rgb_max <= rgb_max + 0.002, "{name}: RGB max {} over {rgb_max} + 0.002", f.rgb_max);
    assert!(f.rgb_mean <= rgb_mean + 0.0005, "{name}: RGB mean {} over {rgb_mean} + 0.0005", f.rgb_mean);
}

#[test]
fn r_on_slice_centres_and_boundaries() {
    // Origin z = 2: the plane z = 10.5 has r = 8.5 (slice 8's centre: gamma 0), z = 10 has
    // r = 8 (the boundary of slices 7 and 8: gamma 1/2).
    for (z, what) in [(10.5, "centre"), (10.0, "boundary")] {
        let s = scene([32, 32, 16], [-16.0, 16.0, 2.0], json!([fronto(z, ["clamp", "clamp", "clamp"])]));
        let f = run(&format!("slice {what}"), &s);
        // At W 9, L 10 (W 8, L 8: 0.6875, 0.11170 at the boundary).
        let (m, a) = if what == "centre" { (0.558594, 0.06346) } else { (0.807292, 0.10689) };
        holds(&format!("slice {what}"), &f, 1000, m, a);
    }
}

#[test]
fn a_one_slice_volume_under_every_wrap_along_r() {
    // An oblique plane through a 32x32x1 volume: r sweeps far past the one slice, which
    // every wrap mode maps to slice 0 (gamma 0: both quads the same slice).
    for wr in ["clamp", "mirror", "repeat"] {
        let poly = json!([[-20, -16, 4], [20, -16, 4], [20, 16, 20], [-20, 16, 20]]);
        let n = (16.0f64).hypot(32.0);
        let v = [0.0, 32.0 / n, 16.0 / n];
        let p = plane("oblique", poly, [1.0, 0.0, 0.0], v, [-20.0, -16.0, 4.0], ["repeat", "repeat", wr]);
        let s = scene([32, 32, 1], [-16.0, 16.0, 11.5], json!([p]));
        let f = run(&format!("one slice, {wr}"), &s);
        // The same figures under all three: slice 0 whatever r is.
        holds(&format!("one slice, {wr}"), &f, 2678, 0.695652, 0.07668);
    }
}

#[test]
fn wrap_along_r_far_past_the_volume() {
    // The same oblique plane through a 32x32x8 volume: r runs over several periods.
    for wr in ["clamp", "mirror", "repeat"] {
        let poly = json!([[-20, -16, 4], [20, -16, 4], [20, 16, 40], [-20, 16, 40]]);
        let n = (36.0f64).hypot(32.0);
        let v = [0.0, 32.0 / n, 36.0 / n];
        let p = plane("oblique", poly, [1.0, 0.0, 0.0], v, [-20.0, -16.0, 4.0], ["mirror", "clamp", wr]);
        let s = scene([32, 32, 8], [-16.0, 16.0, 10.0], json!([p]));
        let f = run(&format!("wrap r {wr}"), &s);
        let (m, a) = match wr {
            "clamp" => (0.708806, 0.09118),
            "mirror" => (0.620019, 0.10901),
            _ => (0.620019, 0.11211),
        };
        holds(&format!("wrap r {wr}"), &f, 1760, m, a);
    }
}

#[test]
fn edge_on_and_grazing_slices() {
    // A plane through the eye (x = 0) sees nothing; a floor y = -1 through the volume is
    // a slice parallel to the view rays near the horizon.
    let edge = plane("edge-on", json!([]), [0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [0.0, 0.0, 10.0], ["clamp"; 3]);
    let s = scene([32, 32, 32], [-16.0, 16.0, 2.0], json!([edge]));
    let f = run("edge-on", &s);
    assert_eq!(f.fragments, 0, "a plane through the eye covers no pixel");
    let floor = plane("grazing floor", json!([]), [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0], ["clamp"; 3]);
    let s = scene([64, 32, 512], [-32.0, 16.0, 2.0], json!([floor]));
    let f = run("grazing", &s);
    holds("grazing", &f, 736, 0.5, 0.00136);
}

#[test]
fn r_far_from_the_origin() {
    // The volume's voxel (0, 0, 0) a hundred thousand units behind the eye: r is about
    // 1e5 at the plane. Repeat and mirror re-anchor by whole periods (the driver, 15.7);
    // clamp reads the last slice.
    for wr in ["repeat", "mirror", "clamp"] {
        // The box is far behind the eye: the plane gets an explicit square.
        let p = plane(
            "far",
            json!([[-16, -16, 10.3], [16, -16, 10.3], [16, 16, 10.3], [-16, 16, 10.3]]),
            [1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 10.3],
            ["clamp", "clamp", wr],
        );
        let s = scene([32, 32, 16], [-16.0, 16.0, -1.0e5], json!([p]));
        let f = run(&format!("far r, {wr}"), &s);
        if wr == "clamp" {
            // Clamp cannot re-anchor: r near 1e5 voxels (17 integer bits) keeps 2^-7 of a
            // voxel, short of the 2^-8 target (measured 0.012891 at W 9, 0.010938 at W 8,
            // the division's relative error rounded to the weight step; bound 2% above),
            // as the 2-D far_origin_clamp case. Every r there clamps to the last slice, so
            // the colour is exact.
            assert!(f.coord_max <= 0.01315, "far r, clamp: coordinate error {}", f.coord_max);
            assert_eq!((f.fragments, f.rgb_max), (3072, 0.0));
        } else {
            holds(&format!("far r, {wr}"), &f, 3072, 0.696875, 0.06767);
        }
    }
}

#[test]
fn two_post_classified_volumes_need_one_table() {
    // The pipeline has one classification table (15.9): a second post-classified volume
    // with another ramp is refused by the driver, naming it; the same ramp is accepted.
    let scene_of = |high: u32| {
        let v = json!({
            "version": 0, "camera": {"width": 64, "height": 48, "fov_y_deg": 90}, "textures": {},
            "volumes": {
                "a": {"source": {"shepp_logan": {"dims": [16, 16, 16]}}, "origin": [-8, 8, 2],
                      "axes": [[1, 0, 0], [0, -1, 0], [0, 0, 1]], "voxels_per_unit": [1, 1, 1],
                      "classify": {"low": 10, "high": 100, "color": [255, 255, 255], "opacity": 1.0},
                      "post_classify": true},
                "b": {"source": {"shepp_logan": {"dims": [16, 16, 16]}}, "origin": [-8, 8, 2],
                      "axes": [[1, 0, 0], [0, -1, 0], [0, 0, 1]], "voxels_per_unit": [1, 1, 1],
                      "classify": {"low": 10, "high": high, "color": [255, 255, 255], "opacity": 1.0},
                      "post_classify": true}},
            "planes": [
                plane("a", json!([]), [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 10.5], ["clamp"; 3]),
                plane("b", json!([]), [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 11.5], ["clamp"; 3])
            ]
        });
        let mut v = v;
        v["planes"][0]["texture"] = json!("a");
        v["planes"][1]["texture"] = json!("b");
        let file = Path::new("two_tables.json");
        let s = Scene::from_json_str(&v.to_string(), file).unwrap_or_else(|e| panic!("{e}"));
        LoadedScene::from_scene(s, file, BTreeMap::new()).unwrap_or_else(|e| panic!("{e}"))
    };
    let err = pipeline::render(&scene_of(200), &PipeConfig::default()).err().expect("two tables are refused");
    assert!(err.contains("volumes.b") && err.contains("another table"), "{err}");
    let f = run("one table", &scene_of(100));
    // Plane a hides plane b (both opaque, a nearer): a's section of the box, post-classified.
    holds("one table", &f, 1296, 2.0, 0.00617);
}
