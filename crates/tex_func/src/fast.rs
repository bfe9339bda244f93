//! The fast functional path: the same bits as [`crate::pipeline`] (address generator,
//! texel memory, trilinear ALU, contour unit, classification table), computed the way a
//! software sampler would rather than stage by stage.
//!
//! The reference path ([`tex_addr_gen::addr_gen`] then [`crate::pipeline::shade`]) mirrors
//! the RTL's stages: each stage function takes the whole configuration, looks its tables up
//! through a thread-local cache, and works in `i128` so that every width the configuration
//! accepts is exact. That is what makes it a trustworthy oracle, and slow: about 200 ns a
//! sample (docs/ARCHITECTURE.md section 11, "The fast functional path"). Here:
//!
//! - everything that depends only on the configuration or the plane (tables, masks, level
//!   sizes, grid offsets, level bases) is hoisted into [`Fast`] once per scene;
//! - the linear forms are formed in wrapping 64-bit arithmetic: eq. 1's accumulators wrap at
//!   `acc_bits <= 62`, so the low 64 bits of the exact sum decide them, and so does every
//!   later step up to the products `P = acc * r` (in `i128`, they need up to 93 bits; the
//!   level coordinates are taken in i64 once `P >> (s-1)` fits, [`CoordK`]);
//! - a texel address is the sum of a u part and a v part for every layout (tiled, linear,
//!   Morton: section 10.3's bit fields of u and v never overlap), so a quad costs two axis
//!   offsets per axis instead of four whole addresses;
//! - the ALU runs its four channels as lanes of `u32` when every intermediate fits: texel
//!   memory holds 8-bit channels, so a stage's value is below `255 * 2^(guard + weight)`
//!   (or `+ lod_frac`) and `8 + guard + max(weight, lod_frac) <= 32` is enough (the default
//!   is 20); wider configurations use [`tex_trilinear::trilinear`] itself. The lanes are
//!   what the compiler vectorises;
//! - [`Fast::run`] takes the fragments in blocks of [`BLOCK`] of one plane (windows of 64
//!   are sorted by plane, since a rasteriser interleaves a pixel's layers; a plane's short
//!   tail is a block padded with a repeat of its first fragment): stages 1 to 5 for a
//!   window's blocks at once (`Fast::fronts`: `Fast::front8` across the lanes, and
//!   `front8_avx2` in AVX2 registers), exact where the widths allow, then per block S5's
//!   wraps, S6's address parts, the texel reads and the ALU (`Fast::back`: `u32` lane
//!   loops, or on AVX2 `back_avx2`, its ALU in 16-bit lanes, `alu16`, and the coarse level
//!   skipped where gamma is 0 in every lane); a lane outside the vector forms' bounds goes
//!   through the scalar form, and a fragment left out of the sort goes alone;
//! - on x86-64 with AVX2, BMI2 and LZCNT (detected at run time) the loop is compiled for
//!   them; elsewhere the same code runs on the baseline target. Integer code only (the f64
//!   steps are exact conversions), so both give the same bits;
//! - [`Fast::run_threads`] splits the fragments across threads, each writing its own slice.
//!
//! Volume planes (section 15.6) and coordinate fragments (15.10) are not on this path: a
//! volume plane's fragments go through the reference functions, fragment by fragment, so
//! the output is always the reference's. The property test
//! (`crates/tex_func/tests/fast_exact.rs`) holds the two paths equal, every output bit, on
//! random scenes and configurations, and [`Fast::front8_agrees`] the vector forms of stages
//! 1 to 5 to the scalar one across every shift.

// Lane loops index several arrays in step, `for l in 0..N`: the form the vectoriser reads.
#![allow(clippy::needless_range_loop)]

use crate::pipeline::PipeConfig;
use tex_addr_gen::driver::{DriverPlane, ProgrammedScene};
use tex_addr_gen::{spread16, tables, wrap, AddrOut, CoordK, Layout, LevelGeom, PlaneState, Probe, WrapMode};
use tex_scene::Fragment;
use tex_trilinear::AluConfig;

fn mask64(bits: u32) -> u64 {
    if bits >= 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    }
}

/// A programmed scene, hoisted for the fast path. Borrowing the scene's texel memory and
/// plane table, it holds only per-plane constants and the two small tables.
pub struct Fast<'a> {
    cfg: PipeConfig,
    recip: Vec<u32>,
    log2: Vec<u32>,
    planes: &'a [DriverPlane],
    memory: &'a [tex_texture::Rgbt],
    table: &'a [u32],
    /// The ALU's channels fit `u32` lanes.
    lanes32: bool,
    /// Blocks of [`BLOCK`] fragments of one plane run stages 5 and 6, the texel reads and the
    /// ALU lane by lane ([`Fast::back`]): the ALU fits `u32` lanes and every shift of a
    /// texel address part is below 32, so `u32` arithmetic gives the address's low 32 bits.
    blocks: bool,
    /// The blocks' back end runs in AVX2 registers (`back_avx2`), its ALU in 16-bit lanes
    /// (`alu16`): `weight_bits` and `lod_frac_bits` at most 15 and `guard_bits` 1 to 6, the
    /// bounds under which `alu16`'s products are exact.
    alu16: bool,
    /// The blocks run stages 1 to 5 step by step across the lanes ([`Fast::front8`]): the
    /// accumulators and the LOD sum are below 2^51, the mantissas at most 24 bits, the
    /// reciprocal table's entries below 2^M; and, for `front8_avx2`'s i32 LOD lanes, the
    /// log2 entries below 2^24, at most 16 LOD fraction bits and LOD widths of at most 31,
    /// and at most 28 weight bits (its coordinates' bias).
    front8: bool,
    /// Each plane's A and B coefficients fit i32 (as `coef_bits` <= 32 fields do) and its
    /// LOD centre is below 2^20: [`Fast::front8`] multiplies them in 32 x 32-bit products;
    /// and its `lod_k` is below 2^30, so that `front8_avx2`'s LOD sum stays below 2^31.
    coef32: Vec<bool>,
    /// Each plane's eq. 1 sums stay inside `acc_bits` (signed) at every `x, y` below
    /// `2^x_bits`: `front8_avx2` skips their sign extension.
    nowrap: Vec<bool>,
    /// Every texel address each plane's levels can form lies below both the memory's length
    /// and `2^addr_bits`: `back_avx2` reads with no mask and no bound check.
    inside: Vec<bool>,
    k: Consts,
}

/// The configuration's masks, shifts and bounds, formed once: the front reads them from
/// one small struct instead of re-deriving them from the widths each fragment.
#[derive(Clone, Copy, Debug)]
struct Consts {
    xm: u64,
    /// `64 - acc_bits`: the accumulators' sign extension.
    acc_sh: u32,
    mant_bits: u32,
    recip_sh: u32,
    recip_mask: u32,
    s_mask: u64,
    lodr_lo: i64,
    lodr_hi: i64,
    lod_lo: i64,
    lod_hi: i64,
    lod_mask: u64,
    lod_frac: u32,
    lod_frac_mask: u64,
    nr: bool,
    weight_bits: u32,
    coord: CoordK,
}

/// Fragments of one block: eight `u32` lanes fill an AVX2 register.
pub const BLOCK: usize = 8;
/// Fragments that [`Fast::run`] sorts into blocks by plane at a time (a bit each in a `u64`).
const WINDOW: usize = 64;
/// Planes a window looks for blocks of; fragments of further planes go one by one.
const MAX_PASSES: u32 = 8;

/// A block's fragments after stage 5's coordinates: per level (0 fine, 1 coarse) the
/// level, the unwrapped indices and the weights; gamma and the LOD output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Front8 {
    lvl: [[u32; BLOCK]; 2],
    iu: [[i32; BLOCK]; 2],
    iv: [[i32; BLOCK]; 2],
    alpha: [[u32; BLOCK]; 2],
    beta: [[u32; BLOCK]; 2],
    gamma: [u32; BLOCK],
    lod: [u32; BLOCK],
}

/// A window's blocks of pixels and their fronts ([`Fast::fronts`]).
struct Scratch {
    xy: [[[u32; BLOCK]; 2]; WINDOW / BLOCK],
    fr: [Front8; WINDOW / BLOCK],
}

/// Where a window's blocks take their pixels from: arrays of x and y, or (a window all on
/// one plane, in order) the fragments themselves, whose x and y `front8_avx2` loads as one
/// 64-bit word where they are adjacent ([`XY_PAIR`]).
#[derive(Clone, Copy)]
enum Src<'s> {
    Xy(&'s [[[u32; BLOCK]; 2]]),
    Frags(&'s [Fragment]),
}

impl Src<'_> {
    /// Block `b`'s x and y lanes.
    #[inline(always)]
    fn block(&self, b: usize) -> [[u32; BLOCK]; 2] {
        match self {
            Src::Xy(xy) => xy[b],
            Src::Frags(f) => {
                let mut o = [[0; BLOCK]; 2];
                for l in 0..BLOCK {
                    o[0][l] = f[BLOCK * b + l].x;
                    o[1][l] = f[BLOCK * b + l].y;
                }
                o
            }
        }
    }

    /// Lane `l` of block `b`.
    #[inline(always)]
    fn at(&self, b: usize, l: usize) -> (u32, u32) {
        match self {
            Src::Xy(xy) => (xy[b][0][l], xy[b][1][l]),
            Src::Frags(f) => (f[BLOCK * b + l].x, f[BLOCK * b + l].y),
        }
    }
}

/// A fragment's y follows its x in memory, so that one 64-bit load reads both.
const XY_PAIR: bool = std::mem::offset_of!(Fragment, y) == std::mem::offset_of!(Fragment, x) + 4;

/// A planar fragment after stages 1 to 4 ([`Fast::front`]).
#[derive(Clone, Copy, Debug)]
struct Front {
    fine: u32,
    coarse: u32,
    gamma: u32,
    lod_o: u32,
    lod_raw: i64,
    pu: i128,
    pv: i128,
    /// Section 10.5's shift of level 0.
    sh: i32,
}

/// The largest texel address, before the `addr_bits` mask, that a planar plane's levels
/// form: the offsets grow with su and sv in every layout, so a level's is at
/// `su = 2^lw - 1`, `sv = 2^lh - 1`.
fn plane_top(p: &PlaneState, a: &tex_addr_gen::AddrConfig) -> u64 {
    (0..=p.last_level()).map(|l| level_top(&LevelGeom::of(p, l), a.tile_bits, p.layout)).max().unwrap_or(0)
}

/// The largest address of one level, [`plane_top`]'s term.
fn level_top(g: &LevelGeom, t: u32, layout: Layout) -> u64 {
    g.base + g.off_u(t, layout, g.wm.wrapping_add(g.du) & g.wm) + g.off_v(t, layout, g.hm.wrapping_add(g.dv) & g.hm)
}

/// [`Fast::inside`] of one plane: a planar plane whose every address is below both the
/// memory's `len` and `2^addr_bits` (so the mask is the identity and every read is in).
fn plane_inside(p: &PlaneState, a: &tex_addr_gen::AddrConfig, len: usize) -> bool {
    !p.volume && plane_top(p, a) < (len as u64).min(1u64 << a.addr_bits.min(63))
}

/// The texel at `addr` as one little-endian word (R in the low byte); beyond the
/// memory, 0.
#[inline(always)]
fn texel_word(memory: &[tex_texture::Rgbt], addr: u32) -> u32 {
    match memory.get(addr as usize) {
        Some(t) => u32::from_le_bytes(*t),
        None => 0,
    }
}

/// Eq. 1's accumulator `a x + b y + c`, its low `64 - sh` bits sign-extended.
#[inline(always)]
fn lin(a: i64, b: i64, c: i64, x: i64, y: i64, sh: u32) -> i64 {
    let v = a.wrapping_mul(x).wrapping_add(b.wrapping_mul(y)).wrapping_add(c);
    (v << sh) >> sh
}

/// The texel at `addr` as four `u32` channels; beyond the memory, 0. (Loops and plain
/// functions, not closures, on the hot path: a closure does not take `run_avx2`'s target
/// features, and `array::map` was left as a call.)
#[inline(always)]
fn texel_u32(memory: &[tex_texture::Rgbt], addr: u32) -> [u32; 4] {
    match memory.get(addr as usize) {
        Some(t) => [t[0] as u32, t[1] as u32, t[2] as u32, t[3] as u32],
        None => [0; 4],
    }
}

/// `round_s(x)` on a `u32` lane (the caller guarantees `x + 2^(s-1)` fits).
#[inline(always)]
fn rs32(x: u32, s: u32) -> u32 {
    if s == 0 {
        x
    } else {
        (x + (1 << (s - 1))) >> s
    }
}

/// `a*2^wb + w*(b - a)` on `u32` lanes: exact whenever the true value fits, as the
/// wrapping terms cancel modulo 2^32.
#[inline(always)]
fn lerp4(a: [u32; 4], b: [u32; 4], w: u32, wb: u32) -> [u32; 4] {
    let mut o = [0u32; 4];
    for c in 0..4 {
        o[c] = (a[c] << wb).wrapping_add(w.wrapping_mul(b[c])).wrapping_sub(w.wrapping_mul(a[c]));
    }
    o
}

#[inline(always)]
fn round4(x: [u32; 4], s: u32) -> [u32; 4] {
    let mut o = x;
    for v in &mut o {
        *v = rs32(*v, s);
    }
    o
}

impl<'a> Fast<'a> {
    /// Hoists `programmed` (the scene in texel memory, [`tex_addr_gen::driver::program_scene`]
    /// with `cfg.addr` and `cfg.layout`) for the fast path.
    pub fn new(cfg: &PipeConfig, programmed: &'a ProgrammedScene) -> Fast<'a> {
        let a = &cfg.addr;
        let recip: Vec<u32> = (0..1u32 << a.recip_table_bits).map(|k| tables::recip_entry(a, k)).collect();
        let log2: Vec<u32> = (0..1u32 << a.log_table_bits).map(|k| tables::log2_entry(a, k)).collect();
        let alu = &cfg.alu;
        let lanes32 = 8 + alu.guard_bits + alu.weight_bits.max(alu.lod_frac_bits) <= 32;
        let t = a.tile_bits;
        // The largest shift of an address part is `lw + t` (tiled v), `2 min(lw, lh)` (Morton).
        let blocks = lanes32
            && a.addr_bits <= 32
            && programmed.planes.iter().all(|d| d.state.volume || d.state.last_level() + 2 * t < 32);
        let lodr = a.lodr_bits();
        let lb = a.lod_bits();
        let k = Consts {
            xm: mask64(a.x_bits),
            acc_sh: 64 - a.acc_bits,
            mant_bits: a.mant_bits,
            recip_sh: a.mant_bits - 1 - a.recip_table_bits,
            recip_mask: mask64(a.recip_table_bits) as u32,
            s_mask: mask64(a.s_bits()),
            lodr_lo: -(1i64 << (lodr - 1)),
            lodr_hi: (1i64 << (lodr - 1)) - 1,
            lod_lo: -(1i64 << (lb - 1)),
            lod_hi: (1i64 << (lb - 1)) - 1,
            lod_mask: mask64(lb),
            lod_frac: a.lod_frac_bits,
            lod_frac_mask: mask64(a.lod_frac_bits),
            nr: a.nr_iters == 1,
            weight_bits: a.weight_bits,
            coord: CoordK::of(a),
        };
        let front8 = blocks
            && a.acc_bits <= 51
            && a.s_bits() <= 51
            && a.mant_bits <= 24
            && recip.iter().all(|&r| (r as u64) < 1u64 << a.mant_bits)
            && log2.iter().all(|&l| l < 1 << 24)
            && a.lod_frac_bits <= 16
            && lodr <= 31
            && lb <= 31
            && a.weight_bits <= 28;
        let fits = |v: i64| v as i32 as i64 == v;
        let coef32 = programmed
            .planes
            .iter()
            .map(|d| {
                let p = &d.state;
                [p.au, p.bu, p.av, p.bv, p.aw, p.bw].into_iter().all(fits)
                    && p.cx2 < 1 << 20
                    && p.cy2 < 1 << 20
                    && p.lod_k.unsigned_abs() < 1 << 30
            })
            .collect();
        let nowrap = programmed
            .planes
            .iter()
            .map(|d| {
                let p = &d.state;
                let xm = mask64(a.x_bits) as i128;
                let sum = |ka: i64, kb: i64, kc: i64| {
                    (ka as i128).abs() * xm + (kb as i128).abs() * xm + (kc as i128).abs() < 1i128 << (a.acc_bits - 1)
                };
                sum(p.au, p.bu, p.cu) && sum(p.av, p.bv, p.cv) && sum(p.aw, p.bw, p.cw)
            })
            .collect();
        let inside = programmed.planes.iter().map(|d| plane_inside(&d.state, a, programmed.memory.len())).collect();
        let alu16 = lanes32
            && alu.weight_bits <= 15
            && (1..=15).contains(&alu.lod_frac_bits)
            && (1..=6).contains(&alu.guard_bits);
        Fast {
            alu16,
            front8,
            coef32,
            nowrap,
            inside,
            k,
            cfg: *cfg,
            recip,
            log2,
            planes: &programmed.planes,
            memory: &programmed.memory,
            table: &programmed.class_table,
            lanes32,
            blocks,
        }
    }

    /// `LOG2(z)` of section 10.4 with the hoisted table: the address generator's own.
    #[inline(always)]
    fn log2_fixed(&self, z: u64) -> i64 {
        tex_addr_gen::log2_fixed_with(&self.cfg.addr, &self.log2, z)
    }

    /// Section 10.5's level coordinate, `(P + 2^(s-1) - 2^(s+W-1)) >> s` saturated: the
    /// address generator's own (it computes in 64 bits).
    #[inline(always)]
    fn level_coord(&self, pw: i128, shift: i32) -> i128 {
        self.k.coord.level_coord(pw, shift) as i128
    }

    /// The four addresses and the weights of one level (`shift` its section 10.5 shift),
    /// and its unwrapped coordinates.
    #[inline(always)]
    fn level(&self, p: &PlaneState, level: u32, pu: i128, pv: i128, shift: i32, addr: &mut [u32]) -> [i128; 4] {
        let w = self.cfg.addr.weight_bits;
        let lv = &LevelGeom::of(p, level);
        let t = self.cfg.addr.tile_bits;
        let vu = self.level_coord(pu, shift);
        let vv = self.level_coord(pv, shift);
        let (iu, iv) = ((vu >> w) as i64, (vv >> w) as i64);
        let alpha = (vu as u64 & mask64(w)) as u32;
        let beta = (vv as u64 & mask64(w)) as u32;
        let u0 = lv.off_u(t, p.layout, wrap(iu, lv.lw, p.wrap_u));
        let u1 = lv.off_u(t, p.layout, wrap(iu + 1, lv.lw, p.wrap_u));
        let v0 = lv.off_v(t, p.layout, wrap(iv, lv.lh, p.wrap_v));
        let v1 = lv.off_v(t, p.layout, wrap(iv + 1, lv.lh, p.wrap_v));
        let m = mask64(self.cfg.addr.addr_bits);
        let b = lv.base;
        addr[0] = ((b + u0 + v0) & m) as u32;
        addr[1] = ((b + u1 + v0) & m) as u32;
        addr[2] = ((b + u0 + v1) & m) as u32;
        addr[3] = ((b + u1 + v1) & m) as u32;
        [alpha as i128, beta as i128, vu, vv]
    }

    /// [`tex_addr_gen::addr_gen`] of pixel `(x, y)` on `plane`, the same bits.
    #[inline(always)]
    pub fn addr(&self, plane: usize, x: u32, y: u32) -> AddrOut {
        self.addr_probe(plane, x, y).0
    }

    /// [`tex_addr_gen::addr_gen_probe`] of pixel `(x, y)` on `plane`, the same bits.
    #[inline(always)]
    pub fn addr_probe(&self, plane: usize, x: u32, y: u32) -> (AddrOut, Probe) {
        let p = &self.planes[plane].state;
        if p.volume {
            return tex_addr_gen::addr_gen_probe(&self.cfg.addr, p, x, y);
        }
        let f = self.front(p, x, y);
        let mut addr = [0u32; 8];
        let [alpha_f, beta_f, val_u, val_v] = self.level(p, f.fine, f.pu, f.pv, f.sh + f.fine as i32, &mut addr[..4]);
        let [alpha_c, beta_c, _, _] = self.level(p, f.coarse, f.pu, f.pv, f.sh + f.coarse as i32, &mut addr[4..]);
        let out = AddrOut {
            addr,
            alpha_f: alpha_f as u32,
            beta_f: beta_f as u32,
            alpha_c: alpha_c as u32,
            beta_c: beta_c as u32,
            gamma: f.gamma,
            lod: f.lod_o,
            fine: f.fine,
            coarse: f.coarse,
            contour: p.contour,
            classify: p.classify,
            layout: p.layout,
        };
        (out, Probe { val_u, val_v, val_r: 0, lod_raw: f.lod_raw })
    }

    /// Stages 1 to 4 of a planar fragment: everything before the level coordinates.
    #[inline(always)]
    fn front(&self, p: &PlaneState, x: u32, y: u32) -> Front {
        let k = &self.k;
        let (x, y) = ((x as u64 & k.xm) as i64, (y as u64 & k.xm) as i64);
        let acc_u = lin(p.au, p.bu, p.cu, x, y, k.acc_sh);
        let acc_v = lin(p.av, p.bv, p.cv, x, y, k.acc_sh);
        let acc_w = lin(p.aw, p.bw, p.cw, x, y, k.acc_sh);
        // S2: normalise W, seed the reciprocal, the LOD sum.
        let wv = acc_w.max(1) as u64;
        let e = 63 - wv.leading_zeros();
        let mm = k.mant_bits;
        let m = if e >= mm - 1 { (wv >> (e - (mm - 1))) as u32 } else { (wv << (mm - 1 - e)) as u32 };
        let r0 = self.recip[((m >> k.recip_sh) & k.recip_mask) as usize];
        let mut lod = p.lod_k - 2 * self.log2_fixed(wv);
        if p.lod_exact {
            let dx = 2 * x - p.cx2 as i64;
            let dy = 2 * y - p.cy2 as i64;
            let s = ((dx.wrapping_mul(dx) as u64).wrapping_add(dy.wrapping_mul(dy) as u64)
                << tex_addr_gen::F4_FRAC_BITS)
                .wrapping_add(p.f4)
                & k.s_mask;
            lod += self.log2_fixed(s);
        }
        let lod_raw = lod.max(k.lodr_lo).min(k.lodr_hi);
        let pexp = e as i32 - (mm as i32 - 1);
        // S3: Newton-Raphson, level selection.
        let r = if k.nr {
            let t = m as u128 * r0 as u128;
            ((r0 as u128 * ((1u128 << (2 * mm)) - t)) >> (2 * mm - 1)) as u32
        } else {
            r0
        };
        let l = k.lod_frac;
        let last = p.last_level();
        let mag = lod_raw < 0;
        let fine = if mag { 0 } else { ((lod_raw >> l) as u64).min(last as u64) as u32 };
        let coarse = (fine + 1).min(last);
        let gamma = if mag || fine >= last { 0 } else { (lod_raw as u64 & k.lod_frac_mask) as u32 };
        let lod_o = (lod_raw.max(k.lod_lo).min(k.lod_hi) as u64 & k.lod_mask) as u32;
        // S4: the products; S5 and S6 take them per level.
        Front {
            fine,
            coarse,
            gamma,
            lod_o,
            lod_raw,
            pu: acc_u as i128 * r as i128,
            pv: acc_v as i128 * r as i128,
            sh: p.uv_shift + pexp - k.weight_bits as i32,
        }
    }

    /// [`crate::pipeline::shade`], the same bits.
    #[inline(always)]
    pub fn shade(&self, a: &AddrOut) -> [u32; 4] {
        self.classified(a, self.shade_unclassified(a))
    }

    /// `out` (the ALU's and contour unit's, [`Self::shade_unclassified`]) through the
    /// classification table where the fragment's plane classifies (15.9).
    #[inline(always)]
    pub fn classified(&self, a: &AddrOut, out: [u32; 4]) -> [u32; 4] {
        match if a.classify { self.table.get(out[0] as usize) } else { None } {
            Some(&e) => [e & 0xff, (e >> 8) & 0xff, (e >> 16) & 0xff, e >> 24],
            None => out,
        }
    }

    /// The ALU's and contour unit's output, before the classification table: a
    /// post-classified fragment's filtered scalar is its R.
    #[inline(always)]
    pub fn shade_unclassified(&self, a: &AddrOut) -> [u32; 4] {
        let cfg = &self.cfg;
        let m = self.memory;
        let mut t = [[0u32; 4]; 8];
        for k in 0..8 {
            t[k] = texel_u32(m, a.addr[k]);
        }
        let (rgbt, t_ext) = if self.lanes32 {
            tri32(&cfg.alu, t, a)
        } else {
            let t: tex_trilinear::Quads = [[t[0], t[1], t[2], t[3]], [t[4], t[5], t[6], t[7]]];
            let w = tex_trilinear::Weights {
                alpha_f: a.alpha_f,
                beta_f: a.beta_f,
                alpha_c: a.alpha_c,
                beta_c: a.beta_c,
                gamma: a.gamma,
            };
            tex_trilinear::trilinear(&cfg.alu, &t, &w)
        };
        // The contour unit passes a non-contour plane's colour through untouched.
        if a.contour {
            tex_contour::contour(&cfg.contour, rgbt, t_ext, a.lod, true)
        } else {
            rgbt
        }
    }

    /// One fragment's RGBT: [`Self::addr`] then [`Self::shade`].
    #[inline(always)]
    pub fn sample(&self, f: &Fragment) -> [u32; 4] {
        self.shade(&self.addr(f.plane as usize, f.x, f.y))
    }

    #[inline(always)]
    fn run_body<const AVX2: bool>(&self, frags: &[Fragment], out: &mut [[u32; 4]]) {
        if !self.blocks {
            for (f, o) in frags.iter().zip(out.iter_mut()) {
                *o = self.sample(f);
            }
            return;
        }
        // A window's blocks and their fronts, written before they are read: scratch kept
        // across windows, not zeroed for each.
        let mut sc = Scratch { xy: [[[0; BLOCK]; 2]; WINDOW / BLOCK], fr: [Front8::default(); WINDOW / BLOCK] };
        for (fw, ow) in frags.chunks(WINDOW).zip(out.chunks_mut(WINDOW)) {
            self.window::<AVX2>(fw, ow, &mut sc);
        }
    }

    /// Up to [`WINDOW`] fragments: those of each planar plane in blocks of [`BLOCK`] (a
    /// rasteriser interleaves the layers of a pixel, so a run of one plane is often shorter
    /// than a block), what is left one by one.
    #[inline(always)]
    fn window<const AVX2: bool>(&self, fw: &[Fragment], ow: &mut [[u32; 4]], sc: &mut Scratch) {
        let n = fw.len();
        // A whole window on one planar plane (most of a frame): blocks in order, no sort.
        let plane = fw[0].plane;
        let mut one = n == WINDOW;
        for f in fw {
            one &= f.plane == plane;
        }
        let p = &self.planes[plane as usize].state;
        if one && !p.volume {
            let Scratch { xy, fr } = sc;
            let src = if AVX2 && XY_PAIR {
                Src::Frags(fw)
            } else {
                for (fb, b) in fw.chunks_exact(BLOCK).zip(xy.iter_mut()) {
                    for l in 0..BLOCK {
                        b[0][l] = fb[l].x;
                        b[1][l] = fb[l].y;
                    }
                }
                Src::Xy(&xy[..])
            };
            self.fronts::<AVX2>(plane as usize, src, &mut fr[..]);
            for (f, ob) in fr.iter().zip(ow.chunks_exact_mut(BLOCK)) {
                let ob: &mut [[u32; 4]; BLOCK] = ob.try_into().expect("a block of outputs");
                self.back::<AVX2>(p, self.inside[plane as usize], f, ob);
            }
            return;
        }
        // Bit j: fragment j still to do.
        let mut todo: u64 = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
        // The window's planes, compared a pass at a time as one bit mask.
        let mut pl = [0u16; WINDOW];
        for (p, f) in pl.iter_mut().zip(fw) {
            *p = f.plane;
        }
        let mut passes = 0;
        while todo != 0 && passes < MAX_PASSES {
            passes += 1;
            let plane = fw[todo.trailing_zeros() as usize].plane;
            if self.planes[plane as usize].state.volume {
                break;
            }
            let mut on = 0u64;
            for j in 0..WINDOW {
                on |= ((pl[j] == plane) as u64) << j;
            }
            let mut idx = [0u8; WINDOW];
            let mut m = 0;
            let mut rest = todo & on;
            while rest != 0 {
                idx[m] = rest.trailing_zeros() as u8;
                rest &= rest - 1;
                m += 1;
            }
            // Blocks; the last one's lanes beyond `m` repeat the plane's first fragment,
            // which gives that fragment's colour again.
            let nb = m.div_ceil(BLOCK);
            for j in m..nb * BLOCK {
                idx[j] = idx[0];
            }
            let Scratch { xy, fr } = &mut *sc;
            for (b, bx) in idx[..nb * BLOCK].chunks_exact(BLOCK).zip(xy.iter_mut()) {
                for l in 0..BLOCK {
                    let f = &fw[b[l] as usize];
                    bx[0][l] = f.x;
                    bx[1][l] = f.y;
                    todo &= !(1u64 << b[l]);
                }
            }
            self.fronts::<AVX2>(plane as usize, Src::Xy(&xy[..nb]), &mut fr[..nb]);
            let p = &self.planes[plane as usize].state;
            for (b, f) in idx[..nb * BLOCK].chunks_exact(BLOCK).zip(fr.iter()) {
                let mut o = [[0u32; 4]; BLOCK];
                self.back::<AVX2>(p, self.inside[plane as usize], f, &mut o);
                for l in 0..BLOCK {
                    ow[b[l] as usize] = o[l];
                }
            }
        }
        while todo != 0 {
            let j = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            ow[j] = self.sample(&fw[j]);
        }
    }

    /// Stages 1 to 5's coordinates of one fragment into lane `l` of `fr`, in scalar code.
    #[inline(always)]
    fn front_lane(&self, p: &PlaneState, x: u32, y: u32, l: usize, fr: &mut Front8) {
        let w = self.k.weight_bits;
        let wm = mask64(w) as u32;
        let f = self.front(p, x, y);
        // The coarse level is the fine one or the next: one wide shift per axis.
        let sf = f.sh + f.fine as i32;
        let c = &self.k.coord;
        let (uf, uc, vf, vc) = if f.coarse == f.fine {
            let (u, v) = (c.level_coord(f.pu, sf), c.level_coord(f.pv, sf));
            (u, u, v, v)
        } else {
            let ((uf, uc), (vf, vc)) = (c.level_coord_pair(f.pu, sf), c.level_coord_pair(f.pv, sf));
            (uf, uc, vf, vc)
        };
        for (k, level, vu, vv) in [(0, f.fine, uf, vf), (1, f.coarse, uc, vc)] {
            // `val_bits = 32 + W`: an index `v >> W` is exactly an i32.
            fr.lvl[k][l] = level;
            fr.iu[k][l] = (vu >> w) as i32;
            fr.iv[k][l] = (vv >> w) as i32;
            fr.alpha[k][l] = vu as u32 & wm;
            fr.beta[k][l] = vv as u32 & wm;
        }
        fr.gamma[l] = f.gamma;
        fr.lod[l] = f.lod_o;
    }

    /// [`Self::front_lane`] of a block's eight fragments, step by step across the lanes so
    /// that the compiler can vectorise each step. Exact where the widths allow
    /// ([`Fast::front8`] is set): an accumulator or LOD sum below 2^52 is an f64 exactly, so
    /// its exponent and mantissa give the leading one and the bits below it (the
    /// normalisation and both log2 indices); Newton-Raphson's 72-bit product and the
    /// products `acc * r` split into 32 x 32-bit ones; the shift `P >> (s-1)` is taken on
    /// `floor(P / 2^24)`, so a lane whose `s - 1` is below 24 (or whose shift saturates)
    /// is recomputed by `front_lane`.
    #[inline(always)]
    fn front8(&self, p: &PlaneState, xy: &[[u32; BLOCK]; 2], fr: &mut Front8) -> u8 {
        const N: usize = BLOCK;
        const EXP: u64 = 0x4330_0000_0000_0000; // 2^52 as an f64
        const M52: u64 = (1 << 52) - 1;
        const BIAS: i64 = 1 << 53;
        let k = &self.k;
        let mm = k.mant_bits;
        let t = self.cfg.addr.log_table_bits;
        let lf = k.lod_frac;
        let mut xx = [0i64; N];
        let mut yy = [0i64; N];
        for l in 0..N {
            xx[l] = (xy[0][l] as u64 & k.xm) as i64;
            yy[l] = (xy[1][l] as u64 & k.xm) as i64;
        }
        let mut acc_u = [0i64; N];
        let mut acc_v = [0i64; N];
        let mut acc_w = [0i64; N];
        // The A and B coefficients fit i32 (`coef32`) and x, y 15 bits: 32 x 32-bit products,
        // exact, and the sums do not wrap below `acc_bits` <= 51.
        let m32 = |a: i64, x: i64| (a as i32 as i64) * (x as i32 as i64);
        for l in 0..N {
            let s = 64 - self.cfg.addr.acc_bits;
            acc_u[l] = ((m32(p.au, xx[l]) + m32(p.bu, yy[l]) + p.cu) << s) >> s;
            acc_v[l] = ((m32(p.av, xx[l]) + m32(p.bv, yy[l]) + p.cv) << s) >> s;
            acc_w[l] = ((m32(p.aw, xx[l]) + m32(p.bw, yy[l]) + p.cw) << s) >> s;
        }
        // S2: W's leading one from its f64 form (`wv` < 2^51).
        let mut e = [0i64; N];
        let mut mant = [0u64; N];
        for l in 0..N {
            let wv = acc_w[l].max(1) as u64;
            let b = (f64::from_bits(wv | EXP) - f64::from_bits(EXP)).to_bits();
            e[l] = (b >> 52) as i64 - 1023;
            mant[l] = b & M52;
        }
        let mut m = [0u32; N];
        let mut lod = [0i64; N];
        for l in 0..N {
            // The top M bits, the leading one at bit M-1: `wv >> (e - (M-1))` or `wv << ...`.
            m[l] = (((1u64 << 52) | mant[l]) >> (53 - mm)) as u32;
            let idx = (mant[l] >> (52 - t)) as usize & ((1 << t) - 1);
            lod[l] = p.lod_k - 2 * ((e[l] << lf) + self.log2[idx] as i64);
        }
        let mut r0 = [0u32; N];
        for l in 0..N {
            r0[l] = self.recip[((m[l] >> k.recip_sh) & k.recip_mask) as usize];
        }
        if p.lod_exact {
            let mut sb = [0u64; N];
            for l in 0..N {
                let dx = 2 * xx[l] - p.cx2 as i64;
                let dy = 2 * yy[l] - p.cy2 as i64;
                let s = ((dx.wrapping_mul(dx) as u64).wrapping_add(dy.wrapping_mul(dy) as u64)
                    << tex_addr_gen::F4_FRAC_BITS)
                    .wrapping_add(p.f4)
                    & k.s_mask;
                sb[l] = (f64::from_bits(s.max(1) | EXP) - f64::from_bits(EXP)).to_bits();
            }
            for l in 0..N {
                let idx = ((sb[l] & M52) >> (52 - t)) as usize & ((1 << t) - 1);
                lod[l] += (((sb[l] >> 52) as i64 - 1023) << lf) + self.log2[idx] as i64;
            }
        }
        // S3: Newton-Raphson in 32 x 32-bit products (`m`, `r0` < 2^M, M <= 24), the level.
        let mut r = r0;
        if k.nr {
            for l in 0..N {
                let d = (1u64 << (2 * mm)) - m[l] as u64 * r0[l] as u64;
                let (dh, dl) = ((d >> mm) as u32 as u64, (d & ((1 << mm) - 1)) as u32 as u64);
                let a = r0[l] as u64 * dh + ((r0[l] as u64 * dl) >> mm);
                r[l] = (a >> (mm - 1)) as u32;
            }
        }
        let last = p.last_level();
        let mut sh = [0i32; N];
        for l in 0..N {
            let lod_raw = lod[l].max(k.lodr_lo).min(k.lodr_hi);
            let mag = lod_raw < 0;
            let fine = if mag { 0 } else { ((lod_raw >> lf) as u64).min(last as u64) as u32 };
            fr.lvl[0][l] = fine;
            fr.lvl[1][l] = (fine + 1).min(last);
            fr.gamma[l] = if mag || fine >= last { 0 } else { (lod_raw as u64 & k.lod_frac_mask) as u32 };
            fr.lod[l] = (lod_raw.max(k.lod_lo).min(k.lod_hi) as u64 & k.lod_mask) as u32;
            sh[l] = p.uv_shift + (e[l] as i32 - (mm as i32 - 1)) - k.weight_bits as i32 + fine as i32;
        }
        // S4, S5: `floor(acc * r / 2^24)` from 32 x 32-bit products, then `>> (s - 1 - 24)`.
        let c = &k.coord;
        let w = k.weight_bits;
        let wm = mask64(w) as u32;
        for (acc, ix, wt) in [(&acc_u, &mut fr.iu, &mut fr.alpha), (&acc_v, &mut fr.iv, &mut fr.beta)] {
            for l in 0..N {
                let ah = (acc[l] >> 24) as i32 as i64;
                let al = (acc[l] as u64 & ((1 << 24) - 1)) as u32 as u64;
                let v = ah * r[l] as i32 as i64 + ((al * r[l] as u64) >> 24) as i64;
                let n = (sh[l] - 25).clamp(0, 53) as u32;
                let q = (((v + BIAS) as u64) >> n) as i64 - (BIAS >> n);
                let vf = c.of_q(q);
                let vc = if fr.lvl[1][l] == fr.lvl[0][l] { vf } else { c.of_q(q >> 1) };
                ix[0][l] = (vf >> w) as i32;
                ix[1][l] = (vc >> w) as i32;
                wt[0][l] = vf as u32 & wm;
                wt[1][l] = vc as u32 & wm;
            }
        }
        let mut special = 0u8;
        for l in 0..N {
            special |= ((sh[l] < 25 || sh[l] as u32 >= c.p_bits()) as u8) << l;
        }
        special
    }

    /// Stages 1 to 5 of blocks `xy` of `plane` into `fr`: across the lanes where the widths
    /// allow ([`Fast::front8`], `front8_avx2`), the lanes these leave out and every lane
    /// otherwise by [`Fast::front_lane`].
    #[inline(always)]
    fn fronts<const AVX2: bool>(&self, plane: usize, src: Src, fr: &mut [Front8]) {
        let p = &self.planes[plane].state;
        if !(self.front8 && self.coef32[plane]) {
            for (b, f) in fr.iter_mut().enumerate() {
                let xy = src.block(b);
                for l in 0..BLOCK {
                    self.front_lane(p, xy[0][l], xy[1][l], l, f);
                }
            }
            return;
        }
        let mut special = 0u64;
        #[cfg(target_arch = "x86_64")]
        if AVX2 {
            // SAFETY: AVX2 is set only by run_avx2, which runs after its features were
            // detected; a `Src::Frags` comes from a whole window (`fr.len()` blocks).
            special = unsafe { self.front8_avx2(p, self.nowrap[plane], src, fr) };
        }
        if !AVX2 || cfg!(not(target_arch = "x86_64")) {
            for (b, f) in fr.iter_mut().enumerate() {
                special |= (self.front8(p, &src.block(b), f) as u64) << (BLOCK * b);
            }
        }
        if special != 0 {
            self.front_lanes(p, src, fr, special);
        }
    }

    /// [`Fast::front_lane`] of the lanes set in `special` (bit `BLOCK * b + l`: block b's
    /// lane l): a shift outside the vector forms' bounds, rare.
    #[cold]
    #[inline(never)]
    fn front_lanes(&self, p: &PlaneState, src: Src, fr: &mut [Front8], mut special: u64) {
        while special != 0 {
            let j = special.trailing_zeros() as usize;
            special &= special - 1;
            let (b, l) = (j / BLOCK, j % BLOCK);
            let (x, y) = src.at(b, l);
            self.front_lane(p, x, y, l, &mut fr[b]);
        }
    }

    /// [`BLOCK`] fragments of one planar plane `p` after stages 1 to 5 (`fr`, [`Fast::fronts`])
    /// into `out`: the levels' wraps and addresses, the texel reads and the ALU lane by
    /// lane (`u32` lanes, which the compiler vectorises, or `back_avx2`), then the contour unit
    /// and the classification table fragment by fragment. The same bits as [`Self::sample`].
    #[inline(always)]
    fn back<const AVX2: bool>(&self, p: &PlaneState, inside: bool, fr: &Front8, out: &mut [[u32; 4]; BLOCK]) {
        const N: usize = BLOCK;
        #[cfg(target_arch = "x86_64")]
        if AVX2 && self.alu16 {
            // SAFETY: AVX2 is set only by run_avx2, which runs after its features were
            // detected; `alu16` holds alu16's width bounds.
            unsafe { self.back_avx2(p, inside, fr, out) };
            return;
        }
        let a = &self.cfg.addr;
        let Front8 { lvl, iu, iv, alpha, beta, gamma, lod } = *fr;
        // S5's wraps and S6's addresses, lane by lane.
        let t = a.tile_bits;
        let am = mask64(a.addr_bits) as u32;
        let mut addr = [[0u32; N]; 8];
        for k in 0..2 {
            let g = Lanes::of(p, &lvl[k]);
            let (u0, u1) = wrap_lanes(&iu[k], &g.lw, p.wrap_u);
            let (v0, v1) = wrap_lanes(&iv[k], &g.lh, p.wrap_v);
            let (u0, u1) = (off_u_lanes(&g, t, p.layout, &u0), off_u_lanes(&g, t, p.layout, &u1));
            let (v0, v1) = (off_v_lanes(&g, t, p.layout, &v0), off_v_lanes(&g, t, p.layout, &v1));
            for l in 0..N {
                let b = g.base[l];
                addr[4 * k][l] = b.wrapping_add(u0[l]).wrapping_add(v0[l]) & am;
                addr[4 * k + 1][l] = b.wrapping_add(u1[l]).wrapping_add(v0[l]) & am;
                addr[4 * k + 2][l] = b.wrapping_add(u0[l]).wrapping_add(v1[l]) & am;
                addr[4 * k + 3][l] = b.wrapping_add(u1[l]).wrapping_add(v1[l]) & am;
            }
        }
        // The texel reads: an address beyond the memory reads 0.
        let mem = self.memory;
        let mut tx = [[0u32; N]; 8];
        // (An AVX2 gather here issued fewer instructions but ran slower than these loads;
        // a block's addresses are checked once, not each.)
        let mut top = 0;
        for k in 0..8 {
            for l in 0..N {
                top = top.max(addr[k][l]);
            }
        }
        if (top as usize) < mem.len() {
            for k in 0..8 {
                for l in 0..N {
                    // SAFETY: every address of the block is below the memory's length.
                    tx[k][l] = u32::from_le_bytes(unsafe { *mem.get_unchecked(addr[k][l] as usize) });
                }
            }
        } else {
            for k in 0..8 {
                for l in 0..N {
                    tx[k][l] = texel_word(mem, addr[k][l]);
                }
            }
        }
        // The ALU: tri32's steps, a lane a fragment, channel by channel.
        let alu = &self.cfg.alu;
        let wb = alu.weight_bits;
        let s1 = wb - alu.guard_bits;
        let lf = alu.lod_frac_bits;
        let mut rgbt = [[0u32; N]; 4];
        let mut t_ext = [0u32; N];
        for c in 0..4 {
            let mut ch = [[0u32; N]; 8];
            for k in 0..8 {
                for l in 0..N {
                    ch[k][l] = (tx[k][l] >> (8 * c)) & 0xff;
                }
            }
            let f = level_lanes(&ch[..4], &alpha[0], &beta[0], wb, s1);
            let co = level_lanes(&ch[4..], &alpha[1], &beta[1], wb, s1);
            let x3 = lerp_lanes(&f, &co, &gamma, lf);
            if c == 3 {
                t_ext = round_lanes(x3, lf);
            }
            rgbt[c] = round_lanes(x3, alu.guard_bits + lf);
        }
        for l in 0..N {
            out[l] = self.finish(p, [rgbt[0][l], rgbt[1][l], rgbt[2][l], rgbt[3][l]], t_ext[l], lod[l]);
        }
    }

    /// The ALU's RGBT `o` of a fragment of `p` through the contour unit and the
    /// classification table, where the plane has them.
    #[inline(always)]
    fn finish(&self, p: &PlaneState, mut o: [u32; 4], t_ext: u32, lod: u32) -> [u32; 4] {
        if p.contour {
            o = tex_contour::contour(&self.cfg.contour, o, t_ext, lod, true);
        }
        if p.classify {
            if let Some(&e) = self.table.get(o[0] as usize) {
                o = [e & 0xff, (e >> 8) & 0xff, (e >> 16) & 0xff, e >> 24];
            }
        }
        o
    }

    /// # Safety
    /// The CPU must have AVX2, BMI1, BMI2 and LZCNT ([`Fast::run`] checks).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt")]
    unsafe fn run_avx2(&self, frags: &[Fragment], out: &mut [[u32; 4]]) {
        self.run_body::<true>(frags, out)
    }

    /// The RGBT of every fragment of `frags` into `out` (the same length), on this thread.
    pub fn run(&self, frags: &[Fragment], out: &mut [[u32; 4]]) {
        assert_eq!(frags.len(), out.len(), "one output per fragment");
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("bmi1")
            && std::is_x86_feature_detected!("bmi2")
            && std::is_x86_feature_detected!("lzcnt")
        {
            // SAFETY: the features run_avx2 is compiled for were just detected.
            return unsafe { self.run_avx2(frags, out) };
        }
        self.run_body::<false>(frags, out)
    }

    /// Whether [`Fast::front8`] (the blocks' stages 1 to 5 across the lanes) and, on a CPU
    /// with AVX2, `front8_avx2` equal [`Fast::front_lane`] on pixels `xy` of `plane` with its `uv_shift` moved by every
    /// offset in -64..=64, which takes each lane's shift across the vector form's bounds
    /// (a test hook: `Err` names the first difference; a plane or configuration the
    /// vector form does not take agrees trivially).
    #[doc(hidden)]
    pub fn front8_agrees(&self, plane: usize, xy: &[[u32; BLOCK]; 2]) -> Result<(), String> {
        let base = &self.planes[plane].state;
        if !self.front8 || !self.coef32[plane] || base.volume {
            return Ok(());
        }
        for du in -64..=64 {
            let p = PlaneState { uv_shift: base.uv_shift.wrapping_add(du), ..base.clone() };
            let mut a = Front8::default();
            let special = self.front8(&p, xy, &mut a);
            self.front_lanes(&p, Src::Xy(&[*xy]), std::slice::from_mut(&mut a), special as u64);
            let mut b = Front8::default();
            for l in 0..BLOCK {
                self.front_lane(&p, xy[0][l], xy[1][l], l, &mut b);
            }
            if a != b {
                return Err(format!("uv_shift {}: front8 {a:?}, lane by lane {b:?}", p.uv_shift));
            }
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                // The sign extension is always right; skipping it, where the plane allows.
                for nowrap in [false, self.nowrap[plane]] {
                    let mut v = Front8::default();
                    // SAFETY: AVX2 was just detected.
                    let special =
                        unsafe { self.front8_avx2(&p, nowrap, Src::Xy(&[*xy]), std::slice::from_mut(&mut v)) };
                    self.front_lanes(&p, Src::Xy(&[*xy]), std::slice::from_mut(&mut v), special);
                    if v != b {
                        return Err(format!(
                            "uv_shift {} (nowrap {nowrap}): front8_avx2 {v:?}, lane by lane {b:?}",
                            p.uv_shift
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// [`Fast::run`] without the AVX2 code, as a machine without it runs (tests compare
    /// both with the reference).
    pub fn run_baseline(&self, frags: &[Fragment], out: &mut [[u32; 4]]) {
        assert_eq!(frags.len(), out.len(), "one output per fragment");
        self.run_body::<false>(frags, out)
    }

    /// [`Fast::run`] on `threads` threads of a persistent pool, which take chunks in order
    /// from a shared queue (a frame's cost is uneven: contiguous halves of the default
    /// scene differ by a quarter). The pool's threads live across calls, and `broadcast`
    /// wakes each of them: spawning threads for every call cost a 1.4 ms frame about a
    /// tenth of its time, and handing an idle pool one job to split left its second thread
    /// idle for the whole frame (docs/ARCHITECTURE.md section 11, "Threads"). Should no
    /// pool be built (the system refuses the threads), the call runs on this thread: the
    /// same colours, slower.
    pub fn run_threads(&self, frags: &[Fragment], out: &mut [[u32; 4]], threads: usize) {
        assert_eq!(frags.len(), out.len(), "one output per fragment");
        let threads = threads.max(1);
        let pool = if threads == 1 || frags.len() < CHUNK_MIN { None } else { pool(threads) };
        let Some(pool) = pool else {
            return self.run(frags, out);
        };
        let chunk = chunk_len(frags.len(), threads);
        let queue = std::sync::Mutex::new(frags.chunks(chunk).zip(out.chunks_mut(chunk)));
        let next = || queue.lock().unwrap_or_else(|e| e.into_inner()).next();
        // Every thread of the pool woken at once, each taking chunks until none is left.
        pool.broadcast(|_| {
            while let Some((f, o)) = next() {
                self.run(f, o);
            }
        });
    }
}

/// The smallest chunk [`Fast::run_threads`] hands a thread, a multiple of [`WINDOW`].
const CHUNK_MIN: usize = 4096;

/// About eight chunks a thread, in whole multiples of [`CHUNK_MIN`] and at most 64 of them:
/// few and long enough that each thread walks long runs of rows (on llvmpipe's 2048x2048
/// workload 262,144-fragment chunks ran 7% faster than 4096 ones), and enough that the
/// last chunk taken leaves the other threads little to wait for.
fn chunk_len(n: usize, threads: usize) -> usize {
    (n / (threads * 8)).clamp(CHUNK_MIN, 64 * CHUNK_MIN) / CHUNK_MIN * CHUNK_MIN
}

/// A persistent pool of `threads` threads, built on the first call for that count and
/// kept for the process.
fn pool(threads: usize) -> Option<std::sync::Arc<rayon::ThreadPool>> {
    use std::sync::{Arc, Mutex};
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Some(p.clone());
    }
    let p = Arc::new(rayon::ThreadPoolBuilder::new().num_threads(threads).build().ok()?);
    pools.push((threads, p.clone()));
    Some(p)
}

#[cfg(target_arch = "x86_64")]
impl Fast<'_> {
    /// [`Fast::back`] in AVX2 registers, a lane a fragment: stage 5's wraps and stage 6's
    /// address parts as `wrap_lanes`, `off_u_lanes` and `off_v_lanes` form them (every
    /// mode and layout in `u32` lanes, exact as there), the texel reads inserted straight
    /// into registers, then [`alu16`].
    ///
    /// # Safety
    /// The CPU must have AVX2; `self.alu16` must hold; `inside` is set only when
    /// `Fast::inside` holds for plane `p` (every address it forms is in the memory).
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn back_avx2(&self, p: &PlaneState, inside: bool, fr: &Front8, out: &mut [[u32; 4]; BLOCK]) {
        use std::arch::x86_64::*;
        let a = &self.cfg.addr;
        let t = a.tile_bits as i32;
        let ld = |v: &[u32; BLOCK]| _mm256_loadu_si256(v.as_ptr() as *const __m256i);
        let ldi = |v: &[i32; BLOCK]| _mm256_loadu_si256(v.as_ptr() as *const __m256i);
        let set = _mm256_set1_epi32;
        let (add, sub, and) = (_mm256_add_epi32, _mm256_sub_epi32, _mm256_and_si256);
        let one = set(1);
        let zero = _mm256_setzero_si256();
        // `2^n - 1` lane by lane (n < 32).
        let ones = |n: __m256i| sub(_mm256_sllv_epi32(one, n), one);
        let wrap = |i: __m256i, lw: __m256i, mode: WrapMode| match mode {
            WrapMode::Repeat => {
                let m = ones(lw);
                (and(i, m), and(add(i, one), m))
            }
            WrapMode::Mirror => {
                let s = _mm256_sllv_epi32(one, lw);
                let m2 = sub(add(s, s), one);
                let fold = |x: __m256i| {
                    let x = and(x, m2);
                    // x >= s, both below 2^31.
                    _mm256_blendv_epi8(x, sub(m2, x), _mm256_cmpgt_epi32(x, sub(s, one)))
                };
                (fold(i), fold(add(i, one)))
            }
            WrapMode::Clamp => {
                let s1 = sub(_mm256_sllv_epi32(one, lw), one);
                let lo = _mm256_min_epi32(_mm256_max_epi32(i, zero), s1);
                let hi = add(_mm256_min_epi32(_mm256_max_epi32(i, set(-1)), sub(s1, one)), one);
                (lo, hi)
            }
        };
        let spread = |x: __m256i| {
            let x = and(x, set(0xffff));
            let x = and(_mm256_or_si256(x, _mm256_slli_epi32::<8>(x)), set(0x00ff_00ff));
            let x = and(_mm256_or_si256(x, _mm256_slli_epi32::<4>(x)), set(0x0f0f_0f0f));
            let x = and(_mm256_or_si256(x, _mm256_slli_epi32::<2>(x)), set(0x3333_3333));
            and(_mm256_or_si256(x, _mm256_slli_epi32::<1>(x)), set(0x5555_5555))
        };
        let tm = set((1 << t) - 1);
        let tv = _mm_cvtsi32_si128(t);
        let t2 = _mm_cvtsi32_si128(2 * t);
        let am = set(mask64(a.addr_bits) as u32 as i32);
        let bases = p.level_base.as_ptr() as *const i32;
        // With gamma 0 in every lane the coarse level's texels are weighted by 0: its
        // addresses, reads and lerps are skipped (a magnified or last-level block).
        let gamma = ld(&fr.gamma);
        let levels = if _mm256_testz_si256(gamma, gamma) != 0 { 1 } else { 2 };
        // A level's four addresses, then its four texel registers. (Macros, not a loop over
        // arrays: a loop kept them zeroed in memory.)
        macro_rules! addrs {
            ($k:expr) => {{
                let k: usize = $k;
                // The level's geometry, LevelGeom::of lane by lane (levels below LEVELS).
                let lvl = ld(&fr.lvl[k]);
                let lw = _mm256_max_epi32(sub(set(p.log2_w as i32), lvl), zero);
                let lh = _mm256_max_epi32(sub(set(p.log2_h as i32), lvl), zero);
                let du = _mm256_srlv_epi32(set(p.d_u as i32), lvl);
                let dv = _mm256_srlv_epi32(set(p.d_v as i32), lvl);
                let base = _mm256_i32gather_epi32::<4>(bases, lvl);
                let n = _mm256_min_epi32(lw, lh);
                let (u0, u1) = wrap(ldi(&fr.iu[k]), lw, p.wrap_u);
                let (v0, v1) = wrap(ldi(&fr.iv[k]), lh, p.wrap_v);
                let (mw, mh) = (ones(lw), ones(lh));
                let off_u = |iu: __m256i| {
                    let su = and(sub(iu, du), mw);
                    match p.layout {
                        Layout::Tiled => add(_mm256_sll_epi32(_mm256_srl_epi32(su, tv), t2), and(su, tm)),
                        Layout::Linear => su,
                        Layout::Morton => {
                            add(spread(and(su, ones(n))), _mm256_sllv_epi32(_mm256_srlv_epi32(su, n), add(n, n)))
                        }
                    }
                };
                let off_v = |iv: __m256i| {
                    let sv = and(sub(iv, dv), mh);
                    match p.layout {
                        Layout::Tiled => {
                            let sh = add(_mm256_max_epi32(sub(lw, set(t)), zero), set(2 * t));
                            add(_mm256_sllv_epi32(_mm256_srl_epi32(sv, tv), sh), _mm256_sll_epi32(and(sv, tm), tv))
                        }
                        Layout::Linear => _mm256_sllv_epi32(sv, lw),
                        Layout::Morton => add(
                            _mm256_slli_epi32::<1>(spread(and(sv, ones(n)))),
                            _mm256_sllv_epi32(_mm256_srlv_epi32(sv, n), add(n, n)),
                        ),
                    }
                };
                let (u0, u1, v0, v1) = (off_u(u0), off_u(u1), off_v(v0), off_v(v1));
                let (r0, r1) = (add(base, v0), add(base, v1));
                if inside {
                    [add(r0, u0), add(r0, u1), add(r1, u0), add(r1, u1)]
                } else {
                    [and(add(r0, u0), am), and(add(r0, u1), am), and(add(r1, u0), am), and(add(r1, u1), am)]
                }
            }};
        }
        // The texel reads: an address beyond the memory reads 0.
        let mem = self.memory;
        macro_rules! reads {
            ($a:expr) => {{
                let a: [__m256i; 4] = $a;
                let mut ix = [0u32; BLOCK];
                let fits = inside || {
                    let top = _mm256_max_epu32(_mm256_max_epu32(a[0], a[1]), _mm256_max_epu32(a[2], a[3]));
                    let top = _mm_max_epu32(_mm256_castsi256_si128(top), _mm256_extracti128_si256::<1>(top));
                    let top = _mm_max_epu32(top, _mm_shuffle_epi32::<0x4e>(top));
                    let top = _mm_max_epu32(top, _mm_shuffle_epi32::<0xb1>(top));
                    (_mm_cvtsi128_si32(top) as u32 as usize) < mem.len()
                };
                if fits {
                    let m = mem.as_ptr() as *const i32;
                    macro_rules! read8 {
                        ($v:expr) => {{
                            _mm256_storeu_si256(ix.as_mut_ptr() as *mut __m256i, $v);
                            // SAFETY: every address of the level is below the memory's
                            // length; a texel is four bytes, read unaligned.
                            let rd = |l: usize| m.add(ix[l] as usize).read_unaligned();
                            let lo = _mm_cvtsi32_si128(rd(0));
                            let lo = _mm_insert_epi32::<1>(lo, rd(1));
                            let lo = _mm_insert_epi32::<2>(lo, rd(2));
                            let lo = _mm_insert_epi32::<3>(lo, rd(3));
                            let hi = _mm_cvtsi32_si128(rd(4));
                            let hi = _mm_insert_epi32::<1>(hi, rd(5));
                            let hi = _mm_insert_epi32::<2>(hi, rd(6));
                            let hi = _mm_insert_epi32::<3>(hi, rd(7));
                            _mm256_inserti128_si256::<1>(_mm256_castsi128_si256(lo), hi)
                        }};
                    }
                    [read8!(a[0]), read8!(a[1]), read8!(a[2]), read8!(a[3])]
                } else {
                    let mut t = [zero; 4];
                    for (t, v) in t.iter_mut().zip(a) {
                        _mm256_storeu_si256(ix.as_mut_ptr() as *mut __m256i, v);
                        let mut w = [0u32; BLOCK];
                        for l in 0..BLOCK {
                            w[l] = texel_word(mem, ix[l]);
                        }
                        *t = ld(&w);
                    }
                    t
                }
            }};
        }
        let fine = reads!(addrs!(0));
        let coarse = if levels == 2 { reads!(addrs!(1)) } else { fine };
        let mut t_ext = [0u32; BLOCK];
        let ab = [ld(&fr.alpha[0]), ld(&fr.alpha[1]), ld(&fr.beta[0]), ld(&fr.beta[1])];
        alu16(&self.cfg.alu, [&fine, &coarse], &ab, gamma, levels, p.contour, out, &mut t_ext);
        if p.contour || p.classify {
            for l in 0..BLOCK {
                out[l] = self.finish(p, out[l], t_ext[l], fr.lod[l]);
            }
        }
    }

    /// [`Fast::front8`] in AVX2 registers, step for step the same arithmetic, for blocks
    /// `xys` of one plane (the constants formed once). The 64-bit steps (eq. 1, the
    /// normalisation, Newton-Raphson, the products and the level coordinates) run in four
    /// lanes of i64 a register, built from 32 x 32-bit products, logical shifts, compares
    /// and blends (AVX2 has no 64-bit multiply, arithmetic shift or min/max); the LOD and
    /// the levels in eight lanes of i32, where `coef32` and `front8` bound them below
    /// 2^31. Returns the lanes `front_lanes` must redo (bit `BLOCK * b + l`).
    #[target_feature(enable = "avx2")]
    #[inline]
    fn front8_avx2(&self, p: &PlaneState, nowrap: bool, src: Src, frs: &mut [Front8]) -> u64 {
        use std::arch::x86_64::*;
        let k = &self.k;
        let a = &self.cfg.addr;
        let c = &k.coord;
        let mm = k.mant_bits as i64;
        let t = a.log_table_bits as i64;
        let w = k.weight_bits as i64;
        let set = _mm256_set1_epi64x;
        let set32 = _mm256_set1_epi32;
        let sllv = |v: __m256i, n: i64| _mm256_sllv_epi64(v, set(n));
        let srlv = |v: __m256i, n: i64| _mm256_srlv_epi64(v, set(n));
        let max = |x: __m256i, y: __m256i| _mm256_blendv_epi8(y, x, _mm256_cmpgt_epi64(x, y));
        let and = _mm256_and_si256;
        let add = _mm256_add_epi64;
        let sub = _mm256_sub_epi64;
        let exp = set(0x4330_0000_0000_0000);
        let exp_pd = _mm256_castsi256_pd(exp);
        let m52 = set((1 << 52) - 1);
        // The exact f64 form of `z` (0 <= z < 2^52), as bits: exponent 1023 + e, mantissa
        // the bits below the leading one.
        let f64bits =
            |z: __m256i| _mm256_castpd_si256(_mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(z, exp)), exp_pd));
        let tmask = set((1 << t) - 1);
        let log2 = self.log2.as_ptr() as *const i32;
        let recip = self.recip.as_ptr() as *const i32;
        // Two registers of four i64 lanes as one of eight i32 lanes (each lane's low half).
        let pack2 = |lo: __m256i, hi: __m256i| {
            let s = _mm256_shuffle_ps::<0x88>(_mm256_castsi256_ps(lo), _mm256_castsi256_ps(hi));
            _mm256_permute4x64_epi64::<0xd8>(_mm256_castps_si256(s))
        };
        let halves = |v: __m256i| [_mm256_castsi256_si128(v), _mm256_extracti128_si256::<1>(v)];
        let st = |dst: &mut [u32; BLOCK], v: __m256i| {
            // SAFETY: eight u32.
            unsafe { _mm256_storeu_si256(dst.as_mut_ptr() as *mut __m256i, v) }
        };
        let st_i = |dst: &mut [i32; BLOCK], v: __m256i| {
            // SAFETY: eight i32.
            unsafe { _mm256_storeu_si256(dst.as_mut_ptr() as *mut __m256i, v) }
        };
        let sbit = set(1i64 << (a.acc_bits - 1));
        let amask = set(mask64(a.acc_bits) as i64);
        let one = set(1);
        let zero = _mm256_setzero_si256();
        let lf = _mm_cvtsi32_si128(k.lod_frac as i32);
        let last = set32(p.last_level() as i32);
        let bias = set(1 << 53);
        // `CoordK::of_q` on `q + 2^62` (positive: |q| < 2^52), by logical shifts:
        // `(q >> 1) + (q & 1) - half` is `(q + 1 - 2 half) >> 1`, the bias leaves it as
        // `2^61` (`2^60` for the coarse level's `q >> 1`). The bias is a multiple of
        // `2^(W+32)` (W <= 28): an index's low 32 bits and the weight do not see it. A lane
        // whose fine coordinate leaves `val_bits` (where `of_q` clamps) goes to
        // `front_lanes`; the coarse one, `q >> 1` rounded the same way, lies between the
        // fine one and `-half` and needs no clamp either.
        let k62 = set(1 << 62);
        let rnd = set(1 - 2 * c.half());
        let vb = a.val_bits();
        let in_range = set((1i64 << (vb - 1)).wrapping_sub(1 << 61));
        let vbc = _mm_cvtsi32_si128(vb as i32);
        let wm = set(mask64(w as u32) as i64);
        let mut special = 0u64;
        match src {
            Src::Xy(xy) => assert!(xy.len() >= frs.len()),
            Src::Frags(f) => assert!(XY_PAIR && f.len() >= BLOCK * frs.len()),
        }
        // x < 2^32: the mask also clears a pair's y from its x.
        let xm = set((k.xm & 0xffff_ffff) as i64);
        for (b, fr) in frs.iter_mut().enumerate() {
            // One half-block's four lanes: acc_u, acc_v, r, e, the log2 index, and the exact
            // LOD's exponent and index.
            // (A macro, not a closure: called twice, a closure was left as a call.)
            macro_rules! half {
                ($h:expr) => {{
                    let h: usize = $h;
                    let (x, y) = match src {
                        Src::Xy(xys) => {
                            // SAFETY: four u32 at h * 4 of an eight-lane array.
                            let ld =
                                |v: &[u32; BLOCK]| unsafe { _mm_loadu_si128(v.as_ptr().add(h * 4) as *const __m128i) };
                            (
                                and(_mm256_cvtepu32_epi64(ld(&xys[b][0])), xm),
                                and(_mm256_cvtepu32_epi64(ld(&xys[b][1])), xm),
                            )
                        }
                        Src::Frags(fs) => {
                            // SAFETY: fragments BLOCK b + 4 h .. + 4 exist (asserted above);
                            // each one's x and y are 8 adjacent bytes (XY_PAIR), read unaligned.
                            let q = |i: usize| unsafe {
                                (std::ptr::addr_of!(fs.get_unchecked(BLOCK * b + 4 * h + i).x) as *const i64)
                                    .read_unaligned()
                            };
                            let lo = _mm_insert_epi64::<1>(_mm_cvtsi64_si128(q(0)), q(1));
                            let hi = _mm_insert_epi64::<1>(_mm_cvtsi64_si128(q(2)), q(3));
                            let v = _mm256_inserti128_si256::<1>(_mm256_castsi128_si256(lo), hi);
                            (and(v, xm), and(_mm256_srli_epi64::<32>(v), xm))
                        }
                    };
                    // Eq. 1 in 32 x 32-bit products, sign-extended from acc_bits.
                    let lin = |ka: i64, kb: i64, kc: i64| {
                        let v = add(add(_mm256_mul_epi32(set(ka), x), _mm256_mul_epi32(set(kb), y)), set(kc));
                        if nowrap {
                            v
                        } else {
                            sub(_mm256_xor_si256(and(v, amask), sbit), sbit)
                        }
                    };
                    let acc_u = lin(p.au, p.bu, p.cu);
                    let acc_v = lin(p.av, p.bv, p.cv);
                    let acc_w = lin(p.aw, p.bw, p.cw);
                    // S2: the leading one, the mantissa's top M bits, the log2 index.
                    let wb = f64bits(max(acc_w, one));
                    let e = sub(_mm256_srli_epi64::<52>(wb), set(1023));
                    let mant = and(wb, m52);
                    let m = srlv(_mm256_or_si256(mant, set(1 << 52)), 53 - mm);
                    let li = and(srlv(mant, 52 - t), tmask);
                    let ri = and(srlv(m, k.recip_sh as i64), set(k.recip_mask as i64));
                    // SAFETY: the index is masked into the reciprocal table.
                    let r0 = _mm256_cvtepu32_epi64(unsafe { _mm256_i64gather_epi32::<4>(recip, ri) });
                    let (mut es, mut ls) = (zero, zero);
                    if p.lod_exact {
                        let dx = sub(add(x, x), set(p.cx2 as i64));
                        let dy = sub(add(y, y), set(p.cy2 as i64));
                        let sq = add(_mm256_mul_epi32(dx, dx), _mm256_mul_epi32(dy, dy));
                        let s = and(
                            add(sllv(sq, tex_addr_gen::F4_FRAC_BITS as i64), set(p.f4 as i64)),
                            set(k.s_mask as i64),
                        );
                        let sb = f64bits(max(s, one));
                        es = sub(_mm256_srli_epi64::<52>(sb), set(1023));
                        ls = and(srlv(and(sb, m52), 52 - t), tmask);
                    }
                    // S3: Newton-Raphson.
                    let r = if k.nr {
                        let d = sub(set(1i64 << (2 * mm)), _mm256_mul_epu32(m, r0));
                        let (dh, dl) = (srlv(d, mm), and(d, set((1 << mm) - 1)));
                        let q = add(_mm256_mul_epu32(r0, dh), srlv(_mm256_mul_epu32(r0, dl), mm));
                        srlv(q, mm - 1)
                    } else {
                        r0
                    };
                    [acc_u, acc_v, r, e, li, es, ls]
                }};
            }
            let (h0, h1) = (half!(0), half!(1));
            let (acc_u, acc_v, r) = ([h0[0], h1[0]], [h0[1], h1[1]], [h0[2], h1[2]]);
            let (e, li, es, ls) = ([h0[3], h1[3]], [h0[4], h1[4]], [h0[5], h1[5]], [h0[6], h1[6]]);
            // The LOD and the levels, eight lanes of i32.
            let e32 = pack2(e[0], e[1]);
            // SAFETY: the indices are masked into the log2 table.
            let lg = unsafe { _mm256_i32gather_epi32::<4>(log2, pack2(li[0], li[1])) };
            let lw = _mm256_add_epi32(_mm256_sll_epi32(e32, lf), lg);
            let mut lod = _mm256_sub_epi32(set32(p.lod_k as i32), _mm256_add_epi32(lw, lw));
            if p.lod_exact {
                // SAFETY: as above.
                let lg = unsafe { _mm256_i32gather_epi32::<4>(log2, pack2(ls[0], ls[1])) };
                lod = _mm256_add_epi32(lod, _mm256_add_epi32(_mm256_sll_epi32(pack2(es[0], es[1]), lf), lg));
            }
            let clamp32 = |v: __m256i, lo: i64, hi: i64| {
                _mm256_min_epi32(_mm256_max_epi32(v, set32(lo as i32)), set32(hi as i32))
            };
            let lod_raw = clamp32(lod, k.lodr_lo, k.lodr_hi);
            let mag = _mm256_cmpgt_epi32(_mm256_setzero_si256(), lod_raw);
            let fine = _mm256_andnot_si256(mag, _mm256_min_epi32(_mm256_sra_epi32(lod_raw, lf), last));
            let fine1 = _mm256_add_epi32(fine, set32(1));
            let coarse = _mm256_min_epi32(fine1, last);
            let top = _mm256_or_si256(mag, _mm256_cmpgt_epi32(fine1, last));
            st(&mut fr.lvl[0], fine);
            st(&mut fr.lvl[1], coarse);
            st(&mut fr.gamma, _mm256_andnot_si256(top, and(lod_raw, set32(k.lod_frac_mask as i32))));
            st(&mut fr.lod, and(clamp32(lod_raw, k.lod_lo, k.lod_hi), set32(k.lod_mask as i32)));
            let shift = _mm256_add_epi32(set32(p.uv_shift - (mm as i32 - 1) - w as i32), _mm256_add_epi32(e32, fine));
            let sp = _mm256_or_si256(
                _mm256_cmpgt_epi32(set32(25), shift),
                _mm256_cmpgt_epi32(shift, set32(c.p_bits() as i32 - 1)),
            );
            special |= (_mm256_movemask_ps(_mm256_castsi256_ps(sp)) as u32 as u64) << (BLOCK * b);
            // S4, S5: floor(acc r / 2^24), then >> (s - 25) by a biased logical shift.
            let n = halves(_mm256_min_epi32(_mm256_max_epi32(_mm256_sub_epi32(shift, set32(25)), zero), set32(53)));
            let n = [_mm256_cvtepu32_epi64(n[0]), _mm256_cvtepu32_epi64(n[1])];
            let same = halves(_mm256_cmpeq_epi32(fine, coarse));
            let same = [_mm256_cvtepi32_epi64(same[0]), _mm256_cvtepi32_epi64(same[1])];
            // `q + 2^62` is `floor((v + 2^53) / 2^n) - 2^(53 - n) + 2^62`.
            let kb = [sub(k62, _mm256_srlv_epi64(bias, n[0])), sub(k62, _mm256_srlv_epi64(bias, n[1]))];
            // A lane's coordinates outside `val_bits`, bits above it set.
            let mut oor = [zero; 2];
            for (axis, acc) in [acc_u, acc_v].iter().enumerate() {
                // A half-block's fine and coarse indices and weights.
                macro_rules! coords {
                    ($h:expr) => {{
                        let h: usize = $h;
                        // `acc >> 24` (|acc| < 2^51): the product reads only the low 32 bits,
                        // which the logical shift has too.
                        let ah = _mm256_srli_epi64::<24>(acc[h]);
                        let al = and(acc[h], set((1 << 24) - 1));
                        let v = add(_mm256_mul_epi32(ah, r[h]), _mm256_srli_epi64::<24>(_mm256_mul_epu32(al, r[h])));
                        let q = add(_mm256_srlv_epi64(add(v, bias), n[h]), kb[h]);
                        let vf = _mm256_srli_epi64::<1>(add(q, rnd));
                        oor[h] = _mm256_or_si256(oor[h], _mm256_srl_epi64(add(vf, in_range), vbc));
                        let q2 = _mm256_srli_epi64::<1>(q);
                        let vc = _mm256_blendv_epi8(_mm256_srli_epi64::<1>(add(q2, rnd)), vf, same[h]);
                        [srlv(vf, w), srlv(vc, w), and(vf, wm), and(vc, wm)]
                    }};
                }
                let (c0, c1) = (coords!(0), coords!(1));
                let (i0, i1, w0, w1) = ([c0[0], c1[0]], [c0[1], c1[1]], [c0[2], c1[2]], [c0[3], c1[3]]);
                let (ix, wt) = if axis == 0 { (&mut fr.iu, &mut fr.alpha) } else { (&mut fr.iv, &mut fr.beta) };
                st_i(&mut ix[0], pack2(i0[0], i0[1]));
                st_i(&mut ix[1], pack2(i1[0], i1[1]));
                st(&mut wt[0], pack2(w0[0], w0[1]));
                st(&mut wt[1], pack2(w1[0], w1[1]));
            }
            for (h, o) in oor.iter().enumerate() {
                let ok = _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpeq_epi64(*o, zero))) as u64;
                special |= (!ok & 15) << (BLOCK * b + 4 * h);
            }
        }
        special
    }
}

/// The blocks' ALU in AVX2 registers: [`tri32`]'s bits for eight fragments, in 16-bit
/// lanes, four fragments' four channels a register (fragments 0, 1, 4, 5 and 2, 3, 6, 7,
/// as the byte unpacks leave them). Each rounded lerp is one `vpmulhrs`
/// (`(x y + 2^14) >> 15`) of a difference and a weight, both scaled into i16 so that the
/// product is the lerp's term at the rounding's scale:
///
/// - a level's rows: `round_s1(a 2^W + alpha (b - a))` with `s1 = W - G` is
///   `a 2^G + round_s1(alpha (b - a))`, and `round_s1(X) = mulhrs((b - a) 2^G, alpha
///   2^(15-W))` since the product is `X 2^(15 - s1)`;
/// - between the rows: `r0 + round_W(beta (r1 - r0))`, `mulhrs(r1 - r0, beta 2^(15-W))`;
/// - between the levels, `x3 = f 2^L + gamma (c - f)`: the colour `round_{G+L}(x3)` is
///   `(f + 2^(G-1) + floor(gamma (c - f) / 2^L)) >> G` (nested floors), the floor one
///   `vpmulhw` (`(x y) >> 16`) of `2 (c - f)` and `gamma 2^(15-L)`; the contour unit's
///   `round_L(x3)` is `f + mulhrs(c - f, gamma 2^(15-L))` (the contour unit acts only
///   when magnifying, where gamma is 0 and this is `f` whatever its rounding, so no test
///   can see a wrong one here: it is the reference's form regardless).
///
/// Exact under `Fast::alu16`: a difference times its scale is at most `255 * 2^(G+1)` <=
/// 2^15 - 1 (G <= 6), a weight times its scale below 2^15, so no operand or result leaves
/// i16 and no product saturates (the weights are non-negative).
///
/// # Safety
/// The CPU must have AVX2. `levels` is 1 only when every lane's gamma is 0, and then
/// `tx[1]` and `ab`'s coarse halves are not read.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(clippy::too_many_arguments)]
unsafe fn alu16(
    alu: &AluConfig,
    tx: [&[std::arch::x86_64::__m256i; 4]; 2],
    ab: &[std::arch::x86_64::__m256i; 4],
    gamma: std::arch::x86_64::__m256i,
    levels: usize,
    contour: bool,
    out: &mut [[u32; 4]; BLOCK],
    t_ext: &mut [u32; BLOCK],
) {
    use std::arch::x86_64::*;
    let zero = _mm256_setzero_si256();
    let g = _mm_cvtsi32_si128(alu.guard_bits as i32);
    // A fragment's weight (the low word of its lane) in the four words of its texel.
    #[rustfmt::skip]
    let rep = [
        _mm256_setr_epi8(0, 1, 0, 1, 0, 1, 0, 1, 4, 5, 4, 5, 4, 5, 4, 5,
                         0, 1, 0, 1, 0, 1, 0, 1, 4, 5, 4, 5, 4, 5, 4, 5),
        _mm256_setr_epi8(8, 9, 8, 9, 8, 9, 8, 9, 12, 13, 12, 13, 12, 13, 12, 13,
                         8, 9, 8, 9, 8, 9, 8, 9, 12, 13, 12, 13, 12, 13, 12, 13),
    ];
    let spread = |w: __m256i, k: u32| {
        let w = _mm256_sll_epi32(w, _mm_cvtsi32_si128(k as i32));
        [_mm256_shuffle_epi8(w, rep[0]), _mm256_shuffle_epi8(w, rep[1])]
    };
    let words = |t: __m256i| [_mm256_unpacklo_epi8(t, zero), _mm256_unpackhi_epi8(t, zero)];
    let ws = 15 - alu.weight_bits;
    // Level k's bilinear value, two registers of four fragments.
    macro_rules! level {
        ($k:expr) => {{
            let k: usize = $k;
            let wa = spread(ab[k], ws);
            let wbt = spread(ab[2 + k], ws);
            let q = [words(tx[k][0]), words(tx[k][1]), words(tx[k][2]), words(tx[k][3])];
            let row = |a: __m256i, b: __m256i, h: usize| {
                let d = _mm256_sll_epi16(_mm256_sub_epi16(b, a), g);
                _mm256_add_epi16(_mm256_sll_epi16(a, g), _mm256_mulhrs_epi16(d, wa[h]))
            };
            let bil = |h: usize| {
                let (r0, r1) = (row(q[0][h], q[1][h], h), row(q[2][h], q[3][h], h));
                _mm256_add_epi16(r0, _mm256_mulhrs_epi16(_mm256_sub_epi16(r1, r0), wbt[h]))
            };
            [bil(0), bil(1)]
        }};
    }
    let f = level!(0);
    // With gamma 0 the coarse level's value is never needed (c - f is taken as 0).
    let lev = [f, if levels == 2 { level!(1) } else { f }];
    let wg = spread(gamma, 15 - alu.lod_frac_bits);
    let half = _mm256_set1_epi16(1 << (alu.guard_bits - 1));
    let o = out.as_mut_ptr() as *mut __m128i;
    for h in 0..2 {
        let (f, d) = (lev[0][h], _mm256_sub_epi16(lev[1][h], lev[0][h]));
        let fl = _mm256_mulhi_epi16(_mm256_add_epi16(d, d), wg[h]);
        let col = _mm256_srl_epi16(_mm256_add_epi16(_mm256_add_epi16(f, half), fl), g);
        let (lo, hi) = (_mm256_unpacklo_epi16(col, zero), _mm256_unpackhi_epi16(col, zero));
        // SAFETY: fragments 2h, 2h + 1, 2h + 4 and 2h + 5 of eight.
        _mm_storeu_si128(o.add(2 * h), _mm256_castsi256_si128(lo));
        _mm_storeu_si128(o.add(2 * h + 4), _mm256_extracti128_si256::<1>(lo));
        _mm_storeu_si128(o.add(2 * h + 1), _mm256_castsi256_si128(hi));
        _mm_storeu_si128(o.add(2 * h + 5), _mm256_extracti128_si256::<1>(hi));
        if contour {
            // T (word 3 of a fragment's four) of the same four fragments.
            let te = _mm256_add_epi16(f, _mm256_mulhrs_epi16(d, wg[h]));
            t_ext[2 * h] = _mm256_extract_epi16::<3>(te) as u16 as u32;
            t_ext[2 * h + 1] = _mm256_extract_epi16::<7>(te) as u16 as u32;
            t_ext[2 * h + 4] = _mm256_extract_epi16::<11>(te) as u16 as u32;
            t_ext[2 * h + 5] = _mm256_extract_epi16::<15>(te) as u16 as u32;
        }
    }
}

/// One level's bilinear blend of the four texels `q` on `u32` lanes.
#[inline(always)]
fn level4(q: &[[u32; 4]], alpha: u32, beta: u32, wb: u32, s1: u32) -> [u32; 4] {
    let r0 = round4(lerp4(q[0], q[1], alpha, wb), s1);
    let r1 = round4(lerp4(q[2], q[3], alpha, wb), s1);
    round4(lerp4(r0, r1, beta, wb), wb)
}

/// The ALU on `u32` lanes, one lane a channel ([`tex_trilinear::trilinear`]'s bits on
/// 8-bit texels when `8 + guard + max(weight, lod_frac) <= 32`: the largest stage value,
/// `255 * 2^24` plus a rounding half, is below `2^32`; the lerps' wrapping terms cancel).
#[inline(always)]
fn tri32(alu: &AluConfig, t: [[u32; 4]; 8], a: &AddrOut) -> ([u32; 4], u32) {
    let wb = alu.weight_bits;
    let s1 = wb - alu.guard_bits;
    let f = level4(&t[..4], a.alpha_f, a.beta_f, wb, s1);
    let c = level4(&t[4..], a.alpha_c, a.beta_c, wb, s1);
    let x3 = lerp4(f, c, a.gamma, alu.lod_frac_bits);
    (round4(x3, alu.guard_bits + alu.lod_frac_bits), rs32(x3[3], alu.lod_frac_bits))
}

/// [`wrap`] of indices `i` and `i + 1` on axes of `2^lw` texels, lane by lane. Repeat and
/// mirror read only the low `lw + 1` bits, so `u32` arithmetic is exact; clamp takes
/// `clamp(i + 1, 0, s - 1)` as `clamp(i, -1, s - 2) + 1`, which cannot overflow.
#[inline(always)]
fn wrap_lanes<const N: usize>(i: &[i32; N], lw: &[u32; N], mode: WrapMode) -> ([u32; N], [u32; N]) {
    let mut a = [0u32; N];
    let mut b = [0u32; N];
    match mode {
        WrapMode::Repeat => {
            for l in 0..N {
                let m = (1u32 << lw[l]) - 1;
                a[l] = i[l] as u32 & m;
                b[l] = (i[l] as u32).wrapping_add(1) & m;
            }
        }
        WrapMode::Mirror => {
            for l in 0..N {
                let s = 1u32 << lw[l];
                let m2 = 2 * s - 1;
                let x = i[l] as u32 & m2;
                let y = (i[l] as u32).wrapping_add(1) & m2;
                a[l] = if x >= s { m2 - x } else { x };
                b[l] = if y >= s { m2 - y } else { y };
            }
        }
        WrapMode::Clamp => {
            for l in 0..N {
                let s = 1i32 << lw[l];
                a[l] = i[l].max(0).min(s - 1) as u32;
                b[l] = (i[l].max(-1).min(s - 2) + 1) as u32;
            }
        }
    }
    (a, b)
}

/// A block's level constants ([`LevelGeom`] in `u32`), a lane each. Formed per block from
/// the plane, not kept per plane: a mesh scene has tens of thousands of planes.
struct Lanes {
    lw: [u32; BLOCK],
    lh: [u32; BLOCK],
    du: [u32; BLOCK],
    dv: [u32; BLOCK],
    base: [u32; BLOCK],
    n: [u32; BLOCK],
}

impl Lanes {
    /// The constants of level `lvl[l]` in lane `l`: one read when the block is on one
    /// level (nearly always), a read a lane otherwise.
    #[inline(always)]
    fn of(p: &PlaneState, lvl: &[u32; BLOCK]) -> Lanes {
        let mut one = true;
        for l in 1..BLOCK {
            one &= lvl[l] == lvl[0];
        }
        if one {
            let g = LevelGeom::of(p, lvl[0]);
            return Lanes {
                lw: [g.lw; BLOCK],
                lh: [g.lh; BLOCK],
                du: [g.du; BLOCK],
                dv: [g.dv; BLOCK],
                base: [g.base as u32; BLOCK],
                n: [g.n; BLOCK],
            };
        }
        let mut o =
            Lanes { lw: [0; BLOCK], lh: [0; BLOCK], du: [0; BLOCK], dv: [0; BLOCK], base: [0; BLOCK], n: [0; BLOCK] };
        for l in 0..BLOCK {
            let g = LevelGeom::of(p, lvl[l]);
            o.lw[l] = g.lw;
            o.lh[l] = g.lh;
            o.du[l] = g.du;
            o.dv[l] = g.dv;
            o.base[l] = g.base as u32;
            o.n[l] = g.n;
        }
        o
    }
}

/// [`LevelGeom::off_u`] lane by lane, modulo 2^32: the layout is matched once a block and
/// each arm is its own lane loop (`off_v_lanes` is the v axis's twin, as `off_v` is).
#[inline(always)]
fn off_u_lanes(g: &Lanes, t: u32, layout: Layout, iu: &[u32; BLOCK]) -> [u32; BLOCK] {
    let mut o = [0u32; BLOCK];
    let mut su = [0u32; BLOCK];
    for l in 0..BLOCK {
        su[l] = iu[l].wrapping_sub(g.du[l]) & ((1u32 << g.lw[l]) - 1);
    }
    let tm = (1u32 << t) - 1;
    match layout {
        Layout::Tiled => {
            for l in 0..BLOCK {
                o[l] = ((su[l] >> t) << (2 * t)) + (su[l] & tm);
            }
        }
        Layout::Linear => o = su,
        Layout::Morton => {
            for l in 0..BLOCK {
                let n = g.n[l];
                o[l] = spread16(su[l] & ((1u32 << n) - 1)) + ((su[l] >> n) << (2 * n));
            }
        }
    }
    o
}

/// [`LevelGeom::off_v`] lane by lane, modulo 2^32.
#[inline(always)]
fn off_v_lanes(g: &Lanes, t: u32, layout: Layout, iv: &[u32; BLOCK]) -> [u32; BLOCK] {
    let mut o = [0u32; BLOCK];
    let mut sv = [0u32; BLOCK];
    for l in 0..BLOCK {
        sv[l] = iv[l].wrapping_sub(g.dv[l]) & ((1u32 << g.lh[l]) - 1);
    }
    let tm = (1u32 << t) - 1;
    match layout {
        Layout::Tiled => {
            for l in 0..BLOCK {
                o[l] = ((sv[l] >> t) << (g.lw[l].saturating_sub(t) + 2 * t)) + ((sv[l] & tm) << t);
            }
        }
        Layout::Linear => {
            for l in 0..BLOCK {
                o[l] = sv[l] << g.lw[l];
            }
        }
        Layout::Morton => {
            for l in 0..BLOCK {
                let n = g.n[l];
                o[l] = (spread16(sv[l] & ((1u32 << n) - 1)) << 1) + ((sv[l] >> n) << (2 * n));
            }
        }
    }
    o
}

/// [`lerp4`] lane by lane (each lane its own weight).
#[inline(always)]
fn lerp_lanes<const N: usize>(a: &[u32; N], b: &[u32; N], w: &[u32; N], wb: u32) -> [u32; N] {
    let mut o = [0u32; N];
    for l in 0..N {
        o[l] = (a[l] << wb).wrapping_add(w[l].wrapping_mul(b[l])).wrapping_sub(w[l].wrapping_mul(a[l]));
    }
    o
}

/// One level's bilinear blend of `q` (its four corners), lane by lane: [`tri32`]'s steps.
/// (A function, not a closure: a closure does not take `run_avx2`'s target features.)
#[inline(always)]
fn level_lanes<const N: usize>(q: &[[u32; N]], alpha: &[u32; N], beta: &[u32; N], wb: u32, s1: u32) -> [u32; N] {
    let r0 = round_lanes(lerp_lanes(&q[0], &q[1], alpha, wb), s1);
    let r1 = round_lanes(lerp_lanes(&q[2], &q[3], alpha, wb), s1);
    round_lanes(lerp_lanes(&r0, &r1, beta, wb), wb)
}

/// [`rs32`] lane by lane.
#[inline(always)]
fn round_lanes<const N: usize>(x: [u32; N], s: u32) -> [u32; N] {
    if s == 0 {
        x
    } else {
        let mut o = x;
        for v in &mut o {
            *v = (*v + (1 << (s - 1))) >> s;
        }
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A plane whose levels the driver places at `base` (`level_layout`).
    fn plane(lw: u32, lh: u32, du: u32, dv: u32, layout: Layout, base: u32) -> PlaneState {
        let a = tex_addr_gen::AddrConfig::default();
        let (level_base, _) = tex_addr_gen::driver::level_layout(&a, lw, lh, layout, base as u64);
        PlaneState { log2_w: lw, log2_h: lh, d_u: du, d_v: dv, layout, level_base, ..PlaneState::default() }
    }

    /// Chunks are whole windows, eight or so a thread, within their bounds.
    #[test]
    fn chunks_are_whole_windows_within_bounds() {
        for n in [0, 1, 4095, 4096, 287_384, 4_194_304, 1 << 30] {
            for threads in [2, 3, 8] {
                let c = chunk_len(n, threads);
                assert!(c.is_multiple_of(WINDOW) && (CHUNK_MIN..=64 * CHUNK_MIN).contains(&c), "{n} {threads}: {c}");
                if (CHUNK_MIN * threads * 8..64 * CHUNK_MIN * threads * 8).contains(&n) {
                    assert!(n.div_ceil(c) >= threads * 8 && n.div_ceil(c) < threads * 16, "{n} {threads}: {c}");
                }
            }
        }
        assert_eq!(chunk_len(287_384, 2), 16_384);
        assert_eq!(chunk_len(4_194_304, 2), 262_144);
    }

    proptest! {
        /// `level_top` is the largest address of the level's every texel, in each layout,
        /// and `plane_top` the largest of the levels'.
        #[test]
        fn plane_top_is_the_largest_address(
            lw in 0u32..7, lh in 0u32..7, du in any::<u32>(), dv in any::<u32>(),
            layout in prop_oneof![Just(Layout::Tiled), Just(Layout::Linear), Just(Layout::Morton)],
            base in 0u32..1000,
        ) {
            let a = tex_addr_gen::AddrConfig::default();
            let p = plane(lw, lh, du, dv, layout, base);
            let mut top = 0;
            for l in 0..=p.last_level() {
                let g = LevelGeom::of(&p, l);
                let mut level = 0;
                for u in 0..=g.wm {
                    for v in 0..=g.hm {
                        level = level.max(g.base + g.off_u(a.tile_bits, layout, u) + g.off_v(a.tile_bits, layout, v));
                    }
                }
                prop_assert_eq!(level_top(&g, a.tile_bits, layout), level, "level {}", l);
                top = top.max(level);
            }
            prop_assert_eq!(plane_top(&p, &a), top);
        }
    }

    /// A plane is inside a memory one texel longer than its top address, not one of exactly
    /// that length, nor past `2^addr_bits`; a volume plane never.
    #[test]
    fn inside_stops_at_the_last_texel() {
        let a = tex_addr_gen::AddrConfig::default();
        let p = plane(4, 3, 5, 9, Layout::Tiled, 100);
        let top = plane_top(&p, &a) as usize;
        assert!(plane_inside(&p, &a, top + 1));
        assert!(!plane_inside(&p, &a, top));
        let narrow = tex_addr_gen::AddrConfig { addr_bits: (top as u64).ilog2(), ..a };
        assert!(!plane_inside(&p, &narrow, usize::MAX));
        assert!(!plane_inside(&PlaneState { volume: true, ..p }, &a, usize::MAX));
    }
}
