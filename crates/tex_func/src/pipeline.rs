//! The functional bit-exact pipeline: address generator -> ideal texel memory ->
//! trilinear ALU -> contour unit, one fragment at a time and untimed. It computes exactly
//! what the cycle models compute (the same stage functions), so a cycle-level run of the
//! same fragments must give the same colours (tested per unit).

use serde::Serialize;
use tex_addr_gen::driver::{program_scene, ProgrammedScene};
use tex_addr_gen::{AddrConfig, AddrOut, Layout, Probe};
use tex_contour::ContourConfig;
use tex_ref::RefImage;
use tex_scene::{Fragment, LoadedScene};
use tex_trilinear::{AluConfig, Quads, Weights};

/// Widths of every unit of the pipeline.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct PipeConfig {
    pub addr: AddrConfig,
    pub alu: AluConfig,
    pub contour: ContourConfig,
    /// How the driver stores the textures (tiled, linear or Morton; section 10.3).
    pub layout: Layout,
}

/// Everything the pipeline produced for a scene.
pub struct PipeImage {
    pub width: u32,
    pub height: u32,
    pub fragments: Vec<Fragment>,
    pub addr: Vec<AddrOut>,
    pub probes: Vec<Probe>,
    pub rgbt: Vec<[u32; 4]>,
    pub pixels: Vec<[f64; 4]>,
    pub programmed: ProgrammedScene,
}

/// The order in which a tiled rasteriser emits the fragments: screen tiles of
/// `tile x tile` pixels in raster order, pixels in raster order inside a tile, layers in
/// order (Hakura and Gupta 1997: neighbouring pixels share texels, so a small cache holds
/// a tile's working set). `tile <= 1` is plain raster order.
pub fn tile_order(frags: &[Fragment], tile: u32) -> Vec<usize> {
    let mut order: Vec<usize> = (0..frags.len()).collect();
    if tile > 1 {
        order.sort_by_key(|&k| tile_key(&frags[k], tile));
    }
    order
}

/// The sort key of [`tile_order`]: unique per fragment (a pixel's layers differ).
fn tile_key(f: &Fragment, tile: u32) -> (u32, u32, u32, u32, u8) {
    (f.y / tile, f.x / tile, f.y, f.x, f.layer)
}

/// Sorts `v` in place into [`tile_order`]'s order of the fragments `frag` gives: a band
/// with what rides along each fragment (its colour, say) reordered without a second copy.
pub fn sort_tile_order<T>(v: &mut [T], tile: u32, frag: impl Fn(&T) -> &Fragment) {
    if tile > 1 {
        v.sort_unstable_by_key(|t| tile_key(frag(t), tile));
    }
}

/// The address generator's input for the fragment `f` (tag 0: a driver numbers them).
pub fn addr_gen_fragment(f: &Fragment) -> tex_addr_gen::unit::Fragment {
    tex_addr_gen::unit::Fragment { x: f.x, y: f.y, plane: f.plane as u32, ..Default::default() }
}

/// The address generator's input for each fragment of `order` (tag 0: a driver numbers
/// them).
pub fn addr_gen_fragments(frags: &[Fragment], order: &[usize]) -> Vec<tex_addr_gen::unit::Fragment> {
    order.iter().map(|&k| addr_gen_fragment(&frags[k])).collect()
}

/// One fragment through the ALU, the contour unit and the classification table (`table`:
/// its entries, R in the low byte; empty when no plane classifies), given its addresses.
pub fn shade(cfg: &PipeConfig, memory: &[tex_texture::Rgbt], table: &[u32], a: &AddrOut) -> [u32; 4] {
    let mut texels: Quads = [[[0; 4]; 4]; 2];
    for (k, addr) in a.addr.iter().enumerate() {
        let t = memory.get(*addr as usize).copied().unwrap_or([0; 4]);
        texels[k / 4][k % 4] = t.map(u32::from);
    }
    let w = Weights { alpha_f: a.alpha_f, beta_f: a.beta_f, alpha_c: a.alpha_c, beta_c: a.beta_c, gamma: a.gamma };
    let (rgbt, t_ext) = tex_trilinear::trilinear(&cfg.alu, &texels, &w);
    let out = tex_contour::contour(&cfg.contour, rgbt, t_ext, a.lod, a.contour);
    match table.get(out[0] as usize).filter(|_| a.classify) {
        Some(&e) => e.to_le_bytes().map(u32::from),
        // An unwritten entry of the RTL's table is undefined; the driver writes all of
        // them whenever a plane classifies, so this is only reached with classify off.
        None => out,
    }
}

/// The coordinate fragment (section 15.10) that samples what the f64 reference sampled
/// for `frag`: the reference's own (u, v, r) and LOD, quantised to the ports' formats.
/// A repeat or mirror axis is first reduced by whole wrap periods (`2^log2` or
/// `2^(log2+1)` level-0 texels, which every level's wrap ignores) to the period nearest
/// zero, as a producer must to stay inside the port's range; a clamp axis saturates.
pub fn coord_fragment(
    cfg: &AddrConfig,
    p: &tex_addr_gen::PlaneState,
    frag: &Fragment,
    s: &tex_ref::RefSample,
) -> Option<tex_addr_gen::unit::Fragment> {
    use tex_addr_gen::WrapMode;
    let reduce = |x: f64, log2: u32, mode: WrapMode| {
        let period = match mode {
            WrapMode::Repeat => (1u64 << log2) as f64,
            WrapMode::Mirror => (1u64 << (log2 + 1)) as f64,
            WrapMode::Clamp => return x,
        };
        x - period * (x / period).round()
    };
    let u = reduce(s.u, p.log2_w, p.wrap_u);
    let v = reduce(s.v, p.log2_h, p.wrap_v);
    let r = if s.volume { reduce(s.r, p.log2_d, p.wrap_r) } else { 0.0 };
    let c = tex_addr_gen::Coords::quantise(cfg, u, v, r, s.lod)?;
    Some(tex_addr_gen::unit::Fragment {
        x: frag.x,
        y: frag.y,
        ..tex_addr_gen::unit::Fragment::at(frag.plane as u32, c)
    })
}

/// A scene rendered through coordinate fragments: each fragment's colour from its
/// [`coord_fragment`] and the composed image.
#[derive(Clone, Debug)]
pub struct CoordRoute {
    pub fragments: Vec<tex_addr_gen::unit::Fragment>,
    pub rgbt: Vec<[u32; 4]>,
    pub pixels: Vec<[f64; 4]>,
}

/// Renders every fragment of `reference` a second way: as a coordinate fragment carrying
/// the reference's coordinates (no linear forms, no divide), through the same address
/// generator, ALU, contour unit and table. The difference to the pixel route's error is
/// what eq. 1's fixed point costs; what remains is the filter's own rounding.
pub fn render_coord_route(scene: &LoadedScene, cfg: &PipeConfig, reference: &RefImage) -> Result<CoordRoute, String> {
    let programmed = program_scene(&cfg.addr, scene, cfg.layout).map_err(|e| e.to_string())?;
    let mut fragments = Vec::with_capacity(reference.samples.len());
    let mut rgbt = Vec::with_capacity(reference.samples.len());
    for (f, s) in reference.fragments.iter().zip(&reference.samples) {
        let p = &programmed.planes[f.plane as usize].state;
        let cf = coord_fragment(&cfg.addr, p, f, s)
            .ok_or_else(|| format!("fragment ({}, {}): non-finite reference coordinates", f.x, f.y))?;
        let a = tex_addr_gen::addr_gen_in(&cfg.addr, p, cf.x, cf.y, cf.coords());
        rgbt.push(shade(cfg, &programmed.memory, &programmed.class_table, &a));
        fragments.push(cf);
    }
    let samples: Vec<[f64; 4]> = rgbt.iter().map(|p| p.map(|c| c as f64)).collect();
    let pixels = scene.compose(&reference.fragments, &samples);
    Ok(CoordRoute { fragments, rgbt, pixels })
}

/// Renders a scene through the fixed-point pipeline.
pub fn render(scene: &LoadedScene, cfg: &PipeConfig) -> Result<PipeImage, String> {
    let programmed = program_scene(&cfg.addr, scene, cfg.layout).map_err(|e| e.to_string())?;
    let b = render_band(scene, cfg, &programmed, 0..scene.height());
    Ok(PipeImage {
        width: scene.width(),
        height: scene.height(),
        fragments: b.fragments,
        addr: b.addr,
        probes: b.probes,
        rgbt: b.rgbt,
        pixels: b.pixels,
        programmed,
    })
}

/// What the pipeline produced for a band of the frame ([`render_band`]).
pub struct Band {
    pub rows: std::ops::Range<u32>,
    pub fragments: Vec<Fragment>,
    pub addr: Vec<AddrOut>,
    pub probes: Vec<Probe>,
    pub rgbt: Vec<[u32; 4]>,
    /// The post-classified fragments (15.9): index in the band and the filtered scalar
    /// the table was indexed with.
    pub scalars: Vec<(u32, u32)>,
    /// The band's composed rows.
    pub pixels: Vec<[f64; 4]>,
}

/// [`render`] of the band `rows` of the frame (within it), on a scene already in texel
/// memory (`programmed`): a streamed frame keeps one band, not the frame.
pub fn render_band(
    scene: &LoadedScene,
    cfg: &PipeConfig,
    programmed: &ProgrammedScene,
    rows: std::ops::Range<u32>,
) -> Band {
    let fragments = tex_scene::fragments_rows(scene, rows.clone());
    let mut addr = Vec::with_capacity(fragments.len());
    let mut probes = Vec::with_capacity(fragments.len());
    let mut rgbt = Vec::with_capacity(fragments.len());
    // The fast path computes these stage functions' bits (crate::fast; tested equal on
    // random plane tables and every bundled scene), and `tmu run` holds the cycle model to
    // its colours, fragment by fragment.
    let fast = crate::fast::Fast::new(cfg, programmed);
    let mut scalars = Vec::new();
    for (k, f) in fragments.iter().enumerate() {
        let (a, probe) = fast.addr_probe(f.plane as usize, f.x, f.y);
        // The ALU runs once; the table's index is kept for the classification report.
        let out = fast.shade_unclassified(&a);
        if a.classify && !programmed.class_table.is_empty() {
            scalars.push((k as u32, out[0]));
        }
        rgbt.push(fast.classified(&a, out));
        addr.push(a);
        probes.push(probe);
    }
    let samples: Vec<[f64; 4]> = rgbt.iter().map(|p| p.map(|c| c as f64)).collect();
    let pixels = scene.compose_rows(rows.clone(), &fragments, &samples);
    Band { rows, fragments, addr, probes, rgbt, scalars, pixels }
}

/// A post-classified fragment's colour is a table entry of its filtered scalar (15.9), a
/// step function: wherever the reference's scalar lies within the unit's error of a
/// rounding boundary the two take neighbouring entries, and the colour is off by the
/// table's step there, at any width. What the unit computes is the scalar: its error,
/// and how far the table index moved, are measured here.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ClassifyReport {
    /// Post-classified fragments.
    pub fragments: usize,
    /// |scalar - reference's unrounded scalar| (LSB of the 8-bit scalar), max and mean.
    pub scalar_max_lsb: f64,
    pub scalar_mean_lsb: f64,
    /// Fragments whose table index differs from the reference's (round half up), and the
    /// largest difference in entries.
    pub index_off: usize,
    pub index_off_max: u32,
}

/// [`ClassifyReport`] accumulated band by band.
#[derive(Clone, Debug, Default)]
pub struct ClassifyAcc {
    r: ClassifyReport,
    sum: f64,
}

impl ClassifyAcc {
    pub fn add(&mut self, reference: &RefImage, band: &Band) {
        for &(k, sc) in &band.scalars {
            let f = reference.samples[k as usize].filtered[0];
            let e = (sc as f64 - f).abs();
            self.r.fragments += 1;
            self.r.scalar_max_lsb = self.r.scalar_max_lsb.max(e);
            self.sum += e;
            let d = (tex_volume::reference::class_index(f) as u32).abs_diff(sc);
            self.r.index_off += (d > 0) as usize;
            self.r.index_off_max = self.r.index_off_max.max(d);
        }
    }

    /// `None` when no fragment was post-classified.
    pub fn finish(&self) -> Option<ClassifyReport> {
        (self.r.fragments > 0)
            .then(|| ClassifyReport { scalar_mean_lsb: self.sum / self.r.fragments as f64, ..self.r.clone() })
    }
}

/// Texture-coordinate and LOD error of the pipeline against the reference.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CoordReport {
    /// |u_l - u_l_ref| in texels of the selected (fine) level, max over u and v (and r,
    /// in voxels, on a volume plane; the LOD figures are over 2-D fragments only).
    pub coord_max_texels: f64,
    pub coord_mean_texels: f64,
    /// Fragments whose coordinate error exceeds 2^-8 texel.
    pub coord_over_target: usize,
    pub lod_max_levels: f64,
    pub lod_mean_levels: f64,
    pub lod_over_target: usize,
}

/// Compares the unwrapped fine-level coordinates and the LOD with the reference.
pub fn coord_report(cfg: &PipeConfig, reference: &RefImage, pipe: &PipeImage) -> CoordReport {
    let mut acc = CoordAcc::default();
    acc.add(cfg, &pipe.programmed, reference, &pipe.addr, &pipe.probes);
    acc.finish()
}

/// [`coord_report`] accumulated band by band, in fragment order (bit-identical to the
/// whole frame's).
#[derive(Clone, Debug, Default)]
pub struct CoordAcc {
    r: CoordReport,
    csum: f64,
    lsum: f64,
    n: usize,
    nl: usize,
}

impl CoordAcc {
    pub fn add(
        &mut self,
        cfg: &PipeConfig,
        programmed: &ProgrammedScene,
        reference: &RefImage,
        addr: &[AddrOut],
        probes: &[Probe],
    ) {
        let wscale = (1u64 << cfg.addr.weight_bits) as f64;
        let lscale = (1u64 << cfg.addr.lod_frac_bits) as f64;
        let r = &mut self.r;
        for ((f, s), (a, pr)) in reference.fragments.iter().zip(&reference.samples).zip(addr.iter().zip(probes)) {
            let dp = &programmed.planes[f.plane as usize];
            // A volume has one level: u, v, r in stored voxels, no LOD to compare.
            let l = if s.volume { 1.0 } else { 2f64.powi(a.fine as i32) };
            let ur = (s.u - dp.u_shift) / l - 0.5;
            let vr = (s.v - dp.v_shift) / l - 0.5;
            let eu = (pr.val_u as f64 / wscale - ur).abs();
            let ev = (pr.val_v as f64 / wscale - vr).abs();
            let er = if s.volume { (pr.val_r as f64 / wscale - (s.r - dp.r_shift - 0.5)).abs() } else { 0.0 };
            let e = eu.max(ev).max(er);
            let el = if s.volume { 0.0 } else { (pr.lod_raw as f64 / lscale - s.lod).abs() };
            r.coord_max_texels = r.coord_max_texels.max(e);
            r.lod_max_levels = r.lod_max_levels.max(el);
            r.coord_over_target += (e > 1.0 / 256.0) as usize;
            r.lod_over_target += (el > 1.0 / 64.0) as usize;
            self.csum += e;
            self.lsum += el;
            self.n += 1;
            self.nl += !s.volume as usize;
        }
    }

    pub fn finish(&self) -> CoordReport {
        let mut r = self.r.clone();
        r.coord_mean_texels = self.csum / self.n.max(1) as f64;
        r.lod_mean_levels = self.lsum / self.nl.max(1) as f64;
        r
    }
}

/// Per-pixel error heat map of two composed images: black 0, then blue, green, yellow,
/// red at 1, 2, 4 and 8+ codes of the worst RGB channel.
pub fn heat_map(reference: &[[f64; 4]], fixed: &[[f64; 4]]) -> Vec<[f64; 4]> {
    reference
        .iter()
        .zip(fixed)
        .map(|(a, b)| {
            let e = (0..3)
                .map(|c| (tex_scene::quantize_code(a[c]) as f64 - tex_scene::quantize_code(b[c]) as f64).abs())
                .fold(0.0, f64::max);
            heat_colour(e as u32).map(f64::from)
        })
        .collect()
}

/// [`heat_map`]'s colour for a worst-channel difference of `e` codes.
pub fn heat_colour(e: u32) -> [u8; 4] {
    match e {
        0 => [0, 0, 0, 255],
        1 => [0, 0, 255, 255],
        2..=3 => [0, 200, 0, 255],
        4..=7 => [255, 220, 0, 255],
        _ => [255, 0, 0, 255],
    }
}
