//! The mapping unit (docs/ARCHITECTURE.md section 16): a texture object's parametrisation
//! `(X, Y, Z) -> (U, V, W)` (linear, cylindrical, spherical) in fixed point, bit-exact.
//! Its f64 counterpart is [`reference`].
//!
//! The angles come from CORDIC in vectoring mode and the radii from its gain-corrected
//! `x`; a sphere needs two passes (the turn of `(X, Y)`, then the polar angle of
//! `(Z, rho)`). The unit is a pipeline of [`MapConfig::stages`] stages, one fragment a
//! clock; [`stage`] is one stage's register transfer and [`map_fixed`] chains them, so the
//! cycle model and the function cannot disagree.

pub mod reference;
pub mod unit;

pub use reference::Mapping;
use serde::{Deserialize, Serialize};

/// Widths and iterations of the mapping unit (the module parameters the RTL will take).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapConfig {
    /// X, Y, Z: signed, `in_bits` bits with `in_frac` fraction bits.
    pub in_bits: u32,
    pub in_frac: u32,
    /// CORDIC iterations per pass, N.
    pub iters: u32,
    /// Fraction bits of the datapath beyond `out_frac` (rounding guard), G.
    pub guard_bits: u32,
    /// U, V, W: signed, `out_bits()` bits with `out_frac` fraction bits; U and V in turns
    /// and half turns as fractions of 1, W in the units of X, Y, Z.
    pub out_frac: u32,
    /// Fraction bits of the CORDIC gain correction `1/K_N`.
    pub gain_bits: u32,
    pub tag_bits: u32,
}

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig { in_bits: 24, in_frac: 20, iters: 20, guard_bits: 3, out_frac: 24, gain_bits: 24, tag_bits: 16 }
    }
}

impl MapConfig {
    pub fn validate(&self) -> Result<(), String> {
        let c = self;
        if !(2..=32).contains(&c.in_bits) || c.in_frac >= c.in_bits {
            return Err(format!("in_bits {}, in_frac {}: need in_frac < in_bits <= 32", c.in_bits, c.in_frac));
        }
        if c.out_frac < c.in_frac + 1 || c.out_frac > 32 {
            return Err(format!("out_frac {}: must be in_frac + 1 ..= 32 (the linear map halves exactly)", c.out_frac));
        }
        if !(1..=8).contains(&c.guard_bits) {
            return Err(format!("guard_bits {}: must be 1..=8", c.guard_bits));
        }
        if c.iters < 1 || c.iters > c.frac() {
            return Err(format!("iters {}: must be 1 ..= out_frac + guard_bits (a later shift adds nothing)", c.iters));
        }
        if !(8..=30).contains(&c.gain_bits) {
            return Err(format!("gain_bits {}: must be 8..=30", c.gain_bits));
        }
        if !(1..=32).contains(&c.tag_bits) {
            return Err(format!("tag_bits {}: must be 1..=32", c.tag_bits));
        }
        if c.width() > 62 {
            return Err(format!("datapath of {} bits: at most 62", c.width()));
        }
        Ok(())
    }

    /// Fraction bits of the datapath and of the angle, F = out_frac + G.
    pub fn frac(&self) -> u32 {
        self.out_frac + self.guard_bits
    }

    /// Integer bits of X, Y, Z, sign included.
    pub fn int_bits(&self) -> u32 {
        self.in_bits - self.in_frac
    }

    /// Datapath width D (signed): the input's integer bits, 2 more for the CORDIC's growth
    /// (`|x|, |y| <= K_N sqrt(2) max|X| < 2.33 max|X|`), and F fraction bits.
    pub fn width(&self) -> u32 {
        self.int_bits() + 2 + self.frac()
    }

    /// Output width: the datapath's integer bits and `out_frac`.
    pub fn out_bits(&self) -> u32 {
        self.int_bits() + 2 + self.out_frac
    }

    /// Pipeline stages: the first pre-rotation, N iterations, the middle stage (radius of
    /// the first pass, second pre-rotation), N iterations, the last stage.
    pub fn stages(&self) -> usize {
        2 * self.iters as usize + 3
    }
}

fn sext(v: i128, bits: u32) -> i128 {
    let sh = 128 - bits;
    (v << sh) >> sh
}

/// `round(atan(2^-i) / (2 pi) * 2^F)`: iteration `i`'s angle in turns (the ROM of the RTL).
pub fn atan_entry(cfg: &MapConfig, i: u32) -> i64 {
    let t = (2f64.powi(-(i as i32))).atan() / std::f64::consts::TAU;
    (t * 2f64.powi(cfg.frac() as i32)).round() as i64
}

/// `K_N = prod_{i<N} sqrt(1 + 2^-2i)`: how much N vectoring steps lengthen a vector.
pub fn cordic_gain(cfg: &MapConfig) -> f64 {
    (0..cfg.iters).map(|i| (1.0 + 4f64.powi(-(i as i32))).sqrt()).product()
}

/// `round(2^gain_bits / K_N)` ([`cordic_gain`]): the gain correction.
pub fn inv_gain(cfg: &MapConfig) -> i64 {
    (2f64.powi(cfg.gain_bits as i32) / cordic_gain(cfg)).round() as i64
}

/// Index bits of the ROM's two tables: iterations 0..63, `N` 1..63.
pub const ROM_IDX_BITS: u32 = 6;

/// `rtl/tex_mapping_rom.v`: the angle table `A_i` (`idx_i = i`) and the gain correction
/// `INVK` for `N = iters_i` iterations, both for `cfg`'s F and `gain_bits` (the RTL checks
/// that its parameters match them). Written by `tmu rtl-tables`.
pub fn rom_verilog(cfg: &MapConfig) -> String {
    let (f, g, ib) = (cfg.frac(), cfg.gain_bits, ROM_IDX_BITS);
    let mut s = format!(
        "// tex_mapping_rom: the mapping unit's constants (docs/ARCHITECTURE.md section 16.2) for\n\
         // F = {f} fraction bits and GAIN_BITS = {g}: atan_o = round(atan(2^-idx) / (2 pi) * 2^F),\n\
         // inv_gain_o = round(2^GAIN_BITS / K_N), K_N = prod_(i < N) sqrt(1 + 2^-2i), N = iters_i.\n\
         // Generated by `tmu rtl-tables` from crates/tex_mapping/src/lib.rs.\n\
         // Do not edit: regenerate (a test checks this file matches the generator).\n\
         module tex_mapping_rom (\n  input  wire [{}:0] idx_i,\n  input  wire [{}:0] iters_i,\n  \
         output reg  [{}:0] atan_o,\n  output reg  [{}:0] inv_gain_o\n);\n  always @(*) begin\n    case (idx_i)\n",
        ib - 1,
        ib - 1,
        f - 1,
        g - 1
    );
    for i in 0..(1u32 << ib) {
        s += &format!("      {ib}'d{i}: atan_o = {f}'d{};\n", atan_entry(cfg, i));
    }
    s += &format!("      default: atan_o = {f}'d0;\n    endcase\n    case (iters_i)\n");
    for n in 1..(1u32 << ib) {
        s += &format!("      {ib}'d{n}: inv_gain_o = {g}'d{};\n", inv_gain(&MapConfig { iters: n, ..*cfg }));
    }
    s += &format!("      default: inv_gain_o = {g}'d0;\n    endcase\n  end\nendmodule\n");
    s
}

/// The unit's constants (the ROM's contents for one config): the angle table `A_i` and
/// `INVK`. Built once per unit or per call of [`map_fixed`], not per stage: the stages are
/// the simulator's inner loop.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MapConsts {
    pub atan: Vec<i64>,
    pub inv_gain: i64,
}

impl MapConsts {
    pub fn new(cfg: &MapConfig) -> MapConsts {
        MapConsts { atan: (0..cfg.iters).map(|i| atan_entry(cfg, i)).collect(), inv_gain: inv_gain(cfg) }
    }
}

/// What one stage holds (the RTL's stage registers): the mode, the CORDIC's `x`, `y` and
/// angle `a` (F fraction bits; `a` modulo 1 turn), `z` the aligned Z (for the second pass),
/// and the results `u`, `v`, `w` as far as they are known.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MapState {
    pub mode: u32,
    pub x: i64,
    pub y: i64,
    pub a: i64,
    pub z: i64,
    pub u: i64,
    pub v: i64,
    pub w: i64,
}

/// The unit's input: X, Y, Z as the ports carry them (the low `in_bits`, two's complement)
/// and `mode_i`'s 2-bit code ([`Mapping::from_code`]: 3 reads as linear).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MapIn {
    pub p: [i64; 3],
    pub mode: u32,
}

impl MapIn {
    pub fn mapping(&self) -> Mapping {
        Mapping::from_code(self.mode)
    }
}

impl MapIn {
    /// The fixed-point input nearest to the real point, saturated to the ports' range;
    /// `None` for a non-finite coordinate.
    pub fn quantise(cfg: &MapConfig, m: Mapping, p: [f64; 3]) -> Option<MapIn> {
        let hi = ((1i64 << (cfg.in_bits - 1)) - 1) as f64;
        let mut q = [0i64; 3];
        for (o, x) in q.iter_mut().zip(p) {
            if !x.is_finite() {
                return None;
            }
            *o = (x * 2f64.powi(cfg.in_frac as i32)).round().clamp(-hi - 1.0, hi) as i64;
        }
        Some(MapIn { p: q, mode: m as u32 })
    }
}

/// `X` from the port to the datapath: sign-extended, `F - in_frac` zeros appended.
fn align(cfg: &MapConfig, x: i64) -> i64 {
    (sext(x as i128, cfg.in_bits) << (cfg.frac() - cfg.in_frac)) as i64
}

/// `(1 + x) / 2` on the datapath (exact: `x` has at least one zero fraction bit).
fn half_plus(cfg: &MapConfig, x: i64) -> i64 {
    ((1i64 << cfg.frac()) + x) >> 1
}

/// The angle register: F bits, modulo one turn.
fn turns(cfg: &MapConfig, a: i64) -> i64 {
    a & ((1i64 << cfg.frac()) - 1)
}

/// Pre-rotation: a vector with `x < 0` is turned by half a turn (`x, y` negated, the
/// angle starts at 1/2), so the iterations see `x >= 0`, an angle within a quarter turn.
fn pre_rotate(cfg: &MapConfig, s: &mut MapState, x: i64, y: i64) {
    if x < 0 {
        (s.x, s.y, s.a) = (-x, -y, 1i64 << (cfg.frac() - 1));
    } else {
        (s.x, s.y, s.a) = (x, y, 0);
    }
}

/// CORDIC iteration `i` (vectoring): rotate by `-+atan(2^-i)` towards `y = 0`, with
/// arithmetic (floor) shifts.
fn iterate(cfg: &MapConfig, k: &MapConsts, s: &mut MapState, i: u32) {
    let (x, y) = (s.x, s.y);
    let e = k.atan[i as usize];
    if y >= 0 {
        (s.x, s.y, s.a) = (x + (y >> i), y - (x >> i), turns(cfg, s.a + e));
    } else {
        (s.x, s.y, s.a) = (x - (y >> i), y + (x >> i), turns(cfg, s.a - e));
    }
}

/// The CORDIC's `x` times `1/K_N`, truncated: the radius.
fn radius(cfg: &MapConfig, k: &MapConsts, x: i64) -> i64 {
    ((x as i128 * k.inv_gain as i128) >> cfg.gain_bits) as i64
}

/// Stage `k` (0 ..= 2N + 2) of the unit: its register transfer from the previous stage's
/// registers (`prev`; stage 0 reads the input instead).
pub fn stage(cfg: &MapConfig, c: &MapConsts, k: usize, prev: &MapState, inp: &MapIn) -> MapState {
    let n = cfg.iters as usize;
    let mut s = *prev;
    if k == 0 {
        let [x, y, z] = inp.p.map(|c| align(cfg, c));
        // The mode register holds the decoded mapping (code 3 becomes 0, linear).
        s = MapState { mode: inp.mapping() as u32, z, ..MapState::default() };
        // Linear: all three results now; cylindrical: V along the axis.
        match inp.mapping() {
            Mapping::Linear => (s.u, s.v, s.w) = (half_plus(cfg, x), half_plus(cfg, y), half_plus(cfg, z)),
            Mapping::Cylindrical => s.v = half_plus(cfg, z),
            Mapping::Spherical => {}
        }
        pre_rotate(cfg, &mut s, x, y);
    } else if k <= n {
        iterate(cfg, c, &mut s, (k - 1) as u32);
    } else if k == n + 1 {
        // First pass done: U the turn of (X, Y), rho its radius; the second pass measures
        // the angle of (Z, rho) from +Z.
        let rho = radius(cfg, c, s.x);
        let m = Mapping::from_code(s.mode);
        if m != Mapping::Linear {
            s.u = s.a;
        }
        if m == Mapping::Cylindrical {
            s.w = rho;
        }
        let z = s.z;
        pre_rotate(cfg, &mut s, z, rho);
    } else if k <= 2 * n + 1 {
        iterate(cfg, c, &mut s, (k - n - 2) as u32);
    } else {
        if Mapping::from_code(s.mode) == Mapping::Spherical {
            // theta in [0, 1/2] turn read with its wrap at -1/4 (away from both poles),
            // then V = theta / pi = 2 theta in turns.
            let q = 1i64 << (cfg.frac() - 2);
            s.v = 2 * (turns(cfg, s.a + q) - q);
            s.w = radius(cfg, c, s.x);
        }
        // The results rounded half up from F to out_frac fraction bits, registered (the
        // output ports are the last stage's registers).
        let g = cfg.guard_bits;
        [s.u, s.v, s.w] = [s.u, s.v, s.w].map(|r| (r + (1i64 << (g - 1))) >> g);
    }
    s
}

/// The outputs of a finished fragment: the last stage's `u`, `v`, `w` (already rounded to
/// `out_frac` fraction bits), cut to `out_bits` two's complement.
pub fn outputs(cfg: &MapConfig, s: &MapState) -> [i64; 3] {
    [s.u, s.v, s.w].map(|r| sext(r as i128, cfg.out_bits()) as i64)
}

/// The whole unit for one fragment: `(U, V, W)` with `out_frac` fraction bits.
pub fn map_fixed(cfg: &MapConfig, inp: &MapIn) -> [i64; 3] {
    map_fixed_with(cfg, &MapConsts::new(cfg), inp)
}

/// [`map_fixed`] with the constants already built (a caller mapping many points builds
/// them once: `MapConsts::new` takes N arctangents).
pub fn map_fixed_with(cfg: &MapConfig, c: &MapConsts, inp: &MapIn) -> [i64; 3] {
    let mut s = MapState::default();
    for k in 0..cfg.stages() {
        s = stage(cfg, c, k, &s, inp);
    }
    outputs(cfg, &s)
}

/// [`map_fixed`] in real units (`U, V, W` divided by `2^out_frac`).
pub fn map_fixed_f64(cfg: &MapConfig, inp: &MapIn) -> [f64; 3] {
    map_fixed(cfg, inp).map(|r| r as f64 / 2f64.powi(cfg.out_frac as i32))
}

/// An output of the unit (`out_frac` fraction bits, a fraction of the texture) in the
/// texels of an axis of `2^log2` texels with `coord_frac` fraction bits: the coordinate
/// fragment's `u_i`, `v_i` or `r_i` (15.10). A shift, rounding half up when it drops bits
/// (`out_frac > log2 + coord_frac`), exact otherwise. Not a pipeline stage yet: the
/// renderer that joins the two units (issue 12) is to do it.
pub fn to_texels(cfg: &MapConfig, r: i64, log2: u32, coord_frac: u32) -> i64 {
    let sh = cfg.out_frac as i32 - log2 as i32 - coord_frac as i32;
    if sh > 0 {
        (r + (1i64 << (sh - 1))) >> sh
    } else {
        r << (-sh)
    }
}

/// One row of the error table (docs/ARCHITECTURE.md 16.4): the largest error of the
/// unit against [`reference::map`] over random points of one mapping.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorRow {
    pub iters: u32,
    pub mapping: Mapping,
    pub points: usize,
    /// U on the circle in turns, V, W.
    pub max: [f64; 3],
    pub mean: [f64; 3],
}

/// The error of `cfg` with `iters` iterations over `points` random points of `mapping`
/// (uniform in the cube `[-5.5, 5.5)^3`, kept when `|(X, Y)| >= 1/16` and `|p| < 7.9`:
/// within the ports' range and away from the axis, where every turn is the same point).
/// Deterministic for a seed.
pub fn error_row(cfg: &MapConfig, mapping: Mapping, points: usize, seed: u64) -> ErrorRow {
    let mut rng = tex_sim::SplitMix64::new(seed);
    let (mut max, mut sum) = ([0.0f64; 3], [0.0f64; 3]);
    let scale = 2f64.powi(-(cfg.in_frac as i32));
    let mut k = 0;
    while k < points {
        let p: [f64; 3] = std::array::from_fn(|_| (rng.below(1 << 24) as f64 / (1u64 << 24) as f64 - 0.5) * 11.0);
        let r = p[0].hypot(p[1]);
        if r < 1.0 / 16.0 || r.hypot(p[2]) >= 7.9 {
            continue;
        }
        let Some(inp) = MapIn::quantise(cfg, mapping, p) else { continue };
        let want = reference::map(mapping, inp.p.map(|x| x as f64 * scale));
        let got = map_fixed_f64(cfg, &inp);
        let e = [
            if mapping == Mapping::Linear {
                (got[0] - want[0]).abs()
            } else {
                reference::turn_distance(got[0], want[0])
            },
            (got[1] - want[1]).abs(),
            (got[2] - want[2]).abs(),
        ];
        for a in 0..3 {
            max[a] = max[a].max(e[a]);
            sum[a] += e[a];
        }
        k += 1;
    }
    ErrorRow { iters: cfg.iters, mapping, points, max, mean: sum.map(|x| x / points.max(1) as f64) }
}

#[cfg(test)]
mod tests;
