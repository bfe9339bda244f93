//! Rasteriser (fragments per pixel), front-to-back compositor, 8-bit PNG output.
//!
//! # Fragments
//!
//! For each pixel in raster order (row-major, `y` then `x`), the centre ray is tested
//! against every plane: the plane contributes a fragment when it is not edge-on, `W > 0`
//! (the hit is in front of the eye) and the hit point `(u, v) = (UW/W, VW/W)` lies inside
//! the plane's convex polygon (test in the plane's texel coordinates; points on an edge are
//! inside; either winding). The candidates are sorted nearest first by depth `Z = f/W`
//! (ties: lower plane index first) and emitted until, and including, the first opaque
//! plane (`blend = false`): nothing behind an opaque plane can be seen. Layers are numbered
//! 0 (nearest), 1, ...; at most [`MAX_LAYERS`] fragments are kept per pixel.
//!
//! # Composition
//!
//! A pixel's fragments composite front to back, which is the same as evaluating back to
//! front from the background:
//!
//! ```text
//! c = background
//! for each fragment from the farthest to the nearest:
//!     opaque plane:  c = rgb(sample),          coverage = 1
//!     blend plane:   a = T(sample) / 255 (clamped to [0, 1])
//!                    c = a * rgb(sample) + (1 - a) * c        per R, G, B
//!                    coverage = a + (1 - a) * coverage
//! ```
//!
//! The background's own coverage is its T code / 255; the output's fourth channel is the
//! final coverage in codes (255 wherever an opaque plane is hit). Samples and output are
//! f64 channel codes (0..255); [`quantize`] rounds them to 8 bits.

use crate::load::LoadedScene;
use std::path::Path;

/// Most fragments kept for one pixel (layer numbers are `u8`).
pub const MAX_LAYERS: usize = 256;

/// One plane seen through one pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    /// Column, from the left.
    pub x: u32,
    /// Row, from the top.
    pub y: u32,
    /// Index into the scene's planes.
    pub plane: u16,
    /// 0 = nearest fragment of this pixel.
    pub layer: u8,
    /// Depth `Z = f/W` of the hit point (viewer Z coordinate).
    pub depth: f64,
}

/// All fragments of the scene, raster order, each pixel's nearest first.
pub fn fragments(scene: &LoadedScene) -> Vec<Fragment> {
    fragments_rows(scene, 0..scene.height())
}

/// The fragments of rows `rows` (a band of the frame; rows past the frame are empty), in
/// the order of [`fragments`]: the frame's fragments are the bands' concatenated in row
/// order, which is what lets a renderer stream the frame band by band.
pub fn fragments_rows(scene: &LoadedScene, rows: std::ops::Range<u32>) -> Vec<Fragment> {
    let w = scene.width();
    let rows = rows.start.min(scene.height())..rows.end.min(scene.height());
    let mut out = Vec::new();
    let mut cand: Vec<(f64, u16)> = Vec::new();
    let live: Vec<usize> = (0..scene.setups.len()).filter(|&k| !scene.setups[k].edge_on).collect();
    for y in rows {
        for x in 0..w {
            cand.clear();
            for &k in &live {
                let s = &scene.setups[k];
                let [uw, vw, ww] = s.uvw(x as f64, y as f64);
                if ww.is_nan() || ww <= 0.0 {
                    continue;
                }
                let (u, v) = (uw / ww, vw / ww);
                if s.contains(u, v) {
                    cand.push((s.focal / ww, k as u16));
                }
            }
            if cand.is_empty() {
                continue;
            }
            cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (layer, &(depth, plane)) in cand.iter().take(MAX_LAYERS).enumerate() {
                out.push(Fragment { x, y, plane, layer: layer as u8, depth });
                if !scene.scene.planes[plane as usize].blend {
                    break;
                }
            }
        }
    }
    out
}

/// Composes a `width x height` image (row-major, f64 codes) from `fragments` (as produced
/// by [`fragments`]: grouped by pixel, nearest first) and one RGBT sample per fragment.
/// `blend[p]` is plane p's `blend` flag. See the module docs for the rule.
///
/// # Panics
/// If `samples.len() != fragments.len()`, a fragment is outside the image or names a
/// plane past `blend`.
pub fn compose(
    width: u32,
    height: u32,
    background: [f64; 4],
    blend: &[bool],
    fragments: &[Fragment],
    samples: &[[f64; 4]],
) -> Vec<[f64; 4]> {
    compose_rows(width, 0..height, background, blend, fragments, samples)
}

/// [`compose`] of the band `rows` of the frame from that band's fragments: the image of
/// `rows.len()` rows, row `rows.start` first.
///
/// # Panics
/// As [`compose`], and if a fragment lies outside the band.
pub fn compose_rows(
    width: u32,
    rows: std::ops::Range<u32>,
    background: [f64; 4],
    blend: &[bool],
    fragments: &[Fragment],
    samples: &[[f64; 4]],
) -> Vec<[f64; 4]> {
    assert_eq!(fragments.len(), samples.len(), "compose: one sample per fragment");
    let (y0, height) = (rows.start, rows.end.saturating_sub(rows.start));
    let mut img = vec![background; width as usize * height as usize];
    let mut a = 0;
    while a < fragments.len() {
        let (x, y) = (fragments[a].x, fragments[a].y);
        let mut b = a + 1;
        while b < fragments.len() && fragments[b].x == x && fragments[b].y == y {
            b += 1;
        }
        assert!(x < width && y >= y0 && y - y0 < height, "compose: fragment outside the image");
        let y = y - y0;
        let mut c = background;
        for k in (a..b).rev() {
            let s = samples[k];
            if blend[fragments[k].plane as usize] {
                let t = (s[3] / 255.0).clamp(0.0, 1.0);
                for ch in 0..3 {
                    c[ch] = t * s[ch] + (1.0 - t) * c[ch];
                }
                c[3] = 255.0 * t + (1.0 - t) * c[3];
            } else {
                c = [s[0], s[1], s[2], 255.0];
            }
        }
        img[y as usize * width as usize + x as usize] = c;
        a = b;
    }
    img
}

impl LoadedScene {
    /// [`compose`] with this scene's size, background and blend flags.
    pub fn compose(&self, fragments: &[Fragment], samples: &[[f64; 4]]) -> Vec<[f64; 4]> {
        self.compose_rows(0..self.height(), fragments, samples)
    }

    /// [`compose_rows`] with this scene's size, background and blend flags.
    pub fn compose_rows(
        &self,
        rows: std::ops::Range<u32>,
        fragments: &[Fragment],
        samples: &[[f64; 4]],
    ) -> Vec<[f64; 4]> {
        let bg = self.scene.background.map(f64::from);
        compose_rows(self.width(), rows, bg, &self.blend_flags(), fragments, samples)
    }
}

/// One f64 code to 8 bits: round half up (`floor(x + 0.5)`), clamp to 0..=255; NaN -> 0.
#[inline]
pub fn quantize_code(x: f64) -> u8 {
    let r = (x + 0.5).floor();
    if r >= 255.0 {
        255
    } else if r >= 0.0 {
        r as u8
    } else {
        0 // negative or NaN
    }
}

/// An f64 RGBA image to 8-bit RGBA bytes ([`quantize_code`] per channel).
pub fn quantize(img: &[[f64; 4]]) -> Vec<u8> {
    img.iter().flat_map(|p| p.map(quantize_code)).collect()
}

/// Encodes 8-bit RGBA bytes as a PNG. The bytes depend only on the pixels (fixed
/// compression and filter, no metadata), so output images can be hashed.
pub fn encode_png(width: u32, height: u32, rgba: &[u8]) -> Result<Vec<u8>, String> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    if rgba.len() as u64 != width as u64 * height as u64 * 4 {
        return Err(format!("{} bytes for a {width}x{height} RGBA image", rgba.len()));
    }
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Default, FilterType::Adaptive)
        .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(|e| format!("cannot encode PNG: {e}"))?;
    Ok(out)
}

/// A PNG written a band of rows at a time, so that a frame of any size costs a band, not
/// the image: the same colour type, compression and filter as [`encode_png`], so the
/// decoded pixels are the same; the bytes differ (the compressed stream is cut into IDAT
/// chunks as it goes).
pub struct PngRows {
    path: std::path::PathBuf,
    writer: png::StreamWriter<'static, std::io::BufWriter<std::fs::File>>,
}

impl PngRows {
    pub fn create(path: impl AsRef<Path>, width: u32, height: u32) -> Result<PngRows, String> {
        let path = path.as_ref().to_path_buf();
        let err = |e: &dyn std::fmt::Display| format!("{}: cannot write PNG: {e}", path.display());
        let f = std::fs::File::create(&path).map_err(|e| err(&e))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Balanced);
        enc.set_filter(png::Filter::Adaptive);
        let writer = enc.write_header().map_err(|e| err(&e))?.into_stream_writer().map_err(|e| err(&e))?;
        Ok(PngRows { path, writer })
    }

    /// Whole rows of RGBA bytes, top to bottom.
    pub fn write_rows(&mut self, rgba: &[u8]) -> Result<(), String> {
        use std::io::Write as _;
        self.writer.write_all(rgba).map_err(|e| format!("{}: cannot write PNG: {e}", self.path.display()))
    }

    /// Ends the file; an error if fewer rows than the height were written.
    pub fn finish(self) -> Result<(), String> {
        let path = self.path;
        self.writer.finish().map_err(|e| format!("{}: cannot write PNG: {e}", path.display()))
    }
}

/// Quantises an f64 image and writes it as a PNG; errors name the path.
pub fn write_png(path: impl AsRef<Path>, width: u32, height: u32, img: &[[f64; 4]]) -> Result<(), String> {
    let path = path.as_ref();
    let bytes = encode_png(width, height, &quantize(img)).map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::write(path, bytes).map_err(|e| format!("{}: cannot write file: {e}", path.display()))
}
