//! The error heat map beside the rendered image, written as SVG by hand (see the crate doc for
//! why not through plotters): the rasters are PNG data URIs, the layout integer pixels.

use std::fmt::Write as _;

use base64::Engine as _;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};

use crate::{fmt_num, xml_escape, PlotError};

/// Longest side of the embedded rasters. A larger image is reduced by a whole factor: the heat
/// map keeps the maximum of each block (the worst error must stay visible), the image the mean.
/// Full-size rasters of a 4K render would make a report of tens of megabytes.
pub const HEAT_MAX_SIDE: u32 = 512;

/// A raster smaller than this on its longer side is shown enlarged by a whole factor (pixelated)
/// so a 64x64 test render is still readable.
const MIN_SHOWN_SIDE: u32 = 256;

const MARGIN: u32 = 16;
const GAP: u32 = 24;
const TITLE_H: u32 = 34;
const CAPTION_H: u32 = 22;
const BAR_W: u32 = 16;
const BAR_GAP: u32 = 14;
/// Estimated width of one label character at 13 px (the viewer's own sans-serif).
const CHAR_W: u32 = 8;

/// Viridis at nine evenly spaced stops (perceptually uniform, readable in grey and by most
/// colour-blind readers); zero error is the dark end.
const VIRIDIS: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x28, 0x78],
    [0x3e, 0x4a, 0x89],
    [0x31, 0x68, 0x8e],
    [0x26, 0x82, 0x8e],
    [0x1f, 0x9e, 0x89],
    [0x35, 0xb7, 0x79],
    [0x6e, 0xce, 0x58],
    [0xfd, 0xe7, 0x25],
];

/// The colour of `t` in [0, 1] (clamped), interpolated linearly between the stops.
pub(crate) fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let pos = t * (VIRIDIS.len() - 1) as f64;
    let i = (pos.floor() as usize).min(VIRIDIS.len() - 2);
    let f = pos - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mut out = [0u8; 3];
    for k in 0..3 {
        let v = f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * f;
        out[k] = v.round().clamp(0.0, 255.0) as u8;
    }
    out
}

fn png_data_uri(width: u32, height: u32, rgb: &[u8]) -> Result<String, PlotError> {
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(rgb, width, height, ExtendedColorType::Rgb8)
        .map_err(|e| PlotError::Png(e.to_string()))?;
    Ok(format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(&png)))
}

fn push_image(svg: &mut String, x: u32, y: u32, w: u32, h: u32, uri: &str) {
    let _ = writeln!(
        svg,
        "<image x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" preserveAspectRatio=\"none\" \
         style=\"image-rendering:pixelated\" href=\"{uri}\"/>"
    );
}

fn push_text(svg: &mut String, x: u32, y: u32, size: u32, anchor: &str, text: &str) {
    let _ = writeln!(
        svg,
        "<text x=\"{x}\" y=\"{y}\" font-family=\"sans-serif\" font-size=\"{size}\" \
         text-anchor=\"{anchor}\" fill=\"#000000\">{}</text>",
        xml_escape(text)
    );
}

/// The error heat map, and the rendered image left of it when given, in one SVG.
///
/// `values` is row-major, `width * height` of them, each finite and >= 0 (for example the error
/// in LSB against the reference); `image_rgb` is the image as `width * height * 3` bytes. The
/// colour scale runs from 0 to the largest value, labelled beside the bar. Past
/// [`HEAT_MAX_SIDE`] the rasters are reduced (block maximum for the errors, block mean for the
/// image) and the caption says by how much.
pub fn heat_map_svg(
    title: &str,
    width: u32,
    height: u32,
    values: &[f64],
    image_rgb: Option<&[u8]>,
) -> Result<String, PlotError> {
    let bad_size = PlotError::BadSize { width, height };
    if width == 0 || height == 0 {
        return Err(bad_size);
    }
    let n = (width as usize).checked_mul(height as usize).ok_or(bad_size.clone())?;
    if values.len() != n {
        return Err(PlotError::LengthMismatch { what: "values", got: values.len(), expected: n, width, height });
    }
    if let Some(rgb) = image_rgb {
        let expected = n.checked_mul(3).ok_or(bad_size)?;
        if rgb.len() != expected {
            return Err(PlotError::LengthMismatch { what: "image_rgb", got: rgb.len(), expected, width, height });
        }
    }
    let mut h = HeatMap::new(width, height, image_rgb.is_some())?;
    let w = width as usize;
    for y in 0..height as usize {
        h.add_row(&values[y * w..(y + 1) * w], image_rgb.map(|rgb| &rgb[y * w * 3..(y + 1) * w * 3]))?;
    }
    h.to_svg(title)
}

/// [`heat_map_svg`] fed a row at a time, top to bottom, holding only the reduced rasters:
/// what a renderer that streams its frame in bands uses, so that the error map of a
/// 16384x16384 frame costs 512x512 cells, not the frame.
#[derive(Clone, Debug)]
pub struct HeatMap {
    width: u32,
    height: u32,
    f: u32,
    dw: u32,
    dh: u32,
    next_row: u32,
    heat: Vec<f64>,
    sums: Vec<[u64; 3]>,
    counts: Vec<u64>,
    with_image: bool,
}

impl HeatMap {
    /// An empty map of a `width x height` frame; `with_image`: rows carry the image too.
    pub fn new(width: u32, height: u32, with_image: bool) -> Result<HeatMap, PlotError> {
        if width == 0 || height == 0 {
            return Err(PlotError::BadSize { width, height });
        }
        // Reduce by a whole factor f so the longer side is at most HEAT_MAX_SIDE.
        let f = width.max(height).div_ceil(HEAT_MAX_SIDE);
        let (dw, dh) = (width.div_ceil(f), height.div_ceil(f));
        let dn = dw as usize * dh as usize;
        let m = if with_image { dn } else { 0 };
        Ok(HeatMap {
            width,
            height,
            f,
            dw,
            dh,
            next_row: 0,
            heat: vec![0f64; dn],
            sums: vec![[0u64; 3]; m],
            counts: vec![0u64; m],
            with_image,
        })
    }

    /// The next row: `width` values (finite, >= 0) and, when the map has an image, `width *
    /// 3` RGB bytes.
    pub fn add_row(&mut self, values: &[f64], rgb: Option<&[u8]>) -> Result<(), PlotError> {
        let (width, height) = (self.width, self.height);
        let y = self.next_row;
        if y >= height {
            return Err(PlotError::BadSize { width, height: y + 1 });
        }
        let w = width as usize;
        if values.len() != w {
            return Err(PlotError::LengthMismatch { what: "values", got: values.len(), expected: w, width, height });
        }
        match (rgb, self.with_image) {
            (Some(rgb), true) if rgb.len() != w * 3 => {
                return Err(PlotError::LengthMismatch {
                    what: "image_rgb",
                    got: rgb.len(),
                    expected: w * 3,
                    width,
                    height,
                })
            }
            (Some(_), true) | (None, false) => {}
            (got, _) => {
                return Err(PlotError::LengthMismatch {
                    what: "image_rgb",
                    got: got.map_or(0, |r| r.len()),
                    expected: if self.with_image { w * 3 } else { 0 },
                    width,
                    height,
                })
            }
        }
        if let Some((x, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite() || **v < 0.0) {
            return Err(PlotError::BadValue { index: y as usize * w + x, value });
        }
        let row = (y / self.f) as usize * self.dw as usize;
        for (x, &v) in values.iter().enumerate() {
            let dst = row + x / self.f as usize;
            self.heat[dst] = self.heat[dst].max(v);
            if let Some(rgb) = rgb {
                for k in 0..3 {
                    self.sums[dst][k] += u64::from(rgb[x * 3 + k]);
                }
                self.counts[dst] += 1;
            }
        }
        self.next_row += 1;
        Ok(())
    }

    /// The SVG, once every row is in.
    pub fn to_svg(&self, title: &str) -> Result<String, PlotError> {
        if self.next_row != self.height {
            return Err(PlotError::LengthMismatch {
                what: "rows",
                got: self.next_row as usize,
                expected: self.height as usize,
                width: self.width,
                height: self.height,
            });
        }
        let (f, dw, dh) = (self.f, self.dw, self.dh);
        let (heat, sums, counts) = (&self.heat, &self.sums, &self.counts);
        let image_rgb = self.with_image.then_some(());
        let max = heat.iter().copied().fold(0.0, f64::max);
        let heat_rgb: Vec<u8> = heat.iter().flat_map(|&v| viridis(if max > 0.0 { v / max } else { 0.0 })).collect();
        let image_uri = if image_rgb.is_some() {
            let mean: Vec<u8> =
                sums.iter().zip(counts.iter()).flat_map(|(s, &c)| s.map(|v| ((v + c / 2) / c) as u8)).collect();
            Some(png_data_uri(dw, dh, &mean)?)
        } else {
            None
        };
        let heat_uri = png_data_uri(dw, dh, &heat_rgb)?;
        const BAR_STEPS: u32 = 256;
        let bar_rgb: Vec<u8> =
            (0..BAR_STEPS).rev().flat_map(|i| viridis(f64::from(i) / f64::from(BAR_STEPS - 1))).collect();
        let bar_uri = png_data_uri(1, BAR_STEPS, &bar_rgb)?;

        // Layout, all in whole pixels.
        let scale = if dw.max(dh) < MIN_SHOWN_SIDE { MIN_SHOWN_SIDE / dw.max(dh) } else { 1 };
        let (sw, sh) = (dw * scale, dh * scale);
        let top = MARGIN + TITLE_H + CAPTION_H;
        let image_x = MARGIN;
        let heat_x = if image_uri.is_some() { image_x + sw + GAP } else { image_x };
        let bar_x = heat_x + sw + BAR_GAP;
        let labels = [fmt_num(max), fmt_num(max / 2.0), "0".to_string()];
        let label_w = labels.iter().map(|l| l.len() as u32).max().unwrap_or(1) * CHAR_W;
        let heat_caption = if f > 1 { format!("error (max of {f}x{f} blocks)") } else { "error".to_string() };
        let image_caption = if f > 1 { format!("image (mean of {f}x{f} blocks)") } else { "image".to_string() };
        let min_caption_w = heat_caption.len() as u32 * 7;
        let total_w = (bar_x + BAR_W + 6 + label_w + MARGIN).max(heat_x + min_caption_w + MARGIN);
        let total_h = top + sh + MARGIN;

        let mut svg = String::new();
        let _ = writeln!(
            svg,
            "<svg width=\"{total_w}\" height=\"{total_h}\" viewBox=\"0 0 {total_w} {total_h}\" \
             xmlns=\"http://www.w3.org/2000/svg\">"
        );
        let _ = writeln!(svg, "<rect x=\"0\" y=\"0\" width=\"{total_w}\" height=\"{total_h}\" fill=\"#FFFFFF\"/>");
        push_text(&mut svg, total_w / 2, MARGIN + 20, 18, "middle", title);
        let caption_y = MARGIN + TITLE_H + 14;
        if let Some(uri) = &image_uri {
            push_text(&mut svg, image_x + sw / 2, caption_y, 13, "middle", &image_caption);
            push_image(&mut svg, image_x, top, sw, sh, uri);
        }
        push_text(&mut svg, heat_x + sw / 2, caption_y, 13, "middle", &heat_caption);
        push_image(&mut svg, heat_x, top, sw, sh, &heat_uri);
        push_image(&mut svg, bar_x, top, BAR_W, sh, &bar_uri);
        let _ = writeln!(
            svg,
            "<rect x=\"{bar_x}\" y=\"{top}\" width=\"{BAR_W}\" height=\"{sh}\" fill=\"none\" \
             stroke=\"#000000\" stroke-width=\"1\"/>"
        );
        let label_x = bar_x + BAR_W + 6;
        for (i, label) in labels.iter().enumerate() {
            // Top, middle and bottom of the bar; the baseline offset centres 13 px text.
            let y = top + sh * i as u32 / 2 + 5;
            let y = y.min(top + sh);
            push_text(&mut svg, label_x, y.max(top + 10), 13, "start", label);
        }
        svg.push_str("</svg>\n");
        Ok(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::assert_balanced;

    fn pngs(svg: &str) -> Vec<image::RgbImage> {
        let key = "href=\"data:image/png;base64,";
        svg.match_indices(key)
            .map(|(i, _)| {
                let rest = &svg[i + key.len()..];
                let b64 = &rest[..rest.find('"').unwrap()];
                let bytes = base64::engine::general_purpose::STANDARD.decode(b64).unwrap();
                image::load_from_memory(&bytes).unwrap().to_rgb8()
            })
            .collect()
    }

    fn ramp(w: u32, h: u32) -> (Vec<f64>, Vec<u8>) {
        let values = (0..w * h).map(|i| f64::from(i % 7)).collect();
        let rgb = (0..w * h * 3).map(|i| (i % 251) as u8).collect();
        (values, rgb)
    }

    #[test]
    fn heat_map_is_deterministic_and_well_formed() {
        let (v, rgb) = ramp(40, 30);
        let a = heat_map_svg("Error <LSB> & image", 40, 30, &v, Some(&rgb)).unwrap();
        let b = heat_map_svg("Error <LSB> & image", 40, 30, &v, Some(&rgb)).unwrap();
        assert_eq!(a, b);
        assert_balanced(&a);
        assert!(a.contains("Error &lt;LSB&gt; &amp; image"));
        assert!(a.contains(">6</text>"), "max labelled");
        assert!(a.contains(">3</text>") && a.contains(">0</text>"));
        let imgs = pngs(&a);
        assert_eq!(imgs.len(), 3, "image, heat map, scale bar");
        assert_eq!(imgs[0].dimensions(), (40, 30));
        assert_eq!(imgs[0].as_raw(), &rgb, "image embedded unchanged");
        assert_eq!(imgs[1].dimensions(), (40, 30));
        assert_eq!(imgs[1].get_pixel(6, 0).0, viridis(1.0));
        assert_eq!(imgs[1].get_pixel(0, 0).0, viridis(0.0));
        assert_eq!(imgs[2].get_pixel(0, 0).0, viridis(1.0), "bar: max on top");
        // Small rasters are shown enlarged: 40 px becomes 6 * 40.
        assert!(a.contains("width=\"240\" height=\"180\""));
    }

    #[test]
    fn heat_map_without_image_and_all_zero() {
        let svg = heat_map_svg("zero", 3, 2, &[0.0; 6], None).unwrap();
        assert_balanced(&svg);
        let imgs = pngs(&svg);
        assert_eq!(imgs.len(), 2);
        assert!(imgs[0].pixels().all(|p| p.0 == viridis(0.0)));
        assert!(!svg.contains("NaN"));
    }

    #[test]
    fn large_heat_map_keeps_the_worst_error() {
        let (w, h) = (1030u32, 20u32);
        let mut v = vec![0.5; (w * h) as usize];
        v[(7 * w + 1000) as usize] = 9.0;
        let rgb = vec![200u8; (w * h * 3) as usize];
        let svg = heat_map_svg("big", w, h, &v, Some(&rgb)).unwrap();
        assert_balanced(&svg);
        assert!(svg.contains("max of 3x3 blocks"));
        let imgs = pngs(&svg);
        assert_eq!(imgs[0].dimensions(), (344, 7));
        assert_eq!(imgs[1].dimensions(), (344, 7));
        assert!(imgs[0].pixels().all(|p| p.0 == [200; 3]));
        assert_eq!(imgs[1].get_pixel(1000 / 3, 7 / 3).0, viridis(1.0));
        let hot = imgs[1].pixels().filter(|p| p.0 == viridis(1.0)).count();
        assert_eq!(hot, 1);
        assert!(svg.contains(">9</text>"));
    }

    #[test]
    fn heat_map_refuses_bad_input() {
        let ok = [1.0; 6];
        assert!(matches!(heat_map_svg("t", 0, 2, &[], None), Err(PlotError::BadSize { .. })));
        assert!(matches!(heat_map_svg("t", 3, 0, &[], None), Err(PlotError::BadSize { .. })));
        assert!(matches!(
            heat_map_svg("t", 3, 2, &ok[..5], None),
            Err(PlotError::LengthMismatch { what: "values", .. })
        ));
        assert!(matches!(
            heat_map_svg("t", 3, 2, &ok, Some(&[0; 17])),
            Err(PlotError::LengthMismatch { what: "image_rgb", .. })
        ));
        for bad in [f64::NAN, f64::INFINITY, -1.0] {
            let mut v = ok;
            v[4] = bad;
            let e = heat_map_svg("t", 3, 2, &v, None).unwrap_err();
            assert!(matches!(e, PlotError::BadValue { index: 4, .. }), "{e}");
        }
        assert!(heat_map_svg("t", u32::MAX, u32::MAX, &ok, None).is_err());
    }

    #[test]
    fn streamed_rows_must_be_whole() {
        let mut h = HeatMap::new(4, 2, true).unwrap();
        assert!(h.to_svg("t").is_err(), "no rows yet");
        assert!(h.add_row(&[0.0; 3], Some(&[0; 12])).is_err(), "short row");
        assert!(h.add_row(&[0.0; 4], None).is_err(), "image missing");
        assert!(h.add_row(&[0.0, 1.0, f64::NAN, 0.0], Some(&[0; 12])).is_err(), "NaN");
        h.add_row(&[0.0; 4], Some(&[0; 12])).unwrap();
        h.add_row(&[1.0; 4], Some(&[9; 12])).unwrap();
        assert!(h.add_row(&[0.0; 4], Some(&[0; 12])).is_err(), "a row past the frame");
        let (v, rgb) = ([[0.0; 4], [1.0; 4]].concat(), [[0u8; 12], [9u8; 12]].concat());
        assert_eq!(h.to_svg("t").unwrap(), heat_map_svg("t", 4, 2, &v, Some(&rgb)).unwrap());
    }

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(0.5), VIRIDIS[4]);
        assert_eq!(viridis(-3.0), VIRIDIS[0]);
        assert_eq!(viridis(7.0), VIRIDIS[8]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
    }
}
