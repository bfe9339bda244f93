//! The functional bit-exact pipeline, untimed: every fragment goes through the same
//! fixed-point functions as the cycle models and the RTL.
//!
//! Until the address generator exists (issue 3) the texel addresses, weights and LOD come
//! from the f64 reference and are quantised here the way the fixed-point datapath
//! delivers them (docs/ARCHITECTURE.md section 8): fractions truncated to `WEIGHT_BITS`,
//! gamma truncated to `LOD_FRAC_BITS`, the LOD floored to `LOD_FRAC_BITS` and saturated
//! to its `LOD_INT_BITS`. The error report then isolates what the ALU and contour unit
//! lose against f64.

pub mod edges;
pub mod fast;
pub mod frame;
pub mod objects;
pub mod pipeline;

use serde::Serialize;
use tex_contour::ContourConfig;
use tex_ref::RefImage;
use tex_scene::LoadedScene;
use tex_trilinear::{AluConfig, Quads, Weights};

/// Truncates a fraction in [0, 1) to `bits` fraction bits.
pub fn quantise_frac(f: f64, bits: u32) -> u32 {
    let max = (1u64 << bits) - 1;
    ((f * (1u64 << bits) as f64).floor().max(0.0) as u64).min(max) as u32
}

/// The raw `lod_i` code: `floor(lod * 2^L)`, saturated to the signed `LI+L`-bit range.
pub fn quantise_lod(lod: f64, cfg: &ContourConfig) -> u32 {
    let b = cfg.lod_bits();
    let lo = -(1i64 << (b - 1));
    let hi = (1i64 << (b - 1)) - 1;
    let v = (lod * (1u64 << cfg.lod_frac_bits) as f64).floor();
    let v = if v.is_nan() { 0 } else { (v.max(lo as f64).min(hi as f64)) as i64 };
    (v as u64 & ((1u64 << b) - 1)) as u32
}

/// Per-fragment output of the fixed-point units.
#[derive(Clone, Debug)]
pub struct FixedImage {
    pub width: u32,
    pub height: u32,
    /// `rgbt[k]` belongs to the reference's `fragments[k]`.
    pub rgbt: Vec<[u32; 4]>,
    /// Composed like the reference, from the fixed-point fragment colours.
    pub pixels: Vec<[f64; 4]>,
}

/// Runs every fragment of a reference rendering through the bit-exact ALU and contour
/// unit.
pub fn render_fixed_units(
    scene: &LoadedScene,
    reference: &RefImage,
    alu: &AluConfig,
    con: &ContourConfig,
) -> FixedImage {
    render_fixed_units_rows(scene, reference, 0..scene.height(), alu, con)
}

/// [`render_fixed_units`] on the reference of the band `rows` ([`tex_ref::render_rows`]).
pub fn render_fixed_units_rows(
    scene: &LoadedScene,
    reference: &RefImage,
    rows: std::ops::Range<u32>,
    alu: &AluConfig,
    con: &ContourConfig,
) -> FixedImage {
    let mut rgbt = Vec::with_capacity(reference.samples.len());
    for (frag, s) in reference.fragments.iter().zip(&reference.samples) {
        let texels: Quads = s.texels.map(|level| level.map(|texel| texel.map(u32::from)));
        let w = Weights {
            alpha_f: quantise_frac(s.alpha_f, alu.weight_bits),
            beta_f: quantise_frac(s.beta_f, alu.weight_bits),
            alpha_c: quantise_frac(s.alpha_c, alu.weight_bits),
            beta_c: quantise_frac(s.beta_c, alu.weight_bits),
            gamma: quantise_frac(s.gamma, alu.lod_frac_bits),
        };
        let (filtered, t_ext) = tex_trilinear::trilinear(alu, &texels, &w);
        let plane = scene.plane(frag.plane as usize);
        let out = tex_contour::contour(con, filtered, t_ext, quantise_lod(s.lod, con), plane.contour);
        // A post-classified volume: the table after the contour unit (15.9).
        let out = match scene.volume_of(frag.plane as usize).and_then(|v| v.table()) {
            Some(t) => t.get(out[0] as u8).map(u32::from),
            None => out,
        };
        rgbt.push(out);
    }
    let samples: Vec<[f64; 4]> = rgbt.iter().map(|p| p.map(|c| c as f64)).collect();
    let pixels = scene.compose_rows(rows, &reference.fragments, &samples);
    FixedImage { width: reference.width, height: reference.height, rgbt, pixels }
}

/// Error of fixed-point fragments against the f64 reference, in LSB (codes).
///
/// This is the project's one colour-error metric (docs/ARCHITECTURE.md section 2,
/// "Colour error"): per fragment `e_c = |fixed_c - reference_c|` for each channel c, and
/// the fragment's RGB error `e_rgb = max(e_R, e_G, e_B)`. Over the fragments: per channel
/// max and mean of `e_c`, and `rgb_max_lsb` / `rgb_mean_lsb` the max and mean of `e_rgb`.
/// Every test, report and table that says "colour max / mean" or "RGB max / mean" means
/// `rgb_max_lsb` / `rgb_mean_lsb`, read from here.
#[derive(Clone, Debug, Serialize)]
pub struct ErrorReport {
    pub fragments: usize,
    /// Per channel R, G, B, T: max and mean over fragments of that channel's error.
    pub max_lsb: [f64; 4],
    pub mean_lsb: [f64; 4],
    /// Max over fragments of the worst of R, G, B per fragment (equals the largest of
    /// `max_lsb[..3]`).
    pub rgb_max_lsb: f64,
    /// Mean over fragments of the worst of R, G, B per fragment.
    pub rgb_mean_lsb: f64,
    /// Fragments whose worst channel error (R, G, B or T) falls in [k, k+1) LSB, k = 0..7,
    /// last bin 8+.
    pub histogram: [u64; 9],
    /// PSNR of the composed 8-bit image against the composed f64 reference (dB; RGB).
    /// `None` when the two composed images are identical (infinite PSNR).
    pub image_psnr_db: Option<f64>,
    /// Same, counting only contour fragments (the eq. 7 part), when there are any.
    pub contour_fragments: usize,
    pub contour_max_lsb: f64,
    /// The contour's error at step edges as the edge's displacement ([`edges`]).
    pub contour_edges: edges::EdgeReport,
}

pub fn error_report(reference: &RefImage, fixed: &FixedImage) -> ErrorReport {
    error_report_of(reference, &fixed.rgbt, &fixed.pixels)
}

/// [`error_report`] on any fixed-point result: per-fragment colours and the composed image.
pub fn error_report_of(reference: &RefImage, rgbt: &[[u32; 4]], pixels: &[[f64; 4]]) -> ErrorReport {
    let mut acc = ErrorAcc::default();
    acc.add(reference, rgbt, pixels);
    acc.finish()
}

/// [`error_report_of`] accumulated band by band: a streamed frame adds each band's
/// reference, fixed-point colours and composed rows in row order. The sums run in the
/// fragments' order whatever the bands, so the report is the one of the whole frame to the
/// last bit.
#[derive(Clone, Debug, Default)]
pub struct ErrorAcc {
    max: [f64; 4],
    sum: [f64; 4],
    hist: [u64; 9],
    cmax: f64,
    cn: usize,
    rgb_max: f64,
    rgb_sum: f64,
    fragments: usize,
    se: f64,
    pixels: usize,
    edges: edges::EdgeAcc,
}

impl ErrorAcc {
    pub fn add(&mut self, reference: &RefImage, rgbt: &[[u32; 4]], pixels: &[[f64; 4]]) {
        assert_eq!(reference.samples.len(), rgbt.len(), "one fixed-point colour per reference fragment");
        let placed = reference.fragments.len() == reference.samples.len();
        for (k, (s, f)) in reference.samples.iter().zip(rgbt).enumerate() {
            let mut worst = 0.0f64;
            for (c, (m, acc)) in self.max.iter_mut().zip(self.sum.iter_mut()).enumerate() {
                let e = (f[c] as f64 - s.rgbt[c]).abs();
                *m = m.max(e);
                *acc += e;
                if c < 3 {
                    worst = worst.max(e);
                }
            }
            self.rgb_max = self.rgb_max.max(worst);
            self.rgb_sum += worst;
            let t = (f[3] as f64 - s.rgbt[3]).abs();
            self.hist[(worst.max(t).floor() as usize).min(8)] += 1;
            if s.contour_active {
                self.cn += 1;
                self.cmax = self.cmax.max((f[3] as f64 - s.rgbt[3]).abs());
                if placed {
                    let at = &reference.fragments[k];
                    self.edges.add(at.x, at.y, at.plane, s, f[3]);
                }
            }
        }
        self.fragments += reference.samples.len();
        for (a, b) in reference.pixels.iter().zip(pixels) {
            for c in 0..3 {
                let d = tex_scene::quantize_code(a[c]) as f64 - tex_scene::quantize_code(b[c]) as f64;
                self.se += d * d;
            }
        }
        self.pixels += reference.pixels.len();
    }

    pub fn finish(&self) -> ErrorReport {
        let n = self.fragments.max(1) as f64;
        let mse = self.se / (self.pixels.max(1) * 3) as f64;
        let psnr = if mse == 0.0 { None } else { Some(10.0 * (255.0 * 255.0 / mse).log10()) };
        ErrorReport {
            fragments: self.fragments,
            max_lsb: self.max,
            mean_lsb: self.sum.map(|s| s / n),
            rgb_max_lsb: self.rgb_max,
            rgb_mean_lsb: self.rgb_sum / n,
            histogram: self.hist,
            image_psnr_db: psnr,
            contour_fragments: self.cn,
            contour_max_lsb: self.cmax,
            contour_edges: self.edges.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisers_truncate_and_saturate() {
        assert_eq!(quantise_frac(0.0, 8), 0);
        assert_eq!(quantise_frac(0.999_999, 8), 255);
        assert_eq!(quantise_frac(0.5, 8), 128);
        // LOD codes of LI.L bits: -2.5 levels is -2.5 * 2^L, the range +-2^(LI-1) levels.
        let c = ContourConfig::default();
        let one = 1i64 << c.lod_frac_bits;
        let top = one << (c.lod_int_bits - 1);
        assert_eq!(c.lod_value(quantise_lod(-2.5, &c)), -5 * one / 2);
        // Half a code below zero floors to -1.
        assert_eq!(c.lod_value(quantise_lod(-0.5 / one as f64, &c)), -1);
        assert_eq!(c.lod_value(quantise_lod(-1e9, &c)), -top);
        assert_eq!(c.lod_value(quantise_lod(1e9, &c)), top - 1);
        assert_eq!(c.lod_value(quantise_lod(f64::NAN, &c)), 0);
    }

    fn sample(rgbt: [f64; 4]) -> tex_ref::RefSample {
        tex_ref::RefSample::of_colour(rgbt)
    }

    /// The one colour metric: the worst of R, G, B per fragment, then max and mean over
    /// fragments; not the worst of the per-channel means, nor their average.
    #[test]
    fn colour_metric_is_worst_channel_per_fragment() {
        let reference = RefImage {
            width: 2,
            height: 1,
            pixels: vec![[0.0; 4]; 2],
            fragments: vec![],
            samples: vec![sample([10.0, 20.0, 30.0, 40.0]), sample([10.0, 20.0, 30.0, 40.0])],
        };
        // Fragment 0: R off by 1; fragment 1: B off by 0.5 (2 x 0.25 in fixed codes is not
        // possible, so the reference carries the fraction) and T off by 9.
        let mut r = reference.clone();
        r.samples[1].rgbt[2] = 30.5;
        let rgbt = [[11, 20, 30, 40], [10, 20, 30, 49]];
        let e = error_report_of(&r, &rgbt, &[[0.0; 4]; 2]);
        assert_eq!(e.max_lsb, [1.0, 0.0, 0.5, 9.0]);
        assert_eq!(e.mean_lsb, [0.5, 0.0, 0.25, 4.5]);
        assert_eq!(e.rgb_max_lsb, 1.0);
        // Mean of the per-fragment worst (1 and 0.5): 0.75. The worst per-channel mean
        // would say 0.5 and the average of the channel means 0.25.
        assert_eq!(e.rgb_mean_lsb, 0.75);
        // The histogram bins the worst of all four channels: [1, 2) and [8, inf).
        assert_eq!(e.histogram, [0, 1, 0, 0, 0, 0, 0, 0, 1]);
    }
}
