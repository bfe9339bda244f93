//! Scene commands: the reference renderer, the main job, and the contour-texture tool.

use anyhow::{anyhow, bail, Context, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use tex_ref::{ContourForm, RefOptions};
use tex_scene::format::{ContourPngSpec, ContourTextSpec, LodMode, TextureSpec};
use tex_scene::Scene;

fn opts(lod: Option<&str>, contour: &str) -> Result<RefOptions> {
    let lod_mode = match lod {
        None => None,
        Some("exact") => Some(LodMode::Exact),
        Some("z2") => Some(LodMode::Z2),
        Some(o) => bail!("--lod {o}: expected exact or z2"),
    };
    let contour = match contour {
        "eq5" => ContourForm::Eq5,
        "eq7" => ContourForm::Eq7,
        o => bail!("--contour {o}: expected eq5 or eq7"),
    };
    Ok(RefOptions { contour, lod_mode })
}

fn mkdir(d: &Path) -> Result<()> {
    std::fs::create_dir_all(d).with_context(|| format!("{}: cannot create directory", d.display()))
}

/// `--size WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let bad = || anyhow!("--size {s}: expected WxH, each 1..=16384 (e.g. 1920x1080)");
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// Loads a scene, at `size` pixels when given (the camera's field of view kept).
pub fn load_sized(path: &Path, size: Option<&str>) -> Result<tex_scene::LoadedScene> {
    let Some(size) = size else { return Ok(Scene::load(path)?) };
    let (w, h) = parse_size(size)?;
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read scene file", path.display()))?;
    let mut scene = Scene::from_json_str(&text, path)?;
    scene.camera.width = w;
    scene.camera.height = h;
    Ok(tex_scene::LoadedScene::from_scene(scene, path, Default::default())?)
}

/// `tmu render`: the f64 reference image.
pub fn render(scene: &Path, out: &Path, lod: Option<&str>, contour: &str, size: Option<&str>) -> Result<()> {
    let o = opts(lod, contour)?;
    let s = load_sized(scene, size)?;
    if s.objects.is_some() {
        bail!("{}: tmu render draws planes; a scene with objects runs with tmu run", scene.display());
    }
    if let Some(d) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        mkdir(d)?;
    }
    // In chunks of about 16 K pixels: the frame's fragments are never held, and past
    // STREAM_PIXELS nor is the image (its rows go to the PNG as they come).
    let (w, h) = (s.width(), s.height());
    let streamed = w as u64 * h as u64 > tex_cli::cmd_objects::STREAM_PIXELS;
    let mut rows = if streamed { Some(tex_scene::PngRows::create(out, w, h).map_err(|e| anyhow!(e))?) } else { None };
    let mut rgba = Vec::with_capacity(if streamed { 0 } else { w as usize * h as usize * 4 });
    let mut fragments = 0usize;
    for chunk in tex_func::frame::chunks(0..h, w) {
        let band = tex_ref::render_rows(&s, &o, chunk);
        fragments += band.fragments.len();
        let q = tex_scene::quantize(&band.pixels);
        match &mut rows {
            Some(r) => r.write_rows(&q).map_err(|e| anyhow!(e))?,
            None => rgba.extend(q),
        }
    }
    match rows {
        Some(r) => r.finish().map_err(|e| anyhow!(e))?,
        None => {
            let bytes = tex_scene::encode_png(w, h, &rgba).map_err(|e| anyhow!("{}: {e}", out.display()))?;
            std::fs::write(out, bytes).map_err(|e| anyhow!("{}: cannot write file: {e}", out.display()))?;
        }
    }
    println!("{}: {w}x{h}, {fragments} fragments", out.display());
    Ok(())
}

#[derive(Serialize)]
struct RunReport {
    scene: String,
    width: u32,
    height: u32,
    planes: usize,
    fragments: usize,
    config: tex_func::pipeline::PipeConfig,
    /// TC1 textures: eq. 8's grid offsets the encoder chose and the compression error.
    compressed: Vec<CompressedReport>,
    /// 3-D textures: size and how they are stored and classified (docs 15.7, 15.9).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    volumes: Vec<VolumeReport>,
    /// v1 meshes: triangles made into planes, and the ones skipped (and why).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    meshes: Vec<tex_scene::mesh::MeshReport>,
    /// Set when the scene needed a wider plane table than the configuration's.
    #[serde(skip_serializing_if = "Option::is_none")]
    plane_table: Option<PlaneTableReport>,
    /// The whole fixed-point pipeline (address generator, memory, ALU, contour unit),
    /// against the reference filtering the texels the memory holds (TC1 textures decoded).
    pipeline: tex_func::ErrorReport,
    /// With TC1 textures: the pipeline against the reference filtering the uncompressed
    /// source textures, the compression loss included.
    #[serde(skip_serializing_if = "Option::is_none")]
    pipeline_vs_source: Option<tex_func::ErrorReport>,
    /// Post-classified fragments: the filtered scalar's error before the table (15.9).
    #[serde(skip_serializing_if = "Option::is_none")]
    classified: Option<tex_func::pipeline::ClassifyReport>,
    coordinates: tex_func::pipeline::CoordReport,
    /// The ALU and contour unit alone, fed with the reference's addresses and weights.
    units_only: tex_func::ErrorReport,
    /// The cycle model of the whole pipeline (cache, memory, fetch): docs section 13.
    cycle_model: tex_cli::cmd_objects::CycleReport,
    eq7_vs_eq5: Eq7VsEq5,
    outputs: Vec<String>,
}

#[derive(Serialize)]
struct PlaneTableReport {
    configured_bits: u32,
    used_bits: u32,
}

#[derive(Serialize)]
struct CompressedReport {
    texture: String,
    d_u: u32,
    d_v: u32,
    /// RMS colour error of the stored TC1 texels (R, G, B; LSB), and with d = 0.
    rms_error: f64,
    rms_error_d0: f64,
}

#[derive(Serialize)]
struct VolumeReport {
    volume: String,
    dims: [u32; 3],
    stored: [u32; 3],
    /// "pre-classified RGBT8" or "scalar, classified after the ALU".
    classification: String,
    planes: usize,
}

#[derive(Serialize)]
struct Eq7VsEq5 {
    contour_fragments: usize,
    max_abs_codes: f64,
    mean_abs_codes: f64,
}

/// `tmu run` from its command line.
pub fn run_cmd(
    scene: &Path,
    out_dir: &Path,
    tile: u32,
    config: Option<&Path>,
    layout: &str,
    vcd: Option<(std::path::PathBuf, u64, u64)>,
    size: Option<&str>,
) -> Result<()> {
    let layout = crate::cmd_cache::parse_layout(layout)?;
    if size.is_some() && vcd.is_some() {
        bail!("--size and --vcd: the VCD is of the scene at its own size; give one or the other");
    }
    let pipe = match config {
        None => tex_pipe::PipeConfig::default(),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()))?;
            let c: tex_pipe::PipeConfig =
                serde_json::from_str(&text).with_context(|| format!("{}: not a pipeline config", p.display()))?;
            c.validate().map_err(|e| anyhow!("{}: {e}", p.display()))?;
            c
        }
    };
    if tile > 4096 {
        bail!("--tile {tile}: at most 4096");
    }
    if let Some((_, _, n)) = &vcd {
        crate::cmd_units::check_cycles(*n, true)?;
    }
    run(scene, out_dir, &RunOptions { pipe, tile, layout, size: size.map(str::to_string) })?;
    if let Some((path, from, cycles)) = vcd {
        // The same scene, configuration and order through the pipeline unit's session
        // (the plane table goes in through the configuration port, then the fragments).
        let sc = tex_vectors::PipeSession {
            pipe,
            scene: Some(std::path::absolute(scene)?.display().to_string()),
            window: None,
            tile,
            ready_percent: 100,
            layout,
        };
        let cfg = serde_json::to_value(&sc)?;
        let m = tex_vectors::make_unit_with("pipe", 1, Some(&cfg)).map_err(|e| anyhow!("{e}"))?;
        crate::cmd_units::write_trace(m, cycles, from, &path)?;
    }
    Ok(())
}

/// Options of the main job's cycle model.
pub struct RunOptions {
    pub pipe: tex_pipe::PipeConfig,
    pub tile: u32,
    pub layout: tex_addr_gen::Layout,
    /// `--size WxH`: another frame size than the camera's.
    pub size: Option<String>,
}

/// `tmu run`: the main job. The scene through the f64 reference and through the
/// bit-exact fixed-point pipeline, with images, a heat map of the difference and the
/// error report. The cycle model joins it with issue 4.
pub fn run(scene: &Path, out_dir: &Path, opt: &RunOptions) -> Result<()> {
    let s = load_sized(scene, opt.size.as_deref())?;
    if s.objects.is_some() {
        if !s.scene.planes[..s.objects.as_ref().map_or(0, |o| o.first_slot)].is_empty() {
            bail!("{}: planes and objects in one scene are not composed yet: give one or the other", scene.display());
        }
        return tex_cli::cmd_objects::run_objects(&s, scene, out_dir, opt.pipe, opt.tile, opt.layout);
    }
    mkdir(out_dir)?;
    // A scene with more planes than the configured plane table (a mesh scene: a plane per
    // triangle) runs with the table widened to fit it, and the report says so.
    let mut pipe_cfg = opt.pipe;
    let mut plane_table = None;
    let planes = s.scene.planes.len();
    if planes > 1usize << pipe_cfg.addr.plane_bits {
        let from = pipe_cfg.addr.plane_bits;
        pipe_cfg.addr = pipe_cfg.addr.fitted_to(planes);
        plane_table = Some(PlaneTableReport { configured_bits: from, used_bits: pipe_cfg.addr.plane_bits });
    }
    // The functional pipeline with the cycle model's widths (a --config may change them).
    let cfg = pipe_cfg.functional(opt.layout);
    let programmed = tex_addr_gen::driver::program_scene(&cfg.addr, &s, cfg.layout)
        .map_err(|e| anyhow!("{}: {e}", scene.display()))?;
    let images = tex_cli::cmd_objects::Images::for_frame(out_dir, s.width(), s.height())?;
    let mut frame = Frame::new(&s, cfg, &programmed, opt.tile, images)?;
    let t2 = Instant::now();
    let st = tex_pipe::run_stream(pipe_cfg, &programmed, &mut frame, |_| {}).map_err(|e| anyhow!("{e}"))?;
    let total_s = t2.elapsed().as_secs_f64();
    frame.bar.finish_and_clear();
    let (ref_s, pipe_s) = (frame.ref_s, frame.pipe_s);
    let cycle_s = total_s - frame.band_s;
    let cycle = tex_cli::cmd_objects::CycleReport::of(pipe_cfg, opt.tile, st, frame.reads);
    let Frame { images, .. } = frame;
    images.write(out_dir)?;
    let pipe = &programmed;
    let report = RunReport {
        scene: scene.display().to_string(),
        width: s.width(),
        height: s.height(),
        planes: s.scene.planes.len(),
        fragments: frame.fragments,
        config: cfg,
        meshes: s.meshes.clone(),
        plane_table,
        volumes: (0..s.volumes.len())
            .map(|v| VolumeReport {
                volume: s.volume_names[v].clone(),
                dims: s.volumes[v].dims(),
                stored: s.volumes[v].sides(),
                classification: if s.volumes[v].is_scalar() {
                    "scalar, classified after the ALU".into()
                } else {
                    "pre-classified RGBT8".into()
                },
                planes: s.plane_volume.iter().filter(|p| **p == Some(v)).count(),
            })
            .collect(),
        compressed: pipe
            .compressed
            .iter()
            .map(|c| {
                let rms = |e: u64| (e as f64 / (3 * c.texels.max(1)) as f64).sqrt();
                CompressedReport {
                    texture: s.texture_names[c.texture].clone(),
                    d_u: c.d[0],
                    d_v: c.d[1],
                    rms_error: rms(c.sq_error),
                    rms_error_d0: rms(c.sq_error_d0),
                }
            })
            .collect(),
        pipeline: frame.pipeline.finish(),
        pipeline_vs_source: frame.held.is_some().then(|| frame.source.finish()),
        classified: frame.classify.finish(),
        coordinates: frame.coords.finish(),
        units_only: frame.units.finish(),
        cycle_model: cycle,
        eq7_vs_eq5: Eq7VsEq5 {
            contour_fragments: frame.contour_form.finish().fragments,
            max_abs_codes: frame.contour_form.finish().max_abs,
            mean_abs_codes: frame.contour_form.finish().mean_abs,
        },
        outputs: ["reference.png", "fixed.png", "heatmap.png", "error.svg", "report.txt", "report.json"]
            .map(String::from)
            .to_vec(),
    };
    let text = report_text(&report);
    print!("{text}");
    println!("written to   {}", out_dir.display());
    // Timings go to the terminal only: the report files are byte-identical run to run.
    println!(
        "time         reference {ref_s:.3} s, fixed-point pipeline {pipe_s:.3} s, cycle model {cycle_s:.3} s ({:.2} M cycles/s)",
        report.cycle_model.stats.cycles as f64 / cycle_s / 1e6
    );
    tex_cli::cmd_objects::write_reports(out_dir, &text, &report)
}

/// The frame walked in bands of whole rows, as the cycle model takes the fragments: each
/// band goes through the f64 reference, the functional pipeline and the units-only route,
/// its figures into the accumulators (in fragment order, so the report is the whole
/// frame's to the last bit), its rows into the images, and its fragments, in the
/// rasterisation order, to the cycle model, whose every colour is checked against the
/// functional pipeline's as it leaves. Only a band and what is in flight are held, besides
/// the output images. A band is a whole number of screen tiles high, so the tile order of
/// the frame is the bands' tile orders one after the other.
struct Frame<'a> {
    scene: &'a tex_scene::LoadedScene,
    cfg: tex_func::pipeline::PipeConfig,
    programmed: &'a tex_addr_gen::driver::ProgrammedScene,
    tile: u32,
    band_rows: u32,
    next_row: u32,
    /// The current band's fragments in rasterisation order, with the functional colour.
    queue: std::collections::VecDeque<(tex_scene::Fragment, [u32; 4])>,
    /// Offered to the cycle model, colour not yet out.
    in_flight: std::collections::VecDeque<([u32; 4], u32, u32)>,
    pipeline: tex_func::ErrorAcc,
    /// The scene with its TC1 textures as the memory holds them (`None`: none is
    /// compressed), which the reference filters; and the pipeline against the source.
    held: Option<tex_scene::LoadedScene>,
    source: tex_func::ErrorAcc,
    classify: tex_func::pipeline::ClassifyAcc,
    coords: tex_func::pipeline::CoordAcc,
    units: tex_func::ErrorAcc,
    contour_form: tex_ref::ContourFormAcc,
    reads: u64,
    fragments: usize,
    images: tex_cli::cmd_objects::Images,
    ref_s: f64,
    pipe_s: f64,
    band_s: f64,
    bar: indicatif::ProgressBar,
}

impl<'a> Frame<'a> {
    fn new(
        scene: &'a tex_scene::LoadedScene,
        cfg: tex_func::pipeline::PipeConfig,
        programmed: &'a tex_addr_gen::driver::ProgrammedScene,
        tile: u32,
        images: tex_cli::cmd_objects::Images,
    ) -> Result<Frame<'a>> {
        let band_rows = tex_func::frame::band_rows(tile);
        let bar = indicatif::ProgressBar::new(scene.height() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("frame {bar:40} {pos}/{len} rows, {elapsed} (eta {eta})")
                .expect("template"),
        );
        if (scene.width() as u64) * (scene.height() as u64) < 4 << 20 {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        Ok(Frame {
            scene,
            cfg,
            programmed,
            tile,
            band_rows,
            next_row: 0,
            queue: Default::default(),
            in_flight: Default::default(),
            pipeline: Default::default(),
            held: programmed.held_scene(scene),
            source: Default::default(),
            classify: Default::default(),
            coords: Default::default(),
            units: Default::default(),
            contour_form: Default::default(),
            reads: 0,
            fragments: 0,
            images,
            ref_s: 0.0,
            pipe_s: 0.0,
            band_s: 0.0,
            bar,
        })
    }

    /// The next band through everything but the cycle model. The f64 reference, the
    /// functional pipeline and the units-only route go over it a chunk of rows at a time
    /// ([`tex_func::frame::chunks`]), and only what the cycle model needs of the band is
    /// kept for its rasterisation order (40 bytes a fragment): the band's tile row is the
    /// only state that grows with the frame's width.
    fn band(&mut self) -> Result<(), String> {
        let t = Instant::now();
        let (s, cfg) = (self.scene, self.cfg);
        let rows = self.next_row..(self.next_row + self.band_rows).min(s.height());
        self.next_row = rows.end;
        let mut frags: Vec<(tex_scene::Fragment, [u32; 4])> = Vec::new();
        for rows in tex_func::frame::chunks(rows, s.width()) {
            let t0 = Instant::now();
            let opts = RefOptions { contour: ContourForm::Eq5, lod_mode: None };
            let reference = tex_ref::render_rows(self.held.as_ref().unwrap_or(s), &opts, rows.clone());
            let source = self.held.is_some().then(|| tex_ref::render_rows(s, &opts, rows.clone()));
            self.ref_s += t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let band = tex_func::pipeline::render_band(s, &cfg, self.programmed, rows.clone());
            self.pipe_s += t1.elapsed().as_secs_f64();
            let units = tex_func::render_fixed_units_rows(s, &reference, rows, &cfg.alu, &cfg.contour);
            self.pipeline.add(&reference, &band.rgbt, &band.pixels);
            if let Some(source) = &source {
                self.source.add(source, &band.rgbt, &band.pixels);
            }
            self.classify.add(&reference, &band);
            self.coords.add(&cfg, self.programmed, &reference, &band.addr, &band.probes);
            self.units.add(&reference, &units.rgbt, &units.pixels);
            for r in &reference.samples {
                self.contour_form.add(r);
            }
            self.reads += band.addr.iter().map(|a| tex_cache::fragment_reads(a).count() as u64).sum::<u64>();
            self.fragments += band.fragments.len();
            self.images.add_rows(&reference.pixels, &band.pixels).map_err(|e| format!("{e:#}"))?;
            frags.extend(band.fragments.into_iter().zip(band.rgbt));
        }
        // Sorted in place and handed over without a copy: a band fragment costs 40 bytes.
        tex_func::pipeline::sort_tile_order(&mut frags, self.tile, |f| &f.0);
        debug_assert!(self.queue.is_empty());
        self.queue = frags.into();
        self.bar.set_position(self.next_row as u64);
        self.band_s += t.elapsed().as_secs_f64();
        Ok(())
    }
}

impl tex_pipe::FragmentStream for Frame<'_> {
    fn next_fragment(&mut self) -> Result<Option<tex_addr_gen::unit::Fragment>, String> {
        while self.queue.is_empty() && self.next_row < self.scene.height() {
            self.band()?;
        }
        Ok(self.queue.pop_front().map(|(f, rgbt)| {
            self.in_flight.push_back((rgbt, f.x, f.y));
            tex_func::pipeline::addr_gen_fragment(&f)
        }))
    }

    fn output(&mut self, _k: u64, rgbt: [u32; 4]) -> Result<(), String> {
        let (want, x, y) = self.in_flight.pop_front().ok_or("the cycle model gave a colour for no fragment")?;
        if rgbt != want {
            return Err(format!(
                "cycle model and functional pipeline disagree at pixel ({x}, {y}): {rgbt:?} vs {want:?}"
            ));
        }
        Ok(())
    }
}

fn colour_lines(s: &mut String, e: &tex_func::ErrorReport) {
    tex_cli::cmd_objects::colour_lines(s, e, "composed image");
    s.push_str(&format!("  contour fragments {}: max T error {:.3}\n", e.contour_fragments, e.contour_max_lsb));
    let d = &e.contour_edges;
    if d.edges + d.spurious > 0 {
        s.push_str(&format!(
            "  contour edges {}: displacement max {:.3} px ({:.3} texels), mean {:.4} px ({:.4} texels); lost {}, spurious {}\n",
            d.edges, d.max_px, d.max_texels, d.mean_px, d.mean_texels, d.lost, d.spurious
        ));
    }
}

fn report_text(r: &RunReport) -> String {
    let mut s = String::new();
    s.push_str(&format!("scene        {} ({}x{}, {} planes)\n", r.scene, r.width, r.height, r.planes));
    s.push_str(&format!("fragments    {}\n", r.fragments));
    s.push_str("reference    f64, exact eq. 5 contour\n");
    s.push_str("pipeline     bit-exact address generator -> texel memory -> trilinear ALU -> contour unit (eq. 7) -> classification table\n");
    s.push_str(&format!("layout       {:?}\n", r.config.layout).to_lowercase());
    for v in &r.volumes {
        s.push_str(&format!(
            "volume       {}: {}x{}x{} voxels (stored {}x{}x{}, bricked), {}, {} planes\n",
            v.volume,
            v.dims[0],
            v.dims[1],
            v.dims[2],
            v.stored[0],
            v.stored[1],
            v.stored[2],
            v.classification,
            v.planes
        ));
    }
    for m in &r.meshes {
        s.push_str(&format!(
            "mesh         {} ({}): {} triangles, {} planes (from plane {}); skipped {}: {} degenerate, {} sliver, \
             {} zero UV area, {} back-facing\n",
            m.name,
            m.file,
            m.triangles,
            m.planes,
            m.first_plane,
            m.skipped(),
            m.degenerate,
            m.sliver,
            m.uv_degenerate,
            m.back_facing
        ));
    }
    if let Some(t) = &r.plane_table {
        s.push_str(&format!(
            "plane table  widened to 2^{} entries for this scene (the configuration's 2^{} holds fewer than its {} planes)\n",
            t.used_bits, t.configured_bits, r.planes
        ));
    }
    for c in &r.compressed {
        s.push_str(&format!(
            "TC1          {}: grid offsets d_u {}, d_v {} (eq. 8), RMS colour error {:.3} LSB ({:.3} with d = 0)\n",
            c.texture, c.d_u, c.d_v, c.rms_error, c.rms_error_d0
        ));
    }
    if r.pipeline_vs_source.is_some() {
        s.push_str("colour error of the pipeline against the reference of the texels the memory holds (TC1 decoded), per fragment (LSB):\n");
    } else {
        s.push_str("colour error of the pipeline against the reference, per fragment (LSB):\n");
    }
    colour_lines(&mut s, &r.pipeline);
    if let Some(src) = &r.pipeline_vs_source {
        s.push_str("colour error against the uncompressed source textures, TC1's loss included (LSB):\n");
        colour_lines(&mut s, src);
    }
    if let Some(c) = &r.classified {
        s.push_str(&format!(
            "classified   {} fragments: filtered scalar before the table max {:.3} LSB, mean {:.4}; table index off the reference's on {} (by at most {} entry)\n",
            c.fragments, c.scalar_max_lsb, c.scalar_mean_lsb, c.index_off, c.index_off_max
        ));
    }
    let c = &r.coordinates;
    s.push_str(&format!(
        "texture coordinates at the selected level: max {:.6} texel, mean {:.6}; {} fragments over 2^-8\n",
        c.coord_max_texels, c.coord_mean_texels, c.coord_over_target
    ));
    s.push_str(&format!(
        "LOD: max error {:.5} levels, mean {:.5}; {} fragments over 2^-6\n",
        c.lod_max_levels, c.lod_mean_levels, c.lod_over_target
    ));
    s.push_str("the ALU and contour unit alone (reference addresses, weights truncated to 8 bits):\n");
    colour_lines(&mut s, &r.units_only);
    tex_cli::cmd_objects::cycle_lines(&mut s, &r.cycle_model);
    s.push_str(&format!(
        "eq. 7 vs eq. 5 in f64: {} contour fragments, max {:.3} codes, mean {:.4}\n",
        r.eq7_vs_eq5.contour_fragments, r.eq7_vs_eq5.max_abs_codes, r.eq7_vs_eq5.mean_abs_codes
    ));
    s.push_str(&format!("outputs      {}\n", r.outputs.join(", ")));
    s
}

/// `tmu contour`: a binary mask (PNG or text in the built-in font) to a contour texture.
#[allow(clippy::too_many_arguments)]
pub fn contour(
    text: Option<String>,
    mask: Option<&Path>,
    threshold: u8,
    scale: u32,
    downsample: u32,
    spread: f64,
    fill: [u8; 3],
    out: &Path,
) -> Result<()> {
    let spec = match (text, mask) {
        (Some(t), None) => TextureSpec::ContourText(ContourTextSpec { text: t, scale, downsample, spread, fill }),
        (None, Some(m)) => TextureSpec::ContourPng(ContourPngSpec {
            path: m.display().to_string(),
            threshold,
            downsample,
            spread,
            fill,
        }),
        _ => bail!("give exactly one of --text or --mask"),
    };
    let tex = tex_scene::texture_from_spec(&spec, Path::new(".")).map_err(|e| anyhow!("{e}"))?;
    if let Some(d) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        mkdir(d)?;
    }
    tex.save_png(out)?;
    println!(
        "{}: {}x{} contour texture (T = distance field, spread {spread} texels)",
        out.display(),
        tex.width,
        tex.height
    );
    Ok(())
}
