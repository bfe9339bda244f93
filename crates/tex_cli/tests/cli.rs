//! End-to-end tests of the `tmu` binary: the main job, determinism, and bad input. Every
//! bad input must give one line on stderr naming the file and the problem, a non-zero
//! exit, and no panic.

use std::path::PathBuf;
use std::process::{Command, Output};

mod common;
use common::{fails_with, repo, scratch, tmu};

#[test]
fn main_job_writes_images_and_reports_deterministically() {
    let a = scratch("run_a");
    let b = scratch("run_b");
    for d in [&a, &b] {
        let o = tmu(&["run", "scenes/default.json", "--out", d.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in ["reference.png", "fixed.png", "heatmap.png", "error.svg", "report.txt", "report.json"] {
        let x = std::fs::read(a.join(f)).unwrap();
        assert!(!x.is_empty());
        assert!(x == std::fs::read(b.join(f)).unwrap(), "{f} differs between runs");
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(a.join("report.json")).unwrap()).unwrap();
    assert!(report["fragments"].as_u64().unwrap() > 200_000);
    assert!(report["pipeline"]["contour_fragments"].as_u64().unwrap() > 1000);
    // The figures themselves are held to their measured values in tests/headlines.rs.
}

#[test]
fn contour_tool_makes_a_distance_field() {
    let d = scratch("contour");
    let out = d.join("tmu.png");
    let o = tmu(&[
        "contour",
        "--text",
        "A",
        "--scale",
        "8",
        "--downsample",
        "4",
        "--spread",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = tex_texture::Texture::from_png(&out).unwrap();
    let ts: Vec<u8> = t.texels.iter().map(|p| p[3]).collect();
    // Both sides of the contour are present, and the field has intermediate values.
    assert!(ts.iter().any(|&x| x >= 160) && ts.contains(&0));
    assert!(ts.iter().any(|&x| (100..155).contains(&x)));
    fails_with(&tmu(&["contour", "--text", "A", "--spread", "0", "-o", out.to_str().unwrap()]), &["spread"]);
    fails_with(&tmu(&["contour", "--text", "A", "--spread", "NaN", "-o", out.to_str().unwrap()]), &["spread"]);
    fails_with(&tmu(&["contour", "--mask", "no/such/mask.png", "-o", out.to_str().unwrap()]), &["no/such/mask.png"]);
}

fn bad_scene(name: &str, body: &str) -> (PathBuf, Output) {
    let d = scratch(&format!("scene_{name}"));
    let p = d.join(format!("{name}.json"));
    std::fs::write(&p, body).unwrap();
    let o = tmu(&["run", p.to_str().unwrap(), "--out", d.join("out").to_str().unwrap()]);
    (p, o)
}

fn default_scene() -> String {
    std::fs::read_to_string(repo().join("scenes/default.json")).unwrap()
}

#[test]
fn malformed_and_truncated_scenes_are_rejected() {
    let full = default_scene();
    let (p, o) = bad_scene("truncated", &full[..full.len() / 2]);
    fails_with(&o, &[p.to_str().unwrap()]);
    let (p, o) = bad_scene("garbage", "this is not json");
    fails_with(&o, &[p.to_str().unwrap()]);
    let (p, o) = bad_scene("empty", "");
    fails_with(&o, &[p.to_str().unwrap()]);
    fails_with(&tmu(&["run", "no/such/scene.json"]), &["no/such/scene.json"]);
}

#[test]
fn infinite_zero_and_missing_inputs_in_a_scene_are_rejected() {
    let full = default_scene();
    let inf = full.replacen("\"fov_y_deg\": 60", "\"fov_y_deg\": 1e999", 1);
    assert_ne!(inf, full, "default.json changed its camera line");
    let (p, o) = bad_scene("inf", &inf);
    fails_with(&o, &[p.to_str().unwrap(), "fov_y_deg"]);
    let zero = full.replacen("\"width\": 640", "\"width\": 0", 1);
    assert_ne!(zero, full);
    let (p, o) = bad_scene("zero", &zero);
    fails_with(&o, &[p.to_str().unwrap(), "width"]);
    let missing = r#"{"version": 0, "camera": {"width": 8, "height": 8, "fov_y_deg": 60},
      "textures": {"t": {"png": "missing_texture.png"}},
      "planes": [{"polygon": [[-1,-1,2],[1,-1,2],[1,1,2]], "u_axis": [1,0,0], "v_axis": [0,1,0],
                  "anchor": [0,0,2], "texels_per_unit": 4.0, "texture": "t"}]}"#;
    let (_, o) = bad_scene("missing_png", missing);
    fails_with(&o, &["missing_texture.png"]);
}

/// Copies every file of the committed trilinear and contour sets (hex, .coe, .mif and
/// manifest) to a scratch directory.
fn copy_vectors(name: &str) -> PathBuf {
    let d = scratch(name);
    for u in ["trilinear", "contour"] {
        std::fs::create_dir_all(d.join(u)).unwrap();
        for e in std::fs::read_dir(repo().join("vectors").join(u)).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, d.join(u).join(p.file_name().unwrap())).unwrap();
        }
    }
    d
}

#[test]
fn committed_vectors_check_and_bad_vector_files_are_rejected() {
    let o = tmu(&["vectors", "--check"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Truncated.
    let d = copy_vectors("vec_truncated");
    let f = d.join("trilinear/stimulus.hex");
    let body = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, &body[..body.len() / 3]).unwrap();
    fails_with(&tmu(&["vectors", "--check", "--unit", "trilinear", "--out", d.to_str().unwrap()]), &["stimulus.hex"]);
    // One digit changed.
    let d = copy_vectors("vec_corrupt");
    let f = d.join("contour/expected.hex");
    let mut b = std::fs::read(&f).unwrap();
    b[5] = if b[5] == b'0' { b'1' } else { b'0' };
    std::fs::write(&f, b).unwrap();
    fails_with(
        &tmu(&["vectors", "--check", "--unit", "contour", "--out", d.to_str().unwrap()]),
        &["expected.hex", "SHA-256"],
    );
    // A block-RAM file that no longer holds its hex file's words.
    let d = copy_vectors("vec_coe");
    let f = d.join("trilinear/expected.coe");
    let text = std::fs::read_to_string(&f).unwrap();
    let (head, tail) = text.split_at(text.len() - 3);
    let edited = format!(
        "{head}{}",
        if tail.starts_with('0') { tail.replacen('0', "1", 1) } else { format!("0{}", &tail[1..]) }
    );
    assert_ne!(edited, text);
    std::fs::write(&f, edited).unwrap();
    fails_with(
        &tmu(&["vectors", "--check", "--unit", "trilinear", "--out", d.to_str().unwrap()]),
        &["expected.coe", "expected.hex", "words"],
    );
    // Manifest edited to claim another seed: files are intact but do not regenerate.
    let d = copy_vectors("vec_seed");
    let m = d.join("contour/manifest.json");
    let text = std::fs::read_to_string(&m).unwrap().replacen("\"seed\": 2002", "\"seed\": 2003", 1);
    std::fs::write(&m, text).unwrap();
    fails_with(
        &tmu(&["vectors", "--check", "--unit", "contour", "--out", d.to_str().unwrap()]),
        &["contour", "different bytes"],
    );
    fails_with(&tmu(&["vectors", "--unit", "nosuch"]), &["nosuch"]);
}

#[test]
fn missing_verilator_is_a_clear_error() {
    // A PATH with no verilator on it (the shell tools the binary needs are not used
    // before the Verilator check).
    let empty = scratch("empty_path");
    let o = Command::new(env!("CARGO_BIN_EXE_tmu"))
        .args(["cosim", "--unit", "trilinear", "--cycles", "10"])
        .current_dir(repo())
        .env("PATH", &empty)
        .output()
        .unwrap();
    fails_with(&o, &["verilator not found", "apt-get install"]);
    // tmu bench's Verilator builds (the harness and the -O3 C++ main) need it too.
    let o = Command::new(env!("CARGO_BIN_EXE_tmu"))
        .args(["bench", "--units", "contour", "--cycles", "10", "--repeats", "1"])
        .current_dir(repo())
        .env("PATH", &empty)
        .output()
        .unwrap();
    fails_with(&o, &["verilator not found", "apt-get install"]);
}

#[test]
fn bench_replays_the_same_inputs_in_a_verilator_o3_main() {
    // Correctness, not speed: tmu bench fails unless the stand-alone Verilator -O3 build's
    // checksum of every cycle's outputs equals the model's (no figure is checked).
    let o = tmu(&["bench", "--units", "contour", "--cycles", "300", "--repeats", "2"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}{out}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("model/best"), "{out}");
    assert!(out.contains("contour: replay checksum ") && out.contains("= Verilator -O3 C++ main (1t)"), "{out}");
    fails_with(&tmu(&["bench", "--units", "contour,nosuch", "--cycles", "10"]), &["--units", "nosuch"]);
    fails_with(
        &tmu(&["bench", "--units", "functional", "--like-llvmpipe", "scenes/bench/nosuch.json"]),
        &["scenes/bench/nosuch.json", "cannot read"],
    );
    // A 1x1 camera on the default scene sees only the floor's horizon: no fragments, so no
    // rate (it printed 0.00x against llvmpipe before).
    let tiny =
        default_scene().replacen("\"width\": 640", "\"width\": 1", 1).replacen("\"height\": 480", "\"height\": 1", 1);
    let p = scratch("bench_empty").join("tiny.json");
    std::fs::write(&p, tiny).unwrap();
    fails_with(&tmu(&["bench", "--units", "functional", p.to_str().unwrap()]), &["tiny.json", "no fragments"]);
}

#[test]
fn tradeoffs_speed_times_every_fidelity_level_on_the_same_bits() {
    // Correctness, not speed: the command fails unless the fast path's colours equal the
    // cycle model's output for output and Verilator's checksum equals the model's.
    let o = tmu(&["tradeoffs", "scenes/hard/texel_centres.json", "--no-cells", "--speed", "--repeats", "1"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}{out}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("fidelity levels on scenes/hard/texel_centres.json: 12288 fragments"), "{out}");
    for level in [
        "f64 reference tex_ref::sample_fragment",
        "functional tex_func::fast, 1 thread",
        "cycle model tex_pipe::PipeUnit",
        "RTL Verilator -O3 --threads 1",
        "RTL Verilator -O3 --threads 2",
    ] {
        assert!(out.contains(level), "no row {level:?}:\n{out}");
    }
    fails_with(&tmu(&["tradeoffs", "--no-cells", "--svg", "x.svg"]), &["--svg", "--no-cells"]);
    fails_with(&tmu(&["tradeoffs", "scenes/objects.json", "--no-cells", "--speed"]), &["objects.json", "--speed"]);
}

#[test]
fn trace_writes_a_vcd_with_rtl_names() {
    let d = scratch("trace");
    let p = d.join("t.vcd");
    let o = tmu(&["trace", "--unit", "contour", "--cycles", "40", "-o", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = std::fs::read_to_string(&p).unwrap();
    for name in ["$scope module TOP", "$scope module tex_contour", " in_valid_i ", " s1_p_q ", " s2_rgbt_q ", "#395"] {
        assert!(v.contains(name), "VCD lacks {name}");
    }
}

#[test]
fn committed_rtl_roms_match_the_model_tables() {
    let o = tmu(&["rtl-tables", "--check"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = scratch("roms");
    std::fs::copy(repo().join("rtl/tex_addr_gen_log2_rom.v"), d.join("tex_addr_gen_log2_rom.v")).unwrap();
    let f = d.join("tex_addr_gen_recip_rom.v");
    let body = std::fs::read_to_string(repo().join("rtl/tex_addr_gen_recip_rom.v")).unwrap().replacen(
        "10'd0: val_o = 24'd",
        "10'd0: val_o = 24'd1",
        1,
    );
    std::fs::write(&f, body).unwrap();
    fails_with(
        &tmu(&["rtl-tables", "--check", "--out", d.to_str().unwrap()]),
        &["tex_addr_gen_recip_rom.v", "differs"],
    );
}

#[test]
fn zero_and_huge_cycle_counts_are_rejected() {
    let d = scratch("cycles");
    let v = d.join("t.vcd");
    fails_with(&tmu(&["vectors", "--cycles", "0", "--out", d.to_str().unwrap()]), &["--cycles"]);
    fails_with(&tmu(&["trace", "--unit", "contour", "--cycles", "0", "-o", v.to_str().unwrap()]), &["--cycles"]);
    fails_with(&tmu(&["vectors", "--cycles", "100000000000", "--out", d.to_str().unwrap()]), &["--cycles", "memory"]);
    fails_with(&tmu(&["cosim", "--unit", "contour", "--cycles", "0"]), &["--cycles"]);
    fails_with(&tmu(&["bench", "--cycles", "0"]), &["--cycles"]);
    fails_with(&tmu(&["error", "--samples", "0"]), &["--samples"]);
}

#[test]
fn main_job_reports_the_cycle_model_and_writes_a_vcd_window() {
    let d = scratch("run_vcd");
    let v = d.join("w.vcd");
    let o = tmu(&[
        "run",
        "scenes/hard/grazing_89_9.json",
        "--out",
        d.to_str().unwrap(),
        "--vcd",
        v.to_str().unwrap(),
        "--vcd-from",
        "300",
        "--vcd-cycles",
        "50",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    for s in ["fragments/clock", "hit rate", "cold", "B/fragment", "memory bus busy", "stall cycles", "M cycles/s"] {
        assert!(out.contains(s), "report lacks '{s}':\n{out}");
    }
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("report.json")).unwrap()).unwrap();
    let c = &r["cycle_model"];
    assert_eq!(c["stats"]["fragments"], r["fragments"]);
    assert_eq!(c["raster_tile"], 16);
    let vcd = std::fs::read_to_string(&v).unwrap();
    // The registers sit in the RTL's instance scopes (TOP.tex_pipe.u_cache.count_q).
    for name in ["$scope module tex_pipe", " mem_req_valid_o ", "$scope module u_cache", " count_q ", "#3000", "#3495"]
    {
        assert!(vcd.contains(name), "VCD lacks {name}");
    }
    assert!(!vcd.contains("#2995\n"), "the window starts at cycle 300");
}

#[test]
fn bad_pipeline_configs_are_rejected() {
    let d = scratch("pipe_cfg");
    let write = |name: &str, body: &str| {
        let p = d.join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let three_ways =
        write("w3.json", r#"{"cache":{"size_bytes":12288,"ways":3,"policy":"lru","split_by_level":true}}"#);
    fails_with(&tmu(&["run", "scenes/hard/grazing_89_9.json", "--config", &three_ways]), &["w3.json", "ways"]);
    let zero_latency = write("l0.json", r#"{"mem":{"latency":0}}"#);
    fails_with(&tmu(&["run", "scenes/hard/grazing_89_9.json", "--config", &zero_latency]), &["l0.json", "latency"]);
    let typo = write("typo.json", r#"{"fifo_dpeth":8}"#);
    fails_with(&tmu(&["run", "scenes/hard/grazing_89_9.json", "--config", &typo]), &["typo.json", "fifo_dpeth"]);
    let truncated = write("trunc.json", r#"{"scene":"scenes/default.json","#);
    fails_with(&tmu(&["cosim", "--unit", "pipe", "--config", &truncated]), &["trunc.json", "JSON"]);
    let no_scene = write("nos.json", r#"{"scene":"scenes/nope.json"}"#);
    fails_with(
        &tmu(&["vectors", "--unit", "pipe", "--config", &no_scene, "--out", d.to_str().unwrap()]),
        &["nope.json"],
    );
    let empty = write("empty.json", r#"{"scene":"scenes/default.json","window":[0,0,0,0]}"#);
    fails_with(&tmu(&["trace", "--unit", "pipe", "--config", &empty, "-o", "x.vcd"]), &["no fragments"]);
    fails_with(&tmu(&["vectors", "--config", &empty, "--out", d.to_str().unwrap()]), &["--config", "--unit"]);
    fails_with(&tmu(&["run", "scenes/hard/grazing_89_9.json", "--tile", "100000"]), &["--tile"]);
}

#[test]
fn sweep_runs_a_grid_and_rejects_bad_lists() {
    let o = tmu(&["sweep", "scenes/hard/grazing_89_9.json", "--sizes", "4,16", "--ways", "2,3", "--policies", "lru"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().filter(|l| l.trim_end().ends_with('x')).count(), 2, "{out}");
    assert!(out.contains("skipped 4 KB 3-way lru"), "{out}");
    fails_with(&tmu(&["sweep", "scenes/hard/grazing_89_9.json", "--ways", "two"]), &["--ways"]);
    fails_with(&tmu(&["sweep", "scenes/hard/grazing_89_9.json", "--policies", "random"]), &["--policies"]);
    fails_with(&tmu(&["sweep", "scenes/hard/grazing_89_9.json", "--ways", "3"]), &["no valid configuration"]);
    fails_with(&tmu(&["cache", "scenes/hard/grazing_89_9.json", "--layout", "zorder"]), &["--layout"]);
    // Line sizes: one table row per (size, ways, policy, line); a tile size out of range is refused.
    let o = tmu(&[
        "sweep",
        "scenes/hard/grazing_89_9.json",
        "--sizes",
        "16",
        "--ways",
        "4",
        "--policies",
        "lru",
        "--tile-bits",
        "2,4",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.lines().any(|l| l.contains(" 64 ")) && out.lines().any(|l| l.contains(" 1024 ")), "{out}");
    fails_with(&tmu(&["sweep", "scenes/hard/grazing_89_9.json", "--tile-bits", "5"]), &["--tile-bits"]);
    fails_with(&tmu(&["sweep", "scenes/hard/grazing_89_9.json", "--bandwidth", "3"]), &["--bandwidth"]);
    fails_with(&tmu(&["cache", "scenes/hard/grazing_89_9.json", "--tile-bits", "1"]), &["tile_bits"]);
    let o = tmu(&["cache", "scenes/hard/grazing_89_9.json", "--tile-bits", "2"]);
    assert!(
        o.status.success() && String::from_utf8_lossy(&o.stdout).contains("64-byte lines"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    fails_with(&tmu(&["run", "scenes/hard/grazing_89_9.json", "--layout", "rows"]), &["--layout"]);
    fails_with(&tmu(&["sweep", "scenes/hard/grazing_89_9.json", "--layout", ""]), &["--layout"]);
    // Every layout runs through the cycle model, and the colours equal the functional
    // pipeline's (the main job checks it).
    for layout in ["morton", "linear"] {
        let dir = std::env::temp_dir().join(format!("tmu-layout-{layout}-{}", std::process::id()));
        let o = tmu(&["run", "scenes/hard/grazing_89_9.json", "--out", dir.to_str().unwrap(), "--layout", layout]);
        assert!(o.status.success(), "{layout}: {}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            out.contains(&format!("layout       {layout}")) && out.contains("colours equal the functional pipeline"),
            "{out}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

/// A plane that no pixel sees gives no fragments, never an error that stops the frame: a
/// 1x1 camera on the default scene has its only pixel on the floor's horizon (W = 0 on the
/// whole screen). Small odd screens put the horizon on a row of pixel centres.
#[test]
fn a_plane_on_the_horizon_of_every_pixel_renders_with_no_fragments() {
    let full = default_scene();
    for (w, h) in [(1, 1), (3, 3), (1, 5)] {
        let tiny = full.replacen("\"width\": 640", &format!("\"width\": {w}"), 1).replacen(
            "\"height\": 480",
            &format!("\"height\": {h}"),
            1,
        );
        assert_ne!(tiny, full, "default.json changed its camera line");
        let (p, o) = bad_scene(&format!("horizon_{w}x{h}"), &tiny);
        assert!(o.status.success(), "{}: {}", p.display(), String::from_utf8_lossy(&o.stderr));
        let out = p.parent().unwrap().join("out");
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        let n = report["fragments"].as_u64().unwrap();
        assert!(n <= (w * h) as u64, "{w}x{h}: {n} fragments");
        assert_eq!(report["cycle_model"]["stats"]["fragments"].as_u64(), Some(n), "{w}x{h}: every fragment delivered");
    }
}

/// A volume scene with bad input: a missing volume file (named, with the fetch script), a
/// plane that misses its volume's box, a NaN in a volume's placement, and a huge phantom.
#[test]
fn bad_volume_scenes_are_rejected() {
    let scene = |source: &str, anchor_z: &str, vpu: &str| {
        format!(
            r#"{{"version": 0, "camera": {{"width": 8, "height": 8, "fov_y_deg": 60}}, "textures": {{}},
              "volumes": {{"v": {{"source": {source}, "origin": [-1, 1, 2], "axes": [[1,0,0],[0,-1,0],[0,0,1]],
                                 "voxels_per_unit": [8, 8, {vpu}]}}}},
              "planes": [{{"polygon": [], "u_axis": [1,0,0], "v_axis": [0,-1,0], "anchor": [0,0,{anchor_z}],
                          "texels_per_unit": 1.0, "texture": "v", "wrap_r": "clamp"}}]}}"#
        )
    };
    let phantom = r#"{"shepp_logan": {"dims": [16, 16, 16]}}"#;
    let (_, o) = bad_scene("volume_ok", &scene(phantom, "3", "8"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (p, o) = bad_scene("volume_missing", &scene(r#"{"nifti": "../data/volumes/none.nii.gz"}"#, "3", "8"));
    fails_with(&o, &[p.to_str().unwrap(), "volumes.v.source.nifti", "none.nii.gz", "tools/fetch_volumes.sh"]);
    let (p, o) = bad_scene("volume_missed", &scene(phantom, "9", "8"));
    fails_with(&o, &[p.to_str().unwrap(), "planes[0].polygon", "does not cut"]);
    let (p, o) = bad_scene("volume_nan", &scene(phantom, "3", "1e999"));
    fails_with(&o, &[p.to_str().unwrap()]);
    let (p, o) = bad_scene("volume_huge", &scene(r#"{"shepp_logan": {"dims": [512, 512, 1024]}}"#, "3", "8"));
    fails_with(&o, &[p.to_str().unwrap(), "dims[2]"]);
}

/// The objects scene (format v1) through the main job: every class of object drawn, the
/// cycle models' results checked inside the run, and byte-identical outputs run to run.
#[test]
fn objects_scene_runs_the_full_report_deterministically() {
    let a = scratch("objects_a");
    let b = scratch("objects_b");
    for d in [&a, &b] {
        let o = tmu(&["run", "scenes/objects.json", "--out", d.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in ["reference.png", "fixed.png", "heatmap.png", "error.svg", "report.txt", "report.json"] {
        let x = std::fs::read(a.join(f)).unwrap();
        assert!(!x.is_empty());
        assert!(x == std::fs::read(b.join(f)).unwrap(), "{f} differs between runs");
    }
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(a.join("report.json")).unwrap()).unwrap();
    let shapes: Vec<&str> = r["objects"].as_array().unwrap().iter().map(|o| o["shape"].as_str().unwrap()).collect();
    for s in ["ellipsoid", "cylinder", "free_form", "height_grid"] {
        assert!(shapes.contains(&s), "{s} not in {shapes:?}");
    }
    assert!(r["objects"].as_array().unwrap().iter().all(|o| o["pixels"].as_u64().unwrap() > 1000));
    assert!(r["translucent_pixels"].as_u64().unwrap() > 1000);
    assert!(r["cycle_model"]["stats"]["fragments"].as_u64().unwrap() == r["textured_fragments"].as_u64().unwrap());
    assert!(r["mapping_unit"]["equal"].as_bool().unwrap());
}

/// Bad v1 scenes: each a one-line error naming the file and the JSON path.
#[test]
fn bad_object_scenes_are_rejected() {
    let scene = |version: u32, texture_objects: &str, objects: &str| {
        format!(
            r#"{{"version": {version}, "camera": {{"width": 8, "height": 8, "fov_y_deg": 60}},
              "textures": {{"c": {{"solid": {{"log2_width": 2, "log2_height": 2, "color": [1, 2, 3, 255]}}}}}},
              "texture_objects": {{{texture_objects}}}, "objects": [{objects}]}}"#
        )
    };
    let t = r#""t": {"array": "c", "mapping": "spherical"}"#;
    let ball =
        r#"{"shape": {"ellipsoid": {"radii": [1, 1, 1]}}, "transform": {"translate": [0, 0, 4]}, "texture": "t"}"#;
    let (_, o) = bad_scene("objects_ok", &scene(1, t, ball));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cases: [(&str, String, &[&str]); 9] = [
        ("v0", scene(0, t, ball), &["objects", "version"]),
        ("v2", scene(2, t, ball), &["version", "unknown version 2"]),
        ("shape", scene(1, t, &ball.replace("ellipsoid", "torus")), &["objects[0].shape", "torus"]),
        ("radius", scene(1, t, &ball.replace("[1, 1, 1]", "[1, -1, 1]")), &["objects[0].shape.ellipsoid.radii[1]"]),
        ("inf", scene(1, t, &ball.replace("[0, 0, 4]", "[0, 0, 1e999]")), &["objects[0].transform.translate"]),
        (
            "clip",
            scene(1, t, &ball.replace(r#"{"ellipsoid": {"radii": [1, 1, 1]}}"#, r#"{"cylinder": {"radii": [1, 1]}}"#)),
            &["objects[0].clip", "clip box"],
        ),
        (
            "texture",
            scene(1, t, &ball.replace(r#""texture": "t""#, r#""texture": "nope""#)),
            &["objects[0].texture", "nope"],
        ),
        ("array", scene(1, &t.replace(r#""c""#, r#""d""#), ball), &["texture_objects.t.array", "\"d\""]),
        (
            "grid",
            scene(
                1,
                t,
                r#"{"shape": {"height_grid": {"heights": {"values": {"nx": 2, "ny": 2, "values": [0, 1, 2]}}}}}"#,
            ),
            &["objects[0].shape.height_grid.heights.values.values", "3 heights"],
        ),
    ];
    // A JPEG texture that is missing or is not a JPEG.
    let jpeg = |path: &str| {
        scene(1, t, ball).replace(
            r#"{"solid": {"log2_width": 2, "log2_height": 2, "color": [1, 2, 3, 255]}}"#,
            &format!(r#"{{"jpeg": "{path}"}}"#),
        )
    };
    let (p, o) = bad_scene("objects_jpeg_missing", &jpeg("no_such.jpg"));
    fails_with(&o, &[p.to_str().unwrap(), "textures.c.jpeg", "no_such.jpg"]);
    let (p, o) = bad_scene("objects_jpeg_garbage", &jpeg("objects_jpeg_garbage.json"));
    fails_with(&o, &[p.to_str().unwrap(), "textures.c.jpeg", "not a valid JPEG"]);
    for (name, body, needles) in &cases {
        let (p, o) = bad_scene(&format!("objects_{name}"), body);
        let mut n = vec![p.to_str().unwrap()];
        n.extend_from_slice(needles);
        fails_with(&o, &n);
    }
}

#[test]
fn cache_plots_are_deterministic_and_name_their_curves() {
    let (a, b) = (scratch("cache_plots_a"), scratch("cache_plots_b"));
    for d in [&a, &b] {
        let o = tmu(&["cache", "scenes/default.json", "--plots", d.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let x = std::fs::read_to_string(a.join("cache.svg")).unwrap();
    assert!(x == std::fs::read_to_string(b.join("cache.svg")).unwrap(), "cache.svg differs between runs");
    for name in ["1-way", "16-way", "fully associative", "LRU miss rate, 256 B lines", "Fill bytes per fragment"] {
        assert!(x.contains(name), "cache.svg lacks '{name}'");
    }
}

/// Issue 14's horizon plane: at 1x1 the floor lies on the horizon of the only pixel. A
/// plane that no pixel sees gives no fragments, never an error; and --size itself is checked.
#[test]
fn a_one_pixel_frame_renders_and_bad_sizes_are_refused() {
    let d = scratch("one_pixel");
    let o = tmu(&["run", "scenes/default.json", "--size", "1x1", "--out", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("report.json")).unwrap()).unwrap();
    assert_eq!((r["width"].as_u64(), r["height"].as_u64()), (Some(1), Some(1)));
    let o = tmu(&["render", "scenes/default.json", "--size", "1x1", "-o", d.join("r.png").to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for bad in ["0x10", "16385x2", "10", "axb", "1x-5"] {
        fails_with(&tmu(&["run", "scenes/default.json", "--size", bad, "--out", d.to_str().unwrap()]), &["--size"]);
    }
    fails_with(&tmu(&["run", "scenes/default.json", "--size", "8x8", "--vcd", "x.vcd"]), &["--size", "--vcd"]);
    // An objects frame is held whole: past 8 Mpixel it is refused before anything is
    // allocated, not left to exhaust the machine.
    let o = tmu(&["run", "scenes/objects.json", "--size", "4097x2048", "--out", d.to_str().unwrap()]);
    fails_with(&o, &["scenes/objects.json", "4097x2048", "not streamed", "8388608"]);
}

/// `tmu cache --size` as `tmu run --size`: the frame resized (the camera's field of view
/// kept), bad sizes refused on one line.
#[test]
fn cache_takes_a_size_and_refuses_bad_ones() {
    let o = tmu(&["cache", "scenes/default.json", "--size", "64x48"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let first = out.lines().next().unwrap_or_default();
    assert!(first.starts_with("scene scenes/default.json: ") && !first.contains(": 287384 fragments"), "{out}");
    for bad in ["0x10", "16385x2", "10", "axb", "1x-5"] {
        fails_with(&tmu(&["cache", "scenes/default.json", "--size", bad]), &["--size"]);
    }
}
