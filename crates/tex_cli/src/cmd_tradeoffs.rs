//! `tmu tradeoffs`: speed (hardware cost) against error, measured in one run.
//!
//! Three tables: the address generator's divider and log2 precision against texture
//! coordinate, LOD and colour error on a scene and against Yosys cell count; the exact
//! (D^2) LOD against the paper's Z^2 across the field of view; eq. 7 against eq. 5.
//!
//! The first table is [`measure`] over [`variants`], printed by [`text_table`] or
//! [`markdown_table`]; `crates/tex_cli/tests/figures.rs` renders docs/ARCHITECTURE.md's
//! table (block `tradeoffs`, section 11) with the same functions.

use anyhow::{anyhow, Result};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use tex_addr_gen::AddrConfig;
use tex_func::pipeline::{coord_report, render, PipeConfig};
use tex_ref::{ContourForm, RefOptions};
use tex_scene::Scene;

/// Yosys `synth` cells of `tex_addr_gen` at `cfg`'s widths (divider, log2 table, weight,
/// LOD fraction and tag; the rest at the RTL's defaults), its ROMs generated for them, and
/// `PLANE_BITS = 1`.
pub fn addr_cells(cfg: &AddrConfig, scratch: &Path) -> Result<u64> {
    std::fs::create_dir_all(scratch)?;
    let root = tex_cosim::repo_root();
    let recip = scratch.join("tex_addr_gen_recip_rom.v");
    let log2 = scratch.join("tex_addr_gen_log2_rom.v");
    std::fs::write(&recip, tex_addr_gen::tables::recip_rom_verilog(cfg))?;
    std::fs::write(&log2, tex_addr_gen::tables::log2_rom_verilog(cfg))?;
    let files: Vec<PathBuf> = vec![root.join("rtl/tex_addr_gen.v"), recip, log2];
    // One plane in the table (PLANE_BITS = 0 is not a legal width, 1 is two planes): the
    // table is the same for every row and would only slow Yosys down.
    let params = vec![
        ("PLANE_BITS".to_string(), 1),
        ("MANT_BITS".to_string(), cfg.mant_bits as u64),
        ("RECIP_TABLE_BITS".to_string(), cfg.recip_table_bits as u64),
        ("NR_ITERS".to_string(), cfg.nr_iters as u64),
        ("LOG_TABLE_BITS".to_string(), cfg.log_table_bits as u64),
        ("WEIGHT_BITS".to_string(), cfg.weight_bits as u64),
        ("LOD_FRAC_BITS".to_string(), cfg.lod_frac_bits as u64),
        ("TAG_BITS".to_string(), cfg.tag_bits as u64),
    ];
    Ok(tex_cosim::synth_cells("tex_addr_gen", &files, &params)?)
}

/// The table's rows: the default widths first, then the divider's variants (mantissa M,
/// seed table RT, Newton steps NR), then the log2 table's (LT).
pub fn variants() -> Vec<AddrConfig> {
    let base = AddrConfig::default();
    let mut rows = vec![];
    for (mant, rt, nr) in [
        (24, 10, 1),
        (24, 6, 1),
        (24, 8, 1),
        (24, 12, 1),
        (16, 8, 1),
        (20, 10, 1),
        (28, 12, 1),
        (24, 10, 0),
        (24, 14, 0),
    ] {
        rows.push(AddrConfig { mant_bits: mant, recip_table_bits: rt, nr_iters: nr, ..base });
    }
    for lt in [4, 6, 8, 12] {
        rows.push(AddrConfig { log_table_bits: lt, ..base });
    }
    rows
}

/// One row: the errors of the functional pipeline at these widths against the f64
/// reference (colour: [`tex_func::ErrorReport::rgb_max_lsb`] and `rgb_mean_lsb`, the worst
/// of R, G, B per fragment), and the cells when synthesised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    pub addr: AddrConfig,
    pub coord_max: f64,
    pub coord_mean: f64,
    pub lod_max: f64,
    pub lod_mean: f64,
    pub rgb_max: f64,
    pub rgb_mean: f64,
    pub cells: Option<u64>,
}

/// The scene's fragment count and one [`Row`] per variant, in order; Yosys runs for the
/// variants `k` with `synth(k)`. Variants are measured on up to `threads` threads (a
/// Yosys run takes about a minute; the table is the same on any number of threads).
pub fn measure(
    scene_path: &Path,
    variants: &[AddrConfig],
    synth: &(dyn Fn(usize) -> bool + Sync),
    threads: usize,
) -> Result<(usize, Vec<Row>)> {
    let scene = Scene::load(scene_path)?;
    let reference = tex_ref::render(&scene, &RefOptions { contour: ContourForm::Eq5, lod_mode: None });
    let scratch = std::env::temp_dir().join(format!("tmu_tradeoffs_{}", std::process::id()));
    let next = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<Result<Row>>>> = Mutex::new((0..variants.len()).map(|_| None).collect());
    let one = |k: usize| -> Result<Row> {
        let c = variants[k];
        let cfg = PipeConfig { addr: c, ..Default::default() };
        let pipe = render(&scene, &cfg).map_err(|e| anyhow!("{}: {e}", scene_path.display()))?;
        let cr = coord_report(&cfg, &reference, &pipe);
        let er = tex_func::error_report_of(&reference, &pipe.rgbt, &pipe.pixels);
        let cells = if synth(k) {
            Some(addr_cells(&c, &scratch.join(k.to_string())).map_err(|e| anyhow!("cell count: {e}"))?)
        } else {
            None
        };
        Ok(Row {
            addr: c,
            coord_max: cr.coord_max_texels,
            coord_mean: cr.coord_mean_texels,
            lod_max: cr.lod_max_levels,
            lod_mean: cr.lod_mean_levels,
            rgb_max: er.rgb_max_lsb,
            rgb_mean: er.rgb_mean_lsb,
            cells,
        })
    };
    // Synthesised variants first, so the long Yosys runs spread over the threads.
    let mut order: Vec<usize> = (0..variants.len()).filter(|&k| synth(k)).collect();
    order.extend((0..variants.len()).filter(|&k| !synth(k)));
    std::thread::scope(|sc| {
        for _ in 0..threads.clamp(1, variants.len().max(1)) {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&k) = order.get(i) else { break };
                let r = one(k);
                rows.lock().expect("rows")[k] = Some(r);
            });
        }
    });
    let _ = std::fs::remove_dir_all(&scratch);
    let rows = rows.into_inner().expect("rows").into_iter().map(|r| r.expect("every variant measured"));
    Ok((reference.fragments.len(), rows.collect::<Result<Vec<_>>>()?))
}

/// The table as `tmu tradeoffs` prints it; the first row is marked as the default.
pub fn text_table(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:>4} {:>3} {:>3} {:>3} | {:>12} {:>12} | {:>10} {:>10} | {:>8} {:>8} | {:>8}",
        "M", "RT", "NR", "LT", "coord_max", "coord_mean", "lod_max", "lod_mean", "rgb_max", "rgb_mean", "cells"
    );
    for (k, r) in rows.iter().enumerate() {
        let c = &r.addr;
        let cells = r.cells.map_or("-".to_string(), |n| n.to_string());
        let mark = if k == 0 { "  <- default" } else { "" };
        let _ = writeln!(
            s,
            "{:>4} {:>3} {:>3} {:>3} | {:>12.6} {:>12.6} | {:>10.5} {:>10.5} | {:>8.3} {:>8.4} | {:>8}{mark}",
            c.mant_bits,
            c.recip_table_bits,
            c.nr_iters,
            c.log_table_bits,
            r.coord_max,
            r.coord_mean,
            r.lod_max,
            r.lod_mean,
            r.rgb_max,
            r.rgb_mean,
            cells
        );
    }
    s
}

/// The table in Markdown (docs/ARCHITECTURE.md section 11); the first row is marked as
/// the default, `-`: not synthesised.
pub fn markdown_table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| M | RT | NR | LT | coord max / mean (texel) | LOD max / mean (levels) | RGB max / mean (LSB) | cells |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for (k, r) in rows.iter().enumerate() {
        let c = &r.addr;
        let cells = r.cells.map_or("-".to_string(), |n| n.to_string());
        let mark = if k == 0 { " (default)" } else { "" };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.6} / {:.6} | {:.5} / {:.5} | {:.3} / {:.3} | {cells}{mark} |",
            c.mant_bits,
            c.recip_table_bits,
            c.nr_iters,
            c.log_table_bits,
            r.coord_max,
            r.coord_mean,
            r.lod_max,
            r.lod_mean,
            r.rgb_max,
            r.rgb_mean
        );
    }
    s
}

/// The SVG of error against cells (`tmu tradeoffs --svg`): RGB max and coordinate max
/// against the address generator's Yosys cells, a curve for the divider's variants and
/// one for the log2 table's, each through the default row. Rows without cells are left out.
pub fn error_svg(rows: &[Row]) -> Result<String> {
    let d = rows.first().ok_or_else(|| anyhow!("no rows to plot"))?.addr;
    let div: Vec<&Row> = rows.iter().filter(|r| r.addr.log_table_bits == d.log_table_bits).collect();
    let log: Vec<&Row> = rows
        .iter()
        .filter(|r| {
            (r.addr.mant_bits, r.addr.recip_table_bits, r.addr.nr_iters)
                == (d.mant_bits, d.recip_table_bits, d.nr_iters)
        })
        .collect();
    let pts = |v: &[&Row], y: fn(&Row) -> f64| -> Vec<(f64, f64)> {
        v.iter().filter_map(|r| r.cells.map(|c| (c as f64, y(r)))).collect()
    };
    let chart = |title: &str, y_label: &str, y: fn(&Row) -> f64| tex_plot::LineChart {
        series: vec![
            tex_plot::Series::new("divider (M, RT, NR)", pts(&div, y)),
            tex_plot::Series::new("log2 table (LT)", pts(&log, y)),
        ],
        ..tex_plot::LineChart::new(title, "tex_addr_gen cells (Yosys synth, PLANE_BITS = 1)", y_label)
    };
    let rgb = chart("Colour error against cells", "RGB max (LSB)", |r| r.rgb_max);
    let coord = chart("Coordinate error against cells", "coordinate max (texel)", |r| r.coord_max);
    tex_plot::panels(&[rgb, coord], 2).map_err(|e| anyhow!("{e}"))
}

/// `tmu tradeoffs`: prints the tables, and with `svg` writes [`error_svg`]. Returns the
/// default row of a scene of planes (`tmu tradeoffs --speed` prints the fidelity levels'
/// speeds beside its error), `None` for a scene of objects.
pub fn tradeoffs(scene_path: &Path, cells: bool, markdown: bool, svg: Option<&Path>) -> Result<Option<Row>> {
    if svg.is_some() && !cells {
        anyhow::bail!("--svg plots error against cells: it cannot go with --no-cells");
    }
    if Scene::load(scene_path)?.objects.is_some() {
        if svg.is_some() {
            anyhow::bail!("{}: --svg takes a scene of planes", scene_path.display());
        }
        // Five timed runs a row; the machine is shared, so the median.
        let rows = measure_objects(scene_path, cells, 5)?;
        if !markdown {
            println!(
                "scene {}: the objects' subdivision depth, mapping-unit iterations and LOD rule against error and time \
                 (time: tex_func::objects::render_objects, both routes, median of 5; PSNR of the pipeline's image \
                 against the f64 image at voxel 1/4 with the exact LOD)",
                scene_path.display()
            );
        }
        print!("{}", objects_markdown(&rows));
        return Ok(None);
    }
    let vars = variants();
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let (fragments, rows) = measure(scene_path, &vars, &|_| cells, threads)?;
    if let Some(p) = svg {
        std::fs::write(p, error_svg(&rows)?).map_err(|e| anyhow!("{}: {e}", p.display()))?;
    }
    if markdown {
        print!("{}", markdown_table(&rows));
        return Ok(rows.into_iter().next());
    }
    if cells {
        println!("cells: Yosys synth of tex_addr_gen at PLANE_BITS = 1 (a 2-plane table) with these widths");
    }
    println!(
        "scene {}: {fragments} fragments; targets: coordinate <= 2^-8 = 0.0039 texel, LOD <= 2^-6 = 0.0156 level",
        scene_path.display(),
    );
    print!("{}", text_table(&rows));

    println!("\nexact (D^2) against the paper's Z^2 LOD: log2(|d|^2/f^2), largest at the screen corner (4:3 screen)");
    println!("{:>8} {:>16} {:>16}", "fov_y", "corner_levels", "edge_mid_levels");
    for fov in [30.0f64, 45.0, 60.0, 90.0, 120.0, 150.0] {
        let (w, h) = (640.0f64, 480.0f64);
        let f = (h / 2.0) / (fov.to_radians() / 2.0).tan();
        let corner = (1.0 + ((w / 2.0).powi(2) + (h / 2.0).powi(2)) / (f * f)).log2();
        let edge = (1.0 + (w / 2.0).powi(2) / (f * f)).log2();
        println!("{fov:>8.0} {corner:>16.4} {edge:>16.4}");
    }

    println!("\neq. 7 (shift form, slope 2^k (1 + g')) against eq. 5 (slope 2^-lod), T one LSB from the contour");
    println!("{:>8} {:>14} {:>16}", "lod", "slope_error_%", "T_error_codes");
    for lod in [-0.25f64, -0.443, -0.5, -0.75, -1.443, -2.443, -4.443, -6.443] {
        let s5 = (-lod).exp2();
        let k = (-lod).floor();
        let s7 = k.exp2() * (1.0 + (-lod - k));
        let t = 128.5;
        let d5 = tex_ref::contour_eq5(t, lod) - 127.5;
        let d7 = tex_ref::contour_eq7(t, lod) - 127.5;
        println!("{lod:>8.3} {:>14.3} {:>16.4}", (s7 / s5 - 1.0) * 100.0, (d7 - d5).abs());
    }
    Ok(rows.into_iter().next())
}

/// One row of the objects' table (`tmu tradeoffs scenes/objects.json`, docs 17.8): a
/// subdivision depth, mapping-unit precision and LOD rule, against error and work.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectRow {
    /// What the row varies: `"voxel"`, `"refine"`, `"iterations"` or `"lod rule"` (`"default"`).
    pub varies: &'static str,
    pub voxel: f64,
    pub refine: u32,
    pub iters: u32,
    pub rule: tex_scene::objects::LodRule,
    /// The descent's cells (both passes).
    pub cells: u64,
    /// The row's pipeline image against the f64 image of the finest row (voxel 1/4,
    /// exact LOD): everything the row gives up (geometry, mapping, filter, LOD rule).
    pub psnr_vs_finest: f64,
    pub pixels_over_1_lsb: usize,
    /// The texture path alone: the pipeline's samples against the f64 reference of the
    /// same hits, and the coordinate fragments against the f64 map.
    pub rgb_max: f64,
    pub rgb_mean: f64,
    pub coord_max: f64,
    /// Yosys cells of `tex_mapping` at these iterations (`None`: not synthesised).
    pub mapping_cells: Option<u64>,
    /// Median wall time of [`tex_func::objects::render_objects`] (both routes), seconds;
    /// `None` when not timed (the docs' block, which must not vary run to run).
    pub seconds: Option<f64>,
}

/// The rows: the default (voxel 1, 4 refining steps, 20 iterations, the exact LOD), then
/// voxels of 1/4 to 2 pixel widths (beyond 2 the leaves do not change: the descent halves a
/// cell in depth while it is deeper than twice its width, 17.3), then other refining steps
/// (0: the leaf's middle), then 8 to 24 iterations, then the voxel LOD rule.
pub fn object_variants() -> Vec<(&'static str, f64, u32, u32, tex_scene::objects::LodRule)> {
    use tex_scene::objects::LodRule;
    let mut v = vec![("default", 1.0, 4, 20, LodRule::Exact)];
    for voxel in [0.25, 0.5, 2.0] {
        v.push(("voxel", voxel, 4, 20, LodRule::Exact));
    }
    for (voxel, refine) in [(1.0, 0), (1.0, 2), (1.0, 8), (0.25, 0), (2.0, 0)] {
        v.push(("refine", voxel, refine, 20, LodRule::Exact));
    }
    for iters in [8, 12, 16, 24] {
        v.push(("iterations", 1.0, 4, iters, LodRule::Exact));
    }
    v.push(("lod rule", 1.0, 4, 20, LodRule::Voxel));
    v
}

/// Yosys `synth` cells of `tex_mapping` with `iters` iterations (its ROM generated for them).
pub fn mapping_cells(iters: u32, scratch: &Path) -> Result<u64> {
    std::fs::create_dir_all(scratch)?;
    let cfg = tex_mapping::MapConfig { iters, ..Default::default() };
    let rom = scratch.join("tex_mapping_rom.v");
    std::fs::write(&rom, tex_mapping::rom_verilog(&cfg))?;
    let files = vec![tex_cosim::repo_root().join("rtl/tex_mapping.v"), rom];
    Ok(tex_cosim::synth_cells("tex_mapping", &files, &[("ITERS".to_string(), iters as u64)])?)
}

fn psnr(a: &[[f64; 4]], b: &[[f64; 4]]) -> (f64, usize) {
    let (mut se, mut over) = (0.0, 0);
    for (x, y) in a.iter().zip(b) {
        let q = |v: f64| f64::from(tex_scene::quantize_code(v));
        let mut worst = 0.0f64;
        for c in 0..3 {
            let d = q(x[c]) - q(y[c]);
            se += d * d;
            worst = worst.max(d.abs());
        }
        if worst > 1.0 {
            over += 1;
        }
    }
    let mse = se / (3 * a.len().max(1)) as f64;
    (if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() }, over)
}

/// Measures [`object_variants`] on an objects scene; `cells`: synthesise the mapping unit
/// per distinct iteration count; `runs`: timed runs per row (0: not timed).
pub fn measure_objects(scene_path: &Path, cells: bool, runs: usize) -> Result<Vec<ObjectRow>> {
    use tex_func::objects::{render_objects, ObjectOptions};
    use tex_scene::objects::LodRule;
    let scene = Scene::load(scene_path)?;
    let os = scene
        .objects
        .as_ref()
        .ok_or_else(|| anyhow!("{}: no objects (the objects' table needs a v1 scene)", scene_path.display()))?;
    let cfg = PipeConfig::default();
    let e = |x: String| anyhow!("{}: {x}", scene_path.display());
    let finest = render_objects(
        &scene,
        &cfg,
        &ObjectOptions { voxel: Some(0.25), refine: Some(16), lod_rule: Some(LodRule::Exact), ..Default::default() },
    )
    .map_err(e)?;
    let scratch = std::env::temp_dir().join(format!("tmu_tradeoffs_map_{}", std::process::id()));
    let mut rows = Vec::new();
    for (varies, voxel, refine, iters, rule) in object_variants() {
        let opt = ObjectOptions {
            map: tex_mapping::MapConfig { iters, ..Default::default() },
            voxel: Some(voxel),
            lod_rule: Some(rule),
            refine: Some(refine),
        };
        let r = render_objects(&scene, &cfg, &opt).map_err(e)?;
        let mut times = Vec::new();
        for _ in 0..runs {
            let t = std::time::Instant::now();
            render_objects(&scene, &cfg, &opt).map_err(e)?;
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let er = tex_func::error_report_of(&r.reference_image(os), &r.fixed_rgbt(), &r.fixed_pixels);
        let (p, over) = psnr(&finest.reference_pixels, &r.fixed_pixels);
        let synth = cells && (varies == "default" || varies == "iterations");
        rows.push(ObjectRow {
            varies,
            voxel,
            refine,
            iters,
            rule,
            cells: r.stats.cells,
            psnr_vs_finest: p,
            pixels_over_1_lsb: over,
            rgb_max: er.rgb_max_lsb,
            rgb_mean: er.rgb_mean_lsb,
            coord_max: r.samples.iter().map(|s| s.coord_err).fold(0.0, f64::max),
            mapping_cells: if synth {
                Some(mapping_cells(iters, &scratch.join(iters.to_string())).map_err(|e| anyhow!("cell count: {e}"))?)
            } else {
                None
            },
            seconds: times.get(times.len() / 2).copied(),
        });
    }
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(rows)
}

/// The objects' table in Markdown; times and cells print `-` when not measured.
pub fn objects_markdown(rows: &[ObjectRow]) -> String {
    let mut s = String::from(
        "| varies | voxel (px) | refine | iterations | LOD rule | cells visited | PSNR vs finest (dB) | pixels > 1 LSB | texture RGB max / mean (LSB) | coordinates max (texel) | mapping unit cells | time (s, median) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.2} | {} | {:.3} / {:.4} | {:.2e} | {} | {} |",
            r.varies,
            r.voxel,
            r.refine,
            r.iters,
            format!("{:?}", r.rule).to_lowercase(),
            r.cells,
            r.psnr_vs_finest,
            r.pixels_over_1_lsb,
            r.rgb_max,
            r.rgb_mean,
            r.coord_max,
            r.mapping_cells.map_or("-".to_string(), |n| n.to_string()),
            r.seconds.map_or("-".to_string(), |t| format!("{t:.3}")),
        );
    }
    s
}
