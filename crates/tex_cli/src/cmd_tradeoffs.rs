//! `tmu tradeoffs`: speed (hardware cost) against error, measured in one run.
//!
//! Three tables: the address generator's divider and log2 precision against texture
//! coordinate, LOD and colour error on a scene and against Yosys cell count; the exact
//! (D^2) LOD against the paper's Z^2 across the field of view; eq. 7 against eq. 5.

use anyhow::{anyhow, Result};
use std::path::{Path, PathBuf};
use tex_addr_gen::AddrConfig;
use tex_func::pipeline::{coord_report, render, PipeConfig};
use tex_ref::{ContourForm, RefOptions};
use tex_scene::Scene;

fn addr_cells(cfg: &AddrConfig, scratch: &Path) -> Result<u64> {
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

pub fn tradeoffs(scene_path: &Path, cells: bool) -> Result<()> {
    let scene = Scene::load(scene_path)?;
    let reference = tex_ref::render(&scene, &RefOptions { contour: ContourForm::Eq5, lod_mode: None });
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
    if cells {
        println!("cells: Yosys synth of tex_addr_gen at PLANE_BITS = 1 (a 2-plane table) with these widths");
    }
    println!(
        "scene {}: {} fragments; targets: coordinate <= 2^-8 = 0.0039 texel, LOD <= 2^-6 = 0.0156 level",
        scene_path.display(),
        reference.fragments.len()
    );
    println!(
        "{:>4} {:>3} {:>3} {:>3} | {:>12} {:>12} | {:>10} {:>10} | {:>8} {:>8} | {:>8}",
        "M", "RT", "NR", "LT", "coord_max", "coord_mean", "lod_max", "lod_mean", "rgb_max", "rgb_mean", "cells"
    );
    let scratch = std::env::temp_dir().join(format!("tmu_tradeoffs_{}", std::process::id()));
    for (k, c) in rows.iter().enumerate() {
        let cfg = PipeConfig { addr: *c, ..Default::default() };
        let pipe = render(&scene, &cfg).map_err(|e| anyhow!("{}: {e}", scene_path.display()))?;
        let cr = coord_report(&cfg, &reference, &pipe);
        let er = tex_func::error_report_of(&reference, &pipe.rgbt, &pipe.pixels);
        let rgb_max = er.max_lsb[..3].iter().cloned().fold(0.0, f64::max);
        let rgb_mean = er.mean_lsb[..3].iter().sum::<f64>() / 3.0;
        let cell = if cells {
            match addr_cells(c, &scratch.join(k.to_string())) {
                Ok(n) => n.to_string(),
                Err(e) => return Err(anyhow!("cell count: {e}")),
            }
        } else {
            "-".into()
        };
        let mark = if k == 0 { "  <- default" } else { "" };
        println!(
            "{:>4} {:>3} {:>3} {:>3} | {:>12.6} {:>12.6} | {:>10.5} {:>10.5} | {:>8.3} {:>8.4} | {:>8}{mark}",
            c.mant_bits,
            c.recip_table_bits,
            c.nr_iters,
            c.log_table_bits,
            cr.coord_max_texels,
            cr.coord_mean_texels,
            cr.lod_max_levels,
            cr.lod_mean_levels,
            rgb_max,
            rgb_mean,
            cell
        );
    }
    let _ = std::fs::remove_dir_all(&scratch);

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
