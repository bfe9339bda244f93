//! `tmu run` on a scene with objects (format v1, docs/ARCHITECTURE.md 17.6): the
//! subdivision renderer's visible voxels, each textured one through the mapping unit and
//! the pipeline, shaded; the f64 reference of the same hits beside it; the mapping unit's
//! and the pipeline's cycle models on the same points and fragments, which must give
//! exactly the functional results; and the full report.
//!
//! The pipeline's cycle model and its report are shared with planar scenes
//! ([`cycle_model_of`]).

use anyhow::{anyhow, bail, Context, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use tex_func::objects::{render_objects, run_mapping_unit, ObjectOptions, ObjectRender};
use tex_scene::LoadedScene;

/// The pipeline's cycle model over a run's fragments.
#[derive(Clone, Debug, Serialize)]
pub struct CycleReport {
    pub config: tex_pipe::PipeConfig,
    /// Screen tile of the rasterisation order (0 or 1: raster order).
    pub raster_tile: u32,
    pub stats: tex_pipe::PipeStats,
    pub fragments_per_clock: f64,
    pub hit_rate: f64,
    pub hit_rate_fine: f64,
    pub hit_rate_coarse: f64,
    pub bytes_per_fragment: f64,
    pub uncached_bytes_per_fragment: f64,
    pub memory_bus_utilisation: f64,
}

/// The pipeline's cycle model on `gen` (the address generator's inputs, in the order
/// `order` gives `scene_frags`); its colours must equal `expected` (the functional
/// pipeline's, same order as `scene_frags`), which is checked here. `addr` gives each
/// fragment's texel reads for the uncached figure.
pub fn cycle_model_of(
    programmed: &tex_addr_gen::driver::ProgrammedScene,
    scene_frags: &[tex_scene::Fragment],
    gen: &[tex_addr_gen::unit::Fragment],
    expected: &[[u32; 4]],
    addr: &[tex_addr_gen::AddrOut],
    cfg: tex_pipe::PipeConfig,
    tile: u32,
) -> Result<CycleReport> {
    let order = tex_func::pipeline::tile_order(scene_frags, tile);
    let frags: Vec<tex_addr_gen::unit::Fragment> = order.iter().map(|&k| gen[k]).collect();
    let bar = indicatif::ProgressBar::new(frags.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("cycle model {bar:40} {pos}/{len} fragments").expect("template"),
    );
    if frags.len() < 1_000_000 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let (rgbt, st) = tex_pipe::run(cfg, programmed, &frags, |n| bar.set_position(n)).map_err(|e| anyhow!(e))?;
    bar.finish_and_clear();
    if let Some(k) = (0..rgbt.len()).find(|&k| rgbt[k] != expected[order[k]]) {
        let f = &scene_frags[order[k]];
        bail!(
            "cycle model and functional pipeline disagree at pixel ({}, {}): {:?} vs {:?}",
            f.x,
            f.y,
            rgbt[k],
            expected[order[k]]
        );
    }
    let reads: u64 = addr.iter().map(|a| tex_cache::fragment_reads(a).count() as u64).sum();
    Ok(CycleReport::of(cfg, tile, st, reads))
}

impl CycleReport {
    /// The report of a run's counters `st`, `reads` the texel reads of its fragments (for
    /// the uncached figure).
    pub fn of(cfg: tex_pipe::PipeConfig, tile: u32, st: tex_pipe::PipeStats, reads: u64) -> CycleReport {
        let refs = st.refs_by_level[0] + st.refs_by_level[1];
        let hits = st.hits_by_level[0] + st.hits_by_level[1];
        let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        CycleReport {
            config: cfg,
            raster_tile: tile,
            fragments_per_clock: ratio(st.fragments, st.cycles),
            hit_rate: ratio(hits, refs),
            hit_rate_fine: ratio(st.hits_by_level[0], st.refs_by_level[0]),
            hit_rate_coarse: ratio(st.hits_by_level[1], st.refs_by_level[1]),
            bytes_per_fragment: ratio(st.bytes_filled, st.fragments),
            uncached_bytes_per_fragment: ratio(reads * tex_cache::TEXEL_BYTES, st.fragments),
            memory_bus_utilisation: ratio(st.mem_busy_cycles, st.cycles),
            stats: st,
        }
    }
}

/// `reference.png`, `fixed.png` and the heat map of their difference in `out_dir`.
pub fn write_images(out_dir: &Path, w: u32, h: u32, reference: &[[f64; 4]], fixed: &[[f64; 4]]) -> Result<()> {
    let mut img = Images::new(w, h)?;
    img.add_rows(reference, fixed)?;
    img.write(out_dir)
}

/// Frames of more pixels than this write their PNGs a band of rows at a time
/// ([`tex_scene::PngRows`]: the same pixels, other bytes); smaller ones in one piece, as
/// they always have been, byte for byte.
pub const STREAM_PIXELS: u64 = 1 << 22;

/// The largest objects frame `tmu run` takes (8 Mpixel, about 4.5 GB): the objects
/// renderer holds the whole frame (docs/ARCHITECTURE.md 18.1), and a bigger one would
/// exhaust the machine rather than fail with a message.
pub const OBJECT_PIXELS: u64 = 1 << 23;

/// The run's images, filled band by band: reference.png, fixed.png and heatmap.png, either
/// held as 8-bit images and written at the end, or (past [`STREAM_PIXELS`]) written as the
/// rows come; and the error map's reduced rasters.
pub struct Images {
    w: u32,
    h: u32,
    sink: Sink,
    heat: tex_plot::HeatMap,
}

enum Sink {
    Whole { reference: Vec<u8>, fixed: Vec<u8> },
    Rows { reference: Box<tex_scene::PngRows>, fixed: Box<tex_scene::PngRows>, heat: Box<tex_scene::PngRows> },
}

/// heatmap.png's pixels of two 8-bit images.
fn heat_pixels(reference: &[u8], fixed: &[u8]) -> Vec<u8> {
    reference
        .chunks(4)
        .zip(fixed.chunks(4))
        .flat_map(|(a, b)| {
            let e = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0);
            tex_func::pipeline::heat_colour(u32::from(e))
        })
        .collect()
}

impl Images {
    /// Images held whole, written by [`Images::write`].
    pub fn new(w: u32, h: u32) -> Result<Images> {
        let n = w as usize * h as usize * 4;
        let sink = Sink::Whole { reference: Vec::with_capacity(n), fixed: Vec::with_capacity(n) };
        Images::with(w, h, sink)
    }

    /// Images written into `out_dir` as the rows come.
    pub fn streamed(out_dir: &Path, w: u32, h: u32) -> Result<Images> {
        let png =
            |name: &str| tex_scene::PngRows::create(out_dir.join(name), w, h).map(Box::new).map_err(|e| anyhow!(e));
        let sink = Sink::Rows { reference: png("reference.png")?, fixed: png("fixed.png")?, heat: png("heatmap.png")? };
        Images::with(w, h, sink)
    }

    /// [`Images::streamed`] past [`STREAM_PIXELS`], else [`Images::new`].
    pub fn for_frame(out_dir: &Path, w: u32, h: u32) -> Result<Images> {
        if w as u64 * h as u64 > STREAM_PIXELS {
            Images::streamed(out_dir, w, h)
        } else {
            Images::new(w, h)
        }
    }

    fn with(w: u32, h: u32, sink: Sink) -> Result<Images> {
        let heat = tex_plot::HeatMap::new(w.max(1), h.max(1), true).map_err(|e| anyhow!("error.svg: {e}"))?;
        Ok(Images { w, h, sink, heat })
    }

    /// The next whole rows of both composed images (f64 codes).
    pub fn add_rows(&mut self, reference: &[[f64; 4]], fixed: &[[f64; 4]]) -> Result<()> {
        let w = self.w as usize;
        let (qr, qf) = (tex_scene::quantize(reference), tex_scene::quantize(fixed));
        match &mut self.sink {
            Sink::Whole { reference, fixed } => {
                reference.extend_from_slice(&qr);
                fixed.extend_from_slice(&qf);
            }
            Sink::Rows { reference, fixed, heat } => {
                reference.write_rows(&qr).map_err(|e| anyhow!(e))?;
                fixed.write_rows(&qf).map_err(|e| anyhow!(e))?;
                heat.write_rows(&heat_pixels(&qr, &qf)).map_err(|e| anyhow!(e))?;
            }
        }
        // The error beside the image: the worst channel's unrounded difference in LSB, so
        // the scale shows how far below one code the errors sit, which heatmap.png's bands
        // do not.
        for (ra, fa) in reference.chunks(w.max(1)).zip(fixed.chunks(w.max(1))) {
            let err: Vec<f64> =
                ra.iter().zip(fa).map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max)).collect();
            let rgb: Vec<u8> = fa.iter().flat_map(|p| (0..3).map(move |c| tex_scene::quantize_code(p[c]))).collect();
            self.heat.add_row(&err, Some(&rgb)).map_err(|e| anyhow!("error.svg: {e}"))?;
        }
        Ok(())
    }

    /// reference.png, fixed.png, heatmap.png (what is left of them) and error.svg.
    pub fn write(self, out_dir: &Path) -> Result<()> {
        match self.sink {
            Sink::Whole { reference, fixed } => {
                let heat = heat_pixels(&reference, &fixed);
                for (name, px) in [("reference.png", &reference), ("fixed.png", &fixed), ("heatmap.png", &heat)] {
                    let p = out_dir.join(name);
                    let bytes =
                        tex_scene::encode_png(self.w, self.h, px).map_err(|e| anyhow!("{}: {e}", p.display()))?;
                    std::fs::write(&p, bytes).map_err(|e| anyhow!("{}: cannot write file: {e}", p.display()))?;
                }
            }
            Sink::Rows { reference, fixed, heat } => {
                for png in [reference, fixed, heat] {
                    png.finish().map_err(|e| anyhow!(e))?;
                }
            }
        }
        let svg = self
            .heat
            .to_svg("fixed-point image and its error against f64 (LSB)")
            .map_err(|e| anyhow!("error.svg: {e}"))?;
        let p = out_dir.join("error.svg");
        std::fs::write(&p, svg).map_err(|e| anyhow!("{}: cannot write: {e}", p.display()))?;
        Ok(())
    }
}

/// The colour error's lines of a report (`image`: what the PSNR line compares).
pub fn colour_lines(s: &mut String, e: &tex_func::ErrorReport, image: &str) {
    s.push_str(&format!(
        "  RGB (worst of R, G, B per fragment)  max {:.3}  mean {:.4}\n",
        e.rgb_max_lsb, e.rgb_mean_lsb
    ));
    for (k, name) in ["R", "G", "B", "T"].iter().enumerate() {
        s.push_str(&format!("  {name}  max {:.3}  mean {:.4}\n", e.max_lsb[k], e.mean_lsb[k]));
    }
    s.push_str(&format!("  worst-channel histogram [0,1) [1,2) ... [8,inf): {:?}\n", e.histogram));
    match e.image_psnr_db {
        Some(p) => s.push_str(&format!("  {image} PSNR {p:.2} dB\n")),
        None => s.push_str(&format!("  {image} PSNR infinite (identical)\n")),
    }
}

/// The cycle model's lines of a report.
pub fn cycle_lines(s: &mut String, c: &CycleReport) {
    let st = &c.stats;
    s.push_str(&format!(
        "cycle model  {}-way {} KB cache of {}-byte lines ({:?}{}), fragment FIFO {}, memory latency {} cycles, {} B/cycle, {}\n",
        c.config.cache.ways,
        c.config.cache.size_bytes / 1024,
        c.config.cache.line_bytes(),
        c.config.cache.policy,
        if c.config.cache.split_by_level { ", halves by level parity" } else { "" },
        c.config.fifo_depth,
        c.config.mem.latency,
        c.config.mem.bytes_per_cycle,
        if c.raster_tile > 1 { format!("{0}x{0} screen tiles", c.raster_tile) } else { "raster order".into() }
    ));
    s.push_str(&format!(
        "  {} cycles, {} fragments: {:.4} fragments/clock; colours equal the functional pipeline\n",
        st.cycles, st.fragments, c.fragments_per_clock
    ));
    s.push_str(&format!(
        "  hit rate {:.3}% (fine {:.3}%, coarse {:.3}%); misses cold {}, capacity {}, conflict {}\n",
        100.0 * c.hit_rate,
        100.0 * c.hit_rate_fine,
        100.0 * c.hit_rate_coarse,
        st.cold,
        st.capacity,
        st.conflict
    ));
    s.push_str(&format!(
        "  filled {} bytes, {:.3} B/fragment (uncached {:.2} with the coarse skip, 32 without: {:.1}x saved); memory bus busy {:.2}% of cycles\n",
        st.bytes_filled,
        c.bytes_per_fragment,
        c.uncached_bytes_per_fragment,
        if c.bytes_per_fragment > 0.0 { 32.0 / c.bytes_per_fragment } else { f64::INFINITY },
        100.0 * c.memory_bus_utilisation
    ));
    s.push_str(&format!(
        "  stall cycles: tag stage waiting for a victim {}, for the memory queue {}, behind another miss {}, FIFO full {}; FIFO head waiting for a fill {}; fetch backpressure {}, extra rounds for bank conflicts {}\n",
        st.stall_victim,
        st.stall_mem_queue,
        st.stall_second_miss,
        st.stall_fifo_full,
        st.head_waiting_fill,
        st.fetch_backpressure,
        st.fetch_bank_conflicts
    ));
}

#[derive(Serialize)]
struct ObjectLine {
    name: String,
    shape: String,
    texture: Option<String>,
    /// Pixels whose front surface it is.
    pixels: usize,
}

#[derive(Serialize)]
struct TextureObjectLine {
    name: String,
    array: String,
    mapping: String,
    size: [u32; 3],
    plane_entry: usize,
    fragments: usize,
}

#[derive(Serialize)]
struct LodLine {
    rule: String,
    /// The rule's LOD minus the other rule's, over the textured fragments (levels).
    minus_other_min: f64,
    minus_other_max: f64,
    minus_other_mean: f64,
    /// LODs not finite (a zero stretch), clamped.
    clamped: usize,
}

#[derive(Serialize)]
struct MappingLine {
    config: tex_mapping::MapConfig,
    points: usize,
    cycles: u64,
    /// The cycle model's results equal `map_fixed`'s (checked; a difference is an error).
    equal: bool,
}

#[derive(Serialize)]
struct CoordLine {
    /// The coordinate fragment's (u, v, r) against the f64 map, level-0 texels (voxels).
    max_texels: f64,
    mean_texels: f64,
    over_2_pow_minus_8: usize,
}

#[derive(Serialize)]
struct SubdivisionLine {
    voxel: f64,
    /// Steps of false position refining each hit along its ray (17.3).
    refine: u32,
    cells: u64,
    tests: u64,
    leaves: u64,
    cells_per_pixel_drawn: f64,
}

#[derive(Serialize)]
struct ObjectsReport {
    scene: String,
    width: u32,
    height: u32,
    objects: Vec<ObjectLine>,
    texture_objects: Vec<TextureObjectLine>,
    hits: usize,
    textured_fragments: usize,
    translucent_pixels: usize,
    subdivision: SubdivisionLine,
    lod: LodLine,
    mapping_unit: MappingLine,
    coordinates: CoordLine,
    /// The texture samples of the pipeline against the f64 reference's (codes), and the
    /// shaded images' PSNR.
    pipeline: tex_func::ErrorReport,
    cycle_model: CycleReport,
    outputs: Vec<String>,
}

/// The shape's kind as the scene names it (its one key).
fn shape_name(s: &tex_scene::objects::ShapeSpec) -> String {
    serde_json::to_value(s).ok().and_then(|v| v.as_object().and_then(|o| o.keys().next().cloned())).unwrap_or_default()
}

/// The main job on an objects scene.
pub fn run_objects(
    s: &LoadedScene,
    scene: &Path,
    out_dir: &Path,
    pipe: tex_pipe::PipeConfig,
    tile: u32,
    layout: tex_addr_gen::Layout,
) -> Result<()> {
    let os = s.objects.as_ref().ok_or_else(|| anyhow!("{}: no objects", scene.display()))?;
    let pixels = s.width() as u64 * s.height() as u64;
    if pixels > OBJECT_PIXELS {
        bail!(
            "{}: {}x{} is {pixels} pixels; an objects frame is not streamed yet (its subdivision holds the frame's hits, about 550 bytes a pixel) and runs up to {OBJECT_PIXELS} pixels",
            scene.display(),
            s.width(),
            s.height()
        );
    }
    let cfg = pipe.functional(layout);
    let opt = ObjectOptions::default();
    let t0 = Instant::now();
    let r = render_objects(s, &cfg, &opt).map_err(|e| anyhow!("{}: {e}", scene.display()))?;
    let render_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let inputs: Vec<tex_mapping::MapIn> = r.samples.iter().map(|x| x.map_in).collect();
    let (outs, map_cycles) = run_mapping_unit(&opt.map, &inputs).map_err(|e| anyhow!(e))?;
    if let Some(k) = (0..outs.len()).find(|&k| outs[k] != r.samples[k].map_out) {
        let x = &r.samples[k];
        bail!(
            "mapping unit cycle model and map_fixed disagree at pixel ({}, {}): {:?} vs {:?}",
            x.x,
            x.y,
            outs[k],
            x.map_out
        );
    }
    let reference = r.reference_image(os);
    let gen: Vec<_> = r.samples.iter().map(|x| x.frag).collect();
    let addr: Vec<_> = r
        .samples
        .iter()
        .map(|x| {
            let st = &r.programmed.planes[x.frag.plane as usize].state;
            tex_addr_gen::addr_gen_in(&cfg.addr, st, x.x, x.y, x.frag.coords())
        })
        .collect();
    let rgbt = r.fixed_rgbt();
    let cycle = cycle_model_of(&r.programmed, &reference.fragments, &gen, &rgbt, &addr, pipe, tile)?;
    let cycle_s = t1.elapsed().as_secs_f64();
    std::fs::create_dir_all(out_dir).with_context(|| format!("{}: cannot create directory", out_dir.display()))?;
    write_images(out_dir, r.width, r.height, &r.reference_pixels, &r.fixed_pixels)?;
    let report = report(s, scene, os, &r, &opt, map_cycles, &reference, cycle);
    let text = report_text(&report);
    print!("{text}");
    println!("written to   {}", out_dir.display());
    println!(
        "time         subdivision, mapping and pipeline (both routes) {render_s:.3} s, cycle models {cycle_s:.3} s"
    );
    write_reports(out_dir, &text, &report)
}

/// `report.txt` and `report.json` in `out_dir` (the JSON pretty, one newline at the end:
/// byte-identical run to run).
pub fn write_reports(out_dir: &Path, text: &str, report: &impl Serialize) -> Result<()> {
    let rt = out_dir.join("report.txt");
    std::fs::write(&rt, text).with_context(|| format!("{}: cannot write", rt.display()))?;
    let rj = out_dir.join("report.json");
    let mut json = serde_json::to_string_pretty(report)?;
    json.push('\n');
    std::fs::write(&rj, json).with_context(|| format!("{}: cannot write", rj.display()))?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn report(
    s: &LoadedScene,
    scene: &Path,
    os: &tex_scene::objects::ObjectScene,
    r: &ObjectRender,
    opt: &ObjectOptions,
    map_cycles: u64,
    reference: &tex_ref::RefImage,
    cycle: CycleReport,
) -> ObjectsReport {
    let front = &r.front_pixels;
    let n = r.samples.len().max(1) as f64;
    let diffs: Vec<f64> = r.samples.iter().map(|x| x.lod - x.lod_other).filter(|d| d.is_finite()).collect();
    let errs: Vec<f64> = r.samples.iter().map(|x| x.coord_err).collect();
    let drawn = front.iter().sum::<usize>().max(1) as f64;
    ObjectsReport {
        scene: scene.display().to_string(),
        width: r.width,
        height: r.height,
        objects: (0..os.solids.len())
            .map(|k| ObjectLine {
                name: os.names[k].clone(),
                shape: shape_name(&s.scene.objects[k].shape),
                texture: os.texture_of[k].map(|t| os.textures[t].name.clone()),
                pixels: front[k],
            })
            .collect(),
        texture_objects: os
            .textures
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let st = &r.programmed.planes[t.plane].state;
                TextureObjectLine {
                    name: t.name.clone(),
                    array: s.scene.texture_objects[&t.name].array.clone(),
                    mapping: format!("{:?}", t.object.mapping).to_lowercase(),
                    size: [1 << st.log2_w, 1 << st.log2_h, if st.volume { 1 << st.log2_d } else { 1 }],
                    plane_entry: t.plane,
                    fragments: r.samples.iter().filter(|x| x.texture == k).count(),
                }
            })
            .collect(),
        hits: r.hits,
        textured_fragments: r.samples.len(),
        translucent_pixels: r.translucent_pixels,
        subdivision: SubdivisionLine {
            voxel: r.view.voxel,
            refine: r.view.refine,
            cells: r.stats.cells,
            tests: r.stats.tests,
            leaves: r.stats.leaves,
            cells_per_pixel_drawn: r.stats.cells as f64 / drawn,
        },
        lod: LodLine {
            rule: format!("{:?}", os.lod_rule).to_lowercase(),
            minus_other_min: diffs.iter().copied().fold(f64::INFINITY, f64::min),
            minus_other_max: diffs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            minus_other_mean: diffs.iter().sum::<f64>() / diffs.len().max(1) as f64,
            clamped: r.lod_clamped,
        },
        mapping_unit: MappingLine { config: opt.map, points: r.samples.len(), cycles: map_cycles, equal: true },
        coordinates: CoordLine {
            max_texels: errs.iter().copied().fold(0.0, f64::max),
            mean_texels: errs.iter().sum::<f64>() / n,
            over_2_pow_minus_8: errs.iter().filter(|&&e| e > 1.0 / 256.0).count(),
        },
        pipeline: tex_func::error_report_of(reference, &r.fixed_rgbt(), &r.fixed_pixels),
        cycle_model: cycle,
        outputs: ["reference.png", "fixed.png", "heatmap.png", "error.svg", "report.txt", "report.json"]
            .map(String::from)
            .to_vec(),
    }
}

fn report_text(r: &ObjectsReport) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "scene        {} ({}x{}, {} objects, {} texture objects)\n",
        r.scene,
        r.width,
        r.height,
        r.objects.len(),
        r.texture_objects.len()
    ));
    for o in &r.objects {
        s.push_str(&format!(
            "object       {}: {}, {} pixels in front, {}\n",
            o.name,
            o.shape,
            o.pixels,
            o.texture.as_deref().map_or("no texture (its properties)".to_string(), |t| format!("texture object {t}"))
        ));
    }
    for t in &r.texture_objects {
        s.push_str(&format!(
            "texture obj  {}: {} mapping of {} ({}x{}x{}), plane entry {}, {} fragments\n",
            t.name, t.mapping, t.array, t.size[0], t.size[1], t.size[2], t.plane_entry, t.fragments
        ));
    }
    let d = &r.subdivision;
    s.push_str(&format!(
        "subdivision  voxel {} pixel widths, hits refined by {} steps: {} cells, {} object tests, {} leaves ({:.2} cells per pixel drawn)\n",
        d.voxel, d.refine, d.cells, d.tests, d.leaves, d.cells_per_pixel_drawn
    ));
    s.push_str(&format!(
        "hits         {} drawn ({} pixels show a second layer through a translucent front), {} textured fragments\n",
        r.hits, r.translucent_pixels, r.textured_fragments
    ));
    s.push_str("reference    f64 mapping (ARCHITECTURE 16.1), f64 sampler, eq. 5 contour\n");
    s.push_str("pipeline     bit-exact mapping unit -> coordinate fragment -> address generator -> texel memory -> trilinear ALU -> contour unit -> classification table\n");
    let l = &r.lod;
    s.push_str(&format!(
        "LOD rule     {}: minus the other rule, levels: min {:.4}, max {:.4}, mean {:.4}; {} not finite (clamped)\n",
        l.rule, l.minus_other_min, l.minus_other_max, l.minus_other_mean, l.clamped
    ));
    let m = &r.mapping_unit;
    s.push_str(&format!(
        "mapping unit {} iterations: {} points in {} cycles ({} stages); results equal map_fixed\n",
        m.config.iters,
        m.points,
        m.cycles,
        m.config.stages()
    ));
    let c = &r.coordinates;
    s.push_str(&format!(
        "coordinates  against the f64 map: max {:.6} texel, mean {:.6}; {} fragments over 2^-8\n",
        c.max_texels, c.mean_texels, c.over_2_pow_minus_8
    ));
    s.push_str("texture samples of the pipeline against the reference, per fragment (LSB):\n");
    colour_lines(&mut s, &r.pipeline, "shaded image");
    cycle_lines(&mut s, &r.cycle_model);
    s.push_str(&format!("outputs      {}\n", r.outputs.join(", ")));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two ways of writing the images give the same pixels (the streamed one is what
    /// frames past STREAM_PIXELS use, so it is tested here on a small frame).
    #[test]
    fn streamed_images_have_the_whole_ones_pixels() {
        let (w, h) = (37u32, 21u32);
        let px = |k: usize, salt: f64| {
            let x = (k as f64 * 0.37 + salt).sin() * 140.0 + 120.0;
            [x, 255.0 - x * 0.5, (x * 1.7) % 256.0, 255.0]
        };
        let reference: Vec<[f64; 4]> = (0..(w * h) as usize).map(|k| px(k, 0.0)).collect();
        let fixed: Vec<[f64; 4]> = (0..(w * h) as usize).map(|k| px(k, if k % 7 == 0 { 0.05 } else { 0.0 })).collect();
        let dir = std::env::temp_dir().join(format!("tmu_images_{}", std::process::id()));
        let (a, b) = (dir.join("whole"), dir.join("rows"));
        for d in [&a, &b] {
            std::fs::create_dir_all(d).unwrap();
        }
        let mut whole = Images::new(w, h).unwrap();
        let mut rows = Images::streamed(&b, w, h).unwrap();
        // Bands of 5 rows (the last one short).
        for band in (0..h as usize).step_by(5) {
            let r = band * w as usize..((band + 5).min(h as usize)) * w as usize;
            whole.add_rows(&reference[r.clone()], &fixed[r.clone()]).unwrap();
            rows.add_rows(&reference[r.clone()], &fixed[r]).unwrap();
        }
        whole.write(&a).unwrap();
        rows.write(&b).unwrap();
        for f in ["reference.png", "fixed.png", "heatmap.png"] {
            let x = image::open(a.join(f)).unwrap().to_rgba8();
            let y = image::open(b.join(f)).unwrap().to_rgba8();
            assert_eq!((x.width(), x.height()), (w, h));
            assert!(x == y, "{f}: the streamed PNG's pixels differ");
        }
        let heat = image::open(a.join("heatmap.png")).unwrap().to_rgba8();
        assert!(heat.pixels().any(|p| p.0 != [0, 0, 0, 255]), "the test images differ somewhere");
        assert_eq!(std::fs::read(a.join("error.svg")).unwrap(), std::fs::read(b.join("error.svg")).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
