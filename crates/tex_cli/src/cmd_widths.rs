//! `tmu widths`: the colour error of the functional pipeline on a set of scenes at every
//! combination of weight, LOD-fraction and guard widths, and (with `--cells`) what each
//! combination costs in Yosys cells: the study behind the choice of default widths
//! (issue 14 item 4, docs/ARCHITECTURE.md section 9, "Widths against the 1 LSB target").
//!
//! The widths go in as `tmu run --config` would set them (`tex_pipe::PipeConfig`: the
//! address generator's `weight_bits` and `lod_frac_bits`, which the ALU and the contour unit
//! share, and `guard_bits`), so each cell of the table is the "RGB max" `tmu run` reports at
//! those widths. The ALU's tag carries the contour unit's LOD (`2 + lod_bits + tag_bits <=
//! 32`), so a wider LOD fraction shortens the fragment tag to fit; the table says how wide.
//! The frame is walked in bands: the f64 reference of a band once, then every combination
//! on it.

use anyhow::{anyhow, bail, Result};
use std::path::{Path, PathBuf};
use tex_ref::{ContourForm, RefOptions};

/// One combination of widths and what it gives.
#[derive(Clone, Debug)]
pub struct WidthRow {
    pub weight_bits: u32,
    pub lod_frac_bits: u32,
    pub guard_bits: u32,
    /// The fragment tag's width at these widths (the ALU's tag must fit 32 bits).
    pub tag_bits: u32,
    /// Per scene, in the order given: RGB max and mean (LSB).
    pub rgb: Vec<(f64, f64)>,
    /// Yosys cells of tex_addr_gen (PLANE_BITS = 1), tex_trilinear and tex_contour.
    pub cells: Option<[u64; 3]>,
}

/// The pipeline configuration of one combination, from the default one.
pub fn config(weight_bits: u32, lod_frac_bits: u32, guard_bits: u32) -> Result<tex_pipe::PipeConfig> {
    let mut c = tex_pipe::PipeConfig::default();
    c.addr.weight_bits = weight_bits;
    c.addr.lod_frac_bits = lod_frac_bits;
    c.guard_bits = guard_bits;
    // 2 + lod_bits + tag_bits <= 32 (the ALU's tag, docs section 13): 16 bits where they
    // fit, so the former defaults' column (W 8, L 8, tag 16) is tools/pipe_w8_l8.json.
    c.addr.tag_bits = 16u32.min(30u32.saturating_sub(c.addr.lod_bits()));
    c.addr.validate().map_err(|e| anyhow!("weight_bits {weight_bits}, lod_frac_bits {lod_frac_bits}: {e}"))?;
    c.alu().validate().map_err(|e| anyhow!("weight_bits {weight_bits}, guard_bits {guard_bits}: {e}"))?;
    c.contour().validate().map_err(|e| anyhow!("guard_bits {guard_bits}, lod_frac_bits {lod_frac_bits}: {e}"))?;
    Ok(c)
}

/// Parses a comma-separated list of widths (`what` names the option in errors).
pub fn parse_widths(s: &str, what: &str) -> Result<Vec<u32>> {
    let v: Vec<u32> = s
        .split(',')
        .map(|x| x.trim().parse::<u32>().map_err(|_| anyhow!("{what}: {x:?} is not a width (expected e.g. 8,9,10)")))
        .collect::<Result<_>>()?;
    if v.is_empty() || v.len() > 16 {
        bail!("{what}: give 1 to 16 widths");
    }
    Ok(v)
}

/// Measures every combination of `weights x lod_fracs x guards` on `scenes`.
pub fn measure(
    scenes: &[PathBuf],
    weights: &[u32],
    lod_fracs: &[u32],
    guards: &[u32],
    cells: bool,
) -> Result<Vec<WidthRow>> {
    let mut combos = Vec::new();
    for &w in weights {
        for &l in lod_fracs {
            for &g in guards {
                combos.push((w, l, g, config(w, l, g)?));
            }
        }
    }
    let mut rows: Vec<WidthRow> = combos
        .iter()
        .map(|&(w, l, g, c)| WidthRow {
            weight_bits: w,
            lod_frac_bits: l,
            guard_bits: g,
            tag_bits: c.addr.tag_bits,
            rgb: Vec::new(),
            cells: None,
        })
        .collect();
    for path in scenes {
        let s = tex_scene::Scene::load(path)?;
        if s.objects.is_some() {
            bail!("{}: a scene of objects (its widths study is tmu tradeoffs {0})", path.display());
        }
        let planes = s.scene.planes.len();
        let mut runs = Vec::new();
        for (_, _, _, c) in &combos {
            let mut c = *c;
            if planes > 1usize << c.addr.plane_bits {
                c.addr = c.addr.fitted_to(planes);
            }
            let cfg = c.functional(Default::default());
            let programmed = tex_addr_gen::driver::program_scene(&cfg.addr, &s, cfg.layout)
                .map_err(|e| anyhow!("{}: {e}", path.display()))?;
            runs.push((cfg, programmed, tex_func::ErrorAcc::default()));
        }
        // The reference filters the texels the memory holds (TC1 textures decoded, as `tmu
        // run` measures): the widths change no stored texel, so the first run's serve all.
        let held = runs.first().and_then(|r| r.1.held_scene(&s));
        let rs = held.as_ref().unwrap_or(&s);
        for rows in tex_func::frame::chunks(0..s.height(), s.width()) {
            let reference =
                tex_ref::render_rows(rs, &RefOptions { contour: ContourForm::Eq5, lod_mode: None }, rows.clone());
            for (cfg, programmed, acc) in runs.iter_mut() {
                let band = tex_func::pipeline::render_band(&s, cfg, programmed, rows.clone());
                acc.add(&reference, &band.rgbt, &band.pixels);
            }
        }
        for (row, (_, _, acc)) in rows.iter_mut().zip(&runs) {
            let r = acc.finish();
            row.rgb.push((r.rgb_max_lsb, r.rgb_mean_lsb));
        }
    }
    if cells {
        let scratch = std::env::temp_dir().join(format!("tmu_widths_{}", std::process::id()));
        let r = (|| -> Result<()> {
            for (k, (row, (_, _, _, c))) in rows.iter_mut().zip(&combos).enumerate() {
                row.cells = Some(unit_cells(c, &scratch.join(k.to_string()))?);
            }
            Ok(())
        })();
        let _ = std::fs::remove_dir_all(&scratch);
        r?;
    }
    Ok(rows)
}

/// Yosys cells of the three units the widths touch, at `c`'s widths.
fn unit_cells(c: &tex_pipe::PipeConfig, scratch: &Path) -> Result<[u64; 3]> {
    let root = tex_cosim::repo_root();
    let addr = crate::cmd_tradeoffs::addr_cells(&c.addr, scratch).map_err(|e| anyhow!("tex_addr_gen cells: {e}"))?;
    let alu = c.alu();
    let p = |v: &[(&str, u32)]| v.iter().map(|(k, x)| (k.to_string(), *x as u64)).collect::<Vec<_>>();
    let tri = tex_cosim::synth_cells(
        "tex_trilinear",
        &[root.join("rtl/tex_trilinear.v")],
        &p(&[
            ("TEXEL_BITS", alu.texel_bits),
            ("WEIGHT_BITS", alu.weight_bits),
            ("LOD_FRAC_BITS", alu.lod_frac_bits),
            ("GUARD_BITS", alu.guard_bits),
            ("TAG_BITS", alu.tag_bits),
        ]),
    )
    .map_err(|e| anyhow!("tex_trilinear cells: {e}"))?;
    let con = c.contour();
    let cont = tex_cosim::synth_cells(
        "tex_contour",
        &[root.join("rtl/tex_contour.v")],
        &p(&[
            ("TEXEL_BITS", con.texel_bits),
            ("LOD_FRAC_BITS", con.lod_frac_bits),
            ("LOD_INT_BITS", con.lod_int_bits),
            ("GUARD_BITS", con.guard_bits),
            ("TAG_BITS", con.tag_bits),
        ]),
    )
    .map_err(|e| anyhow!("tex_contour cells: {e}"))?;
    Ok([addr, tri, cont])
}

/// The table in Markdown: a row a combination, its worst scene, the scenes over 1 LSB, the
/// cells; then the colour max of every scene at every combination.
pub fn markdown(scenes: &[PathBuf], rows: &[WidthRow]) -> String {
    let name = |p: &PathBuf| {
        let s = p.to_string_lossy();
        let s = s.rfind("scenes/").map_or(&s[..], |k| &s[k + "scenes/".len()..]);
        s.trim_end_matches(".json").to_string()
    };
    let mut t = String::from(
        "| W | L | G | tag | RGB max, worst scene | scenes over 1 LSB | cells: addr_gen / trilinear / contour |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (worst, k) =
            r.rgb.iter().enumerate().fold((0.0f64, 0), |(m, k), (j, x)| if x.0 > m { (x.0, j) } else { (m, k) });
        let over: Vec<String> = r.rgb.iter().zip(scenes).filter(|(x, _)| x.0 > 1.0).map(|(_, p)| name(p)).collect();
        let cells = r.cells.map_or("-".to_string(), |c| format!("{} / {} / {}", c[0], c[1], c[2]));
        t.push_str(&format!(
            "| {} | {} | {} | {} | {:.3} ({}) | {} | {cells} |\n",
            r.weight_bits,
            r.lod_frac_bits,
            r.guard_bits,
            r.tag_bits,
            worst,
            scenes.get(k).map(name).unwrap_or_default(),
            if over.is_empty() { "none".to_string() } else { format!("{}: {}", over.len(), over.join(", ")) }
        ));
    }
    t.push_str("\n| scene |");
    for r in rows {
        t.push_str(&format!(" W{} L{} G{} |", r.weight_bits, r.lod_frac_bits, r.guard_bits));
    }
    t.push_str("\n|---|");
    t.push_str(&"---|".repeat(rows.len()));
    t.push('\n');
    for (k, p) in scenes.iter().enumerate() {
        t.push_str(&format!("| {} |", name(p)));
        for r in rows {
            t.push_str(&format!(" {:.3} |", r.rgb[k].0));
        }
        t.push('\n');
    }
    t
}

/// Every bundled scene but the scenes of objects (`scenes/*.json`, `scenes/hard/*.json`),
/// sorted per directory.
pub fn default_scenes(root: &Path) -> Result<Vec<PathBuf>> {
    let mut v = Vec::new();
    for d in ["scenes", "scenes/hard"] {
        let rd = std::fs::read_dir(root.join(d)).map_err(|e| anyhow!("{}: {e}", root.join(d).display()))?;
        let mut here: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        here.sort();
        for p in here {
            let text = std::fs::read_to_string(&p).map_err(|e| anyhow!("{}: {e}", p.display()))?;
            let objects = tex_scene::Scene::parse_json(&text, &p).map(|s| !s.objects.is_empty()).unwrap_or(false);
            if !objects {
                v.push(p);
            }
        }
    }
    Ok(v)
}

/// `tmu widths`.
pub fn widths(scenes: &[PathBuf], weights: &str, lod_fracs: &str, guards: &str, cells: bool) -> Result<()> {
    let weights = parse_widths(weights, "--weights")?;
    let lod_fracs = parse_widths(lod_fracs, "--lod-frac")?;
    let guards = parse_widths(guards, "--guard")?;
    let scenes: Vec<PathBuf> =
        if scenes.is_empty() { default_scenes(&tex_cosim::repo_root())? } else { scenes.to_vec() };
    let rows = measure(&scenes, &weights, &lod_fracs, &guards, cells)?;
    println!(
        "colour error (RGB max over fragments, LSB; the figure tmu run reports) at every combination of weight (W), \
         LOD-fraction (L) and guard (G) bits; {} scenes",
        scenes.len()
    );
    print!("{}", markdown(&scenes, &rows));
    Ok(())
}
