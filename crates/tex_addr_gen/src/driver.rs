//! The driver: turns a scene plane (f64 setup from `tex_scene`) and its texture's place in
//! memory into the hardware's plane state (docs/ARCHITECTURE.md section 10.2), and lays
//! the scene's textures out in texel memory.
//!
//! Scaling: each linear form is a column of the eq. 1 matrix times `2^S`, rounded to
//! integers. `S_W` is the largest shift that keeps `|W|` over the whole screen and the
//! W coefficients in range; u and v share one shift `S_U` (the common exponent), chosen
//! the same way over both columns. Before scaling, a repeat or mirror plane is re-anchored
//! by a whole number of wrap periods so that its polygon's u, v range is centred on 0:
//! wrapping makes the shift invisible, and it keeps the coordinates small where
//! precision matters (texture coordinates far from the origin).

use crate::{AddrConfig, Layout, PlaneState, WrapMode, LEVELS, LODK_INT_BITS, MAX_LOG2};
use tex_scene::format::{LodMode, Wrap};
use tex_scene::{LoadedScene, PlaneSetup};
use tex_texture::{MipPyramid, Rgbt};

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("{0}")]
pub struct DriverError(pub String);

/// A plane as the driver programs it, plus what it did to the coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverPlane {
    pub state: PlaneState,
    /// Texels subtracted from u, v (and voxels from r) by re-anchoring (whole wrap
    /// periods).
    pub u_shift: f64,
    pub v_shift: f64,
    pub r_shift: f64,
}

fn wrap_code(w: Wrap) -> WrapMode {
    match w {
        Wrap::Repeat => WrapMode::Repeat,
        Wrap::Mirror => WrapMode::Mirror,
        Wrap::Clamp => WrapMode::Clamp,
    }
}

fn period(mode: WrapMode, log2: u32) -> Option<f64> {
    match mode {
        WrapMode::Repeat => Some((1u64 << log2) as f64),
        WrapMode::Mirror => Some((1u64 << (log2 + 1)) as f64),
        WrapMode::Clamp => None,
    }
}

/// Largest shift `S` with `max|value| * 2^S < 2^limit_bits`; `None` for all-zero input.
fn fit_shift(max_abs: f64, limit_bits: u32) -> Option<i32> {
    if max_abs <= 0.0 || !max_abs.is_finite() {
        return None;
    }
    Some((limit_bits as f64 - max_abs.log2()).floor() as i32 - 1)
}

fn scaled(v: f64, s: i32) -> i64 {
    (v * 2f64.powi(s)).round() as i64
}

/// Level bases of a texture placed at `base` (texel address), and the texels it uses.
pub fn level_layout(cfg: &AddrConfig, log2_w: u32, log2_h: u32, layout: Layout, base: u64) -> ([u32; LEVELS], u64) {
    let t = cfg.tile_bits;
    let mut bases = [0u32; LEVELS];
    let mut at = base;
    let last = log2_w.max(log2_h);
    for (l, b) in bases.iter_mut().enumerate().take(last as usize + 1) {
        *b = at as u32;
        let lw = log2_w.saturating_sub(l as u32);
        let lh = log2_h.saturating_sub(l as u32);
        at += match layout {
            Layout::Tiled => (1u64 << lw.saturating_sub(t)) * (1u64 << lh.saturating_sub(t)) * cfg.line_texels(),
            Layout::Linear => 1u64 << (lw + lh),
            // Whole lines, as tiled: a line never holds two levels.
            Layout::Morton => (1u64 << (lw + lh)).next_multiple_of(cfg.line_texels()),
        };
    }
    (bases, at - base)
}

/// The texture coordinates (u, v, and r on a volume plane) of the visible point of the
/// plane nearest the eye (largest W), searched on a 33 x 33 grid of pixels; for a 2-D
/// plane no grid point sees, the polygon's centre.
fn anchor_point(setup: &PlaneSetup, width: u32, height: u32) -> Option<[f64; 3]> {
    let mut best: Option<(f64, [f64; 3])> = None;
    for gy in 0..=32u32 {
        for gx in 0..=32u32 {
            let i = ((width - 1) as u64 * gx as u64 / 32) as f64;
            let j = ((height - 1) as u64 * gy as u64 / 32) as f64;
            let [uw, vw, w] = setup.uvw(i, j);
            if w <= 0.0 {
                continue;
            }
            let (u, v) = (uw / w, vw / w);
            if setup.contains(u, v) && best.is_none_or(|(bw, _)| w > bw) {
                let c = match setup.vol {
                    Some(_) => {
                        let [a, b, c, w] = setup.uvrw(i, j);
                        [a / w, b / w, c / w]
                    }
                    None => [u, v, 0.0],
                };
                best = Some((w, c));
            }
        }
    }
    if let Some((_, c)) = best {
        return Some(c);
    }
    let n = setup.polygon_uv.len();
    if n == 0 || setup.vol.is_some() {
        return None;
    }
    let sum = setup.polygon_uv.iter().fold([0.0, 0.0], |a, q| [a[0] + q[0], a[1] + q[1]]);
    Some([sum[0] / n as f64, sum[1] / n as f64, 0.0]).filter(|c| c[0].is_finite() && c[1].is_finite())
}

/// The linear forms of a plane scaled to the hardware's integers (10.2): columns u, v, r
/// (r zero on a 2-D plane) share the shift `su`, W has its own `sw`.
struct Forms {
    /// `[UW, VW, RW, W]` rows i, j, 1, after re-anchoring.
    m: [[f64; 4]; 3],
    su: i32,
    sw: i32,
    /// Re-anchoring shifts of u, v, r (whole wrap periods).
    shifts: [f64; 3],
}

/// Re-anchors by whole periods so that the coordinates are near zero where the plane is
/// nearest the eye (the finest LOD, where absolute precision matters most), then picks the
/// shifts. `axes` are the wrap mode and log2 size of u, v (and r). `Ok(None)`: W is zero on
/// the whole screen, no fragment.
fn scale_forms(
    cfg: &AddrConfig,
    setup: &PlaneSetup,
    mut m: [[f64; 4]; 3],
    axes: &[(WrapMode, u32)],
    width: u32,
    height: u32,
) -> Result<Option<Forms>, DriverError> {
    let centre = anchor_point(setup, width, height);
    let mut shifts = [0.0f64; 3];
    for (axis, &(mode, log2)) in axes.iter().enumerate() {
        if let (Some(p), Some(c)) = (period(mode, log2), centre) {
            let k = (c[axis] / p).round();
            shifts[axis] = k * p;
            for row in m.iter_mut() {
                row[axis] -= shifts[axis] * row[3];
            }
        }
    }
    let corners =
        [(0.0, 0.0), ((width - 1) as f64, 0.0), (0.0, (height - 1) as f64), ((width - 1) as f64, (height - 1) as f64)];
    let col_max =
        |c: usize| corners.iter().map(|&(x, y)| (m[0][c] * x + m[1][c] * y + m[2][c]).abs()).fold(0.0f64, f64::max);
    let coef_max = |c: usize| m[0][c].abs().max(m[1][c].abs());
    let shift_for = |cols: &[usize]| -> Option<i32> {
        let acc = cols.iter().map(|&c| col_max(c)).fold(0.0f64, f64::max);
        let coef = cols.iter().map(|&c| coef_max(c)).fold(0.0f64, f64::max);
        let s_acc = fit_shift(acc, cfg.acc_bits - 2)?;
        Some(match fit_shift(coef, cfg.coef_bits - 1) {
            Some(s) => s_acc.min(s),
            None => s_acc,
        })
    };
    // W = 0 at the four screen corners means W = 0 on the whole screen (W is linear in the
    // pixel position): the plane's horizon covers the screen, as for a floor seen by a
    // 1x1 camera whose one pixel centre lies on it. W > 0 nowhere, so no fragment.
    if col_max(3) == 0.0 {
        return Ok(None);
    }
    let sw = shift_for(&[3]).ok_or_else(|| DriverError("plane's W form is not finite on the screen".into()))?;
    let su = shift_for(&[0, 1, 2]).unwrap_or(sw);
    Ok(Some(Forms { m, su, sw, shifts }))
}

/// The common exponent's per-plane field, `SU - SW + 2M - 1` (10.2), checked.
fn uv_shift_of(cfg: &AddrConfig, f: &Forms) -> Result<i32, DriverError> {
    let uv_shift = f.su - f.sw + 2 * cfg.mant_bits as i32 - 1;
    if !(-128..=127).contains(&uv_shift) {
        return Err(DriverError(format!("common exponent {uv_shift} outside the 8-bit uv_shift field")));
    }
    Ok(uv_shift)
}

/// The texture a plane samples and where it lives in texel memory.
#[derive(Clone, Copy, Debug)]
pub struct PlaneTexture<'a> {
    pub pyramid: &'a MipPyramid,
    pub wrap: [Wrap; 2],
    pub contour: bool,
    pub layout: Layout,
    /// Texel address of level 0.
    pub base: u64,
    /// Eq. 8's grid offsets `[d_u, d_v]` the texture was stored with (0 unless compressed).
    pub d: [u32; 2],
}

/// Programs one plane of a `width x height` screen.
pub fn plane_state(
    cfg: &AddrConfig,
    setup: &PlaneSetup,
    width: u32,
    height: u32,
    tex: &PlaneTexture,
) -> Result<DriverPlane, DriverError> {
    let PlaneTexture { pyramid, wrap, contour, layout, base, d } = *tex;
    let base_tex = pyramid.base();
    let log2_w = base_tex.width.trailing_zeros();
    let log2_h = base_tex.height.trailing_zeros();
    if log2_w > MAX_LOG2 || log2_h > MAX_LOG2 {
        return Err(DriverError(format!(
            "texture {}x{} exceeds 2^{MAX_LOG2} texels per side",
            base_tex.width, base_tex.height
        )));
    }
    let (wrap_u, wrap_v) = (wrap_code(wrap[0]), wrap_code(wrap[1]));
    let (level_base, _) = level_layout(cfg, log2_w, log2_h, layout, base);
    // A plane no pixel can see gets an all-zero matrix, which keeps its table entry
    // harmless: no fragment ever reaches it (docs/ARCHITECTURE.md section 8).
    let unseen = || {
        let state = PlaneState {
            log2_w,
            log2_h,
            wrap_u,
            wrap_v,
            contour,
            layout,
            d_u: d[0],
            d_v: d[1],
            level_base,
            cx2: width - 1,
            cy2: height - 1,
            ..Default::default()
        };
        Ok(DriverPlane { state, u_shift: 0.0, v_shift: 0.0, r_shift: 0.0 })
    };
    if setup.edge_on {
        return unseen();
    }
    let m4 = setup.m.map(|r| [r[0], r[1], 0.0, r[2]]);
    let Some(forms) = scale_forms(cfg, setup, m4, &[(wrap_u, log2_w), (wrap_v, log2_h)], width, height)? else {
        return unseen();
    };
    let uv_shift = uv_shift_of(cfg, &forms)?;
    let (m, su, sw, shifts) = (forms.m, forms.su, forms.sw, forms.shifts);
    let lod_exact = setup.lod_mode == LodMode::Exact;
    // F4 = 4 f^2 with F4_FRAC_BITS fraction bits; K takes log2 of the stored F4, so the
    // sum's scale 2^F4_FRAC_BITS cancels (log2 of the scaled sum is exactly F4_FRAC_BITS
    // more).
    let f4 = (4.0 * setup.focal * setup.focal * 2f64.powi(crate::F4_FRAC_BITS as i32)).round();
    if f4 >= 2f64.powi(cfg.s_bits() as i32 - 2) {
        return Err(DriverError(format!(
            "focal length {:.1} px too long for the exact-LOD sum (s_bits = {})",
            setup.focal,
            cfg.s_bits()
        )));
    }
    let l = cfg.lod_frac_bits as i32;
    let k_real = setup.l0 + 2.0 * sw as f64 + setup.lod_bias - if lod_exact { f4.log2() } else { 0.0 };
    let lod_k = (k_real * 2f64.powi(l)).round() as i64;
    let kmax = 1i64 << (LODK_INT_BITS as i32 - 1 + l);
    if !(-kmax..kmax).contains(&lod_k) || !k_real.is_finite() {
        return Err(DriverError(format!("LOD constant {k_real:.2} outside the {LODK_INT_BITS}-bit integer range")));
    }
    let state = PlaneState {
        au: scaled(m[0][0], su),
        bu: scaled(m[1][0], su),
        cu: scaled(m[2][0], su),
        av: scaled(m[0][1], su),
        bv: scaled(m[1][1], su),
        cv: scaled(m[2][1], su),
        aw: scaled(m[0][3], sw),
        bw: scaled(m[1][3], sw),
        cw: scaled(m[2][3], sw),
        uv_shift,
        lod_k,
        lod_exact,
        f4: f4 as u64,
        cx2: width - 1,
        cy2: height - 1,
        log2_w,
        log2_h,
        wrap_u,
        wrap_v,
        contour,
        layout,
        d_u: d[0],
        d_v: d[1],
        level_base,
        ..PlaneState::default()
    };
    Ok(DriverPlane { state, u_shift: shifts[0], v_shift: shifts[1], r_shift: 0.0 })
}

/// Programs a plane on a volume of stored size `2^log2[0] x 2^log2[1] x 2^log2[2]` bricked
/// at texel address `base` (docs/ARCHITECTURE.md 15.6, 15.7): u, v and r share the common
/// exponent, W its own shift as on a 2-D plane; the LOD fields stay 0 (a volume has no
/// MIP levels, S3 ignores them); the layout field is Morton, whose bank function the bricked
/// lines take (15.2).
pub fn volume_plane_state(
    cfg: &AddrConfig,
    setup: &PlaneSetup,
    width: u32,
    height: u32,
    log2: [u32; 3],
    wrap: [Wrap; 3],
    base: u64,
) -> Result<DriverPlane, DriverError> {
    if let Some(a) = (0..3).find(|&a| log2[a] > tex_volume::brick::MAX_LOG2) {
        return Err(DriverError(format!(
            "volume side 2^{} along {} exceeds 2^{}",
            log2[a],
            ["x", "y", "z"][a],
            tex_volume::brick::MAX_LOG2
        )));
    }
    let wraps = wrap.map(wrap_code);
    let mut level_base = [0u32; LEVELS];
    level_base[0] = base as u32;
    let mut state = PlaneState {
        log2_w: log2[0],
        log2_h: log2[1],
        log2_d: log2[2],
        wrap_u: wraps[0],
        wrap_v: wraps[1],
        wrap_r: wraps[2],
        layout: Layout::Morton,
        volume: true,
        level_base,
        cx2: width - 1,
        cy2: height - 1,
        ..PlaneState::default()
    };
    let Some(m4) = setup.vol.filter(|_| !setup.edge_on) else {
        return Ok(DriverPlane { state, u_shift: 0.0, v_shift: 0.0, r_shift: 0.0 });
    };
    let axes = [(wraps[0], log2[0]), (wraps[1], log2[1]), (wraps[2], log2[2])];
    let Some(f) = scale_forms(cfg, setup, m4, &axes, width, height)? else {
        return Ok(DriverPlane { state, u_shift: 0.0, v_shift: 0.0, r_shift: 0.0 });
    };
    state.uv_shift = uv_shift_of(cfg, &f)?;
    let (m, su, sw) = (f.m, f.su, f.sw);
    [state.au, state.bu, state.cu] = [0, 1, 2].map(|r| scaled(m[r][0], su));
    [state.av, state.bv, state.cv] = [0, 1, 2].map(|r| scaled(m[r][1], su));
    [state.ar, state.br, state.cr] = [0, 1, 2].map(|r| scaled(m[r][2], su));
    [state.aw, state.bw, state.cw] = [0, 1, 2].map(|r| scaled(m[r][3], sw));
    Ok(DriverPlane { state, u_shift: f.shifts[0], v_shift: f.shifts[1], r_shift: f.shifts[2] })
}

/// Writes volume `vol` bricked at `base` with `T = cfg.tile_bits`; returns the texels it
/// occupies (whole lines, padding included). The layout is
/// `tex_volume::brick::BrickLayout`, the one `voxel_address` computes. An RGBT8 voxel is
/// its texel; a scalar voxel `s` the texel `[s, s, s, s]` (15.9).
fn store_volume(
    cfg: &AddrConfig,
    vol: &tex_volume::Volume,
    base: u64,
    memory: &mut Vec<Rgbt>,
) -> Result<u64, DriverError> {
    let bl = tex_volume::brick::BrickLayout::new(cfg.tile_bits, vol.log2()).map_err(|e| DriverError(e.to_string()))?;
    let used = bl.lines() * bl.line_texels() as u64;
    if base + used > 1u64 << cfg.addr_bits.min(40) {
        return Err(DriverError("volumes do not fit the texel address space".into()));
    }
    memory.resize((base + used) as usize, [0; 4]);
    let [nx, ny, nz] = vol.dims();
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                memory[bl.address(base, x, y, z, cfg.addr_bits) as usize] = match vol.scalar_at(x, y, z) {
                    Some(s) => [s; 4],
                    None => vol.rgbt_at(x, y, z),
                };
            }
        }
    }
    Ok(used)
}

/// Texel memory holding every texture of a scene, and each plane's programmed state.
#[derive(Clone, Debug)]
pub struct ProgrammedScene {
    pub planes: Vec<DriverPlane>,
    /// Texel memory, indexed by texel address. Lines of compressed textures hold their
    /// decoded texels (what a fill decompresses), so the functional pipeline sees exactly
    /// what the cache does.
    pub memory: Vec<Rgbt>,
    /// The TC1 bytes of every compressed line, by line address (texel address >> 6).
    pub tc1: std::collections::BTreeMap<u64, [u8; tex_texture::tc1::LINE_BYTES]>,
    /// The classification table's entries (RGBT, R in the low byte), entry 0 first: the
    /// table of the scene's scalar volumes (15.9); empty when no plane classifies.
    pub class_table: Vec<u32>,
    /// Per compressed texture (scene texture index): eq. 8's grid offsets `[d_u, d_v]` the
    /// encoder chose, and the squared colour error of its TC1 texels with them and with
    /// `d = 0` (summed over R, G, B and every stored texel).
    pub compressed: Vec<CompressedTexture>,
}

impl ProgrammedScene {
    /// `scene` with every compressed texture as the memory holds it, decoded; `None` when
    /// none is compressed. The f64 reference filters this scene to measure the unit's own
    /// error (docs/ARCHITECTURE.md 2): TC1's loss is the asset's, reported apart.
    pub fn held_scene(&self, scene: &LoadedScene) -> Option<LoadedScene> {
        if self.compressed.is_empty() {
            return None;
        }
        let mut held = scene.clone();
        for c in &self.compressed {
            held.pyramids[c.texture] = c.decoded.clone();
        }
        Some(held)
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompressedTexture {
    pub texture: usize,
    pub d: [u32; 2],
    pub sq_error: u64,
    pub sq_error_d0: u64,
    /// Texels stored (all levels, padding included).
    pub texels: u64,
    /// Every level as the memory holds it, decoded: what the unit filters, and so what the
    /// f64 reference filters to measure the unit's own error (docs/ARCHITECTURE.md 2).
    pub decoded: MipPyramid,
}

/// Lays out the scene's textures (in name order, each on a line of at least 64 texels) and
/// programs every plane.
pub fn program_scene(cfg: &AddrConfig, scene: &LoadedScene, layout: Layout) -> Result<ProgrammedScene, DriverError> {
    if scene.scene.planes.len() > 1 << cfg.plane_bits {
        return Err(DriverError(format!(
            "{} planes, the plane table holds {}",
            scene.scene.planes.len(),
            1 << cfg.plane_bits
        )));
    }
    let mut bases = Vec::with_capacity(scene.pyramids.len());
    let mut offsets = Vec::with_capacity(scene.pyramids.len());
    let mut memory: Vec<Rgbt> = Vec::new();
    let mut tc1 = std::collections::BTreeMap::new();
    let mut compressed_list = Vec::new();
    for (ti, pyr) in scene.pyramids.iter().enumerate() {
        let base = memory.len() as u64;
        let t = pyr.base();
        let (lw, lh) = (t.width.trailing_zeros(), t.height.trailing_zeros());
        let (lb, used) = level_layout(cfg, lw, lh, layout, base);
        if base + used > 1u64 << cfg.addr_bits.min(40) {
            return Err(DriverError("textures do not fit the texel address space".into()));
        }
        // Each texture starts on a line (64 texels at least: a TC1 line).
        let end = (base + used).next_multiple_of(cfg.line_texels().max(64)) as usize;
        memory.resize(end, [0; 4]);
        let probe = PlaneState { log2_w: lw, log2_h: lh, layout, level_base: lb, ..Default::default() };
        let mut d = [0, 0];
        let compressed = scene.scene.compressed.contains(&scene.texture_names[ti]);
        if compressed {
            if layout == Layout::Linear || cfg.tile_bits != 3 {
                return Err(DriverError(
                    "compressed textures need the tiled or Morton layout with 8x8-texel lines (tile_bits 3)".into(),
                ));
            }
            // Eq. 8's grid offsets: the encoder tries the 16 positions of the 4x4 block grid
            // against the texel grid and keeps the one with the least squared error.
            let mut best: Option<(u64, [u32; 2])> = None;
            let mut err_d0 = 0;
            for dv in 0..4 {
                for du in 0..4 {
                    let p = PlaneState { d_u: du, d_v: dv, ..probe.clone() };
                    store_texture(cfg, pyr, &p, &mut memory);
                    let (_, err) = compress_lines(&mut memory[base as usize..end], layout, false);
                    if (du, dv) == (0, 0) {
                        err_d0 = err;
                    }
                    if best.is_none_or(|(e, _)| err < e) {
                        best = Some((err, [du, dv]));
                    }
                }
            }
            let (err, best_d) = best.expect("16 candidates");
            d = best_d;
            compressed_list.push(CompressedTexture {
                texture: ti,
                d,
                sq_error: err,
                sq_error_d0: err_d0,
                texels: end as u64 - base,
                decoded: MipPyramid { levels: vec![] },
            });
        }
        let p = PlaneState { d_u: d[0], d_v: d[1], ..probe };
        store_texture(cfg, pyr, &p, &mut memory);
        if compressed {
            let (lines, _) = compress_lines(&mut memory[base as usize..end], layout, true);
            for (k, bytes) in lines.into_iter().enumerate() {
                tc1.insert(base / 64 + k as u64, bytes);
            }
            if let Some(c) = compressed_list.last_mut() {
                c.decoded = load_texture(cfg, pyr, &p, &memory);
            }
        }
        bases.push(base);
        offsets.push(d);
    }
    // Volumes after the textures, each on a line of its own. The scalar ones share the
    // pipeline's one classification table.
    let mut volume_bases = Vec::with_capacity(scene.volumes.len());
    let mut class_table: Vec<u32> = Vec::new();
    for (vi, vol) in scene.volumes.iter().enumerate() {
        if let Some(t) = vol.table() {
            let words: Vec<u32> = t.0.iter().map(|e| u32::from_le_bytes(*e)).collect();
            if !class_table.is_empty() && class_table != words {
                return Err(DriverError(format!(
                    "volumes.{}: a second post-classified volume with another table (the pipeline has one)",
                    scene.volume_names[vi]
                )));
            }
            class_table = words;
        }
        let base = (memory.len() as u64).next_multiple_of(cfg.line_texels());
        store_volume(cfg, vol, base, &mut memory)?;
        volume_bases.push(base);
    }
    let mut planes = Vec::with_capacity(scene.scene.planes.len());
    for (k, spec) in scene.scene.planes.iter().enumerate() {
        if let Some(vi) = scene.plane_volume[k] {
            let wrap = [spec.wrap[0], spec.wrap[1], spec.wrap_r.unwrap_or_default()];
            let log2 = scene.volumes[vi].log2();
            let mut dp =
                volume_plane_state(cfg, &scene.setups[k], scene.width(), scene.height(), log2, wrap, volume_bases[vi])
                    .map_err(|e| DriverError(format!("planes[{k}]: {e}")))?;
            // A scalar volume is post-classified (15.9): the table after the ALU.
            dp.state.classify = scene.volumes[vi].is_scalar();
            planes.push(dp);
            continue;
        }
        let ti = scene.plane_texture[k];
        let tex = PlaneTexture {
            pyramid: &scene.pyramids[ti],
            wrap: spec.wrap,
            contour: spec.contour,
            layout,
            base: bases[ti],
            d: offsets[ti],
        };
        let dp = plane_state(cfg, &scene.setups[k], scene.width(), scene.height(), &tex)
            .map_err(|e| DriverError(format!("planes[{k}]: {e}")))?;
        planes.push(dp);
    }
    Ok(ProgrammedScene { planes, memory, tc1, class_table, compressed: compressed_list })
}

/// Writes every level of `pyr` into `memory` at the addresses plane `p` gives them.
fn store_texture(cfg: &AddrConfig, pyr: &MipPyramid, p: &PlaneState, memory: &mut [Rgbt]) {
    for (l, tex) in pyr.levels.iter().enumerate() {
        for y in 0..tex.height {
            for x in 0..tex.width {
                let a = crate::texel_address(cfg, p, l as u32, x, y) as usize;
                memory[a] = tex.texels[(y * tex.width + x) as usize];
            }
        }
    }
}

/// The texture of `pyr`'s shape as `memory` holds it (the inverse of [`store_texture`]).
fn load_texture(cfg: &AddrConfig, pyr: &MipPyramid, p: &PlaneState, memory: &[Rgbt]) -> MipPyramid {
    let levels = pyr
        .levels
        .iter()
        .enumerate()
        .map(|(l, tex)| {
            let mut t = tex.clone();
            for y in 0..tex.height {
                for x in 0..tex.width {
                    let a = crate::texel_address(cfg, p, l as u32, x, y) as usize;
                    t.texels[(y * tex.width + x) as usize] = memory[a];
                }
            }
            t
        })
        .collect();
    MipPyramid { levels }
}

/// TC1-encodes whole lines of `texels` (64-aligned); returns the lines' bytes and the
/// squared error of the decoded texels; `write` replaces the texels by the decoded ones.
fn compress_lines(texels: &mut [Rgbt], layout: Layout, write: bool) -> (Vec<[u8; tex_texture::tc1::LINE_BYTES]>, u64) {
    use tex_texture::tc1;
    let morton = layout == Layout::Morton;
    let mut lines = Vec::with_capacity(texels.len() / 64);
    let mut err = 0u64;
    for line in texels.chunks_exact_mut(64) {
        let mut square = [[0u8; 4]; 64];
        for (o, t) in line.iter().enumerate() {
            square[tc1::line_position(o, morton)] = *t;
        }
        let bytes = tc1::encode_line(&square);
        for (o, t) in line.iter_mut().enumerate() {
            let dec = tc1::decode_line_texel(&bytes, tc1::line_position(o, morton));
            err += (0..3).map(|c| (dec[c] as i64 - t[c] as i64).pow(2) as u64).sum::<u64>();
            if write {
                *t = dec;
            }
        }
        lines.push(bytes);
    }
    (lines, err)
}

/// A plane in viewer coordinates with no texture name (the texture is bound separately).
pub(crate) fn spec(
    polygon: Vec<[f64; 3]>,
    u_axis: [f64; 3],
    v_axis: [f64; 3],
    anchor: [f64; 3],
    texels_per_unit: f64,
    wrap: [Wrap; 2],
    contour: bool,
) -> tex_scene::format::PlaneSpec {
    tex_scene::format::PlaneSpec {
        name: String::new(),
        polygon,
        u_axis,
        v_axis,
        anchor,
        texels_per_unit,
        texture: String::new(),
        wrap,
        contour,
        blend: false,
        wrap_r: None,
        texel_map: None,
    }
}

/// Realistic planes for co-simulation and tests, without a scene file: a floor to the
/// horizon (exact LOD, repeat), a wall seen close (contour, clamp, Z^2 LOD), a grazing side
/// wall (mirror, linear layout) and a plane far from the texture origin (Morton layout,
/// grid offsets 3, 1).
pub fn sample_planes(cfg: &AddrConfig) -> Vec<PlaneState> {
    use tex_scene::format::Camera;
    let cam = Camera { width: 640, height: 480, fov_y_deg: 60.0 };
    let planes = [
        (
            spec(
                vec![[-50.0, -1.0, 0.5], [50.0, -1.0, 0.5], [50.0, -1.0, 400.0], [-50.0, -1.0, 400.0]],
                [1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, -1.0, 0.0],
                64.0,
                [Wrap::Repeat; 2],
                false,
            ),
            LodMode::Exact,
            8,
            8,
            Layout::Tiled,
        ),
        (
            spec(
                vec![[-2.0, -1.0, 6.0], [2.0, -1.0, 6.0], [2.0, 1.0, 6.0]],
                [1.0, 0.0, 0.0],
                [0.0, -1.0, 0.0],
                [-2.0, 1.0, 6.0],
                12.0,
                [Wrap::Clamp; 2],
                true,
            ),
            LodMode::Z2,
            6,
            5,
            Layout::Tiled,
        ),
        (
            spec(
                vec![[-4.0, -1.0, 0.5], [-4.0, 3.0, 0.5], [-4.0, 3.0, 300.0]],
                [0.0, 0.0, 1.0],
                [0.0, -1.0, 0.0],
                [-4.0, 3.0, 0.0],
                32.0,
                [Wrap::Mirror, Wrap::Repeat],
                false,
            ),
            LodMode::Exact,
            7,
            7,
            Layout::Linear,
        ),
        (
            spec(
                vec![[-3.0, -2.0, 10.0], [3.0, -2.0, 10.0], [3.0, 2.0, 10.0]],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [-2.56e6, 0.0, 10.0],
                1.0,
                [Wrap::Repeat; 2],
                false,
            ),
            LodMode::Exact,
            8,
            8,
            Layout::Morton,
        ),
    ];
    let mut out = Vec::new();
    let mut base = 0u64;
    for (s, mode, lw, lh, layout) in planes {
        let setup = PlaneSetup::new(&cam, mode, 0.0, &s);
        let tex = tex_texture::Texture::new(1 << lw, 1 << lh, [0; 4]).expect("small texture");
        let pyr = MipPyramid::build(tex).expect("power of two");
        // The Morton plane also carries grid offsets (as a compressed texture would).
        let d = if layout == Layout::Morton { [3, 1] } else { [0, 0] };
        let tex = PlaneTexture { pyramid: &pyr, wrap: s.wrap, contour: s.contour, layout, base, d };
        if let Ok(dp) = plane_state(cfg, &setup, cam.width, cam.height, &tex) {
            out.push(dp.state);
        }
        base += 1 << 20;
    }
    out
}
