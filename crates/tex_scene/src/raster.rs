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
///
/// Each pixel tests only the planes whose [`plane_box`] holds it (screen-space binning), so
/// a mesh scene of thousands of small triangles costs about the triangles' areas, not
/// planes x pixels. The boxes are computed per call (O(planes), small next to a band's
/// pixels) rather than cached in the scene, so a caller that edits `setups` never sees
/// stale bins. The output is that of [`fragments_rows_unbinned`], byte for byte: a pixel's
/// candidates are the same planes, tested in the same (increasing index) order.
pub fn fragments_rows(scene: &LoadedScene, rows: std::ops::Range<u32>) -> Vec<Fragment> {
    let (w, h) = (scene.width(), scene.height());
    let rows = rows.start.min(h)..rows.end.min(h);
    let mut out = Vec::new();
    if rows.is_empty() || w == 0 {
        return out;
    }
    let boxes: Vec<Option<PixelBox>> = (0..scene.setups.len())
        .map(|k| scene.scene.planes.get(k).and_then(|spec| plane_box(&scene.setups[k], &spec.polygon, w, h)))
        .collect();
    // Planes whose rows meet the band, by first row (a row sweep: each row adds the planes
    // starting there and drops those that ended, so a row costs its own planes only).
    let mut by_start: Vec<(u32, u16)> = boxes
        .iter()
        .enumerate()
        .filter_map(|(k, b)| {
            b.filter(|b| b.y0 < rows.end && b.y1 >= rows.start).map(|b| (b.y0.max(rows.start), k as u16))
        })
        .collect();
    by_start.sort_unstable();
    let bx = |k: u16| boxes[k as usize].unwrap_or(PixelBox::EMPTY);
    let (mut next, mut active, mut row, mut cur) = (0, Vec::<u16>::new(), Vec::<u16>::new(), Vec::<u16>::new());
    let mut cand: Vec<(f64, u16)> = Vec::new();
    for y in rows {
        while next < by_start.len() && by_start[next].0 <= y {
            active.push(by_start[next].1);
            next += 1;
        }
        active.retain(|&k| bx(k).y1 >= y);
        if active.is_empty() {
            continue;
        }
        // The same sweep along the row: `cur` holds the planes whose columns hold x, kept
        // in increasing index order so the candidates come as the unbinned loop makes them.
        row.clone_from(&active);
        row.sort_unstable_by_key(|&k| (bx(k).x0, k));
        let (mut rn, mut x) = (0, bx(row[0]).x0);
        cur.clear();
        while x < w {
            while rn < row.len() && bx(row[rn]).x0 <= x {
                let k = row[rn];
                let at = cur.partition_point(|&c| c < k);
                cur.insert(at, k);
                rn += 1;
            }
            cur.retain(|&k| bx(k).x1 >= x);
            if cur.is_empty() {
                // Nothing here: jump to the next plane's first column, or end the row.
                match row.get(rn) {
                    Some(&k) => x = bx(k).x0,
                    None => break,
                }
                continue;
            }
            pixel_fragments(scene, x, y, cur.iter().map(|&k| k as usize), &mut cand, &mut out);
            x += 1;
        }
    }
    out
}

/// [`fragments_rows`] without binning: every live plane at every pixel. Kept as the test
/// oracle of the binned rasteriser (and for anyone who doubts a box): the definition of a
/// fragment is this loop.
pub fn fragments_rows_unbinned(scene: &LoadedScene, rows: std::ops::Range<u32>) -> Vec<Fragment> {
    let w = scene.width();
    let rows = rows.start.min(scene.height())..rows.end.min(scene.height());
    let mut out = Vec::new();
    let mut cand: Vec<(f64, u16)> = Vec::new();
    let live: Vec<usize> = (0..scene.setups.len()).filter(|&k| !scene.setups[k].edge_on).collect();
    for y in rows {
        for x in 0..w {
            pixel_fragments(scene, x, y, live.iter().copied(), &mut cand, &mut out);
        }
    }
    out
}

/// The fragments of pixel `(x, y)` among `planes` (increasing indices, none edge-on),
/// appended to `out`: the one definition both rasterisers share.
#[inline]
fn pixel_fragments(
    scene: &LoadedScene,
    x: u32,
    y: u32,
    planes: impl Iterator<Item = usize>,
    cand: &mut Vec<(f64, u16)>,
    out: &mut Vec<Fragment>,
) {
    cand.clear();
    for k in planes {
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
        return;
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (layer, &(depth, plane)) in cand.iter().take(MAX_LAYERS).enumerate() {
        out.push(Fragment { x, y, plane, layer: layer as u8, depth });
        if !scene.scene.planes[plane as usize].blend {
            break;
        }
    }
}

/// Inclusive pixel ranges: columns `x0..=x1`, rows `y0..=y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelBox {
    pub x0: u32,
    pub x1: u32,
    pub y0: u32,
    pub y1: u32,
}

impl PixelBox {
    /// No pixel (`x0 > x1`, `y0 > y1`).
    pub const EMPTY: PixelBox = PixelBox { x0: 1, x1: 0, y0: 1, y1: 0 };
}

/// Largest accepted `|[m * m^-1] - I|` entry: beyond it the inverse map is too inexact to
/// bound the plane and the box is the whole screen.
const INVERSE_TOLERANCE: f64 = 1e-9;

/// Smallest accepted `d_plane / (farthest vertex distance)` (the sine of the angle at
/// which the eye sees the plane): a plane nearly through the eye has a noisy coverage test
/// (its matrix cancels catastrophically), so its box is the whole screen.
const GRAZING_SINE: f64 = 1e-6;

/// Smallest accepted ratio of the nearest to the farthest vertex depth: a vertex near or
/// behind the eye's plane (`W <= 0` or close) projects to infinity or wraps around, so the
/// box is the whole screen.
const NEAR_RATIO: f64 = 1e-6;

/// A conservative box of the pixels of a `width x height` frame whose centre ray can hit
/// plane `s` inside its polygon (`polygon` is the plane spec's, in viewer space): `None`
/// when no pixel can (edge-on, fewer than 3 vertices, off screen).
///
/// Coverage is bounded by the polygon alone (wrap modes only change texels, never which
/// pixels see a plane), so even a ground plane has a box; its projection is the hull of
/// the projected vertices when every vertex is in front of the eye, because the pixel to
/// (u, v) map is projective and keeps `W > 0` on the convex polygon. The vertices are
/// taken back to the screen through the inverse of the plane's own eq. 1 matrix, so the box
/// bounds exactly what [`PlaneSetup::contains`] tests. Pixels are padded by one on each
/// side so rounding never cuts an edge pixel; whenever the inverse is inexact, a vertex is
/// near or behind the eye, or the plane is seen nearly edge-on, the box is the whole frame.
pub fn plane_box(s: &crate::driver::PlaneSetup, polygon: &[[f64; 3]], width: u32, height: u32) -> Option<PixelBox> {
    if s.edge_on || s.polygon_uv.len() < 3 || width == 0 || height == 0 {
        return None;
    }
    let full = Some(PixelBox { x0: 0, x1: width - 1, y0: 0, y1: height - 1 });
    let far = polygon.iter().map(|&p| crate::driver::norm(p)).fold(0.0f64, f64::max);
    if s.d_plane.is_nan() || s.d_plane < GRAZING_SINE * far {
        return full;
    }
    let Some(inv) = inverse3(&s.m) else { return full };
    let mut worst = 0.0f64;
    for (r, row) in s.m.iter().enumerate() {
        for c in 0..3 {
            let e = row.iter().zip(&inv).map(|(x, i)| x * i[c]).sum::<f64>() - if r == c { 1.0 } else { 0.0 };
            // `f64::max` would drop a NaN: test it here.
            if e.is_nan() {
                return full;
            }
            worst = worst.max(e.abs());
        }
    }
    if worst > INVERSE_TOLERANCE {
        return full;
    }
    // `[u, v, 1] * m^-1 = [i, j, 1] / W`: the third column is 1/W, positive in front.
    let (mut rmin, mut rmax) = (f64::INFINITY, 0.0f64);
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &[u, v] in &s.polygon_uv {
        let h = |c: usize| u * inv[0][c] + v * inv[1][c] + inv[2][c];
        let (p, q, r) = (h(0), h(1), h(2));
        let (i, j) = (p / r, q / r);
        if r.is_nan() || r <= 0.0 || !i.is_finite() || !j.is_finite() {
            return full;
        }
        (rmin, rmax) = (rmin.min(r), rmax.max(r));
        (xmin, xmax, ymin, ymax) = (xmin.min(i), xmax.max(i), ymin.min(j), ymax.max(j));
    }
    if rmin < NEAR_RATIO * rmax {
        return full;
    }
    // Pixel index i is its centre: the box holds centres in [xmin, xmax], padded by one.
    let (wl, hl) = ((width - 1) as f64, (height - 1) as f64);
    let (x0, x1) = ((xmin.floor() - 1.0).max(0.0), (xmax.ceil() + 1.0).min(wl));
    let (y0, y1) = ((ymin.floor() - 1.0).max(0.0), (ymax.ceil() + 1.0).min(hl));
    if x0 > x1 || y0 > y1 {
        return None;
    }
    Some(PixelBox { x0: x0 as u32, x1: x1 as u32, y0: y0 as u32, y1: y1 as u32 })
}

/// The inverse of a 3x3 matrix (adjugate over determinant); `None` when singular or not
/// finite.
fn inverse3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |r: usize, k: usize| {
        let (r1, r2, k1, k2) = ((r + 1) % 3, (r + 2) % 3, (k + 1) % 3, (k + 2) % 3);
        m[r1][k1] * m[r2][k2] - m[r1][k2] * m[r2][k1]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    let mut inv = [[0.0; 3]; 3];
    for (r, row) in inv.iter_mut().enumerate() {
        for (k, e) in row.iter_mut().enumerate() {
            *e = c(k, r) / det;
        }
    }
    inv.iter().flatten().all(|e| e.is_finite()).then_some(inv)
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
