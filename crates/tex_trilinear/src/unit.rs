//! Cycle-stepped model of `rtl/tex_trilinear.v`: three register stages with the
//! handshake of docs/ARCHITECTURE.md section 3. Register names follow the RTL.

use crate::{stage1_rows, stage2_level, stage3_out, AluConfig, Quads, Weights};
use tex_sim::{stage_enables, Bits, PortDef, Unit};

/// One transaction: what the fetch unit hands the ALU for a fragment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrilinearTxn {
    pub texels: Quads,
    pub weights: Weights,
    pub tag: u32,
}

/// The input ports in one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrilinearIn {
    pub in_valid: bool,
    pub txn: TrilinearTxn,
    pub out_ready: bool,
}

/// The output ports in one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrilinearOut {
    pub in_ready: bool,
    pub out_valid: bool,
    pub rgbt: [u32; 4],
    pub t_ext: u32,
    pub tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct S1 {
    valid: bool,
    /// Values below `2^(T+G)`, `T + G <= 32`: `u32`, as the AVX2 stages keep them.
    row: [u32; 16],
    beta_f: u32,
    beta_c: u32,
    gamma: u32,
    tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct S2 {
    valid: bool,
    lev: [u32; 8],
    gamma: u32,
    tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct S3 {
    valid: bool,
    rgbt: [u32; 4],
    t_ext: u32,
    tag: u32,
}

#[derive(Clone, Debug)]
pub struct TrilinearUnit {
    cfg: AluConfig,
    s1: S1,
    s2: S2,
    s3: S3,
    /// What each stage holds after an all-zero transaction (a bubble from the fetch: its
    /// registers clear when no fragment is loaded), and whether each stage holds exactly
    /// that now: a bubble then passes through without its 28 lerps being evaluated again,
    /// which on memory-bound traffic is most cycles. Not registers of the RTL.
    zero: (S1, S2, S3),
    holds_zero: [bool; 3],
    /// `T + G + max(W, L) <= 31`: every lerp, with its rounding constant, fits a `u32`
    /// lane (`a*2^W + w*(b - a)` is below `2^(T+G+W)`), so the AVX2 stages compute in
    /// eight 32-bit lanes exactly what the scalar ones compute in `u64`.
    fits32: bool,
}

/// Latency in cycles from acceptance to output (the number of stages).
pub const LATENCY: u64 = 3;

impl TrilinearUnit {
    pub fn new(cfg: AluConfig) -> Self {
        let mut u = TrilinearUnit {
            cfg,
            s1: S1::default(),
            s2: S2::default(),
            s3: S3::default(),
            zero: Default::default(),
            holds_zero: [false; 3],
            fits32: cfg.texel_bits + cfg.guard_bits + cfg.weight_bits.max(cfg.lod_frac_bits) <= 31,
        };
        u.s1 = u.next_s1(&TrilinearTxn::default(), false);
        u.s2 = u.next_s2();
        u.s3 = u.next_s3();
        u.zero = (u.s1, u.s2, u.s3);
        u.reset();
        u
    }

    /// Whether the reset registers are the zero transaction's results (they are: every
    /// lerp of zeros rounds to zero), derived rather than assumed.
    fn zero_at_reset(&self) -> [bool; 3] {
        [self.s1 == self.zero.0, self.s2 == self.zero.1, self.s3 == self.zero.2]
    }

    pub fn config(&self) -> &AluConfig {
        &self.cfg
    }

    #[inline(always)]
    fn next_s1(&self, t: &TrilinearTxn, valid: bool) -> S1 {
        let mut row = [0u32; 16];
        for lvl in 0..2 {
            let alpha = if lvl == 0 { t.weights.alpha_f } else { t.weights.alpha_c };
            for c in 0..4 {
                let r = stage1_rows(&self.cfg, &t.texels[lvl], alpha, c);
                row[lvl * 8 + c] = r[0] as u32;
                row[(lvl * 2 + 1) * 4 + c] = r[1] as u32;
            }
        }
        S1 { valid, row, beta_f: t.weights.beta_f, beta_c: t.weights.beta_c, gamma: t.weights.gamma, tag: t.tag }
    }

    #[inline(always)]
    fn next_s2(&self) -> S2 {
        let s1 = &self.s1;
        let mut lev = [0u32; 8];
        for lvl in 0..2 {
            let beta = if lvl == 0 { s1.beta_f } else { s1.beta_c };
            for c in 0..4 {
                let rows = [s1.row[lvl * 8 + c] as u64, s1.row[(lvl * 2 + 1) * 4 + c] as u64];
                lev[lvl * 4 + c] = stage2_level(&self.cfg, rows, beta) as u32;
            }
        }
        S2 { valid: s1.valid, lev, gamma: s1.gamma, tag: s1.tag }
    }

    #[inline(always)]
    fn next_s3(&self) -> S3 {
        let s2 = &self.s2;
        let mut rgbt = [0u32; 4];
        let mut t_ext = 0;
        for (c, out) in rgbt.iter_mut().enumerate() {
            let (code, ext) = stage3_out(&self.cfg, s2.lev[c] as u64, s2.lev[4 + c] as u64, s2.gamma);
            *out = code;
            if c == 3 {
                t_ext = ext;
            }
        }
        S3 { valid: s2.valid, rgbt, t_ext, tag: s2.tag }
    }

    #[inline(always)]
    unsafe fn next_s1_in<const AVX2: bool>(&self, t: &TrilinearTxn, valid: bool) -> S1 {
        #[cfg(target_arch = "x86_64")]
        if AVX2 && self.fits32 {
            return avx2::next_s1(&self.cfg, t, valid);
        }
        self.next_s1(t, valid)
    }

    #[inline(always)]
    unsafe fn next_s2_in<const AVX2: bool>(&self) -> S2 {
        #[cfg(target_arch = "x86_64")]
        if AVX2 && self.fits32 {
            return avx2::next_s2(&self.cfg, &self.s1);
        }
        self.next_s2()
    }

    #[inline(always)]
    unsafe fn next_s3_in<const AVX2: bool>(&self) -> S3 {
        #[cfg(target_arch = "x86_64")]
        if AVX2 && self.fits32 {
            return avx2::next_s3(&self.cfg, &self.s2);
        }
        self.next_s3()
    }

    /// `Unit::tick`, with the three stages in AVX2 lanes when `AVX2` is set and the
    /// widths fit 32 bits (`fits32`; the same bits as the scalar stages, which run
    /// otherwise). Meant to be inlined into a function compiled with AVX2 (the pipe's
    /// `tick_v3`).
    ///
    /// # Safety
    /// With `AVX2` set, the CPU must have AVX2.
    #[inline(always)]
    pub unsafe fn tick_in<const AVX2: bool>(&mut self, inputs: &TrilinearIn) {
        let en = self.enables(inputs.out_ready);
        // Back to front, so each stage reads its predecessor's old value.
        // A stage whose input is the zero transaction's (or its result) takes the zero
        // result with the valid bit it is handed.
        if en[2] {
            self.s3 =
                if self.holds_zero[1] { S3 { valid: self.s2.valid, ..self.zero.2 } } else { self.next_s3_in::<AVX2>() };
            self.holds_zero[2] = self.holds_zero[1];
        }
        if en[1] {
            self.s2 =
                if self.holds_zero[0] { S2 { valid: self.s1.valid, ..self.zero.1 } } else { self.next_s2_in::<AVX2>() };
            self.holds_zero[1] = self.holds_zero[0];
        }
        if en[0] {
            // Only a bubble is looked at: a valid fragment is rarely all zeros, and the
            // comparison would cost every streaming cycle.
            let zero = !inputs.in_valid && inputs.txn == TrilinearTxn::default();
            self.s1 = if zero {
                S1 { valid: inputs.in_valid, ..self.zero.0 }
            } else {
                self.next_s1_in::<AVX2>(&inputs.txn, inputs.in_valid)
            };
            self.holds_zero[0] = zero;
        }
    }

    fn enables(&self, out_ready: bool) -> [bool; 3] {
        stage_enables([self.s1.valid, self.s2.valid, self.s3.valid], out_ready)
    }

    /// Texels packed as `texels_i` (section 2 order).
    pub fn pack_texels(&self, texels: &Quads) -> Bits {
        let t = self.cfg.texel_bits;
        let mut b = Bits::zero(32 * t);
        for (lvl, quad) in texels.iter().enumerate() {
            for (q, texel) in quad.iter().enumerate() {
                for (c, &ch) in texel.iter().enumerate() {
                    b.set_field(((lvl * 4 + q) * 4 + c) as u32 * t, t, ch as u64);
                }
            }
        }
        b
    }

    fn pack_values(values: &[u64], width: u32) -> Bits {
        let mut b = Bits::zero(values.len() as u32 * width);
        for (i, &v) in values.iter().enumerate() {
            b.set_field(i as u32 * width, width, v);
        }
        b
    }
}

impl Unit for TrilinearUnit {
    type Inputs = TrilinearIn;
    type Outputs = TrilinearOut;

    fn module_name(&self) -> &'static str {
        "tex_trilinear"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let c = &self.cfg;
        vec![
            PortDef::input("in_valid_i", 1, "a fragment's eight texels and weights are offered"),
            PortDef::output("in_ready_o", 1, "the ALU accepts this cycle"),
            PortDef::input("texels_i", 32 * c.texel_bits, "fine quad t00,t10,t01,t11 then coarse quad; RGBT, R low"),
            PortDef::input("alpha_f_i", c.weight_bits, "fine-level u fraction"),
            PortDef::input("beta_f_i", c.weight_bits, "fine-level v fraction"),
            PortDef::input("alpha_c_i", c.weight_bits, "coarse-level u fraction"),
            PortDef::input("beta_c_i", c.weight_bits, "coarse-level v fraction"),
            PortDef::input("gamma_i", c.lod_frac_bits, "LOD fraction: weight of the coarse level"),
            PortDef::input("tag_i", c.tag_bits, "side band carried to tag_o"),
            PortDef::output("out_valid_o", 1, "a result is offered"),
            PortDef::input("out_ready_i", 1, "the consumer accepts this cycle"),
            PortDef::output("rgbt_o", 4 * c.texel_bits, "filtered RGBT, R low"),
            PortDef::output("t_ext_o", c.ext_bits(), "filtered T with guard bits, for the contour unit"),
            PortDef::output("tag_o", c.tag_bits, "tag of the result"),
        ]
    }

    fn reset(&mut self) {
        self.s1 = S1::default();
        self.s2 = S2::default();
        self.s3 = S3::default();
        self.holds_zero = self.zero_at_reset();
    }

    #[inline(always)]
    fn eval(&self, inputs: &TrilinearIn) -> TrilinearOut {
        let en = self.enables(inputs.out_ready);
        TrilinearOut {
            in_ready: en[0],
            out_valid: self.s3.valid,
            rgbt: self.s3.rgbt,
            t_ext: self.s3.t_ext,
            tag: self.s3.tag,
        }
    }

    #[inline(always)]
    fn tick(&mut self, inputs: &TrilinearIn) {
        // SAFETY: without AVX2 no intrinsic runs.
        unsafe { self.tick_in::<false>(inputs) }
    }

    fn input_ports(&self, i: &TrilinearIn) -> Vec<Bits> {
        let c = &self.cfg;
        let w = &i.txn.weights;
        vec![
            Bits::from_bool(i.in_valid),
            self.pack_texels(&i.txn.texels),
            Bits::from_u64(c.weight_bits, w.alpha_f as u64),
            Bits::from_u64(c.weight_bits, w.beta_f as u64),
            Bits::from_u64(c.weight_bits, w.alpha_c as u64),
            Bits::from_u64(c.weight_bits, w.beta_c as u64),
            Bits::from_u64(c.lod_frac_bits, w.gamma as u64),
            Bits::from_u64(c.tag_bits, i.txn.tag as u64),
            Bits::from_bool(i.out_ready),
        ]
    }

    fn output_ports(&self, o: &TrilinearOut) -> Vec<Bits> {
        let c = &self.cfg;
        let rgbt: Vec<u64> = o.rgbt.iter().map(|&v| v as u64).collect();
        vec![
            Bits::from_bool(o.in_ready),
            Bits::from_bool(o.out_valid),
            Self::pack_values(&rgbt, c.texel_bits),
            Bits::from_u64(c.ext_bits(), o.t_ext as u64),
            Bits::from_u64(c.tag_bits, o.tag as u64),
        ]
    }

    fn registers(&self) -> Vec<(String, Bits)> {
        let c = &self.cfg;
        let e = c.ext_bits();
        let rgbt: Vec<u64> = self.s3.rgbt.iter().map(|&v| v as u64).collect();
        vec![
            ("s1_valid_q".into(), Bits::from_bool(self.s1.valid)),
            ("s1_row_q".into(), Self::pack_values(&self.s1.row.map(u64::from), e)),
            ("s1_beta_f_q".into(), Bits::from_u64(c.weight_bits, self.s1.beta_f as u64)),
            ("s1_beta_c_q".into(), Bits::from_u64(c.weight_bits, self.s1.beta_c as u64)),
            ("s1_gamma_q".into(), Bits::from_u64(c.lod_frac_bits, self.s1.gamma as u64)),
            ("s1_tag_q".into(), Bits::from_u64(c.tag_bits, self.s1.tag as u64)),
            ("s2_valid_q".into(), Bits::from_bool(self.s2.valid)),
            ("s2_lev_q".into(), Self::pack_values(&self.s2.lev.map(u64::from), e)),
            ("s2_gamma_q".into(), Bits::from_u64(c.lod_frac_bits, self.s2.gamma as u64)),
            ("s2_tag_q".into(), Bits::from_u64(c.tag_bits, self.s2.tag as u64)),
            ("s3_valid_q".into(), Bits::from_bool(self.s3.valid)),
            ("s3_rgbt_q".into(), Self::pack_values(&rgbt, c.texel_bits)),
            ("s3_t_ext_q".into(), Bits::from_u64(e, self.s3.t_ext as u64)),
            ("s3_tag_q".into(), Bits::from_u64(c.tag_bits, self.s3.tag as u64)),
        ]
    }
}

/// A random transaction for co-simulation and vectors: mostly uniform, with a share of
/// corner cases (extreme weights, constant and saturated quads) that uniform sampling
/// would almost never hit.
pub fn random_txn(cfg: &AluConfig, rng: &mut tex_sim::SplitMix64) -> TrilinearTxn {
    let (mut texels, mut weights) = crate::random_input(cfg, rng);
    let tmax = (1u32 << cfg.texel_bits) - 1;
    let wmax = (1u32 << cfg.weight_bits) - 1;
    match rng.below(8) {
        0 => {
            let v = rng.bits(cfg.texel_bits) as u32;
            texels = [[[v; 4]; 4]; 2];
        }
        1 => {
            for lvl in texels.iter_mut() {
                for q in lvl.iter_mut() {
                    for ch in q.iter_mut() {
                        *ch = if rng.chance(50) { tmax } else { 0 };
                    }
                }
            }
        }
        2 => {
            let pick = |r: &mut tex_sim::SplitMix64, max: u32| match r.below(3) {
                0 => 0,
                1 => max,
                _ => 1u32 << (r.below(16) as u32 % 16).min(31) & max,
            };
            weights.alpha_f = pick(rng, wmax);
            weights.beta_f = pick(rng, wmax);
            weights.alpha_c = pick(rng, wmax);
            weights.beta_c = pick(rng, wmax);
            weights.gamma = pick(rng, (1u32 << cfg.lod_frac_bits) - 1);
        }
        _ => {}
    }
    TrilinearTxn { texels, weights, tag: rng.bits(cfg.tag_bits) as u32 }
}

/// Random traffic for the ALU: handshake phases of [`tex_sim::stim::PHASES`], random and
/// corner-case transactions.
pub struct RandomStimulus {
    cfg: AluConfig,
    drv: tex_sim::stim::Driver<TrilinearTxn>,
}

impl RandomStimulus {
    pub fn new(cfg: AluConfig, seed: u64) -> Self {
        RandomStimulus { cfg, drv: tex_sim::stim::Driver::new(seed, 1000) }
    }
}

impl tex_sim::Stimulus<TrilinearUnit> for RandomStimulus {
    fn next(&mut self) -> TrilinearIn {
        let cfg = self.cfg;
        let d = self.drv.next(|r| random_txn(&cfg, r));
        TrilinearIn { in_valid: d.in_valid, txn: d.txn, out_ready: d.out_ready }
    }
    fn observe(&mut self, o: &TrilinearOut) {
        self.drv.observe(o.in_ready);
    }
}

/// The ALU's stages in eight 32-bit AVX2 lanes (`TrilinearUnit::fits32`): a level's two
/// rows of four channels are one vector, so stage 1 is two lerps of eight lanes, stage 2
/// one, stage 3 one of four. Exact: each lerp `a*2^W + w*(b - a)` is formed modulo 2^32
/// and its true value is in `[0, 2^31)`.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{AluConfig, TrilinearTxn, S1, S2, S3};
    use std::arch::x86_64::*;

    /// `round_shift(a*2^wb + w*(b - a), s)` lane by lane.
    #[inline(always)]
    unsafe fn lerp_round(a: __m256i, b: __m256i, w: __m256i, wb: u32, s: u32) -> __m256i {
        let x = _mm256_add_epi32(
            _mm256_sll_epi32(a, _mm_cvtsi32_si128(wb as i32)),
            _mm256_mullo_epi32(w, _mm256_sub_epi32(b, a)),
        );
        if s == 0 {
            x
        } else {
            _mm256_srl_epi32(_mm256_add_epi32(x, _mm256_set1_epi32(1 << (s - 1))), _mm_cvtsi32_si128(s as i32))
        }
    }

    /// Stage 1: per level, rows 0 and 1 of the four channels from quads `[q0 | q2]` and
    /// `[q1 | q3]`, into `row[8 * level ..]` in its order.
    ///
    /// # Safety
    /// The CPU must have AVX2; `t`'s texels and weights within their widths.
    #[inline(always)]
    pub(super) unsafe fn next_s1(cfg: &AluConfig, t: &TrilinearTxn, valid: bool) -> S1 {
        let mut row = [0u32; 16];
        let s = cfg.weight_bits - cfg.guard_bits;
        for lvl in 0..2 {
            let q = t.texels[lvl].as_ptr() as *const __m256i;
            let (y0, y1) = (_mm256_loadu_si256(q), _mm256_loadu_si256(q.add(1)));
            let a = _mm256_permute2x128_si256(y0, y1, 0x20);
            let b = _mm256_permute2x128_si256(y0, y1, 0x31);
            let alpha = if lvl == 0 { t.weights.alpha_f } else { t.weights.alpha_c };
            let r = lerp_round(a, b, _mm256_set1_epi32(alpha as i32), cfg.weight_bits, s);
            _mm256_storeu_si256(row.as_mut_ptr().add(8 * lvl) as *mut __m256i, r);
        }
        S1 { valid, row, beta_f: t.weights.beta_f, beta_c: t.weights.beta_c, gamma: t.weights.gamma, tag: t.tag }
    }

    /// Stage 2: both levels' column lerps, `[level 0 | level 1]` of four channels.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[inline(always)]
    pub(super) unsafe fn next_s2(cfg: &AluConfig, s1: &S1) -> S2 {
        let p = s1.row.as_ptr() as *const __m256i;
        let (y0, y1) = (_mm256_loadu_si256(p), _mm256_loadu_si256(p.add(1)));
        let a = _mm256_permute2x128_si256(y0, y1, 0x20);
        let b = _mm256_permute2x128_si256(y0, y1, 0x31);
        let beta = _mm256_setr_epi32(
            s1.beta_f as i32,
            s1.beta_f as i32,
            s1.beta_f as i32,
            s1.beta_f as i32,
            s1.beta_c as i32,
            s1.beta_c as i32,
            s1.beta_c as i32,
            s1.beta_c as i32,
        );
        let mut lev = [0u32; 8];
        _mm256_storeu_si256(lev.as_mut_ptr() as *mut __m256i, lerp_round(a, b, beta, cfg.weight_bits, cfg.weight_bits));
        S2 { valid: s1.valid, lev, gamma: s1.gamma, tag: s1.tag }
    }

    /// Stage 3: the level lerp of four channels and its two roundings.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[inline(always)]
    pub(super) unsafe fn next_s3(cfg: &AluConfig, s2: &S2) -> S3 {
        let p = s2.lev.as_ptr() as *const __m128i;
        let (f, c) = (_mm_loadu_si128(p), _mm_loadu_si128(p.add(1)));
        let l = cfg.lod_frac_bits;
        let x3 = _mm_add_epi32(
            _mm_sll_epi32(f, _mm_cvtsi32_si128(l as i32)),
            _mm_mullo_epi32(_mm_set1_epi32(s2.gamma as i32), _mm_sub_epi32(c, f)),
        );
        let round =
            |s: u32| _mm_srl_epi32(_mm_add_epi32(x3, _mm_set1_epi32(1 << (s - 1))), _mm_cvtsi32_si128(s as i32));
        let (mut rgbt, mut ext) = ([0u32; 4], [0u32; 4]);
        _mm_storeu_si128(rgbt.as_mut_ptr() as *mut __m128i, round(cfg.guard_bits + l));
        _mm_storeu_si128(ext.as_mut_ptr() as *mut __m128i, round(l));
        S3 { valid: s2.valid, rgbt, t_ext: ext[3], tag: s2.tag }
    }
}
