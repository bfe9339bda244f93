//! The headline figures the project claims, each pinned twice: a bound just above today's
//! measured value with its margin stated (a regression fails, even after someone re-blesses
//! the docs), and the docs' generated blocks compared with a fresh run (no figure in
//! docs/ARCHITECTURE.md can drift from the code).
//!
//! Colour error is the one metric of docs/ARCHITECTURE.md section 2 ("Colour error"),
//! read from the report (`rgb_max_lsb`, `rgb_mean_lsb`), never recomputed here.

use serde_json::Value;

mod common;
use common::{repo, scratch, tmu};

/// Today's measured value of one figure and the margin its bound allows above it.
struct Bound {
    what: &'static str,
    /// JSON pointer into report.json.
    at: &'static str,
    measured: f64,
    margin: f64,
}

const fn b(what: &'static str, at: &'static str, measured: f64, margin: f64) -> Bound {
    Bound { what, at, measured, margin }
}

/// The figures of one scene that must not get worse, with their margins: colour max by
/// 0.002 LSB, colour mean by 0.0005 LSB, coordinates and LOD by 2%, throughput and fill
/// bytes by 0.2%. Everything is deterministic: the margins absorb only the rounding of the
/// measured value written here, so any real loss shows. A TC1 scene's colour error is
/// against the texels the memory holds (decoded); against the uncompressed source it
/// includes the compression loss, and the same margins are tighter there.
struct SceneBounds {
    scene: &'static str,
    lower_is_better: &'static [Bound],
    higher_is_better: &'static [Bound],
}

const SCENES: &[SceneBounds] = &[
    SceneBounds {
        scene: "scenes/default.json",
        lower_is_better: &[
            b("RGB max (LSB)", "/pipeline/rgb_max_lsb", 0.764999, 0.002),
            b("RGB mean (LSB)", "/pipeline/rgb_mean_lsb", 0.064838, 0.0005),
            b("coordinate max (texel)", "/coordinates/coord_max_texels", 0.001005, 0.00002),
            b("coordinate mean (texel)", "/coordinates/coord_mean_texels", 0.000658, 0.000015),
            b("LOD max (levels)", "/coordinates/lod_max_levels", 0.003214, 0.00007),
            b("LOD mean (levels)", "/coordinates/lod_mean_levels", 0.000896, 0.00002),
            b("bytes filled per fragment", "/cycle_model/bytes_per_fragment", 1.721905, 0.0035),
        ],
        higher_is_better: &[b("fragments per clock", "/cycle_model/fragments_per_clock", 0.988450, 0.002)],
    },
    SceneBounds {
        scene: "scenes/default_tc1.json",
        lower_is_better: &[
            b("RGB max (LSB)", "/pipeline/rgb_max_lsb", 0.864130, 0.002),
            b("RGB mean (LSB)", "/pipeline/rgb_mean_lsb", 0.069001, 0.0005),
            b("RGB max against the source (LSB)", "/pipeline_vs_source/rgb_max_lsb", 15.699342, 0.002),
            b("RGB mean against the source (LSB)", "/pipeline_vs_source/rgb_mean_lsb", 2.537950, 0.0005),
            b("coordinate max (texel)", "/coordinates/coord_max_texels", 0.001005, 0.00002),
            b("LOD max (levels)", "/coordinates/lod_max_levels", 0.003214, 0.00007),
            b("bytes filled per fragment", "/cycle_model/bytes_per_fragment", 0.280712, 0.0006),
        ],
        higher_is_better: &[b("fragments per clock", "/cycle_model/fragments_per_clock", 0.983575, 0.002)],
    },
    SceneBounds {
        scene: "scenes/offset_tc1.json",
        lower_is_better: &[
            b("RGB max (LSB)", "/pipeline/rgb_max_lsb", 0.811200, 0.002),
            b("RGB mean (LSB)", "/pipeline/rgb_mean_lsb", 0.188312, 0.0005),
            b("RGB max against the source (LSB)", "/pipeline_vs_source/rgb_max_lsb", 56.326285, 0.002),
            b("RGB mean against the source (LSB)", "/pipeline_vs_source/rgb_mean_lsb", 2.737001, 0.0005),
            b("TC1 RMS error of the stored texels (LSB)", "/compressed/0/rms_error", 18.150622, 0.002),
            b("bytes filled per fragment", "/cycle_model/bytes_per_fragment", 0.220288, 0.0005),
        ],
        higher_is_better: &[b("fragments per clock", "/cycle_model/fragments_per_clock", 0.988172, 0.002)],
    },
];

fn num(report: &Value, at: &str, scene: &str) -> f64 {
    report.pointer(at).and_then(Value::as_f64).unwrap_or_else(|| panic!("{scene}: report.json has no number at {at}"))
}

fn run_report(scene: &str) -> Value {
    run_report_tiled(scene, "16")
}

/// `tmu run` of a scene in `tile` x `tile` screen tiles ("0": raster order).
fn run_report_tiled(scene: &str, tile: &str) -> Value {
    let d = scratch(&format!("headline_{}_{tile}", scene.replace(['/', '.'], "_")));
    let o = tmu(&["run", scene, "--out", d.to_str().unwrap(), "--tile", tile]);
    assert!(o.status.success(), "{scene}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&std::fs::read(d.join("report.json")).unwrap()).unwrap()
}

/// One row of the docs' block `headline-scenes`: the whole pipeline's figures of a scene
/// (`part` = "pipeline"), or the ALU and contour unit alone ("units_only": fed with the
/// reference's addresses and weights, so no coordinate, LOD or cycle figures).
fn row(scene: &str, r: &Value, part: &str) -> String {
    let n = |at: &str| num(r, &format!("/{part}{at}"), scene);
    let top = |at: &str| num(r, at, scene);
    let psnr = r.pointer(&format!("/{part}/image_psnr_db")).and_then(Value::as_f64);
    let name = scene.trim_start_matches("scenes/").trim_end_matches(".json");
    let (label, coords, cycles) = if part == "pipeline" {
        (
            name.to_string(),
            format!(
                "{:.6} / {:.6} | {:.5} / {:.5}",
                top("/coordinates/coord_max_texels"),
                top("/coordinates/coord_mean_texels"),
                top("/coordinates/lod_max_levels"),
                top("/coordinates/lod_mean_levels")
            ),
            format!("{:.4} | {:.3}", top("/cycle_model/fragments_per_clock"), top("/cycle_model/bytes_per_fragment")),
        )
    } else {
        (format!("{name}, ALU and contour unit alone"), "- | -".to_string(), "- | -".to_string())
    };
    format!(
        "| {label} | {} | {coords} | {:.3} / {:.4} | {:.3}, {:.3}, {:.3} | {:.3} / {:.4} | {} | {cycles} |\n",
        r["fragments"],
        n("/rgb_max_lsb"),
        n("/rgb_mean_lsb"),
        n("/max_lsb/0"),
        n("/max_lsb/1"),
        n("/max_lsb/2"),
        n("/max_lsb/3"),
        n("/mean_lsb/3"),
        psnr.map_or("identical".to_string(), |p| format!("{p:.2}")),
    )
}

/// Checks a scene's report against its bounds, printing each figure; a figure past its
/// bound is pushed to `failures`.
fn check_bounds(s: &SceneBounds, r: &Value, failures: &mut Vec<String>) {
    for bd in s.lower_is_better {
        let v = num(r, bd.at, s.scene);
        let limit = bd.measured + bd.margin;
        println!("{}: {} = {v:.6} (bound {limit:.6} = measured {} + {})", s.scene, bd.what, bd.measured, bd.margin);
        if v > limit {
            failures.push(format!("{}: {} = {v:.6} over its bound {limit:.6}", s.scene, bd.what));
        }
    }
    for bd in s.higher_is_better {
        let v = num(r, bd.at, s.scene);
        let limit = bd.measured - bd.margin;
        println!("{}: {} = {v:.6} (bound {limit:.6} = measured {} - {})", s.scene, bd.what, bd.measured, bd.margin);
        if v < limit {
            failures.push(format!("{}: {} = {v:.6} under its bound {limit:.6}", s.scene, bd.what));
        }
    }
}

#[test]
fn default_and_tc1_scenes_hold_their_figures() {
    let mut table = String::from(
        "| scene | fragments | coord max / mean (texel) | LOD max / mean (levels) | RGB max / mean (LSB) | R, G, B max | T max / mean | PSNR dB | fragments/clock | B/fragment |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut failures = Vec::new();
    let (mut units_only, mut eq7, mut reports) = (String::new(), String::new(), Vec::new());
    for s in SCENES {
        let r = run_report(s.scene);
        check_bounds(s, &r, &mut failures);
        table.push_str(&row(s.scene, &r, "pipeline"));
        reports.push(r.clone());
        if s.scene == "scenes/default.json" {
            units_only = row(s.scene, &r, "units_only");
            let e = &r["eq7_vs_eq5"];
            eq7 = format!(
                "\nEq. 7 against eq. 5 on {}: {} contour fragments, max |eq. 7 - eq. 5| {:.3} codes, mean {:.4}.\n",
                s.scene,
                e["contour_fragments"],
                num(&r, "/eq7_vs_eq5/max_abs_codes", s.scene),
                num(&r, "/eq7_vs_eq5/mean_abs_codes", s.scene)
            );
        }
    }
    table.push_str(&units_only);
    table.push_str(&eq7);
    let readme = readme_headline(&reports[0], &reports[1]);
    let raster = run_report_tiled("scenes/default.json", "0");
    let orders = orders_table(&reports[0], &raster);
    let tc1 = tc1_block(&reports[1], &reports[2]);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", "headline-scenes", &table);
    tex_tests::docs::check_block("README.md", "readme-headlines", &readme);
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", "orders", &orders);
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", "tc1-scenes", &tc1);
}

/// Section 13.6's first table: the default scene in 16x16 screen tiles and in raster
/// order, and the sentence on uncached bytes and stalls.
fn orders_table(tiles: &Value, raster: &Value) -> String {
    let mut t = String::from(
        "| order | cycles | fragments/clock | hit rate (fine, coarse) | cold / capacity / conflict | B/fragment | saving vs 32 B | bus busy |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (name, r) in [("16x16 tiles", tiles), ("raster", raster)] {
        let n = |at: &str| num(r, &format!("/cycle_model{at}"), name);
        t.push_str(&format!(
            "| {name} | {} | {:.4} | {:.3}% ({:.3}%, {:.3}%) | {} / {} / {} | {:.3} | {:.1}x | {:.1}% |\n",
            r["cycle_model"]["stats"]["cycles"],
            n("/fragments_per_clock"),
            100.0 * n("/hit_rate"),
            100.0 * n("/hit_rate_fine"),
            100.0 * n("/hit_rate_coarse"),
            r["cycle_model"]["stats"]["cold"],
            r["cycle_model"]["stats"]["capacity"],
            r["cycle_model"]["stats"]["conflict"],
            n("/bytes_per_fragment"),
            32.0 / n("/bytes_per_fragment"),
            100.0 * n("/memory_bus_utilisation"),
        ));
    }
    let u = num(tiles, "/cycle_model/uncached_bytes_per_fragment", "tiles");
    let st = &tiles["cycle_model"]["stats"];
    t.push_str(&format!(
        "\nUncached, the default scene reads {u:.2} bytes per fragment against 32 for full trilinear: the coarse quad (16 B) is skipped on {:.1}% of the fragments (gamma = 0, which includes magnification). Stall cycles with tiles: a miss behind another miss {}, FIFO full {}, FIFO head waiting for a fill {}, victim {}, memory queue {}.\n",
        100.0 * (32.0 - u) / 16.0,
        st["stall_second_miss"],
        st["stall_fifo_full"],
        st["head_waiting_fill"],
        st["stall_victim"],
        st["stall_mem_queue"],
    ));
    t
}

/// Section 13.8's figures of the two TC1 scenes: the encoder's grid offsets, the stored
/// texels' RMS error with and without them, the pipeline's colour error and the cycle
/// model's throughput and fill.
fn tc1_block(tc1: &Value, offset: &Value) -> String {
    let mut t = String::from(
        "| scene | texture | d_u, d_v | RMS error of stored texels (LSB), with d = 0 | RGB max / mean (LSB) | against the source | R, G, B mean | PSNR dB | fragments/clock | B/fragment (saving) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (scene, r) in [("default_tc1", tc1), ("offset_tc1", offset)] {
        let n = |at: &str| num(r, at, scene);
        for c in r["compressed"].as_array().expect("compressed textures listed") {
            t.push_str(&format!(
                "| {scene} | {} | {}, {} | {:.2}, {:.2} | {:.3} / {:.3} | {:.3} / {:.3} | {:.2}, {:.2}, {:.2} | {:.2} | {:.4} | {:.3} ({:.0}x) |\n",
                c["texture"].as_str().unwrap_or("?"),
                c["d_u"],
                c["d_v"],
                c["rms_error"].as_f64().unwrap_or(f64::NAN),
                c["rms_error_d0"].as_f64().unwrap_or(f64::NAN),
                n("/pipeline/rgb_max_lsb"),
                n("/pipeline/rgb_mean_lsb"),
                n("/pipeline_vs_source/rgb_max_lsb"),
                n("/pipeline_vs_source/rgb_mean_lsb"),
                n("/pipeline/mean_lsb/0"),
                n("/pipeline/mean_lsb/1"),
                n("/pipeline/mean_lsb/2"),
                n("/pipeline/image_psnr_db"),
                n("/cycle_model/fragments_per_clock"),
                n("/cycle_model/bytes_per_fragment"),
                32.0 / n("/cycle_model/bytes_per_fragment"),
            ));
        }
    }
    t
}

/// The README's headline sentence on the default scenes, from their reports.
fn readme_headline(d: &Value, tc1: &Value) -> String {
    let n = |r: &Value, at: &str| num(r, at, "README");
    let saving = |r: &Value| 32.0 / n(r, "/cycle_model/bytes_per_fragment");
    format!(
        "Default scene (`tmu run scenes/default.json`, {} fragments) through the whole fixed-point\n\
         pipeline: texture coordinates within {:.4} texel, LOD within {:.4} levels, RGB max {:.3}\n\
         LSB and mean {:.3} LSB (the worst of R, G, B per fragment, docs section 2); the cycle\n\
         model at {:.3} fragments per clock with a 16 KB 4-way cache and 100-cycle memory, hit\n\
         rate {:.2}%, {:.2} bytes filled per fragment ({:.1}x below uncached trilinear) in 16x16\n\
         screen tiles; {:.2} bytes ({:.0}x) with its colour textures in TC1\n\
         (`scenes/default_tc1.json`, RGB max {:.3} LSB against the decoded texels, {:.1} with\n\
         the compression loss).\n",
        d["fragments"],
        n(d, "/coordinates/coord_max_texels"),
        n(d, "/coordinates/lod_max_levels"),
        n(d, "/pipeline/rgb_max_lsb"),
        n(d, "/pipeline/rgb_mean_lsb"),
        n(d, "/cycle_model/fragments_per_clock"),
        100.0 * n(d, "/cycle_model/hit_rate"),
        n(d, "/cycle_model/bytes_per_fragment"),
        saving(d),
        n(tc1, "/cycle_model/bytes_per_fragment"),
        saving(tc1),
        n(tc1, "/pipeline/rgb_max_lsb"),
        n(tc1, "/pipeline_vs_source/rgb_max_lsb"),
    )
}

/// `tmu targets` at the default configuration on every bundled scene, in 16x16 screen
/// tiles and in raster order, equals its golden file byte for byte (the cycle model is
/// deterministic: any change in cycles, hits or bytes filled on any scene shows), and the
/// docs show the same tables.
#[test]
fn targets_tables_equal_the_golden_files() {
    for (tile, golden, block) in
        [("16", "tests/golden/targets.txt", "targets"), ("0", "tests/golden/targets_raster.txt", "targets-raster")]
    {
        let o = tmu(&["targets", "--tile", tile, "--check", golden]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(repo().join(golden)).unwrap();
        tex_tests::docs::check_block("docs/ARCHITECTURE.md", block, &format!("```\n{text}```\n"));
    }
    // The check is not vacuous: one changed figure fails it, naming the file and the line.
    let golden = std::fs::read_to_string(repo().join("tests/golden/targets.txt")).unwrap();
    let changed = golden.replacen("0.9885", "0.9886", 1);
    assert_ne!(changed, golden, "the golden file holds the default scene's 0.9885 fragments/clock");
    let bad = scratch("targets_golden").join("targets.txt");
    std::fs::write(&bad, changed).unwrap();
    let o = tmu(&["targets", "--check", bad.to_str().unwrap()]);
    assert!(!o.status.success(), "a changed golden file must fail the check");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("differs") && err.contains(bad.to_str().unwrap()) && err.contains("0.9885"), "{err}");
}

/// The volume scenes (docs/ARCHITECTURE.md 15.8): the same bounds as the 2-D scenes' (colour
/// max by 0.002 LSB, mean by 0.0005, coordinates by 2%, throughput and fill bytes by 0.2%),
/// and the docs' block `volume-scenes` equal to a fresh run. `volume_slices` renders the
/// real MRI, fetched if missing.
#[test]
fn volume_scenes_hold_their_figures() {
    tex_volume::data::fetched(&repo(), "example4d.nii.gz").unwrap_or_else(|e| panic!("{e}"));
    const VOLUME_SCENES: &[SceneBounds] = &[
        SceneBounds {
            scene: "scenes/volume_mpr.json",
            lower_is_better: &[
                b("RGB max (LSB)", "/pipeline/rgb_max_lsb", 1.0, 0.002),
                b("RGB mean (LSB)", "/pipeline/rgb_mean_lsb", 0.005289, 0.0005),
                b("coordinate max (voxel)", "/coordinates/coord_max_texels", 0.000990, 0.00002),
                b("coordinate mean (voxel)", "/coordinates/coord_mean_texels", 0.000683, 0.000015),
                b("bytes filled per fragment", "/cycle_model/bytes_per_fragment", 76.569475, 0.15),
            ],
            higher_is_better: &[b("fragments per clock", "/cycle_model/fragments_per_clock", 0.204332, 0.0004)],
        },
        SceneBounds {
            scene: "scenes/volume_slices.json",
            lower_is_better: &[
                b("RGB max (LSB)", "/pipeline/rgb_max_lsb", 0.737150, 0.002),
                b("RGB mean (LSB)", "/pipeline/rgb_mean_lsb", 0.114797, 0.0005),
                b("coordinate max (voxel)", "/coordinates/coord_max_texels", 0.000991, 0.00002),
                b("coordinate mean (voxel)", "/coordinates/coord_mean_texels", 0.000732, 0.000015),
                b("bytes filled per fragment", "/cycle_model/bytes_per_fragment", 17.778854, 0.035),
            ],
            higher_is_better: &[b("fragments per clock", "/cycle_model/fragments_per_clock", 0.621327, 0.0012)],
        },
        SceneBounds {
            scene: "scenes/volume_slices_post.json",
            lower_is_better: &[
                b("RGB max (LSB)", "/pipeline/rgb_max_lsb", 3.0, 0.002),
                b("RGB mean (LSB)", "/pipeline/rgb_mean_lsb", 0.013972, 0.0005),
                b("coordinate max (voxel)", "/coordinates/coord_max_texels", 0.000991, 0.00002),
                b("bytes filled per fragment", "/cycle_model/bytes_per_fragment", 17.778854, 0.035),
                // The unit's own figure on a post-classified plane: the filtered scalar
                // before the table (its colour is off by a table step wherever the two
                // scalars round to neighbouring entries, ARCHITECTURE 2).
                b("filtered scalar max (LSB)", "/classified/scalar_max_lsb", 0.627602, 0.002),
                b("filtered scalar mean (LSB)", "/classified/scalar_mean_lsb", 0.101163, 0.0005),
                b("fragments on a neighbouring table entry", "/classified/index_off", 1075.0, 11.0),
                b("table entries off, at most", "/classified/index_off_max", 1.0, 0.0),
            ],
            higher_is_better: &[b("fragments per clock", "/cycle_model/fragments_per_clock", 0.621327, 0.0012)],
        },
    ];
    let mut table = String::from(
        "| scene | fragments | coord max / mean (voxel) | LOD | RGB max / mean (LSB) | R, G, B max | T max / mean | PSNR dB | fragments/clock | B/fragment |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut failures = Vec::new();
    let mut units = String::new();
    for s in VOLUME_SCENES {
        let r = run_report(s.scene);
        check_bounds(s, &r, &mut failures);
        // A volume has no LOD: the LOD columns of the 2-D table read "-" here.
        let pipe = row(s.scene, &r, "pipeline");
        let pipe = pipe.replacen(" | 0.00000 / 0.00000 |", " | - |", 1);
        table.push_str(&pipe);
        units.push_str(&row(s.scene, &r, "units_only"));
    }
    table.push_str(&units);
    // Post- against pre-classification of the same MRI: the two f64 references' images.
    let png = |scene: &str| {
        // run_report's output directory (not a fresh scratch one: that would empty it).
        let d = repo().join("target/e2e-cli").join(format!("headline_{}_16", scene.replace(['/', '.'], "_")));
        tex_texture::Texture::from_png(d.join("reference.png")).unwrap()
    };
    let (pre, post) = (png("scenes/volume_slices.json"), png("scenes/volume_slices_post.json"));
    let (mut se, mut n, mut max) = (0.0f64, 0usize, 0u8);
    for (a, b) in pre.texels.iter().zip(&post.texels) {
        for c in 0..3 {
            let d = a[c].abs_diff(b[c]);
            max = max.max(d);
            se += f64::from(d) * f64::from(d);
            n += 1;
        }
    }
    let psnr = 10.0 * (255.0f64 * 255.0 / (se / n as f64)).log10();
    table.push_str(&format!(
        "\nPre- against post-classification of the MRI (the f64 references of volume_slices and volume_slices_post, 8-bit RGB): PSNR {psnr:.2} dB, largest difference {max} codes.\n"
    ));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", "volume-scenes", &table);
}
