//! The binned rasteriser against its oracle, `fragments_rows_unbinned`: every bundled scene
//! (and the fetched mesh scenes) and random planes chosen to hit the boxes' hard cases
//! (vertices behind the eye, planes nearly through it, huge and tiny polygons, blending).

use crate::*;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// Fragments as bits: "byte-identical" compares the depth's bits, not its value.
fn bits(f: &[Fragment]) -> Vec<(u32, u32, u16, u8, u64)> {
    f.iter().map(|f| (f.x, f.y, f.plane, f.layer, f.depth.to_bits())).collect()
}

/// The binned fragments of the whole frame, cut into bands of `band` rows, against the
/// unbinned frame in one call; returns the fragment count.
#[track_caller]
fn check_equal(s: &LoadedScene, band: u32, what: &str) -> usize {
    let want = bits(&fragments_rows_unbinned(s, 0..s.height()));
    let mut got = Vec::new();
    let mut y = 0;
    while y < s.height() {
        got.extend(fragments_rows(s, y..y + band));
        y += band;
    }
    let got = bits(&got);
    if got != want {
        let at = got.iter().zip(&want).position(|(a, b)| a != b).unwrap_or(got.len().min(want.len()));
        panic!(
            "{what}: binned {} fragments, unbinned {}; first difference at {at}: {:?} vs {:?}",
            got.len(),
            want.len(),
            got.get(at),
            want.get(at)
        );
    }
    want.len()
}

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn binned_equals_unbinned_on_bundled_scenes() {
    let root = root();
    let mut n = 0;
    for dir in ["scenes", "scenes/hard"] {
        let mut paths: Vec<_> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        paths.sort();
        for path in paths {
            let text = std::fs::read_to_string(&path).unwrap();
            tex_volume::data::fetch_for_scene(&root, &text).unwrap_or_else(|e| panic!("{e}"));
            let s = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            // Bands of 7 rows cross every box edge somewhere; the whole frame in one call too.
            check_equal(&s, 7, &path.display().to_string());
            check_equal(&s, s.height().max(1), &path.display().to_string());
            n += 1;
        }
    }
    assert!(n >= 20, "{n} scenes");
}

/// The mesh scenes need `bash tools/fetch_meshes.sh` (fetched here when missing; a failed
/// fetch fails the test with its reason, never a silent skip).
#[test]
fn binned_equals_unbinned_on_mesh_scenes() {
    let root = root();
    for mesh in ["duck.obj", "torus/torus_textured.obj"] {
        tex_mesh::fetched(&root, mesh).unwrap_or_else(|e| panic!("{e}\n(run `bash tools/fetch_meshes.sh`)"));
    }
    for scene in ["scenes/meshes/duck.json", "scenes/meshes/ducks.json"] {
        let s = Scene::load(root.join(scene)).unwrap_or_else(|e| panic!("{e}"));
        let n = check_equal(&s, 64, scene);
        assert!(n > 10000, "{scene}: {n} fragments");
    }
}

struct Lcg(u64);

impl Lcg {
    fn f(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.f()
    }
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    a.map(|x| x / n)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// A random convex polygon on a random plane: centre anywhere from behind the eye to far
/// ahead, size from a fraction of a pixel's footprint to huge.
fn random_plane(r: &mut Lcg, blend: bool) -> Value {
    let n = unit([r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)]);
    let t = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let u = unit(cross(n, t));
    let v = cross(n, u);
    let kind = r.f();
    let c = if kind < 0.15 {
        // Near the eye: crossing behind it, or nearly through it.
        [r.range(-0.5, 0.5), r.range(-0.5, 0.5), r.range(-0.5, 0.5)]
    } else {
        [r.range(-10.0, 10.0), r.range(-8.0, 8.0), r.range(-5.0, 40.0)]
    };
    let size = 10f64.powf(r.range(-2.5, 2.5));
    let k = 3 + (r.f() * 4.0) as usize;
    let (ea, eb) = (size * r.range(0.2, 1.0), size * r.range(0.2, 1.0));
    let mut angles: Vec<f64> = (0..k).map(|_| r.range(0.0, std::f64::consts::TAU)).collect();
    angles.sort_by(f64::total_cmp);
    let poly: Vec<[f64; 3]> = angles
        .iter()
        .map(|&a| {
            let (x, y) = (ea * a.cos(), eb * a.sin());
            [0, 1, 2].map(|i| c[i] + x * u[i] + y * v[i])
        })
        .collect();
    json!({"polygon": poly, "u_axis": u, "v_axis": v, "anchor": c,
           "texels_per_unit": r.range(0.5, 64.0), "texture": "t", "blend": blend,
           "wrap": [if r.f() < 0.5 { "clamp" } else { "repeat" }, "mirror"]})
}

#[test]
fn binned_equals_unbinned_on_random_planes() {
    let mut r = Lcg(0x5eed_b1e5);
    let mut total = 0;
    for case in 0..60 {
        let planes: Vec<Value> = (0..1 + (r.f() * 40.0) as usize)
            .map(|_| {
                let blend = r.f() < 0.3;
                random_plane(&mut r, blend)
            })
            .collect();
        let v = json!({
            "version": 0,
            "camera": {"width": 24 + (r.f() * 60.0) as u32, "height": 16 + (r.f() * 50.0) as u32,
                       "fov_y_deg": r.range(10.0, 170.0)},
            "textures": {"t": {"solid": {"log2_width": 0, "log2_height": 0, "color": [9, 9, 9, 128]}}},
            "planes": planes
        });
        let scene = match Scene::from_json_str(&v.to_string(), Path::new("random.json")) {
            Ok(s) => s,
            Err(e) => panic!("case {case}: {e}"),
        };
        let s = LoadedScene::from_scene(scene, Path::new("random.json"), BTreeMap::new()).unwrap();
        total += check_equal(&s, 1 + case % 9, &format!("random case {case}"));
    }
    assert!(total > 10000, "{total} fragments: the cases hit too little");
}

/// Bounded planes get a box, and a box is no bigger than needed by more than its padding.
#[test]
fn boxes_are_tight_for_a_small_wall_and_full_for_a_plane_behind() {
    let v = json!({
        "version": 0,
        "camera": {"width": 100, "height": 100, "fov_y_deg": 90},
        "textures": {"t": {"solid": {"log2_width": 0, "log2_height": 0, "color": [9, 9, 9, 255]}}},
        "planes": [
            {"polygon": [[-1, -1, 10], [1, -1, 10], [1, 1, 10], [-1, 1, 10]],
             "u_axis": [1, 0, 0], "v_axis": [0, -1, 0], "anchor": [0, 0, 10],
             "texels_per_unit": 4.0, "texture": "t"},
            {"polygon": [[-50, -1, -5], [50, -1, -5], [50, -1, 400], [-50, -1, 400]],
             "u_axis": [1, 0, 0], "v_axis": [0, 0, 1], "anchor": [0, -1, 0],
             "texels_per_unit": 4.0, "texture": "t"}
        ]
    });
    let s = LoadedScene::from_scene(
        Scene::from_json_str(&v.to_string(), Path::new("b.json")).unwrap(),
        Path::new("b.json"),
        BTreeMap::new(),
    )
    .unwrap();
    let b = |k: usize| plane_box(&s.setups[k], &s.scene.planes[k].polygon, 100, 100);
    // f = 50 px: the wall spans +-5 px about the centre 49.5.
    assert_eq!(b(0), Some(PixelBox { x0: 43, x1: 56, y0: 43, y1: 56 }));
    assert_eq!(b(1), Some(PixelBox { x0: 0, x1: 99, y0: 0, y1: 99 }));
}
