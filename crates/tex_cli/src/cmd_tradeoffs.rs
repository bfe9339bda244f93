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

/// Yosys `synth` cells of `tex_addr_gen` at `cfg`'s widths, its ROMs generated for them,
/// and `PLANE_BITS = 1`.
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

pub fn tradeoffs(scene_path: &Path, cells: bool, markdown: bool) -> Result<()> {
    let vars = variants();
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let (fragments, rows) = measure(scene_path, &vars, &|_| cells, threads)?;
    if markdown {
        print!("{}", markdown_table(&rows));
        return Ok(());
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
    Ok(())
}
