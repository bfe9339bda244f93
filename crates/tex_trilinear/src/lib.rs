//! The trilinear ALU of docs/ARCHITECTURE.md section 4: eq. 4 of the paper with the
//! corrected (4d), in fixed point with guard bits between stages.
//!
//! [`trilinear`] is the bit-exact function; [`TrilinearUnit`] is the cycle-stepped model
//! of `rtl/tex_trilinear.v` (three register stages, bubble-collapsing valid/ready).

pub mod unit;

pub use unit::{TrilinearIn, TrilinearOut, TrilinearTxn, TrilinearUnit};

/// Widths of the ALU. The RTL takes the same names as module parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AluConfig {
    pub texel_bits: u32,
    pub weight_bits: u32,
    pub lod_frac_bits: u32,
    pub guard_bits: u32,
    pub tag_bits: u32,
}

impl Default for AluConfig {
    fn default() -> Self {
        AluConfig { texel_bits: 8, weight_bits: 9, lod_frac_bits: 10, guard_bits: 4, tag_bits: 16 }
    }
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ConfigError {
    #[error("{0}")]
    Invalid(String),
}

impl AluConfig {
    /// Rejects widths the datapath cannot hold: every intermediate must fit in 64 bits.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError::Invalid(m));
        if !(1..=16).contains(&self.texel_bits) {
            return bad(format!("texel_bits = {}: must be 1..=16", self.texel_bits));
        }
        if !(1..=16).contains(&self.weight_bits) {
            return bad(format!("weight_bits = {}: must be 1..=16", self.weight_bits));
        }
        if !(1..=16).contains(&self.lod_frac_bits) {
            return bad(format!("lod_frac_bits = {}: must be 1..=16", self.lod_frac_bits));
        }
        if self.guard_bits > self.weight_bits {
            return bad(format!("guard_bits = {} exceeds weight_bits = {}", self.guard_bits, self.weight_bits));
        }
        if !(1..=32).contains(&self.tag_bits) {
            return bad(format!("tag_bits = {}: must be 1..=32", self.tag_bits));
        }
        Ok(())
    }

    /// Width of the inter-stage values and of `t_ext_o`.
    pub fn ext_bits(&self) -> u32 {
        self.texel_bits + self.guard_bits
    }
}

/// `round_s(x) = (x + 2^(s-1)) >> s`, round half up; `x` itself for `s = 0`.
#[inline]
pub fn round_shift(x: u64, s: u32) -> u64 {
    if s == 0 {
        x
    } else {
        (x + (1 << (s - 1))) >> s
    }
}

/// Exact `a*2^wbits + w*(b - a)`, which equals `a*(2^wbits - w) + b*w` and so is never
/// negative for `w < 2^wbits`: rounding it needs no sign handling.
#[inline]
pub fn lerp_exact(a: u64, b: u64, w: u64, wbits: u32) -> u64 {
    (a << wbits) + w * b - w * a
}

/// Eight texels of one fragment: `[level][q][channel]`, level 0 fine, 1 coarse,
/// `q = 2*dv + du` (t00, t10, t01, t11).
pub type Quads = [[[u32; 4]; 4]; 2];

/// The weights of one fragment, as raw fixed-point codes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Weights {
    pub alpha_f: u32,
    pub beta_f: u32,
    pub alpha_c: u32,
    pub beta_c: u32,
    pub gamma: u32,
}

/// Stage 1: the two row lerps of one level and channel, rounded to G fraction bits.
#[inline]
pub fn stage1_rows(cfg: &AluConfig, quad: &[[u32; 4]; 4], alpha: u32, c: usize) -> [u64; 2] {
    let s = cfg.weight_bits - cfg.guard_bits;
    let w = alpha as u64;
    [
        round_shift(lerp_exact(quad[0][c] as u64, quad[1][c] as u64, w, cfg.weight_bits), s),
        round_shift(lerp_exact(quad[2][c] as u64, quad[3][c] as u64, w, cfg.weight_bits), s),
    ]
}

/// Stage 2: the column lerp of one level, G fraction bits in and out.
#[inline]
pub fn stage2_level(cfg: &AluConfig, rows: [u64; 2], beta: u32) -> u64 {
    round_shift(lerp_exact(rows[0], rows[1], beta as u64, cfg.weight_bits), cfg.weight_bits)
}

/// Stage 3: the level lerp, exact, then the two roundings of the outputs: the texel code
/// (from the exact value, never from `t_ext`) and the G-guard-bit value.
#[inline]
pub fn stage3_out(cfg: &AluConfig, fine: u64, coarse: u64, gamma: u32) -> (u32, u32) {
    let x3 = lerp_exact(fine, coarse, gamma as u64, cfg.lod_frac_bits);
    let code = round_shift(x3, cfg.guard_bits + cfg.lod_frac_bits) as u32;
    let ext = round_shift(x3, cfg.lod_frac_bits) as u32;
    (code, ext)
}

/// The bit-exact ALU: RGBT codes and the T channel with G guard bits (`t_ext`).
pub fn trilinear(cfg: &AluConfig, texels: &Quads, w: &Weights) -> ([u32; 4], u32) {
    let mut rgbt = [0u32; 4];
    let mut t_ext = 0;
    for (c, out) in rgbt.iter_mut().enumerate() {
        let fine = stage2_level(cfg, stage1_rows(cfg, &texels[0], w.alpha_f, c), w.beta_f);
        let coarse = stage2_level(cfg, stage1_rows(cfg, &texels[1], w.alpha_c, c), w.beta_c);
        let (code, ext) = stage3_out(cfg, fine, coarse, w.gamma);
        *out = code;
        if c == 3 {
            t_ext = ext;
        }
    }
    (rgbt, t_ext)
}

/// The same blend in f64 on the same quantised weights: what the fixed-point result is
/// measured against (error in LSB = |fixed - this|).
pub fn trilinear_f64(cfg: &AluConfig, texels: &Quads, w: &Weights) -> [f64; 4] {
    let ws = (1u64 << cfg.weight_bits) as f64;
    let ls = (1u64 << cfg.lod_frac_bits) as f64;
    let lerp = |a: f64, b: f64, t: f64| a + t * (b - a);
    let mut out = [0.0; 4];
    for (c, o) in out.iter_mut().enumerate() {
        let level = |q: &[[u32; 4]; 4], a: u32, b: u32| {
            let (a, b) = (a as f64 / ws, b as f64 / ws);
            let bottom = lerp(q[0][c] as f64, q[1][c] as f64, a);
            let top = lerp(q[2][c] as f64, q[3][c] as f64, a);
            lerp(bottom, top, b)
        };
        let f = level(&texels[0], w.alpha_f, w.beta_f);
        let cc = level(&texels[1], w.alpha_c, w.beta_c);
        *o = lerp(f, cc, w.gamma as f64 / ls);
    }
    out
}

/// Error statistics of [`trilinear`] against [`trilinear_f64`] over `n` random inputs
/// (all four channels counted): `(max, mean)` in LSB of the texel code.
pub fn measure_error(cfg: &AluConfig, n: u64, seed: u64) -> (f64, f64) {
    let mut rng = tex_sim::SplitMix64::new(seed);
    let mut max: f64 = 0.0;
    let mut sum = 0.0;
    for _ in 0..n {
        let (texels, w) = random_input(cfg, &mut rng);
        let (fx, _) = trilinear(cfg, &texels, &w);
        let r = trilinear_f64(cfg, &texels, &w);
        for c in 0..4 {
            let e = (fx[c] as f64 - r[c]).abs();
            max = max.max(e);
            sum += e;
        }
    }
    (max, sum / (4 * n) as f64)
}

/// The analytic worst case of section 4 against exact arithmetic on the same weights:
/// `0.5 + 2 * 2^-(G+1)` LSB (final rounding plus one rounding per stage).
pub fn error_bound_lsb(cfg: &AluConfig) -> f64 {
    0.5 + 2.0 * 0.5f64.powi(cfg.guard_bits as i32 + 1)
}

/// One row of the guard-bit sweep: [`measure_error`] at `guard_bits` and its bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardBitRow {
    pub guard_bits: u32,
    pub max_lsb: f64,
    pub mean_lsb: f64,
    pub bound_lsb: f64,
}

/// [`measure_error`] at every guard-bit width `0..=weight_bits`, the other widths those
/// of `base`, on the same `samples` inputs of `seed` (`tmu error`, docs section 9).
pub fn guard_bit_sweep(base: &AluConfig, samples: u64, seed: u64) -> Vec<GuardBitRow> {
    (0..=base.weight_bits)
        .map(|g| {
            let cfg = AluConfig { guard_bits: g, ..*base };
            let (max_lsb, mean_lsb) = measure_error(&cfg, samples, seed);
            GuardBitRow { guard_bits: g, max_lsb, mean_lsb, bound_lsb: error_bound_lsb(&cfg) }
        })
        .collect()
}

/// A uniformly random ALU input (texels and weights).
pub fn random_input(cfg: &AluConfig, rng: &mut tex_sim::SplitMix64) -> (Quads, Weights) {
    let mut texels = [[[0u32; 4]; 4]; 2];
    for lvl in texels.iter_mut() {
        for q in lvl.iter_mut() {
            for ch in q.iter_mut() {
                *ch = rng.bits(cfg.texel_bits) as u32;
            }
        }
    }
    let w = Weights {
        alpha_f: rng.bits(cfg.weight_bits) as u32,
        beta_f: rng.bits(cfg.weight_bits) as u32,
        alpha_c: rng.bits(cfg.weight_bits) as u32,
        beta_c: rng.bits(cfg.weight_bits) as u32,
        gamma: rng.bits(cfg.lod_frac_bits) as u32,
    };
    (texels, w)
}

/// The paper's (4d) as printed: `F_top = f(u+1,v+1) + alpha*(f(u+1,v+1) - f(u,v+1))`.
/// Kept only so a test can show it is wrong (it is not a convex blend of the texels).
pub fn paper_literal_top(f01: f64, f11: f64, alpha: f64) -> f64 {
    f11 + alpha * (f11 - f01)
}

#[cfg(test)]
mod tests;
