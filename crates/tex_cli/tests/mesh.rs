//! `tmu run` on mesh scenes: the full report with the mesh counts and the widened plane
//! table, on the real duck (fetched first by tools/fetch_meshes.sh), and bad mesh scenes
//! as one-line errors.

mod common;
use common::{repo, scratch, tmu};

#[test]
fn duck_scene_runs_the_full_report() {
    tex_mesh::fetched(&repo(), "duck.obj").unwrap_or_else(|e| panic!("{e}"));
    let d = scratch("mesh_duck");
    let o = tmu(&["run", "scenes/meshes/duck.json", "--out", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("report.json")).unwrap()).unwrap();
    let m = &r["meshes"][0];
    assert_eq!(m["triangles"], 4212);
    assert_eq!(m["degenerate"], 0);
    assert_eq!(m["planes"].as_u64().unwrap() + m["back_facing"].as_u64().unwrap(), 4212);
    assert_eq!(r["planes"].as_u64().unwrap(), m["planes"].as_u64().unwrap() + 1, "the floor and the triangles");
    assert_eq!(r["plane_table"]["used_bits"], 11);
    assert!(r["fragments"].as_u64().unwrap() > 30_000);
    // Measured: max 0.847 LSB (worst channel); the pipeline's usual sub-LSB agreement.
    assert!(r["pipeline"]["rgb_max_lsb"].as_f64().unwrap() < 1.0, "{}", r["pipeline"]);
    let text = std::fs::read_to_string(d.join("report.txt")).unwrap();
    assert!(text.contains("mesh         duck (../../data/meshes/duck.obj): 4212 triangles"), "{text}");
    assert!(text.contains("plane table  widened to 2^11 entries"), "{text}");
}

#[test]
fn bad_mesh_scenes_are_one_line_errors() {
    let d = scratch("mesh_bad");
    let scene = d.join("s.json");
    std::fs::write(
        &scene,
        r#"{"version": 1, "camera": {"width": 8, "height": 8, "fov_y_deg": 60}, "textures": {},
            "meshes": [{"obj": "none.obj"}]}"#,
    )
    .unwrap();
    let o = tmu(&["run", scene.to_str().unwrap(), "--out", d.join("out").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && !err.contains("panicked"), "{err}");
    assert_eq!(err.lines().filter(|l| !l.trim().is_empty()).count(), 1, "{err}");
    assert!(err.contains("s.json: meshes[0].obj") && err.contains("none.obj"), "{err}");
}
