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
//!   later step up to the products `P = acc * r` (kept in `i128`, they need up to 93 bits);
//! - a texel address is the sum of a u part and a v part for every layout (tiled, linear,
//!   Morton: section 10.3's bit fields of u and v never overlap), so a quad costs two axis
//!   offsets per axis instead of four whole addresses;
//! - the ALU runs its four channels as lanes of `u32` when every intermediate fits: texel
//!   memory holds 8-bit channels, so a stage's value is below `255 * 2^(guard + weight)`
//!   (or `+ lod_frac`) and `8 + guard + max(weight, lod_frac) <= 32` is enough (the default
//!   is 20); wider configurations use [`tex_trilinear::trilinear`] itself. The lanes are
//!   what the compiler vectorises;
//! - on x86-64 with AVX2, BMI2 and LZCNT (detected at run time) the loop is compiled for
//!   them; elsewhere the same code runs on the baseline target. Integer code only, so both
//!   give the same bits;
//! - [`Fast::run_threads`] splits the fragments across threads, each writing its own slice.
//!
//! Volume planes (section 15.6) and coordinate fragments (15.10) are not on this path: a
//! volume plane's fragments go through the reference functions, fragment by fragment, so
//! the output is always the reference's. The property test
//! (`crates/tex_func/tests/fast_exact.rs`) holds the two paths equal, every output bit, on
//! random scenes and configurations.

use crate::pipeline::PipeConfig;
use tex_addr_gen::driver::{DriverPlane, ProgrammedScene};
use tex_addr_gen::{tables, wrap, AddrOut, LevelGeom, PlaneState, Probe};
use tex_scene::Fragment;
use tex_trilinear::AluConfig;

fn mask64(bits: u32) -> u64 {
    if bits >= 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    }
}

/// Sign-extends the low `bits` (1..=64) of `v`.
#[inline(always)]
fn sext64(v: i64, bits: u32) -> i64 {
    let sh = 64 - bits;
    (v << sh) >> sh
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
    x.map(|v| rs32(v, s))
}

impl<'a> Fast<'a> {
    /// Hoists `programmed` (the scene in texel memory, [`tex_addr_gen::driver::program_scene`]
    /// with `cfg.addr` and `cfg.layout`) for the fast path.
    pub fn new(cfg: &PipeConfig, programmed: &'a ProgrammedScene) -> Fast<'a> {
        let a = &cfg.addr;
        let recip = (0..1u32 << a.recip_table_bits).map(|k| tables::recip_entry(a, k)).collect();
        let log2 = (0..1u32 << a.log_table_bits).map(|k| tables::log2_entry(a, k)).collect();
        let alu = &cfg.alu;
        Fast {
            cfg: *cfg,
            recip,
            log2,
            planes: &programmed.planes,
            memory: &programmed.memory,
            table: &programmed.class_table,
            lanes32: 8 + alu.guard_bits + alu.weight_bits.max(alu.lod_frac_bits) <= 32,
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
        tex_addr_gen::level_coord(&self.cfg.addr, pw, shift)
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
        let a = &self.cfg.addr;
        let xm = mask64(a.x_bits);
        let (x, y) = ((x as u64 & xm) as i64, (y as u64 & xm) as i64);
        let lin = |k: i64, l: i64, m: i64| {
            sext64(k.wrapping_mul(x).wrapping_add(l.wrapping_mul(y)).wrapping_add(m), a.acc_bits)
        };
        let acc_u = lin(p.au, p.bu, p.cu);
        let acc_v = lin(p.av, p.bv, p.cv);
        let acc_w = lin(p.aw, p.bw, p.cw);
        // S2: normalise W, seed the reciprocal, the LOD sum.
        let wv = acc_w.max(1) as u64;
        let e = 63 - wv.leading_zeros();
        let mm = a.mant_bits;
        let m = if e >= mm - 1 { (wv >> (e - (mm - 1))) as u32 } else { (wv << (mm - 1 - e)) as u32 };
        let idx = (m >> (mm - 1 - a.recip_table_bits)) & mask64(a.recip_table_bits) as u32;
        let r0 = self.recip[idx as usize];
        let mut lod = p.lod_k - 2 * self.log2_fixed(wv);
        if p.lod_exact {
            let dx = 2 * x - p.cx2 as i64;
            let dy = 2 * y - p.cy2 as i64;
            let s = ((dx.wrapping_mul(dx) as u64).wrapping_add(dy.wrapping_mul(dy) as u64)
                << tex_addr_gen::F4_FRAC_BITS)
                .wrapping_add(p.f4)
                & mask64(a.s_bits());
            lod += self.log2_fixed(s);
        }
        let lodr = a.lodr_bits();
        let lod_raw = lod.clamp(-(1i64 << (lodr - 1)), (1i64 << (lodr - 1)) - 1);
        let pexp = e as i32 - (mm as i32 - 1);
        // S3: Newton-Raphson, level selection.
        let r = if a.nr_iters == 1 {
            let t = m as u128 * r0 as u128;
            ((r0 as u128 * ((1u128 << (2 * mm)) - t)) >> (2 * mm - 1)) as u32
        } else {
            r0
        };
        let l = a.lod_frac_bits;
        let last = p.last_level();
        let mag = lod_raw < 0;
        let fine = if mag { 0 } else { ((lod_raw >> l) as u64).min(last as u64) as u32 };
        let coarse = (fine + 1).min(last);
        let gamma = if mag || fine >= last { 0 } else { (lod_raw as u64 & mask64(l)) as u32 };
        let lb = a.lod_bits();
        let lod_o = (lod_raw.clamp(-(1i64 << (lb - 1)), (1i64 << (lb - 1)) - 1) as u64 & mask64(lb)) as u32;
        // S4, S5, S6.
        let pu = acc_u as i128 * r as i128;
        let pv = acc_v as i128 * r as i128;
        let sh = p.uv_shift + pexp - a.weight_bits as i32;
        let mut addr = [0u32; 8];
        let [alpha_f, beta_f, val_u, val_v] = self.level(p, fine, pu, pv, sh + fine as i32, &mut addr[..4]);
        let [alpha_c, beta_c, _, _] = self.level(p, coarse, pu, pv, sh + coarse as i32, &mut addr[4..]);
        let out = AddrOut {
            addr,
            alpha_f: alpha_f as u32,
            beta_f: beta_f as u32,
            alpha_c: alpha_c as u32,
            beta_c: beta_c as u32,
            gamma,
            lod: lod_o,
            fine,
            coarse,
            contour: p.contour,
            classify: p.classify,
            layout: p.layout,
        };
        (out, Probe { val_u, val_v, val_r: 0, lod_raw })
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
        match self.table.get(out[0] as usize).filter(|_| a.classify) {
            Some(&e) => e.to_le_bytes().map(u32::from),
            None => out,
        }
    }

    /// The ALU's and contour unit's output, before the classification table: a
    /// post-classified fragment's filtered scalar is its R.
    #[inline(always)]
    pub fn shade_unclassified(&self, a: &AddrOut) -> [u32; 4] {
        let cfg = &self.cfg;
        let texel = |k: usize| self.memory.get(a.addr[k] as usize).copied().unwrap_or([0; 4]).map(u32::from);
        let (rgbt, t_ext) = if self.lanes32 {
            tri32(&cfg.alu, [texel(0), texel(1), texel(2), texel(3), texel(4), texel(5), texel(6), texel(7)], a)
        } else {
            let t: tex_trilinear::Quads =
                [[texel(0), texel(1), texel(2), texel(3)], [texel(4), texel(5), texel(6), texel(7)]];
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
    fn run_body(&self, frags: &[Fragment], out: &mut [[u32; 4]]) {
        for (f, o) in frags.iter().zip(out.iter_mut()) {
            *o = self.sample(f);
        }
    }

    /// # Safety
    /// The CPU must have AVX2, BMI1, BMI2 and LZCNT ([`Fast::run`] checks).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt")]
    unsafe fn run_avx2(&self, frags: &[Fragment], out: &mut [[u32; 4]]) {
        self.run_body(frags, out)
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
        self.run_body(frags, out)
    }

    /// [`Fast::run`] on `threads` threads, each on its own contiguous share.
    pub fn run_threads(&self, frags: &[Fragment], out: &mut [[u32; 4]], threads: usize) {
        assert_eq!(frags.len(), out.len(), "one output per fragment");
        let threads = threads.max(1);
        if threads == 1 || frags.len() < 4096 {
            return self.run(frags, out);
        }
        let per = frags.len().div_ceil(threads);
        std::thread::scope(|s| {
            for (f, o) in frags.chunks(per).zip(out.chunks_mut(per)) {
                s.spawn(move || self.run(f, o));
            }
        });
    }
}

/// The ALU on `u32` lanes, one lane a channel ([`tex_trilinear::trilinear`]'s bits on
/// 8-bit texels when `8 + guard + max(weight, lod_frac) <= 32`: the largest stage value,
/// `255 * 2^24` plus a rounding half, is below `2^32`; the lerps' wrapping terms cancel).
#[inline(always)]
fn tri32(alu: &AluConfig, t: [[u32; 4]; 8], a: &AddrOut) -> ([u32; 4], u32) {
    let wb = alu.weight_bits;
    let s1 = wb - alu.guard_bits;
    let level = |q: &[[u32; 4]], alpha: u32, beta: u32| {
        let r0 = round4(lerp4(q[0], q[1], alpha, wb), s1);
        let r1 = round4(lerp4(q[2], q[3], alpha, wb), s1);
        round4(lerp4(r0, r1, beta, wb), wb)
    };
    let f = level(&t[..4], a.alpha_f, a.beta_f);
    let c = level(&t[4..], a.alpha_c, a.beta_c);
    let x3 = lerp4(f, c, a.gamma, alu.lod_frac_bits);
    (round4(x3, alu.guard_bits + alu.lod_frac_bits), rs32(x3[3], alu.lod_frac_bits))
}
