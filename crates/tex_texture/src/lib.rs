//! RGBT8 textures and MIP pyramids: the data every other crate samples.
//!
//! API contract used by `tex_scene`, `tex_ref` and the CLI (do not change signatures
//! without updating them):
//! - [`Rgbt`], [`Texture`], [`MipPyramid`], [`TextureError`].
//! - [`procedural`] test and demo textures, [`font`] the built-in bitmap font,
//!   [`contour`] binary masks and the distance-field tool that turns them into contour
//!   textures (ARCHITECTURE.md section 5 puts the contour between T codes 127 and 128).
//!
//! Everything here is integer and bit exact: the MIP chain is the one the hardware driver
//! would upload, so the Rust reference model and the RTL can be compared texel for texel.

use std::io::Cursor;
use std::path::{Path, PathBuf};

pub mod contour;
pub mod font;
pub mod procedural;
pub mod tc1;

/// One texel: R, G, B, T (transparency) as 8-bit UNORM codes, in that order.
pub type Rgbt = [u8; 4];

/// Largest texture side accepted. The texture address path (eq. 8) carries at most 14
/// integer bits per coordinate, so anything larger could not be addressed by the unit.
pub const MAX_SIDE: u32 = 16384;

/// Largest texel count accepted (64 Mi texels = 256 MiB of RGBT8). It keeps a stray
/// 16384x16384 PNG, or a typo in a size, from exhausting memory on a shared machine.
pub const MAX_TEXELS: u64 = 1 << 26;

/// A 2-D array of texels, row-major, `texels[y * width + x]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Rgbt>,
}

/// Level 0 is the base texture; level i+1 is level i box-filtered by 2x2.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MipPyramid {
    pub levels: Vec<Texture>,
}

#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    #[error("{path}: {msg}")]
    File { path: PathBuf, msg: String },
    #[error("{0}")]
    Invalid(String),
}

/// Checks a size against [`MAX_SIDE`] and [`MAX_TEXELS`]; `what` names the thing in the
/// message ("texture", "mask") so the user knows which input was rejected.
pub(crate) fn check_size(what: &str, width: u32, height: u32) -> Result<(), TextureError> {
    if width == 0 || height == 0 {
        return Err(TextureError::Invalid(format!("{what} is {width}x{height}: width and height must be at least 1")));
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(TextureError::Invalid(format!(
            "{what} is {width}x{height}: width and height must be at most {MAX_SIDE}"
        )));
    }
    if u64::from(width) * u64::from(height) > MAX_TEXELS {
        return Err(TextureError::Invalid(format!("{what} is {width}x{height}: more than {MAX_TEXELS} texels")));
    }
    Ok(())
}

fn file_err(path: &Path, msg: impl Into<String>) -> TextureError {
    TextureError::File { path: path.to_path_buf(), msg: msg.into() }
}

impl Texture {
    /// A `width` x `height` texture filled with `fill`.
    ///
    /// Sizes are checked here, once, so that every other function can index without
    /// overflow worries: zero sides, sides above [`MAX_SIDE`] and more than
    /// [`MAX_TEXELS`] texels are errors.
    pub fn new(width: u32, height: u32, fill: Rgbt) -> Result<Texture, TextureError> {
        check_size("texture", width, height)?;
        Ok(Texture { width, height, texels: vec![fill; width as usize * height as usize] })
    }

    /// The texel at (`x`, `y`).
    ///
    /// # Panics
    /// If the coordinates are outside the texture: addressing (wrap, clamp) is the
    /// sampler's job, so an out-of-range coordinate here is a bug in the caller. Use
    /// [`Texture::get_checked`] where coordinates come from outside.
    pub fn get(&self, x: u32, y: u32) -> Rgbt {
        assert!(x < self.width && y < self.height, "texel ({x}, {y}) outside {}x{} texture", self.width, self.height);
        self.texels[y as usize * self.width as usize + x as usize]
    }

    /// The texel at (`x`, `y`), or `None` outside the texture.
    pub fn get_checked(&self, x: u32, y: u32) -> Option<Rgbt> {
        if x < self.width && y < self.height {
            self.texels.get(y as usize * self.width as usize + x as usize).copied()
        } else {
            None
        }
    }

    /// Sets the texel at (`x`, `y`).
    ///
    /// # Panics
    /// If the coordinates are outside the texture (see [`Texture::get`]).
    pub fn set(&mut self, x: u32, y: u32, value: Rgbt) {
        assert!(x < self.width && y < self.height, "texel ({x}, {y}) outside {}x{} texture", self.width, self.height);
        let w = self.width as usize;
        self.texels[y as usize * w + x as usize] = value;
    }

    /// True when both sides are powers of two: only those can be MIP mapped, because the
    /// unit forms texel addresses by shifting (ARCHITECTURE.md section 2).
    pub fn is_pow2(&self) -> bool {
        self.width.is_power_of_two() && self.height.is_power_of_two()
    }

    /// Checks that the public fields agree with each other, since any crate can build a
    /// `Texture` literal; functions that take a texture from outside call this first.
    pub fn validate(&self) -> Result<(), TextureError> {
        check_size("texture", self.width, self.height)?;
        let expected = self.width as usize * self.height as usize;
        if self.texels.len() != expected {
            return Err(TextureError::Invalid(format!(
                "texture is {}x{} but holds {} texels, expected {expected}",
                self.width,
                self.height,
                self.texels.len()
            )));
        }
        Ok(())
    }

    /// Loads a PNG of any colour type and bit depth as RGBA8, A becoming T.
    ///
    /// Every error names `path`, because the CLI loads several textures per scene and a
    /// bare "invalid PNG signature" does not tell the user which file is broken.
    pub fn from_png(path: impl AsRef<Path>) -> Result<Texture, TextureError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| file_err(path, format!("cannot read file: {e}")))?;
        decode_png(&bytes).map_err(|msg| file_err(path, msg))
    }

    /// A baseline or progressive JPEG file (photographs: the globe's daymap, section 17.7);
    /// T is 255. Errors name the path.
    pub fn from_jpeg(path: impl AsRef<Path>) -> Result<Texture, TextureError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| file_err(path, format!("cannot read file: {e}")))?;
        decode_jpeg(&bytes).map_err(|msg| file_err(path, msg))
    }

    /// [`Texture::from_png`] for PNG data already in memory (embedded assets, tests).
    pub fn from_png_bytes(bytes: &[u8]) -> Result<Texture, TextureError> {
        decode_png(bytes).map_err(|msg| TextureError::Invalid(format!("PNG data: {msg}")))
    }

    /// Encodes as an RGBA8 PNG (T in the alpha channel).
    ///
    /// The bytes depend only on the texels (fixed compression and filter, no time stamp
    /// or other metadata), so generated textures can be checked in and hashed.
    pub fn to_png_bytes(&self) -> Result<Vec<u8>, TextureError> {
        use image::codecs::png::{CompressionType, FilterType, PngEncoder};
        use image::ImageEncoder;
        self.validate()?;
        let raw: Vec<u8> = self.texels.iter().flatten().copied().collect();
        let mut out = Vec::new();
        PngEncoder::new_with_quality(&mut out, CompressionType::Default, FilterType::Adaptive)
            .write_image(&raw, self.width, self.height, image::ExtendedColorType::Rgba8)
            .map_err(|e| TextureError::Invalid(format!("cannot encode PNG: {e}")))?;
        Ok(out)
    }

    /// Writes [`Texture::to_png_bytes`] to `path`; errors name the path.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), TextureError> {
        let path = path.as_ref();
        let bytes = self.to_png_bytes()?;
        std::fs::write(path, bytes).map_err(|e| file_err(path, format!("cannot write file: {e}")))
    }
}

/// Decodes PNG bytes; the error is a bare message so the caller can attach the path.
fn decode_png(bytes: &[u8]) -> Result<Texture, String> {
    if bytes.is_empty() {
        return Err("not a PNG file: file is empty".into());
    }
    let decoder =
        image::codecs::png::PngDecoder::new(Cursor::new(bytes)).map_err(|e| format!("not a valid PNG file: {e}"))?;
    decode_with(decoder, "PNG")
}

/// Decodes JPEG bytes, as [`decode_png`].
fn decode_jpeg(bytes: &[u8]) -> Result<Texture, String> {
    if bytes.is_empty() {
        return Err("not a JPEG file: file is empty".into());
    }
    let decoder =
        image::codecs::jpeg::JpegDecoder::new(Cursor::new(bytes)).map_err(|e| format!("not a valid JPEG file: {e}"))?;
    decode_with(decoder, "JPEG")
}

/// The texels of an opened image decoder, its size checked before anything is decoded so
/// that an oversized image is refused without allocating it.
fn decode_with(decoder: impl image::ImageDecoder, kind: &str) -> Result<Texture, String> {
    let (width, height) = decoder.dimensions();
    check_size(&format!("{kind} image"), width, height).map_err(|e| e.to_string())?;
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| format!("cannot decode {kind} (truncated or corrupt?): {e}"))?;
    let rgba = img.to_rgba8();
    let texels = rgba.as_raw().chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
    Ok(Texture { width, height, texels })
}

impl MipPyramid {
    /// Builds the full MIP chain from `base` down to 1x1.
    ///
    /// Both sides must be powers of two (the unit addresses levels by shifting). A
    /// non-square texture keeps halving its longer side after the shorter one has reached
    /// 1, as OpenGL does, so an 8x2 base gives 8x2, 4x1, 2x1, 1x1.
    ///
    /// Rounding, per channel, bit exact:
    /// - both sides > 1: 2x2 box, `(a + b + c + d + 2) >> 2`;
    /// - one side already 1: 2-tap box along the other, `(a + b + 1) >> 1`.
    ///
    /// Why round half up: the result is the exact box mean rounded to the nearest code,
    /// so a constant texture stays exactly constant at every level and no level can
    /// leave the range of its footprint; truncation (no `+2`) would instead bias every
    /// level dark by 0.375 codes on average, compounding down a dozen levels. It is also
    /// what the hardware driver does when it builds the chain, so the Rust model and the
    /// RTL see identical texels.
    pub fn build(base: Texture) -> Result<MipPyramid, TextureError> {
        base.validate()?;
        if !base.is_pow2() {
            return Err(TextureError::Invalid(format!(
                "texture is {}x{}: width and height must be powers of two",
                base.width, base.height
            )));
        }
        let mut levels = vec![base];
        loop {
            let prev = levels.last().expect("levels starts non-empty");
            if prev.width == 1 && prev.height == 1 {
                break;
            }
            let next = downsample(prev);
            levels.push(next);
        }
        Ok(MipPyramid { levels })
    }

    /// Level `i` (0 = base), or `None` past the 1x1 level.
    pub fn level(&self, i: usize) -> Option<&Texture> {
        self.levels.get(i)
    }

    /// Level `i`, clamped to the coarsest level, because a sampler whose LOD exceeds the
    /// chain keeps using the 1x1 level rather than failing.
    pub fn level_clamped(&self, i: usize) -> &Texture {
        let last = self.levels.len() - 1;
        &self.levels[i.min(last)]
    }

    /// Number of levels, `1 + max(log2 width, log2 height)`.
    pub fn num_levels(&self) -> usize {
        self.levels.len()
    }

    /// The base level.
    pub fn base(&self) -> &Texture {
        &self.levels[0]
    }
}

/// One MIP step with the rounding documented on [`MipPyramid::build`].
fn downsample(t: &Texture) -> Texture {
    let (w, h) = (t.width as usize, t.height as usize);
    let nw = (w / 2).max(1);
    let nh = (h / 2).max(1);
    let mut texels = Vec::with_capacity(nw * nh);
    let px = |x: usize, y: usize| t.texels[y * w + x];
    for y in 0..nh {
        for x in 0..nw {
            let mut out = [0u8; 4];
            for (c, o) in out.iter_mut().enumerate() {
                let v = if w > 1 && h > 1 {
                    let s = u32::from(px(2 * x, 2 * y)[c])
                        + u32::from(px(2 * x + 1, 2 * y)[c])
                        + u32::from(px(2 * x, 2 * y + 1)[c])
                        + u32::from(px(2 * x + 1, 2 * y + 1)[c]);
                    (s + 2) >> 2
                } else if w > 1 {
                    (u32::from(px(2 * x, 0)[c]) + u32::from(px(2 * x + 1, 0)[c]) + 1) >> 1
                } else {
                    (u32::from(px(0, 2 * y)[c]) + u32::from(px(0, 2 * y + 1)[c]) + 1) >> 1
                };
                *o = v as u8;
            }
            texels.push(out);
        }
    }
    Texture { width: nw as u32, height: nh as u32, texels }
}

#[cfg(test)]
pub(crate) mod test_util {
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicU32, Ordering};

    /// A fresh directory under the system temp dir, unique per process and call, so
    /// parallel test runs (several engineers on one machine) never collide.
    pub fn temp_dir(tag: &str) -> PathBuf {
        static N: AtomicU32 = AtomicU32::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("tex_texture_test_{}_{}_{}", std::process::id(), tag, n));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        dir
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn tex_from(width: u32, height: u32, texels: Vec<Rgbt>) -> Texture {
        Texture { width, height, texels }
    }

    #[test]
    fn new_rejects_bad_sizes() {
        assert!(Texture::new(0, 4, [0; 4]).is_err());
        assert!(Texture::new(4, 0, [0; 4]).is_err());
        assert!(Texture::new(16385, 1, [0; 4]).is_err());
        assert!(Texture::new(16384, 16384, [0; 4]).is_err());
        assert!(Texture::new(16384, 4096, [0; 4]).is_ok());
        let t = Texture::new(3, 2, [1, 2, 3, 4]).unwrap();
        assert_eq!(t.texels.len(), 6);
        assert_eq!(t.get(2, 1), [1, 2, 3, 4]);
    }

    #[test]
    fn get_set_row_major() {
        let mut t = Texture::new(4, 3, [0; 4]).unwrap();
        t.set(3, 1, [9, 8, 7, 6]);
        assert_eq!(t.texels[4 + 3], [9, 8, 7, 6]);
        assert_eq!(t.get(3, 1), [9, 8, 7, 6]);
        assert_eq!(t.get_checked(4, 0), None);
        assert_eq!(t.get_checked(0, 3), None);
    }

    #[test]
    fn pow2() {
        assert!(Texture::new(8, 2, [0; 4]).unwrap().is_pow2());
        assert!(Texture::new(1, 1, [0; 4]).unwrap().is_pow2());
        assert!(!Texture::new(100, 64, [0; 4]).unwrap().is_pow2());
    }

    #[test]
    fn mip_constant_stays_constant() {
        for &(w, h) in &[(16, 16), (32, 4), (1, 8), (8, 1)] {
            for &v in &[[0, 0, 0, 0], [255, 255, 255, 255], [1, 127, 128, 254]] {
                let p = MipPyramid::build(Texture::new(w, h, v).unwrap()).unwrap();
                for (i, l) in p.levels.iter().enumerate() {
                    assert!(l.texels.iter().all(|&t| t == v), "{w}x{h} level {i}");
                }
            }
        }
    }

    #[test]
    fn mip_sizes_non_square() {
        let p = MipPyramid::build(Texture::new(8, 2, [0; 4]).unwrap()).unwrap();
        let sizes: Vec<(u32, u32)> = p.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(8, 2), (4, 1), (2, 1), (1, 1)]);
        assert_eq!(p.num_levels(), 4);
        assert_eq!(p.level(3).unwrap().texels.len(), 1);
        assert!(p.level(4).is_none());
        assert_eq!(p.level_clamped(99), p.level(3).unwrap());

        let p = MipPyramid::build(Texture::new(1, 4, [0; 4]).unwrap()).unwrap();
        let sizes: Vec<(u32, u32)> = p.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(1, 4), (1, 2), (1, 1)]);

        let p = MipPyramid::build(Texture::new(1, 1, [5; 4]).unwrap()).unwrap();
        assert_eq!(p.num_levels(), 1);
    }

    #[test]
    fn mip_rounding_2x2_hand_computed() {
        // R: 1,2,2,2 -> (7+2)>>2 = 2; G: 0,0,0,1 -> (1+2)>>2 = 0; B: 0,0,0,2 -> (2+2)>>2 = 1;
        // T: 255,255,255,254 -> (1019+2)>>2 = 255.
        let base = tex_from(2, 2, vec![[1, 0, 0, 255], [2, 0, 0, 255], [2, 0, 0, 255], [2, 1, 2, 254]]);
        let p = MipPyramid::build(base).unwrap();
        assert_eq!(p.levels[1].texels, vec![[2, 0, 1, 255]]);
    }

    #[test]
    fn mip_rounding_two_tap_hand_computed() {
        // 4x2 -> 2x1 (2x2 box) -> 1x1 (2-tap): R 1,2 -> (3+1)>>1 = 2; G 0,1 -> 1; B 4,7 -> 6.
        let l1 = tex_from(2, 1, vec![[1, 0, 4, 0], [2, 1, 7, 0]]);
        let got = downsample(&l1);
        assert_eq!(got.texels, vec![[2, 1, 6, 0]]);
        let col = tex_from(1, 2, vec![[1, 0, 4, 0], [2, 1, 7, 0]]);
        assert_eq!(downsample(&col).texels, vec![[2, 1, 6, 0]]);
    }

    #[test]
    fn mip_non_pow2_error_message() {
        let err = MipPyramid::build(Texture::new(100, 64, [0; 4]).unwrap()).unwrap_err();
        assert_eq!(err.to_string(), "texture is 100x64: width and height must be powers of two");
        assert!(matches!(err, TextureError::Invalid(_)));
    }

    #[test]
    fn mip_rejects_inconsistent_literal() {
        let bad = tex_from(4, 4, vec![[0; 4]; 3]);
        assert!(MipPyramid::build(bad).is_err());
    }

    #[test]
    fn png_round_trip_bit_exact() {
        let dir = test_util::temp_dir("png");
        let path = dir.join("round_trip.png");
        let mut t = Texture::new(7, 5, [0; 4]).unwrap();
        for y in 0..5 {
            for x in 0..7 {
                t.set(x, y, [(x * 37) as u8, (y * 51) as u8, (x * y) as u8, (x + 250) as u8]);
            }
        }
        t.save_png(&path).unwrap();
        let back = Texture::from_png(&path).unwrap();
        assert_eq!(back, t);
        // Deterministic bytes: encoding twice gives the same file.
        assert_eq!(std::fs::read(&path).unwrap(), t.to_png_bytes().unwrap());
        assert_eq!(Texture::from_png_bytes(&t.to_png_bytes().unwrap()).unwrap(), t);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn png_other_colour_types_become_rgba8() {
        use image::codecs::png::PngEncoder;
        use image::{ExtendedColorType, ImageEncoder};
        // Grey 8-bit: T becomes 255, RGB = grey.
        let mut bytes = Vec::new();
        PngEncoder::new(&mut bytes).write_image(&[0, 100, 200, 255], 2, 2, ExtendedColorType::L8).unwrap();
        let t = Texture::from_png_bytes(&bytes).unwrap();
        assert_eq!(t.texels, vec![[0, 0, 0, 255], [100, 100, 100, 255], [200, 200, 200, 255], [255; 4]]);
        // RGB 8-bit.
        let mut bytes = Vec::new();
        PngEncoder::new(&mut bytes).write_image(&[1, 2, 3], 1, 1, ExtendedColorType::Rgb8).unwrap();
        assert_eq!(Texture::from_png_bytes(&bytes).unwrap().texels, vec![[1, 2, 3, 255]]);
        // Grey+alpha 16-bit: 0xFFFF -> 255, 0x0000 -> 0.
        let mut bytes = Vec::new();
        PngEncoder::new(&mut bytes).write_image(&[0xFF, 0xFF, 0, 0], 1, 1, ExtendedColorType::La16).unwrap();
        assert_eq!(Texture::from_png_bytes(&bytes).unwrap().texels, vec![[255, 255, 255, 0]]);
    }

    #[test]
    fn png_errors_name_the_path() {
        let dir = test_util::temp_dir("pngerr");
        let missing = dir.join("does_not_exist.png");
        let e = Texture::from_png(&missing).unwrap_err();
        assert!(e.to_string().contains("does_not_exist.png"), "{e}");
        assert!(matches!(e, TextureError::File { .. }));

        let garbage = dir.join("garbage.png");
        std::fs::write(&garbage, b"this is not a png at all").unwrap();
        let e = Texture::from_png(&garbage).unwrap_err();
        assert!(e.to_string().contains("garbage.png"), "{e}");
        assert!(e.to_string().contains("PNG"), "{e}");

        let empty = dir.join("empty.png");
        std::fs::write(&empty, b"").unwrap();
        let e = Texture::from_png(&empty).unwrap_err();
        assert!(e.to_string().contains("empty.png"), "{e}");

        let truncated = dir.join("truncated.png");
        let good = Texture::new(64, 64, [10, 20, 30, 40]).unwrap().to_png_bytes().unwrap();
        std::fs::write(&truncated, &good[..good.len() / 2]).unwrap();
        let e = Texture::from_png(&truncated).unwrap_err();
        assert!(e.to_string().contains("truncated.png"), "{e}");

        assert!(Texture::from_png_bytes(b"\x89PNG\r\n\x1a\n").is_err());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn save_png_error_names_the_path() {
        let dir = test_util::temp_dir("pngsave");
        let bad = dir.join("no_such_dir").join("out.png");
        let e = Texture::new(1, 1, [0; 4]).unwrap().save_png(&bad).unwrap_err();
        assert!(e.to_string().contains("out.png"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    proptest! {
        /// Every MIP texel lies between the min and max of its source footprint, so the
        /// rounding can never overshoot (a property any box filter must keep).
        #[test]
        fn mip_texels_within_footprint(
            lw in 0u32..4, lh in 0u32..4,
            seed in proptest::collection::vec(any::<[u8; 4]>(), 64),
        ) {
            let (w, h) = (1u32 << lw, 1u32 << lh);
            let texels: Vec<Rgbt> = (0..(w * h) as usize).map(|i| seed[i % 64]).collect();
            let p = MipPyramid::build(tex_from(w, h, texels)).unwrap();
            for pair in p.levels.windows(2) {
                let (a, b) = (&pair[0], &pair[1]);
                let fx = a.width / b.width;
                let fy = a.height / b.height;
                for y in 0..b.height {
                    for x in 0..b.width {
                        for c in 0..4 {
                            let mut lo = 255u8;
                            let mut hi = 0u8;
                            for dy in 0..fy {
                                for dx in 0..fx {
                                    let v = a.get(x * fx + dx, y * fy + dy)[c];
                                    lo = lo.min(v);
                                    hi = hi.max(v);
                                }
                            }
                            let v = b.get(x, y)[c];
                            prop_assert!(lo <= v && v <= hi);
                        }
                    }
                }
            }
        }
    }
}
