//! The address generator of docs/ARCHITECTURE.md section 10: from a fragment (pixel x, y
//! and plane) to the eight texel addresses of the fine and coarse 2x2 footprints, the
//! bilinear weights of both levels, gamma and the LOD.
//!
//! The arithmetic is split into the pipeline's six stages ([`s1`] .. [`s6`]); the function
//! [`addr_gen`] chains them and the cycle model ([`unit::AddrGenUnit`]) registers between
//! them, so the two cannot disagree. [`driver`] turns a scene plane into the hardware's
//! per-plane state.

pub mod driver;
pub mod tables;
pub mod unit;

use serde::{Deserialize, Serialize};

/// Widths of the address generator (module parameters of `rtl/tex_addr_gen.v`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddrConfig {
    /// Pixel coordinate bits (x, y unsigned).
    pub x_bits: u32,
    /// A, B coefficients of the linear forms (signed).
    pub coef_bits: u32,
    /// C coefficients and the accumulators (signed); `>= coef_bits + x_bits + 2`.
    pub acc_bits: u32,
    /// Mantissa of the normalised W (the divisor), M.
    pub mant_bits: u32,
    /// Index bits of the reciprocal seed table.
    pub recip_table_bits: u32,
    /// Newton-Raphson iterations after the seed (0 or 1).
    pub nr_iters: u32,
    /// Index bits of the log2 table.
    pub log_table_bits: u32,
    /// Sub-texel weight bits (alpha, beta), W.
    pub weight_bits: u32,
    pub lod_int_bits: u32,
    pub lod_frac_bits: u32,
    /// Plane-table index bits (2^plane_bits planes; 1..=16, the plane index is a u16: a
    /// mesh scene needs a wide table, `tmu run` widens it to fit the scene).
    pub plane_bits: u32,
    /// Texel address bits.
    pub addr_bits: u32,
    pub tag_bits: u32,
    /// A tile of the tiled layout, and a cache line of every layout, is `2^tile_bits`
    /// texels square (2: 4x4, 64 bytes; 3: 8x8, 256 bytes; 4: 16x16, 1 KB).
    #[serde(default = "default_tile_bits")]
    pub tile_bits: u32,
    /// A coordinate fragment's u, v, r (section 15.10): signed, in level-0 texels (voxels
    /// along r) with `coord_frac_bits` fraction bits.
    #[serde(default = "default_coord_bits")]
    pub coord_bits: u32,
    #[serde(default = "default_coord_frac_bits")]
    pub coord_frac_bits: u32,
}

fn default_tile_bits() -> u32 {
    3
}

fn default_coord_bits() -> u32 {
    32
}

fn default_coord_frac_bits() -> u32 {
    16
}

impl Default for AddrConfig {
    fn default() -> Self {
        AddrConfig {
            x_bits: 14,
            coef_bits: 32,
            acc_bits: 48,
            mant_bits: 24,
            recip_table_bits: 10,
            nr_iters: 1,
            log_table_bits: 10,
            weight_bits: 9,
            lod_int_bits: 5,
            lod_frac_bits: 10,
            plane_bits: 3,
            addr_bits: 32,
            tag_bits: 15,
            tile_bits: 3,
            coord_bits: 32,
            coord_frac_bits: 16,
        }
    }
}

/// Integer bits of the per-plane LOD constant K (signed, with `lod_frac_bits` fraction).
pub const LODK_INT_BITS: u32 = 12;
/// Fraction bits of the exact-LOD constant `F4 = 4 f^2` (and so of the sum `s`): a wide
/// view has a focal length near one pixel (1.05 px at 179 degrees), where an integer `F4`
/// moved every LOD by `log2(4.39 / 4) = 0.134` levels (docs/ARCHITECTURE.md 10.3).
pub const F4_FRAC_BITS: u32 = 8;
/// Integer part of the level coordinate (texel index before wrap), signed.
pub const INDEX_BITS: u32 = 32;
/// Largest texture side is 2^MAX_LOG2 texels (16384); levels are 0..=MAX_LOG2.
pub const MAX_LOG2: u32 = 14;
/// Number of level-base words per plane.
pub const LEVELS: usize = 16;
/// Words of one plane in the table (docs/ARCHITECTURE.md section 10.2).
pub const PLANE_WORDS: usize = 17 + LEVELS + 5;

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("{0}")]
pub struct ConfigError(pub String);

impl AddrConfig {
    /// This configuration with the plane table widened, if needed, to hold `planes`
    /// entries (the smallest `plane_bits` from the configured one up, at most 16): a mesh
    /// scene has a plane per triangle (docs/ARCHITECTURE.md 19).
    pub fn fitted_to(mut self, planes: usize) -> AddrConfig {
        while planes > 1usize << self.plane_bits && self.plane_bits < 16 {
            self.plane_bits += 1;
        }
        self
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError(m));
        if !(4..=15).contains(&self.x_bits) {
            return bad(format!("x_bits = {}: must be 4..=15", self.x_bits));
        }
        if !(8..=32).contains(&self.coef_bits) {
            return bad(format!("coef_bits = {}: must be 8..=32", self.coef_bits));
        }
        if self.acc_bits < self.coef_bits + self.x_bits + 2 || self.acc_bits > 62 {
            return bad(format!("acc_bits = {}: must be coef_bits + x_bits + 2 ..= 62", self.acc_bits));
        }
        if !(8..=30).contains(&self.mant_bits) {
            return bad(format!("mant_bits = {}: must be 8..=30", self.mant_bits));
        }
        if !(2..=14).contains(&self.recip_table_bits) || self.recip_table_bits >= self.mant_bits {
            return bad(format!("recip_table_bits = {}: must be 2..=14 and < mant_bits", self.recip_table_bits));
        }
        if self.nr_iters > 1 {
            return bad(format!("nr_iters = {}: must be 0 or 1", self.nr_iters));
        }
        if !(2..=12).contains(&self.log_table_bits) {
            return bad(format!("log_table_bits = {}: must be 2..=12", self.log_table_bits));
        }
        if !(1..=12).contains(&self.weight_bits) || !(1..=12).contains(&self.lod_frac_bits) {
            return bad("weight_bits and lod_frac_bits must be 1..=12".into());
        }
        if !(3..=8).contains(&self.lod_int_bits) {
            return bad(format!("lod_int_bits = {}: must be 3..=8", self.lod_int_bits));
        }
        if !(1..=16).contains(&self.plane_bits) || !(16..=32).contains(&self.addr_bits) {
            return bad("plane_bits must be 1..=16 and addr_bits 16..=32".into());
        }
        if !(1..=32).contains(&self.tag_bits) {
            return bad(format!("tag_bits = {}: must be 1..=32", self.tag_bits));
        }
        if !(2..=4).contains(&self.tile_bits) {
            return bad(format!("tile_bits = {}: must be 2..=4 (4x4 to 16x16-texel tiles)", self.tile_bits));
        }
        // A coordinate rides in the accumulators (coord_bits <= acc_bits); its level-0 shift
        // coord_frac_bits - W must be at least 1 (section 15.10), and 15 integer bits
        // reach every wrapped index.
        if self.coord_bits > self.acc_bits
            || self.coord_frac_bits <= self.weight_bits
            || self.coord_frac_bits > 24
            || self.coord_bits < self.coord_frac_bits + 2
        {
            return bad(format!(
                "coord_bits = {}, coord_frac_bits = {}: need weight_bits < coord_frac_bits <= 24 and \
                 coord_frac_bits + 2 <= coord_bits <= acc_bits",
                self.coord_bits, self.coord_frac_bits
            ));
        }
        Ok(())
    }

    /// Bits of the products `P = acc * r`.
    pub fn p_bits(&self) -> u32 {
        self.acc_bits + self.mant_bits + 1
    }

    /// Bits of the level coordinate in units of `2^-W` texels (signed).
    pub fn val_bits(&self) -> u32 {
        INDEX_BITS + self.weight_bits
    }

    /// Bits of the exact-LOD sum `s = (dx2^2 + dy2^2) 2^F4_FRAC_BITS + F4`.
    pub fn s_bits(&self) -> u32 {
        2 * (self.x_bits + 2) + 8 + F4_FRAC_BITS
    }

    /// Texels of a tile and of a cache line, `4^tile_bits`.
    pub fn line_texels(&self) -> u64 {
        1 << (2 * self.tile_bits)
    }

    pub fn lod_bits(&self) -> u32 {
        self.lod_int_bits + self.lod_frac_bits
    }

    pub fn lodk_bits(&self) -> u32 {
        LODK_INT_BITS + self.lod_frac_bits
    }

    /// Width of the internal LOD sum before saturation.
    pub fn lodr_bits(&self) -> u32 {
        self.lodk_bits() + 2
    }
}

/// Wrap modes, as coded in the plane descriptor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum WrapMode {
    #[default]
    Repeat = 0,
    Mirror = 1,
    Clamp = 2,
}

impl WrapMode {
    pub fn from_code(c: u32) -> WrapMode {
        match c & 3 {
            1 => WrapMode::Mirror,
            2 | 3 => WrapMode::Clamp,
            _ => WrapMode::Repeat,
        }
    }
}

/// Texture memory layout of a plane's texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// 8x8-texel tiles, tiles row-major, texels row-major inside a tile.
    #[default]
    Tiled = 0,
    /// Row-major texels.
    Linear = 1,
    /// Z order (Morton) over the whole level: texel `(u, v)` at the bit interleave of `u`
    /// and `v` (u in the even bits) over `min(lw, lh)` bits, the longer axis's remaining bits
    /// above. Every aligned 8x8 block is one line, and the line's sets follow Z order too.
    Morton = 2,
}

impl Layout {
    /// The 2-bit field of word 13 (`layout[23:22]`): 0 tiled, 1 linear, 2 and 3 Morton.
    pub fn from_code(c: u32) -> Layout {
        match c & 3 {
            0 => Layout::Tiled,
            1 => Layout::Linear,
            _ => Layout::Morton,
        }
    }
}

/// One plane of the hardware plane table, in the hardware's number formats.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlaneState {
    /// Linear forms `acc = a*x + b*y + c` for u, v, w (section 10.2).
    pub au: i64,
    pub bu: i64,
    pub cu: i64,
    pub av: i64,
    pub bv: i64,
    pub cv: i64,
    pub aw: i64,
    pub bw: i64,
    pub cw: i64,
    /// `SU - SW + 2M - 1`: the common exponent's per-plane part.
    pub uv_shift: i32,
    /// LOD constant K, `lod_frac_bits` fraction bits.
    pub lod_k: i64,
    /// Add `log2(dx2^2 + dy2^2 + f4)` (exact D^2 LOD) or not (Z^2).
    pub lod_exact: bool,
    /// `4 f^2`, rounded (exact LOD only).
    pub f4: u64,
    /// `width - 1`, `height - 1`: `dx2 = 2x - cx2`, `dy2 = 2y - cy2`.
    pub cx2: u32,
    pub cy2: u32,
    pub log2_w: u32,
    pub log2_h: u32,
    pub wrap_u: WrapMode,
    pub wrap_v: WrapMode,
    pub contour: bool,
    pub layout: Layout,
    /// Eq. 8's grid offsets (0..3): texel `i` of level `l` is stored at position
    /// `(i - (d >> l)) mod 2^lw` of its axis, so the compressed 4x4 block grid starts at
    /// texel `d >> l` of the level. 0 for uncompressed textures.
    pub d_u: u32,
    pub d_v: u32,
    /// Texel address of each level's first texel.
    pub level_base: [u32; LEVELS],
    /// A volume plane (section 15.6): `r*W = ar*x + br*y + cr` is the fourth linear form,
    /// the two quads are slices `floor(r - 1/2)` and the next one of a bricked volume of
    /// `2^log2_w x 2^log2_h x 2^log2_d` voxels at `level_base[0]`.
    #[serde(default)]
    pub volume: bool,
    #[serde(default)]
    pub ar: i64,
    #[serde(default)]
    pub br: i64,
    #[serde(default)]
    pub cr: i64,
    #[serde(default)]
    pub log2_d: u32,
    #[serde(default)]
    pub wrap_r: WrapMode,
    /// Word 13 bit 29 (section 15.9): the filtered result indexes the classification
    /// table after the contour unit (a post-classified scalar volume).
    #[serde(default)]
    pub classify: bool,
}

impl PlaneState {
    /// `max(log2_w, log2_h)`: the last level.
    #[inline]
    pub fn last_level(&self) -> u32 {
        self.log2_w.max(self.log2_h)
    }
}

fn mask(bits: u32) -> u64 {
    if bits >= 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    }
}

/// Sign-extends the low `bits` of `v`.
pub fn sext(v: i128, bits: u32) -> i128 {
    let sh = 128 - bits;
    (v << sh) >> sh
}

/// Saturates to the signed `bits`-bit range.
#[inline(always)]
pub fn sat(v: i128, bits: u32) -> i128 {
    let hi = (1i128 << (bits - 1)) - 1;
    v.clamp(-hi - 1, hi)
}

/// [`sat`] of an `i64` (the same value for every `bits >= 1`): a 128-bit clamp is
/// several times the instructions of a 64-bit one.
#[inline(always)]
pub fn sat64(v: i64, bits: u32) -> i64 {
    if bits >= 64 {
        return v;
    }
    let hi = (1i64 << (bits - 1)) - 1;
    v.clamp(-hi - 1, hi)
}

/// Stage 1 output: the three linear forms and the exact-LOD sum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct S1 {
    pub acc_u: i64,
    pub acc_v: i64,
    pub acc_w: i64,
    pub acc_r: i64,
    pub s: u64,
    /// A coordinate fragment (section 15.10): `acc_u, acc_v, acc_r` hold its u, v, r and
    /// `acc_w` its LOD, each sign-extended; no divide follows.
    pub coord: bool,
}

/// The coordinates a coordinate fragment carries (section 15.10), as its ports hold them:
/// `u`, `v`, `r` the low `coord_bits` (two's complement, `coord_frac_bits` fraction bits,
/// level-0 texels), `lod` the low `lod_bits` (two's complement, `lod_frac_bits` fraction
/// bits: the format of `lod_o`). Higher bits are ignored, as the ports would cut them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Coords {
    pub u: i64,
    pub v: i64,
    pub r: i64,
    pub lod: i64,
}

impl Coords {
    /// The fixed-point coordinates nearest to real `u, v, r` (texels) and `lod` (levels),
    /// saturated to the ports' ranges; `None` for a non-finite value.
    pub fn quantise(cfg: &AddrConfig, u: f64, v: f64, r: f64, lod: f64) -> Option<Coords> {
        let q = |x: f64, frac: u32, bits: u32| -> Option<i64> {
            if !x.is_finite() {
                return None;
            }
            let hi = ((1i128 << (bits - 1)) - 1) as f64;
            Some((x * (1u64 << frac) as f64).round().clamp(-hi - 1.0, hi) as i64)
        };
        let (cf, cb) = (cfg.coord_frac_bits, cfg.coord_bits);
        Some(Coords {
            u: q(u, cf, cb)?,
            v: q(v, cf, cb)?,
            r: q(r, cf, cb)?,
            lod: q(lod, cfg.lod_frac_bits, cfg.lod_bits())?,
        })
    }
}

/// Stage 1: eq. 1 in integers, wrapping at `acc_bits` like the RTL (the driver keeps real
/// values in range), and `s = ((2x - cx2)^2 + (2y - cy2)^2) 2^F4_FRAC_BITS + f4`.
pub fn s1(cfg: &AddrConfig, p: &PlaneState, x: u32, y: u32) -> S1 {
    s1_in(cfg, p, x, y, None)
}

/// Stage 1 of any fragment: a coordinate fragment (section 15.10) loads its u, v, r and
/// LOD into the accumulators in place of the linear forms (`s` is formed from x, y as
/// always, and unused).
#[inline(always)]
pub fn s1_in(cfg: &AddrConfig, p: &PlaneState, x: u32, y: u32, coord: Option<&Coords>) -> S1 {
    let (x64, y64) = ((x as u64 & mask(cfg.x_bits)) as i64, (y as u64 & mask(cfg.x_bits)) as i64);
    let (x, y) = (x64 as i128, y64 as i128);
    // The accumulator keeps the low ACC_BITS (at most 62, `validate`) of the form, sign
    // extended: those are the low bits of the wrapping 64-bit sum, so i64 arithmetic gives
    // the same value as the exact form at a fraction of i128's cost.
    let sh = 64 - cfg.acc_bits;
    let lin =
        |a: i64, b: i64, c: i64| (a.wrapping_mul(x64).wrapping_add(b.wrapping_mul(y64)).wrapping_add(c) << sh) >> sh;
    let dx = 2 * x - p.cx2 as i128;
    let dy = 2 * y - p.cy2 as i128;
    let s = ((((dx * dx + dy * dy) << F4_FRAC_BITS) + p.f4 as i128) as u128 & mask(cfg.s_bits()) as u128) as u64;
    if let Some(c) = coord {
        let cb = cfg.coord_bits;
        let ext = |v: i64, bits: u32| sext(v as i128, bits) as i64;
        return S1 {
            acc_u: ext(c.u, cb),
            acc_v: ext(c.v, cb),
            acc_w: ext(c.lod, cfg.lod_bits()),
            acc_r: ext(c.r, cb),
            s,
            coord: true,
        };
    }
    S1 {
        acc_u: lin(p.au, p.bu, p.cu),
        acc_v: lin(p.av, p.bv, p.cv),
        acc_w: lin(p.aw, p.bw, p.cw),
        acc_r: lin(p.ar, p.br, p.cr),
        s,
        coord: false,
    }
}

/// `LOG2(z)` for `z >= 1`: leading-one position and a table of the fraction, with
/// `lod_frac_bits` fraction bits (section 10.4).
pub fn log2_fixed(cfg: &AddrConfig, z: u64) -> i64 {
    tables::with_tables(cfg, |t| log2_fixed_with(cfg, &t.log2, z))
}

/// [`log2_fixed`] with the log2 table in hand (`log2`: [`tables::log2_value`] of every
/// index): stage 2 looks its three ROM entries up under one borrow of the cached tables,
/// and the fast path holds its own copy.
#[inline(always)]
pub fn log2_fixed_with(cfg: &AddrConfig, log2: &[u32], z: u64) -> i64 {
    let z = z.max(1);
    let e = 63 - z.leading_zeros();
    let t = cfg.log_table_bits;
    // The t bits below the leading one (zeros shifted in when e < t).
    let idx = if e >= t { (z >> (e - t)) & mask(t) } else { (z << (t - e)) & mask(t) };
    ((e as i64) << cfg.lod_frac_bits) + log2[idx as usize] as i64
}

/// Stage 2 output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct S2 {
    pub acc_u: i64,
    pub acc_v: i64,
    pub acc_r: i64,
    /// Normalised |W| mantissa, `[2^(M-1), 2^M)`.
    pub m: u32,
    /// Reciprocal seed.
    pub r0: u32,
    /// Exponent of W: the index of its leading one, less `M - 1`.
    pub p: i32,
    /// LOD before clamping, `lodr_bits` signed.
    pub lod_raw: i64,
    pub coord: bool,
}

/// Stage 2: normalise W (W <= 0 is taken as 1: such a fragment is not on the plane and
/// gets a defined, saturated result), seed the reciprocal, and the LOD sum.
pub fn s2(cfg: &AddrConfig, p: &PlaneState, a: &S1) -> S2 {
    tables::with_tables(cfg, |t| s2_with(cfg, t, p, a))
}

/// [`s2`] with the tables in hand (`t` built for `cfg`: [`tables::Tables::fits`]).
#[inline(always)]
pub fn s2_with(cfg: &AddrConfig, t: &tables::Tables, p: &PlaneState, a: &S1) -> S2 {
    debug_assert!(t.fits(cfg));
    // W >= 1 fits 64 bits (an i64 accumulator), as does s (S_BITS <= 64).
    let w = a.acc_w.max(1) as u64;
    let e = 63 - w.leading_zeros();
    let mm = cfg.mant_bits;
    let m = if e >= mm - 1 { (w >> (e - (mm - 1))) as u32 } else { (w << (mm - 1 - e)) as u32 };
    let idx = (m >> (mm - 1 - cfg.recip_table_bits)) & mask(cfg.recip_table_bits) as u32;
    let r0 = t.recip[idx as usize];
    let mut lod = p.lod_k - 2 * log2_fixed_with(cfg, &t.log2, w);
    if p.lod_exact {
        lod += log2_fixed_with(cfg, &t.log2, a.s);
    }
    // A coordinate fragment's LOD is its own (sign-extended in acc_w; the normaliser's
    // m, r0, p are formed from it as from any w and go unused).
    if a.coord {
        lod = a.acc_w;
    }
    S2 {
        acc_u: a.acc_u,
        acc_v: a.acc_v,
        acc_r: a.acc_r,
        m,
        r0,
        p: e as i32 - (mm as i32 - 1),
        lod_raw: sat64(lod, cfg.lodr_bits()),
        coord: a.coord,
    }
}

/// Stage 3 output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct S3 {
    pub acc_u: i64,
    pub acc_v: i64,
    pub acc_r: i64,
    /// Reciprocal `~ 2^(2M-1) / m`, at most `2^M`.
    pub r: u32,
    pub p: i32,
    pub fine: u32,
    pub coarse: u32,
    pub gamma: u32,
    /// Saturated LOD for the contour unit (`lod_bits` two's complement).
    pub lod: u32,
    pub coord: bool,
}

/// Newton-Raphson step `r1 = r0 * (2^(2M) - m*r0) >> (2M - 1)`, truncating; never above
/// the true reciprocal.
pub fn newton(cfg: &AddrConfig, m: u32, r0: u32) -> u32 {
    let mm = cfg.mant_bits;
    let t = m as u128 * r0 as u128;
    let e = (1u128 << (2 * mm)) - t;
    ((r0 as u128 * e) >> (2 * mm - 1)) as u32
}

/// Stage 3: reciprocal refinement and level selection.
#[inline(always)]
pub fn s3(cfg: &AddrConfig, p: &PlaneState, b: &S2) -> S3 {
    let r = if cfg.nr_iters == 1 { newton(cfg, b.m, b.r0) } else { b.r0 };
    let l = cfg.lod_frac_bits;
    let last = p.last_level();
    let mag = b.lod_raw < 0;
    let int = b.lod_raw >> l;
    let fine = if mag { 0 } else { (int as u64).min(last as u64) as u32 };
    let coarse = (fine + 1).min(last);
    let gamma = if mag || fine >= last { 0 } else { (b.lod_raw as u64 & mask(l)) as u32 };
    let lod = (sat64(b.lod_raw, cfg.lod_bits()) as u64 & mask(cfg.lod_bits())) as u32;
    // A volume has no MIP levels (15.1): u and v are read on level 0; S5 sets the slices.
    let (fine, coarse, gamma, lod) = if p.volume { (0, 0, 0, 0) } else { (fine, coarse, gamma, lod) };
    S3 { acc_u: b.acc_u, acc_v: b.acc_v, acc_r: b.acc_r, r, p: b.p, fine, coarse, gamma, lod, coord: b.coord }
}

/// Stage 4 output: the block-floating-point pair (`pu`, `pv` share the exponent `p`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct S4 {
    pub pu: i128,
    pub pv: i128,
    pub pr: i128,
    pub p: i32,
    pub fine: u32,
    pub coarse: u32,
    pub gamma: u32,
    pub lod: u32,
    /// A coordinate fragment: `pu, pv, pr` are its u, v, r (no product), S5's shift is
    /// `level + coord_frac_bits - W`.
    pub coord: bool,
}

/// Stage 4: `P = acc * r` for u, v and r; a coordinate fragment's `P` is its coordinate.
pub fn s4(cfg: &AddrConfig, c: &S3) -> S4 {
    let _ = cfg;
    let prod = |acc: i64| if c.coord { acc as i128 } else { acc as i128 * c.r as i128 };
    S4 {
        pu: prod(c.acc_u),
        pv: prod(c.acc_v),
        pr: prod(c.acc_r),
        p: c.p,
        fine: c.fine,
        coarse: c.coarse,
        gamma: c.gamma,
        lod: c.lod,
        coord: c.coord,
    }
}

/// The level coordinate in units of `2^-W` texels, `u_l = u/2^l - 1/2` rounded half up
/// (section 10.5): `(P + 2^(s-1) - 2^(s+W-1)) >> s`, `s = l + uv_shift + p - W`,
/// saturated; `s < 1` saturates by the sign of `P`, `s > p_bits` is exact as `p_bits`.
#[inline]
pub fn level_coord(cfg: &AddrConfig, pw: i128, shift: i32) -> i128 {
    CoordK::of(cfg).level_coord(pw, shift) as i128
}

/// The constants of [`level_coord`] for one configuration, hoisted out of a loop over
/// fragments (the fast path forms four level coordinates a fragment).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoordK {
    p_bits: u32,
    /// `2^(val_bits - 1) - 1`: the saturation bound.
    hi: i64,
    /// `2^(W-1)`.
    half: i64,
}

impl CoordK {
    pub fn of(cfg: &AddrConfig) -> CoordK {
        CoordK { p_bits: cfg.p_bits(), hi: (1i64 << (cfg.val_bits() - 1)) - 1, half: 1i64 << (cfg.weight_bits - 1) }
    }

    /// [`level_coord`] of `pw` at `shift`.
    #[inline(always)]
    pub fn level_coord(&self, pw: i128, shift: i32) -> i64 {
        if shift < 1 {
            return if pw >= 0 { self.hi } else { -self.hi - 1 };
        }
        // `(P + 2^(s-1) - 2^(s+W-1)) >> s` is `((P >> (s-1)) + 1) >> 1` less `2^(W-1)` (nested
        // floors; `2^(s+W-1)` is a multiple of `2^s`). When `P >> (s-1)` fits 64 bits (nearly
        // always) the rest is i64 arithmetic (`of_q`), where the cycle model, the reference
        // and the fast path spend their time. Beyond 64 bits the result saturates
        // (`val_bits` <= 44).
        let s = (shift as u32).min(self.p_bits);
        self.of_floor(pw >> (s - 1))
    }

    /// [`Self::level_coord`] at `shift` and at `shift + 1` (the coarse level above a fine
    /// one): within `1..p_bits` the second floor is the first one halved,
    /// `floor(floor(P / 2^(s-1)) / 2) = floor(P / 2^s)`, so one wide shift serves both.
    #[inline(always)]
    pub fn level_coord_pair(&self, pw: i128, shift: i32) -> (i64, i64) {
        if shift < 1 || shift as u32 >= self.p_bits {
            return (self.level_coord(pw, shift), self.level_coord(pw, shift + 1));
        }
        let x = pw >> (shift - 1);
        let q = x as i64;
        if q as i128 == x {
            (self.of_q(q), self.of_q(q >> 1))
        } else {
            (self.of_floor(x), self.of_floor(x >> 1))
        }
    }

    /// The coordinate of `x = P >> (s-1)`.
    #[inline(always)]
    fn of_floor(&self, x: i128) -> i64 {
        let q = x as i64;
        if q as i128 != x {
            return if x < 0 { -self.hi - 1 } else { self.hi };
        }
        self.of_q(q)
    }

    /// The saturation bound `2^(val_bits - 1) - 1`.
    pub fn hi(&self) -> i64 {
        self.hi
    }

    /// `2^(W-1)`, half a texel.
    pub fn half(&self) -> i64 {
        self.half
    }

    /// `P_BITS`: shifts from here on give the same coordinate.
    pub fn p_bits(&self) -> u32 {
        self.p_bits
    }

    /// The coordinate of `q = P >> (s-1)` when it fits 64 bits: `(q >> 1) + (q & 1)` is
    /// `(q + 1) >> 1` without its overflow at `i64::MAX`.
    #[inline(always)]
    pub fn of_q(&self, q: i64) -> i64 {
        let v = (q >> 1) + (q & 1) - self.half;
        v.max(-self.hi - 1).min(self.hi)
    }
}

/// Wraps a texel index on an axis of `2^lw` texels.
#[inline]
pub fn wrap(i: i64, lw: u32, mode: WrapMode) -> u32 {
    let size = 1i64 << lw;
    match mode {
        WrapMode::Repeat => (i & (size - 1)) as u32,
        WrapMode::Mirror => {
            let m = i & (2 * size - 1);
            (if m >= size { 2 * size - 1 - m } else { m }) as u32
        }
        WrapMode::Clamp => i.max(0).min(size - 1) as u32,
    }
}

/// One level's footprint after stage 5: wrapped indices `[i, i+1]` per axis and weights.
/// In C layout, `iu` then `iv`: the AVX2 stage 6 loads the four as one vector.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C)]
pub struct LevelQuad {
    pub iu: [u32; 2],
    pub iv: [u32; 2],
    pub alpha: u32,
    pub beta: u32,
}

/// Stage 5 output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct S5 {
    pub fine: u32,
    pub coarse: u32,
    pub gamma: u32,
    pub lod: u32,
    pub q: [LevelQuad; 2],
    /// A volume plane's slices `k0`, `k1` (0 on a 2-D plane).
    pub ir: [u32; 2],
}

/// `sh = level + uv_shift + p - W`: the common exponent and the level in one shift; a
/// coordinate fragment's exponent is fixed, `sh = level + coord_frac_bits - W`.
pub fn level_shift(cfg: &AddrConfig, p: &PlaneState, d: &S4, level: u32) -> i32 {
    let e = if d.coord { cfg.coord_frac_bits as i32 } else { p.uv_shift + d.p };
    level as i32 + e - cfg.weight_bits as i32
}

/// One level's quad from its two coordinates (`vu`, `vv`, units of `2^-W` texels).
#[inline(always)]
fn level_quad(cfg: &AddrConfig, p: &PlaneState, level: u32, vu: i64, vv: i64) -> LevelQuad {
    let w = cfg.weight_bits;
    let axis = |val: i64, log2: u32, mode: WrapMode| {
        let i = val >> w;
        let frac = (val as u64 & mask(w)) as u32;
        let lw = log2.saturating_sub(level);
        ([wrap(i, lw, mode), wrap(i + 1, lw, mode)], frac)
    };
    let (iu, alpha) = axis(vu, p.log2_w, p.wrap_u);
    let (iv, beta) = axis(vv, p.log2_h, p.wrap_v);
    LevelQuad { iu, iv, alpha, beta }
}

/// The fine and the coarse level's quads. The coarse level is the fine one or the next
/// (or, on a volume, whatever S3 chose), so one wide shift usually serves both
/// ([`CoordK::level_coord_pair`]).
#[inline(always)]
fn level_quads(cfg: &AddrConfig, p: &PlaneState, d: &S4) -> [LevelQuad; 2] {
    let ((uf, uc), (vf, vc)) = level_coords(cfg, p, d);
    [level_quad(cfg, p, d.fine, uf, vf), level_quad(cfg, p, d.coarse, uc, vc)]
}

/// The fine and the coarse level's coordinates, `((u_fine, u_coarse), (v_fine,
/// v_coarse))` in units of `2^-W` texels: what [`s5`] wraps.
#[inline(always)]
pub fn level_coords(cfg: &AddrConfig, p: &PlaneState, d: &S4) -> ((i64, i64), (i64, i64)) {
    let k = CoordK::of(cfg);
    let sf = level_shift(cfg, p, d, d.fine);
    // Both axes in each branch: a closure over the axis was left as a call.
    let ((uf, uc), (vf, vc)) = if d.coarse == d.fine {
        let (u, v) = (k.level_coord(d.pu, sf), k.level_coord(d.pv, sf));
        ((u, u), (v, v))
    } else if d.coarse == d.fine + 1 {
        (k.level_coord_pair(d.pu, sf), k.level_coord_pair(d.pv, sf))
    } else {
        let sc = level_shift(cfg, p, d, d.coarse);
        ((k.level_coord(d.pu, sf), k.level_coord(d.pu, sc)), (k.level_coord(d.pv, sf), k.level_coord(d.pv, sc)))
    };
    ((uf, uc), (vf, vc))
}

/// Stage 5: the paper's four numbers per coordinate (fine and coarse integer and
/// fraction), wrapped.
#[inline(always)]
pub fn s5(cfg: &AddrConfig, p: &PlaneState, d: &S4) -> S5 {
    let q = level_quads(cfg, p, d);
    if !p.volume {
        return S5 { fine: d.fine, coarse: d.coarse, gamma: d.gamma, lod: d.lod, q, ir: [0, 0] };
    }
    // Section 15.6: r on level 0's shift (S3 zeroed fine), the two slices, gamma the top
    // L bits of r's fraction (none when both quads are the same slice).
    let w = cfg.weight_bits;
    let val = level_coord(cfg, d.pr, level_shift(cfg, p, d, 0));
    let i = (val >> w) as i64;
    let f = (val as u64 & mask(w)) as u128;
    let k = [wrap(i, p.log2_d, p.wrap_r), wrap(i + 1, p.log2_d, p.wrap_r)];
    let gamma =
        if k[0] == k[1] { 0 } else { (((f << cfg.lod_frac_bits) >> w) as u64 & mask(cfg.lod_frac_bits)) as u32 };
    S5 { fine: k[0] & 15, coarse: k[1] & 15, gamma, lod: d.lod, q, ir: k }
}

/// Bit interleave of the low 16 bits of `u` (even bits) and `v` (odd bits).
pub fn interleave(u: u32, v: u32) -> u64 {
    spread16(u) as u64 | (spread16(v) as u64) << 1
}

/// One level's addressing constants, and the address split into a u part and a v part
/// ([`LevelGeom::off_u`], [`LevelGeom::off_v`]) whose sum plus the level base is
/// [`texel_address`] in every layout: a quad's four addresses then cost two u parts and
/// two v parts, where four whole addresses recomputed the level's constants four times.
/// Stage 6 and the fast path use it; `texel_address` is the plain statement of eq. 8, and a
/// test holds the two equal.
///
/// In C layout, `du, dv, wm, hm` then `lw, lh`: the cycle model's AVX2 stage 6 loads
/// each run as one vector (the offsets are asserted below).
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct LevelGeom {
    /// `d_u >> level`, `d_v >> level`.
    pub du: u32,
    pub dv: u32,
    /// `2^lw - 1`, `2^lh - 1` (formed once, not at each of a quad's corners).
    pub wm: u32,
    pub hm: u32,
    pub lw: u32,
    pub lh: u32,
    /// Morton: `min(lw, lh)`.
    pub n: u32,
    pub base: u64,
}

const _: () = {
    assert!(std::mem::offset_of!(LevelGeom, dv) == 4);
    assert!(std::mem::offset_of!(LevelGeom, wm) == 8);
    assert!(std::mem::offset_of!(LevelGeom, hm) == 12);
    assert!(std::mem::offset_of!(LevelGeom, lw) == 16);
    assert!(std::mem::offset_of!(LevelGeom, lh) == 20);
    assert!(std::mem::offset_of!(LevelQuad, iv) == 8);
};

/// The low 16 bits of `x` on the even bits of the result (Morton order's one axis). In
/// `u32`, which the fast path's lane loops vectorise.
#[inline(always)]
pub fn spread16(x: u32) -> u32 {
    let mut x = x & 0xffff;
    x = (x | x << 8) & 0x00ff_00ff;
    x = (x | x << 4) & 0x0f0f_0f0f;
    x = (x | x << 2) & 0x3333_3333;
    (x | x << 1) & 0x5555_5555
}

impl LevelGeom {
    #[inline(always)]
    pub fn of(p: &PlaneState, level: u32) -> LevelGeom {
        let lw = p.log2_w.saturating_sub(level);
        let lh = p.log2_h.saturating_sub(level);
        LevelGeom {
            lw,
            lh,
            du: p.d_u.checked_shr(level).unwrap_or(0),
            dv: p.d_v.checked_shr(level).unwrap_or(0),
            base: p.level_base[level as usize] as u64,
            n: lw.min(lh),
            wm: mask(lw) as u32,
            hm: mask(lh) as u32,
        }
    }

    /// The u part of a texel address with `t`-bit tiles.
    #[inline(always)]
    pub fn off_u(&self, t: u32, layout: Layout, iu: u32) -> u64 {
        let su = iu.wrapping_sub(self.du) & self.wm;
        match layout {
            Layout::Tiled => (((su >> t) as u64) << (2 * t)) + (su & ((1 << t) - 1)) as u64,
            Layout::Linear => su as u64,
            // Below min(lw, lh) the bits interleave; above it only the longer axis has bits,
            // so the high part `(su | sv) >> n` is the sum of the two axes' high parts.
            Layout::Morton => spread16(su & mask(self.n) as u32) as u64 + (((su >> self.n) as u64) << (2 * self.n)),
        }
    }

    /// The v part of a texel address with `t`-bit tiles.
    #[inline(always)]
    pub fn off_v(&self, t: u32, layout: Layout, iv: u32) -> u64 {
        let sv = iv.wrapping_sub(self.dv) & self.hm;
        match layout {
            Layout::Tiled => {
                (((sv >> t) as u64) << (self.lw.saturating_sub(t) + 2 * t)) + (((sv & ((1 << t) - 1)) as u64) << t)
            }
            Layout::Linear => (sv as u64) << self.lw,
            Layout::Morton => {
                ((spread16(sv & mask(self.n) as u32) as u64) << 1) + (((sv >> self.n) as u64) << (2 * self.n))
            }
        }
    }
}

/// Texel address of texel `(iu, iv)` of `level` (eq. 8, section 10.3 S6): the indices are
/// moved to their storage positions by the grid offsets, then laid out.
pub fn texel_address(cfg: &AddrConfig, p: &PlaneState, level: u32, iu: u32, iv: u32) -> u32 {
    let lw = p.log2_w.saturating_sub(level);
    let lh = p.log2_h.saturating_sub(level);
    let base = p.level_base[level as usize] as u64;
    let su = iu.wrapping_sub(p.d_u.checked_shr(level).unwrap_or(0)) & mask(lw) as u32;
    let sv = iv.wrapping_sub(p.d_v.checked_shr(level).unwrap_or(0)) & mask(lh) as u32;
    let off = match p.layout {
        Layout::Tiled => {
            let t = cfg.tile_bits;
            let m = (1u32 << t) - 1;
            let tile = (((sv >> t) as u64) << lw.saturating_sub(t)) + (su >> t) as u64;
            (tile << (2 * t)) + (((sv & m) as u64) << t) + (su & m) as u64
        }
        Layout::Linear => ((sv as u64) << lw) + su as u64,
        Layout::Morton => {
            let n = lw.min(lh);
            (interleave(su, sv) & mask(2 * n)) | (((su | sv) >> n) as u64) << (2 * n)
        }
    };
    ((base + off) & mask(cfg.addr_bits)) as u32
}

/// Texel address of voxel `(x, y, z)` of a volume plane (section 15.6; the layout of
/// 15.2, `tex_volume::brick::BrickLayout`, for any 4-bit log2 fields).
pub fn voxel_address(cfg: &AddrConfig, p: &PlaneState, x: u32, y: u32, z: u32) -> u32 {
    let t = cfg.tile_bits;
    let hb = [(2 * t).div_ceil(3), (2 * t + 1) / 3, 2 * t / 3];
    let c = [x as u64, y as u64, (z >> 1) as u64];
    let mut o = 0u64;
    for j in 0..2 * t {
        o |= (c[(j % 3) as usize] >> (j / 3) & 1) << j;
    }
    let n = [p.log2_w.saturating_sub(hb[0]), p.log2_h.saturating_sub(hb[1]), p.log2_d.saturating_sub(1 + hb[2])];
    let b = [c[0] >> hb[0], c[1] >> hb[1], c[2] >> hb[2]];
    let mut morton = 0u128;
    let mut k = 0;
    for bit in 0..16 {
        for a in 0..3 {
            if bit < n[a] {
                morton |= ((b[a] >> bit & 1) as u128) << k;
                k += 1;
            }
        }
    }
    let line = ((z as u128 & 1) << (n[0] + n[1] + n[2])) | morton;
    let a = p.level_base[0] as u128 + (line << (2 * t)) + o as u128;
    (a & mask(cfg.addr_bits) as u128) as u32
}

/// What the address generator hands the fetch unit for one fragment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AddrOut {
    /// Fine quad t00, t10, t01, t11, then the coarse quad (section 2 order).
    pub addr: [u32; 8],
    pub alpha_f: u32,
    pub beta_f: u32,
    pub alpha_c: u32,
    pub beta_c: u32,
    pub gamma: u32,
    pub lod: u32,
    pub fine: u32,
    pub coarse: u32,
    pub contour: bool,
    /// The plane's `classify` bit (section 15.9).
    pub classify: bool,
    /// The plane's layout (the cache's bank function depends on it, section 13.1).
    pub layout: Layout,
}

/// Stage 6: the eight addresses.
pub fn s6(cfg: &AddrConfig, p: &PlaneState, e: &S5) -> AddrOut {
    s6_with(cfg, p, e, |level| LevelGeom::of(p, level))
}

/// [`s6`] with each level's [`LevelGeom`] from `geom` (the address generator's unit keeps
/// every plane's levels, formed when the plane is written; `geom` is not asked on a
/// volume plane).
#[inline(always)]
pub fn s6_with(cfg: &AddrConfig, p: &PlaneState, e: &S5, geom: impl Fn(u32) -> LevelGeom) -> AddrOut {
    let mut addr = [0u32; 8];
    let (t, m) = (cfg.tile_bits, mask(cfg.addr_bits));
    if p.volume {
        for (lvl, q) in e.q.iter().enumerate() {
            for dv in 0..2 {
                for du in 0..2 {
                    addr[lvl * 4 + dv * 2 + du] = voxel_address(cfg, p, q.iu[du], q.iv[dv], e.ir[lvl]);
                }
            }
        }
    } else {
        // texel_address of each corner, the level's constants and each axis's part once.
        for (lvl, q) in e.q.iter().enumerate() {
            let g = geom(if lvl == 0 { e.fine } else { e.coarse });
            let u = [g.off_u(t, p.layout, q.iu[0]), g.off_u(t, p.layout, q.iu[1])];
            let v = [g.off_v(t, p.layout, q.iv[0]), g.off_v(t, p.layout, q.iv[1])];
            for dv in 0..2 {
                for du in 0..2 {
                    addr[lvl * 4 + dv * 2 + du] = ((g.base + u[du] + v[dv]) & m) as u32;
                }
            }
        }
    }
    s6_out(p, e, addr)
}

/// Stage 6's outputs for addresses `addr`: the rest is carried from stage 5 and the plane.
#[inline(always)]
pub fn s6_out(p: &PlaneState, e: &S5, addr: [u32; 8]) -> AddrOut {
    AddrOut {
        addr,
        alpha_f: e.q[0].alpha,
        beta_f: e.q[0].beta,
        alpha_c: e.q[1].alpha,
        beta_c: e.q[1].beta,
        gamma: e.gamma,
        lod: e.lod,
        fine: e.fine,
        coarse: e.coarse,
        contour: p.contour,
        classify: p.classify,
        layout: p.layout,
    }
}

/// Internal values of one fragment, for error reports: the unwrapped fine-level
/// coordinates (units of `2^-W` texels) and the LOD before saturation (`2^-L` levels).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Probe {
    pub val_u: i128,
    pub val_v: i128,
    /// A volume plane's r on level 0's shift (0 on a 2-D plane).
    pub val_r: i128,
    pub lod_raw: i64,
}

/// [`addr_gen`] plus the [`Probe`] of the same computation.
pub fn addr_gen_probe(cfg: &AddrConfig, p: &PlaneState, x: u32, y: u32) -> (AddrOut, Probe) {
    addr_gen_probe_in(cfg, p, x, y, None)
}

/// [`addr_gen_probe`] of any fragment (a coordinate fragment with `Some`, section 15.10).
pub fn addr_gen_probe_in(cfg: &AddrConfig, p: &PlaneState, x: u32, y: u32, coord: Option<&Coords>) -> (AddrOut, Probe) {
    let a = s1_in(cfg, p, x, y, coord);
    let b = s2(cfg, p, &a);
    let c = s3(cfg, p, &b);
    let d = s4(cfg, &c);
    let sh = level_shift(cfg, p, &d, d.fine);
    let val_r = if p.volume { level_coord(cfg, d.pr, level_shift(cfg, p, &d, 0)) } else { 0 };
    let probe =
        Probe { val_u: level_coord(cfg, d.pu, sh), val_v: level_coord(cfg, d.pv, sh), val_r, lod_raw: b.lod_raw };
    let e = s5(cfg, p, &d);
    (s6(cfg, p, &e), probe)
}

/// The bit-exact address generator for one fragment.
pub fn addr_gen(cfg: &AddrConfig, p: &PlaneState, x: u32, y: u32) -> AddrOut {
    addr_gen_in(cfg, p, x, y, None)
}

/// The bit-exact address generator for any fragment: a coordinate fragment (section
/// 15.10) with `Some` coordinates, which skip the linear forms and the divide.
pub fn addr_gen_in(cfg: &AddrConfig, p: &PlaneState, x: u32, y: u32, coord: Option<&Coords>) -> AddrOut {
    let a = s1_in(cfg, p, x, y, coord);
    let b = s2(cfg, p, &a);
    let c = s3(cfg, p, &b);
    let d = s4(cfg, &c);
    let e = s5(cfg, p, &d);
    s6(cfg, p, &e)
}

#[cfg(test)]
mod tests;
