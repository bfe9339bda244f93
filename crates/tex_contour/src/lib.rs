//! The contour unit of docs/ARCHITECTURE.md section 5: eq. 7 of the paper, the hardware
//! form of the distance-field sharpening of eq. 5-6, applied when magnifying a contour
//! texture.
//!
//! [`contour`] is the bit-exact function, split into its two pipeline stages so the
//! cycle model ([`ContourUnit`]) and the function cannot drift apart.

pub mod unit;

pub use unit::{ContourIn, ContourOut, ContourTxn, ContourUnit};

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContourConfig {
    pub texel_bits: u32,
    pub guard_bits: u32,
    pub lod_int_bits: u32,
    pub lod_frac_bits: u32,
    pub tag_bits: u32,
}

impl Default for ContourConfig {
    fn default() -> Self {
        ContourConfig { texel_bits: 8, guard_bits: 4, lod_int_bits: 5, lod_frac_bits: 10, tag_bits: 16 }
    }
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ConfigError {
    #[error("{0}")]
    Invalid(String),
}

impl ContourConfig {
    /// Widths whose intermediates fit the model's i128 datapath.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError::Invalid(m));
        if !(1..=16).contains(&self.texel_bits) {
            return bad(format!("texel_bits = {}: must be 1..=16", self.texel_bits));
        }
        if self.guard_bits > 16 {
            return bad(format!("guard_bits = {}: must be 0..=16", self.guard_bits));
        }
        if !(2..=8).contains(&self.lod_int_bits) {
            return bad(format!("lod_int_bits = {}: must be 2..=8", self.lod_int_bits));
        }
        if !(1..=16).contains(&self.lod_frac_bits) {
            return bad(format!("lod_frac_bits = {}: must be 1..=16", self.lod_frac_bits));
        }
        if !(1..=32).contains(&self.tag_bits) {
            return bad(format!("tag_bits = {}: must be 1..=32", self.tag_bits));
        }
        Ok(())
    }

    pub fn ext_bits(&self) -> u32 {
        self.texel_bits + self.guard_bits
    }

    pub fn lod_bits(&self) -> u32 {
        self.lod_int_bits + self.lod_frac_bits
    }

    /// Largest shift applied: beyond it every non-zero distance saturates already.
    pub fn kmax(&self) -> u32 {
        self.texel_bits + self.guard_bits + 2
    }

    /// Width of `s1_kc_q`.
    pub fn kc_bits(&self) -> u32 {
        32 - self.kmax().leading_zeros()
    }

    /// Width of `s1_p_q`: signed `T+G+L+3` bits.
    pub fn p_bits(&self) -> u32 {
        self.texel_bits + self.guard_bits + self.lod_frac_bits + 3
    }

    /// Sign-extends a raw `lod_i` code.
    pub fn lod_value(&self, raw: u32) -> i64 {
        let b = self.lod_bits();
        let v = (raw as u64) & ((1u64 << b) - 1);
        ((v << (64 - b)) as i64) >> (64 - b)
    }
}

/// What stage 1 computes: the product `p = s2 * (2^L + g')` and the clamped shift.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stage1 {
    pub active: bool,
    pub p: i64,
    pub kc: u32,
}

/// Stage 1 of eq. 7 (docs/ARCHITECTURE.md section 5).
#[inline(always)]
pub fn stage1(cfg: &ContourConfig, t_ext: u32, lod_raw: u32, contour_en: bool) -> Stage1 {
    let lod = cfg.lod_value(lod_raw);
    let active = contour_en && lod < 0;
    let n = (-lod) as u64 & ((1u64 << cfg.lod_bits()) - 1);
    let l = cfg.lod_frac_bits;
    let k = (n >> l) as u32;
    let gp = (n & ((1 << l) - 1)) as i64;
    let kc = k.min(cfg.kmax());
    let full = ((1i64 << cfg.texel_bits) - 1) << cfg.guard_bits;
    let s2 = 2 * t_ext as i64 - full;
    let p = s2 * ((1i64 << l) + gp);
    Stage1 { active, p, kc }
}

/// Stage 2 of eq. 7: shift, re-centre, round, clamp. Returns the new T code.
#[inline(always)]
pub fn stage2(cfg: &ContourConfig, p: i64, kc: u32) -> u32 {
    // `p` is a signed `p_bits` value and `kc <= kmax`: the shifted sum is below
    // 2^(p_bits + kmax), so where that is at most 2^61 (the defaults: 2^39) i64 is exact.
    if cfg.p_bits() + cfg.kmax() <= 61 {
        let gl = cfg.guard_bits + cfg.lod_frac_bits;
        let tmax = (1i64 << cfg.texel_bits) - 1;
        let y = ((p << kc) + (tmax << gl) + (1i64 << gl)) >> (gl + 1);
        return y.clamp(0, tmax) as u32;
    }
    stage2_wide(cfg, p, kc)
}

/// [`stage2`] in i128, exact for every width [`ContourConfig::validate`] accepts.
#[inline(always)]
fn stage2_wide(cfg: &ContourConfig, p: i64, kc: u32) -> u32 {
    let gl = cfg.guard_bits + cfg.lod_frac_bits;
    let tmax = (1i128 << cfg.texel_bits) - 1;
    let q = (p as i128) << kc;
    let y = (q + (tmax << gl) + (1i128 << gl)) >> (gl + 1);
    y.clamp(0, tmax) as u32
}

/// The bit-exact unit: `rgbt` with T replaced by eq. 7 when the fragment magnifies a
/// contour texture, unchanged otherwise.
#[inline(always)]
pub fn contour(cfg: &ContourConfig, rgbt: [u32; 4], t_ext: u32, lod_raw: u32, contour_en: bool) -> [u32; 4] {
    let s = stage1(cfg, t_ext, lod_raw, contour_en);
    let mut out = rgbt;
    if s.active {
        out[3] = stage2(cfg, s.p, s.kc);
    }
    out
}

/// Eq. 5-6 in f64: `T = clamp((t - 1/2) / Ps + 1/2, 0, 1)` with `Ps = 2^lod`, in codes.
/// Both forms are evaluated in codes, `tmax/2 + (t - tmax/2) * slope`, which equals the
/// fraction form exactly but divides by nothing: for eq. 7 with dyadic inputs the value is
/// exact, so a tie of the hardware's rounding is a tie here too.
pub fn eq5_f64(cfg: &ContourConfig, t_code: f64, lod: f64) -> f64 {
    let tmax = ((1u64 << cfg.texel_bits) - 1) as f64;
    (tmax / 2.0 + (t_code - tmax / 2.0) * (-lod).exp2()).clamp(0.0, tmax)
}

/// Eq. 7 in f64 (the shift form with `2^g'` replaced by `1 + g'`), in codes.
pub fn eq7_f64(cfg: &ContourConfig, t_code: f64, lod: f64) -> f64 {
    let tmax = ((1u64 << cfg.texel_bits) - 1) as f64;
    let n = -lod;
    let k = n.floor();
    let g = n - k;
    (tmax / 2.0 + (t_code - tmax / 2.0) * k.exp2() * (1.0 + g)).clamp(0.0, tmax)
}

#[cfg(test)]
mod tests;
