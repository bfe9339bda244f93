//! `tmu widths` (issue 14 item 4): each cell of its table is the RGB max that `tmu run`
//! reports at those widths, the widths change the figure, and bad options fail in one line.

mod common;

use common::{fails_with, scratch, tmu};

/// The colour maxima of the scene's row of the per-scene table, in column order.
fn row_of(out: &str, scene: &str) -> Vec<String> {
    let line = out
        .lines()
        .find(|l| l.starts_with(&format!("| {scene} |")))
        .unwrap_or_else(|| panic!("no row for {scene} in:\n{out}"));
    line.split('|').map(str::trim).filter(|c| !c.is_empty()).skip(1).map(String::from).collect()
}

/// `tmu run`'s RGB max (report.json) at the widths of `cfg` (`None`: the defaults).
fn run_rgb_max(scene: &str, cfg: Option<tex_pipe::PipeConfig>, dir: &std::path::Path) -> f64 {
    let out = dir.join("run");
    let mut args = vec!["run", scene, "--out", out.to_str().unwrap()];
    let cfg_path = dir.join("config.json");
    if let Some(c) = cfg {
        std::fs::write(&cfg_path, serde_json::to_string(&c).unwrap()).unwrap();
        args.extend(["--config", cfg_path.to_str().unwrap()]);
    }
    let o = tmu(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    report.pointer("/pipeline/rgb_max_lsb").and_then(|v| v.as_f64()).expect("pipeline.rgb_max_lsb in report.json")
}

#[test]
fn every_cell_is_what_tmu_run_reports_at_those_widths() {
    let scene = "scenes/hard/tiny_textures.json";
    let o = tmu(&["widths", scene, "--weights", "8,9", "--lod-frac", "8,10", "--guard", "4"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let row = row_of(&out, "hard/tiny_textures");
    assert_eq!(row.len(), 4, "{out}");
    let d = scratch("widths_run");
    // Columns W8 L8, W8 L10, W9 L8, W9 L10 (G 4): the defaults last.
    assert_eq!(row[3], format!("{:.3}", run_rgb_max(scene, None, &d)), "{out}");
    for (col, (w, l)) in [(0, (8, 8)), (1, (8, 10))] {
        let cfg = tex_cli::cmd_widths::config(w, l, 4).unwrap();
        assert_eq!(row[col], format!("{:.3}", run_rgb_max(scene, Some(cfg), &d)), "W{w} L{l}: {out}");
    }
    // The widths matter: more bits lower this scene's error (1.150 at W 8, L 8).
    let v: Vec<f64> = row.iter().map(|x| x.parse().unwrap()).collect();
    assert!(v[3] < v[0] - 0.2, "{out}");
    // The summary names the scene over 1 LSB at W 8, L 8 only.
    assert!(out.contains("| 8 | 8 | 4 | 16 | 1.150 (hard/tiny_textures) | 1: hard/tiny_textures | - |"), "{out}");
    assert!(out.contains("| 9 | 10 | 4 | 15 |") && out.contains("| none | - |"), "{out}");
}

#[test]
fn bad_widths_fail_in_one_line() {
    let s = "scenes/hard/texel_edges.json";
    fails_with(&tmu(&["widths", s, "--weights", "x"]), &["--weights", "\"x\"", "not a width"]);
    fails_with(&tmu(&["widths", s, "--weights", "0"]), &["weight_bits 0"]);
    fails_with(&tmu(&["widths", s, "--weights", "13"]), &["weight_bits 13"]);
    fails_with(&tmu(&["widths", s, "--guard", "9"]), &["guard_bits 9"]);
    fails_with(&tmu(&["widths", s, "--lod-frac", ""]), &["--lod-frac"]);
    fails_with(&tmu(&["widths", "scenes/objects.json"]), &["scenes/objects.json", "objects"]);
    fails_with(&tmu(&["widths", "no_such.json"]), &["no_such.json"]);
}

#[test]
fn the_presets_are_the_studys_columns() {
    // The defaults are the study's W 9, L 10, G 4 column, and tools/pipe_w8_l8.json
    // (`tmu run --config`, the former defaults) its W 8, L 8, G 4 column, nothing else
    // changed.
    assert_eq!(tex_pipe::PipeConfig::default(), tex_cli::cmd_widths::config(9, 10, 4).unwrap());
    let path = common::repo().join("tools/pipe_w8_l8.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let preset: tex_pipe::PipeConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(preset, tex_cli::cmd_widths::config(8, 8, 4).unwrap());
    assert_eq!((preset.addr.weight_bits, preset.addr.lod_frac_bits, preset.addr.tag_bits), (8, 8, 16));
}
