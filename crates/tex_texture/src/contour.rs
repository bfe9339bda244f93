//! Contour textures: binary masks and the distance-field tool that turns them into the T
//! channel the contour unit sharpens (BRIEF.md "Contour textures", ARCHITECTURE.md
//! section 5).
//!
//! Without this tool contour textures are useless in practice: the unit needs a T channel
//! that varies smoothly across the contour, so bilinear interpolation of it reconstructs
//! the contour's position between texels, and a 1-bit mask has no such information.
//!
//! # The T code, exactly
//! For each texel, with distances measured between texel centres, in texels:
//! - inside texel: `d = (distance to the nearest outside texel) - 0.5`;
//! - outside texel: `d = -((distance to the nearest inside texel) - 0.5)`;
//! - `T = clamp(floor(127.5 + d * 127.5 / spread + 0.5), 0, 255)` (see [`t_code`]).
//!
//! The `- 0.5` puts `d = 0` on the texel edge between an inside and an outside texel, so
//! `d` is (approximately, exactly for straight axis-aligned edges) the signed distance to
//! the shape's boundary and interpolates linearly across it. Because `|d| >= 0.5`, inside
//! texels always get `T >= 128` and outside texels `T <= 127`: the contour sits between
//! codes 127 and 128, at 127.5, which is one half in UNORM, exactly where the contour
//! unit's `H` is. `spread` is the distance, in texels, over which T goes from one half to
//! fully opaque (or transparent); beyond it T saturates.
//!
//! Texels beyond the mask's border do not exist for the distance transform: they count as
//! neither inside nor outside. Pad a mask (see [`Mask::pad`]) whose shape touches the
//! border if the shape should end there. A mask with no outside texels gives T = 255
//! everywhere and one with no inside texels T = 0 everywhere (the distance to a class
//! that is absent is infinite).

use std::path::Path;

use crate::{check_size, Rgbt, Texture, TextureError};

/// A binary image: `bits[y * width + x]` is true inside the shape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    pub width: u32,
    pub height: u32,
    pub bits: Vec<bool>,
}

impl Mask {
    /// An all-outside mask; size limits as for [`Texture::new`].
    pub fn new(width: u32, height: u32) -> Result<Mask, TextureError> {
        check_size("mask", width, height)?;
        Ok(Mask { width, height, bits: vec![false; width as usize * height as usize] })
    }

    /// Checks the public fields against each other (any crate can build a `Mask` literal).
    pub fn validate(&self) -> Result<(), TextureError> {
        check_size("mask", self.width, self.height)?;
        let expected = self.width as usize * self.height as usize;
        if self.bits.len() != expected {
            return Err(TextureError::Invalid(format!(
                "mask is {}x{} but holds {} bits, expected {expected}",
                self.width,
                self.height,
                self.bits.len()
            )));
        }
        Ok(())
    }

    /// True when (`x`, `y`) is inside the shape.
    ///
    /// # Panics
    /// If the coordinates are outside the mask.
    pub fn get(&self, x: u32, y: u32) -> bool {
        assert!(x < self.width && y < self.height, "({x}, {y}) outside mask");
        self.bits[y as usize * self.width as usize + x as usize]
    }

    /// Sets (`x`, `y`).
    ///
    /// # Panics
    /// If the coordinates are outside the mask.
    pub fn set(&mut self, x: u32, y: u32, inside: bool) {
        assert!(x < self.width && y < self.height, "({x}, {y}) outside mask");
        let w = self.width as usize;
        self.bits[y as usize * w + x as usize] = inside;
    }

    /// Number of inside texels.
    pub fn count_inside(&self) -> usize {
        self.bits.iter().filter(|&&b| b).count()
    }

    /// Thresholds a texture: a texel is inside when its luma, composited over black
    /// (i.e. multiplied by T / 255), is `>= threshold`.
    ///
    /// Luma uses the Rec. 601 weights 0.299, 0.587, 0.114 and the comparison is done
    /// exactly in integers, `(299 R + 587 G + 114 B) * T >= threshold * 1000 * 255`, so a
    /// grey level equal to the threshold is reliably inside. Compositing over black makes
    /// both common glyph sources work: white-on-black opaque art and white (or any
    /// colour) art on a transparent background. For black-on-white art use
    /// [`Mask::inverted`]. `threshold = 0` makes every texel inside.
    pub fn from_texture(texture: &Texture, threshold: u8) -> Result<Mask, TextureError> {
        texture.validate()?;
        let limit = u64::from(threshold) * 1000 * 255;
        let bits = texture
            .texels
            .iter()
            .map(|&[r, g, b, a]| {
                let luma = 299 * u64::from(r) + 587 * u64::from(g) + 114 * u64::from(b);
                luma * u64::from(a) >= limit
            })
            .collect();
        Ok(Mask { width: texture.width, height: texture.height, bits })
    }

    /// Loads a PNG and thresholds it as [`Mask::from_texture`]; errors name the file.
    pub fn from_png(path: impl AsRef<Path>, threshold: u8) -> Result<Mask, TextureError> {
        Mask::from_texture(&Texture::from_png(path)?, threshold)
    }

    /// [`Mask::from_png`] for PNG data in memory.
    pub fn from_png_bytes(bytes: &[u8], threshold: u8) -> Result<Mask, TextureError> {
        Mask::from_texture(&Texture::from_png_bytes(bytes)?, threshold)
    }

    /// The complement: inside and outside swapped (black-on-white art, or the outer layer
    /// of a two-layer contour picture).
    pub fn inverted(&self) -> Mask {
        Mask { width: self.width, height: self.height, bits: self.bits.iter().map(|&b| !b).collect() }
    }

    /// Adds `margin` outside texels on every side, so a shape touching the border gets a
    /// contour there too (the distance field treats beyond-border texels as absent).
    pub fn pad(&self, margin: u32) -> Result<Mask, TextureError> {
        self.validate()?;
        let too_big =
            || TextureError::Invalid(format!("mask of {}x{} padded by {margin} is too large", self.width, self.height));
        let grow = |s: u32| margin.checked_mul(2).and_then(|m| s.checked_add(m)).ok_or_else(too_big);
        let mut out = Mask::new(grow(self.width)?, grow(self.height)?)?;
        let (w, m) = (self.width as usize, margin as usize);
        let ow = out.width as usize;
        for y in 0..self.height as usize {
            let src = &self.bits[y * w..(y + 1) * w];
            let start = (y + m) * ow + m;
            out.bits[start..start + w].copy_from_slice(src);
        }
        Ok(out)
    }

    /// Nearest-neighbour resize: each output texel takes the source texel that contains
    /// its centre. For turning a PNG of arbitrary size into a power-of-two-multiple mask
    /// before [`distance_field_downsampled`]; the SDF smooths the staircase afterwards.
    pub fn resize_nearest(&self, width: u32, height: u32) -> Result<Mask, TextureError> {
        self.validate()?;
        let mut out = Mask::new(width, height)?;
        let (sw, sh) = (u64::from(self.width), u64::from(self.height));
        let (w, h) = (u64::from(width), u64::from(height));
        for y in 0..h {
            let sy = ((2 * y + 1) * sh / (2 * h)) as usize;
            for x in 0..w {
                let sx = ((2 * x + 1) * sw / (2 * w)) as usize;
                out.bits[(y * w + x) as usize] = self.bits[sy * sw as usize + sx];
            }
        }
        Ok(out)
    }

    /// A two-colour picture of the mask, for looking at it (`inside` where true).
    pub fn to_texture(&self, inside: Rgbt, outside: Rgbt) -> Result<Texture, TextureError> {
        self.validate()?;
        Ok(Texture {
            width: self.width,
            height: self.height,
            texels: self.bits.iter().map(|&b| if b { inside } else { outside }).collect(),
        })
    }
}

/// The T code for signed distance `d` (texels, positive inside) at `spread` texels:
/// `clamp(floor(127.5 + d * 127.5 / spread + 0.5), 0, 255)`, i.e. `d` mapped linearly so
/// that `d = 0` is 127.5 (one half) and `d = +-spread` is 255 / 0, rounded half up.
/// Infinite `d` saturates; a NaN `d` (never produced here) gives 0.
pub fn t_code(d: f64, spread: f64) -> u8 {
    let v = (127.5 + d * 127.5 / spread + 0.5).floor();
    // `as` saturates to 0..=255 and maps NaN to 0.
    v.clamp(0.0, 255.0) as u8
}

/// [`t_code`] with the sign guaranteed: inside codes are at least 128, outside at most
/// 127. The formula already gives this for every `|d| >= 0.5` unless `spread` exceeds
/// about 4e15 texels, where f64 rounding could land `127.5 - tiny + 0.5` on 128; the
/// guard makes the contour position a hard invariant rather than a numerical accident.
fn t_code_signed(d: f64, spread: f64, inside: bool) -> u8 {
    let c = t_code(d, spread);
    if inside {
        c.max(128)
    } else {
        c.min(127)
    }
}

fn check_spread(spread: f64) -> Result<(), TextureError> {
    if spread.is_finite() && spread > 0.0 {
        Ok(())
    } else {
        Err(TextureError::Invalid(format!(
            "distance-field spread is {spread}: it must be a finite number of texels > 0"
        )))
    }
}

/// Marks "no texel of the target class in this row/column/mask".
const INF: u32 = u32::MAX;

/// Exact 1-D squared distance transform (Felzenszwalb and Huttenlocher, "Distance
/// Transforms of Sampled Functions", 2012): `out[p] = min_q (p - q)^2 + f[q]`, `INF`
/// entries of `f` excluded, `INF` out when all are.
///
/// The lower envelope of parabolas is computed with integer arithmetic: the breakpoints
/// are kept as fractions `num / den` and compared by cross-multiplication, so the result
/// is exact, deterministic and free of the huge-sentinel precision loss of the usual
/// floating-point version. Magnitudes stay below 2^46 for 16384-texel sides.
fn edt_1d(f: &[u32], out: &mut [u32], v: &mut Vec<usize>, z: &mut Vec<(i64, i64)>) {
    debug_assert_eq!(f.len(), out.len());
    v.clear();
    z.clear();
    let h = |q: usize| i64::from(f[q]) + (q as i64) * (q as i64);
    for (q, &fq) in f.iter().enumerate() {
        if fq == INF {
            continue;
        }
        loop {
            let Some(&vk) = v.last() else {
                v.push(q);
                z.push((0, 0)); // z[0] is minus infinity; never compared.
                break;
            };
            let num = h(q) - h(vk);
            let den = 2 * (q as i64 - vk as i64);
            let (zn, zd) = *z.last().expect("z parallels v");
            // Pop vk while the new parabola overtakes it at or before vk's own start.
            if v.len() > 1 && num * zd <= zn * den {
                v.pop();
                z.pop();
                continue;
            }
            v.push(q);
            z.push((num, den));
            break;
        }
    }
    if v.is_empty() {
        out.fill(INF);
        return;
    }
    let mut k = 0;
    for (p, o) in out.iter_mut().enumerate() {
        let pi = p as i64;
        while k + 1 < v.len() && z[k + 1].0 < pi * z[k + 1].1 {
            k += 1;
        }
        let dx = pi - v[k] as i64;
        // Fits: at most 2 * 16383^2 < 2^32 - 1.
        *o = (dx * dx + i64::from(f[v[k]])) as u32;
    }
}

/// Squared Euclidean distance, in texel units, from every texel centre to the nearest
/// texel whose bit equals `target` (0 on those texels, `INF` if there is none).
///
/// Separable, O(width * height): first the vertical distance to the nearest target in
/// the same column, by a downward and an upward sweep over whole rows (cache friendly,
/// no strided gathers), then the exact parabola-envelope pass along each row on the
/// squared vertical distances.
fn squared_edt(mask: &Mask, target: bool) -> Vec<u32> {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let mut col_dist = vec![INF; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            col_dist[i] = if mask.bits[i] == target {
                0
            } else if y > 0 {
                col_dist[i - w].saturating_add(1)
            } else {
                INF
            };
        }
    }
    for y in (0..h.saturating_sub(1)).rev() {
        for x in 0..w {
            let i = y * w + x;
            let below = col_dist[i + w].saturating_add(1);
            if below < col_dist[i] {
                col_dist[i] = below;
            }
        }
    }
    // Square in place; INF (no target in the column) stays INF. Sides are at most
    // 16384, so a finite distance squared fits easily.
    for d in &mut col_dist {
        if *d != INF {
            *d *= *d;
        }
    }
    let mut out = vec![0u32; w * h];
    let mut v = Vec::new();
    let mut z = Vec::new();
    for (f, o) in col_dist.chunks_exact(w).zip(out.chunks_exact_mut(w)) {
        edt_1d(f, o, &mut v, &mut z);
    }
    out
}

/// Per texel: inside flag and squared distance to the nearest texel of the other class.
struct Sdf<'a> {
    mask: &'a Mask,
    dist_sq: Vec<u32>,
}

impl<'a> Sdf<'a> {
    fn new(mask: &'a Mask) -> Result<Sdf<'a>, TextureError> {
        mask.validate()?;
        let mut dist_sq = squared_edt(mask, false);
        let to_inside = squared_edt(mask, true);
        for ((d, &t), &inside) in dist_sq.iter_mut().zip(&to_inside).zip(&mask.bits) {
            if !inside {
                *d = t;
            }
        }
        Ok(Sdf { mask, dist_sq })
    }

    /// Signed `d` of texel `i` as defined in the module docs; +-infinity when the other
    /// class is absent from the mask.
    fn d(&self, i: usize) -> f64 {
        let inside = self.mask.bits[i];
        let dsq = self.dist_sq[i];
        let mag = if dsq == INF { f64::INFINITY } else { f64::from(dsq).sqrt() - 0.5 };
        if inside {
            mag
        } else {
            -mag
        }
    }
}

/// The signed distance `d` of every texel (module docs), row-major: for callers that
/// want the field itself, e.g. to measure how well the contour unit reconstructs it.
/// `+inf` / `-inf` everywhere for a mask with no outside / no inside texels.
pub fn signed_distances(mask: &Mask) -> Result<Vec<f64>, TextureError> {
    let sdf = Sdf::new(mask)?;
    Ok((0..mask.bits.len()).map(|i| sdf.d(i)).collect())
}

/// Makes a contour texture from `mask`: RGB = `fill`'s RGB everywhere, T = the distance
/// code of the module docs with `spread` in texels (finite, > 0).
///
/// Uses an exact Euclidean distance transform, O(texels), so a 4096x4096 glyph mask takes
/// about half a second (optimised build) where brute force would take hours, and the
/// result is bit exact and reproducible.
pub fn distance_field(mask: &Mask, spread: f64, fill: Rgbt) -> Result<Texture, TextureError> {
    check_spread(spread)?;
    let sdf = Sdf::new(mask)?;
    let texels = (0..mask.bits.len())
        .map(|i| {
            let t = t_code_signed(sdf.d(i), spread, mask.bits[i]);
            [fill[0], fill[1], fill[2], t]
        })
        .collect();
    Ok(Texture { width: mask.width, height: mask.height, texels })
}

/// Makes a `factor`-times smaller contour texture from a high-resolution `mask`: the
/// signed distance `d` is computed at mask resolution, averaged over each `factor` x
/// `factor` block, divided by `factor` to convert it to output texels, and coded as in
/// [`t_code`] with `spread_texels` in output texels.
///
/// This is how contour textures are usually made: a glyph rendered large has accurate
/// sub-texel edge positions that a low-resolution mask has lost, and averaging the
/// distance (not the clamped code) keeps the field linear across the contour, so
/// bilinear interpolation puts the 127.5 crossing where the high-resolution edge was.
/// The output sign follows the averaged distance (`> 0` gives T >= 128, `< 0` gives
/// T <= 127, exactly 0 gives 128). `factor` must be a power of two dividing both mask
/// sides; `factor = 1` is exactly [`distance_field`].
pub fn distance_field_downsampled(
    mask: &Mask,
    factor: u32,
    spread_texels: f64,
    fill: Rgbt,
) -> Result<Texture, TextureError> {
    check_spread(spread_texels)?;
    mask.validate()?;
    if !factor.is_power_of_two() {
        return Err(TextureError::Invalid(format!("downsampling factor is {factor}: it must be a power of two")));
    }
    if mask.width % factor != 0 || mask.height % factor != 0 {
        return Err(TextureError::Invalid(format!(
            "mask is {}x{}: both sides must be multiples of the downsampling factor {factor}",
            mask.width, mask.height
        )));
    }
    if factor == 1 {
        return distance_field(mask, spread_texels, fill);
    }
    let sdf = Sdf::new(mask)?;
    let (w, f) = (mask.width as usize, factor as usize);
    let (ow, oh) = (mask.width / factor, mask.height / factor);
    let scale = 1.0 / (f as f64 * f as f64 * f as f64); // mean, then hi -> output texels
    let mut texels = Vec::with_capacity(ow as usize * oh as usize);
    for oy in 0..oh as usize {
        for ox in 0..ow as usize {
            let mut sum = 0.0f64;
            for y in oy * f..(oy + 1) * f {
                for x in ox * f..(ox + 1) * f {
                    sum += sdf.d(y * w + x);
                }
            }
            let d = sum * scale;
            // d is finite, or +-inf for a one-class mask; never NaN (no mix of signs).
            let t = if d == 0.0 { t_code(0.0, spread_texels) } else { t_code_signed(d, spread_texels, d > 0.0) };
            texels.push([fill[0], fill[1], fill[2], t]);
        }
    }
    Ok(Texture { width: ow, height: oh, texels })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn mask_from(width: u32, height: u32, bits: Vec<bool>) -> Mask {
        Mask { width, height, bits }
    }

    /// Brute force O(n^2) squared distance to the nearest `target` texel.
    fn brute_edt(mask: &Mask, target: bool) -> Vec<u32> {
        let (w, h) = (mask.width as i64, mask.height as i64);
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let mut best = INF;
                for qy in 0..h {
                    for qx in 0..w {
                        if mask.bits[(qy * w + qx) as usize] == target {
                            let d = ((x - qx).pow(2) + (y - qy).pow(2)) as u32;
                            best = best.min(d);
                        }
                    }
                }
                out.push(best);
            }
        }
        out
    }

    fn arb_mask(max: u32) -> impl Strategy<Value = Mask> {
        (1..=max, 1..=max).prop_flat_map(|(w, h)| {
            (0u32..=100).prop_flat_map(move |density| {
                proptest::collection::vec(proptest::bool::weighted(f64::from(density) / 100.0), (w * h) as usize)
                    .prop_map(move |bits| mask_from(w, h, bits))
            })
        })
    }

    proptest! {
        #[test]
        fn edt_equals_brute_force(mask in arb_mask(12)) {
            for target in [false, true] {
                prop_assert_eq!(squared_edt(&mask, target), brute_edt(&mask, target));
            }
        }

        #[test]
        fn edt_1d_equals_brute_force(f in proptest::collection::vec(
            prop_oneof![3 => 0u32..200, 1 => Just(INF)], 1..40)) {
            let mut out = vec![0; f.len()];
            edt_1d(&f, &mut out, &mut Vec::new(), &mut Vec::new());
            for (p, &o) in out.iter().enumerate() {
                let want = f.iter().enumerate()
                    .filter(|&(_, &fq)| fq != INF)
                    .map(|(q, &fq)| (p as i64 - q as i64).pow(2) as u32 + fq)
                    .min()
                    .unwrap_or(INF);
                prop_assert_eq!(o, want);
            }
        }

        #[test]
        fn sign_property(mask in arb_mask(12), spread in 0.01f64..50.0) {
            let t = distance_field(&mask, spread, [1, 2, 3, 4]).unwrap();
            for (texel, &inside) in t.texels.iter().zip(&mask.bits) {
                prop_assert_eq!(&texel[..3], &[1, 2, 3]);
                if inside {
                    prop_assert!(texel[3] >= 128);
                } else {
                    prop_assert!(texel[3] <= 127);
                }
            }
        }

        #[test]
        fn downsampled_sign_of_uniform_blocks(mask in arb_mask(6), spread in 0.1f64..8.0) {
            // A block entirely inside (outside) must come out inside (outside).
            let big = mask.resize_nearest(mask.width * 4, mask.height * 4).unwrap();
            let t = distance_field_downsampled(&big, 4, spread, [0; 4]).unwrap();
            prop_assert_eq!((t.width, t.height), (mask.width, mask.height));
            for (texel, &inside) in t.texels.iter().zip(&mask.bits) {
                if inside {
                    prop_assert!(texel[3] >= 128);
                } else {
                    prop_assert!(texel[3] <= 127);
                }
            }
        }
    }

    #[test]
    fn t_code_values() {
        assert_eq!(t_code(0.0, 1.0), 128);
        assert_eq!(t_code(0.5, 1.0), 191); // floor(127.5 + 63.75 + 0.5)
        assert_eq!(t_code(-0.5, 1.0), 64); // floor(127.5 - 63.75 + 0.5)
        assert_eq!(t_code(1.0, 1.0), 255);
        assert_eq!(t_code(-1.0, 1.0), 0);
        assert_eq!(t_code(f64::INFINITY, 1.0), 255);
        assert_eq!(t_code(f64::NEG_INFINITY, 1.0), 0);
        assert_eq!(t_code(0.5, 4.0), 143); // floor(127.5 + 15.9375 + 0.5)
        assert_eq!(t_code(-0.5, 4.0), 112); // floor(128 - 15.9375)
        assert_eq!(t_code_signed(-0.5, 1e300, false), 127);
        assert_eq!(t_code_signed(0.5, 1e300, true), 128);
    }

    /// Inside where x < k: the exact values are known, d = k - x - 0.5 in texels.
    #[test]
    fn half_plane_exact_and_monotone() {
        let (w, h, k) = (16u32, 5u32, 7u32);
        let mut m = Mask::new(w, h).unwrap();
        for y in 0..h {
            for x in 0..k {
                m.set(x, y, true);
            }
        }
        let spread = 4.0;
        let t = distance_field(&m, spread, [9, 9, 9, 9]).unwrap();
        let d = signed_distances(&m).unwrap();
        for y in 0..h {
            let mut prev = 256u32;
            for x in 0..w {
                let want_d = f64::from(k) - f64::from(x) - 0.5;
                assert_eq!(d[(y * w + x) as usize], want_d);
                let code = t.get(x, y)[3];
                assert_eq!(code, t_code(want_d, spread), "x={x}");
                // Monotone away from the edge: non-increasing in x, strictly until clamped.
                assert!(u32::from(code) <= prev);
                if prev != 256 && prev != 0 && code != 255 {
                    assert!(u32::from(code) < prev, "x={x}");
                }
                prev = u32::from(code);
            }
        }
        // Transposed: inside where y < k.
        let mt = Mask::new(h, w).map(|mut mt| {
            for y in 0..k {
                for x in 0..h {
                    mt.set(x, y, true);
                }
            }
            mt
        });
        let tt = distance_field(&mt.unwrap(), spread, [9; 4]).unwrap();
        for y in 0..w {
            for x in 0..h {
                assert_eq!(tt.get(x, y), t.get(y, x));
            }
        }
    }

    #[test]
    fn disc_distances_are_euclidean() {
        let n = 64u32;
        let (cx, cy, r) = (31.5f64, 31.5f64, 20.0f64);
        let mut m = Mask::new(n, n).unwrap();
        for y in 0..n {
            for x in 0..n {
                let dist = (f64::from(x) - cx).hypot(f64::from(y) - cy);
                m.set(x, y, dist < r);
            }
        }
        let d = signed_distances(&m).unwrap();
        // Texel-centre distances to a digitised circle: within a texel of the true value.
        for y in 0..n {
            for x in 0..n {
                let truth = r - (f64::from(x) - cx).hypot(f64::from(y) - cy);
                let got = d[(y * n + x) as usize];
                assert!((got - truth).abs() < 1.0, "({x},{y}) {got} vs {truth}");
            }
        }
    }

    #[test]
    fn degenerate_masks() {
        let all_in = mask_from(3, 2, vec![true; 6]);
        let t = distance_field(&all_in, 2.0, [5, 6, 7, 8]).unwrap();
        assert!(t.texels.iter().all(|&x| x == [5, 6, 7, 255]));
        let all_out = mask_from(3, 2, vec![false; 6]);
        let t = distance_field(&all_out, 2.0, [5, 6, 7, 8]).unwrap();
        assert!(t.texels.iter().all(|&x| x == [5, 6, 7, 0]));
        let big_in = mask_from(4, 4, vec![true; 16]);
        let t = distance_field_downsampled(&big_in, 2, 1.0, [0; 4]).unwrap();
        assert!(t.texels.iter().all(|&x| x[3] == 255));
        let big_out = mask_from(4, 4, vec![false; 16]);
        let t = distance_field_downsampled(&big_out, 4, 1.0, [0; 4]).unwrap();
        assert_eq!(t.texels, vec![[0; 4]]);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let m = mask_from(4, 4, vec![false; 16]);
        for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = distance_field(&m, s, [0; 4]).unwrap_err();
            assert!(e.to_string().contains("spread"), "{e}");
            assert!(distance_field_downsampled(&m, 2, s, [0; 4]).is_err());
        }
        assert!(distance_field(&mask_from(4, 4, vec![false; 3]), 1.0, [0; 4]).is_err());
        assert!(distance_field(&mask_from(0, 0, vec![]), 1.0, [0; 4]).is_err());
        assert!(distance_field_downsampled(&m, 3, 1.0, [0; 4]).is_err());
        assert!(distance_field_downsampled(&m, 0, 1.0, [0; 4]).is_err());
        assert!(distance_field_downsampled(&m, 8, 1.0, [0; 4]).is_err());
        assert!(m.pad(u32::MAX).is_err());
        assert!(m.resize_nearest(0, 4).is_err());
    }

    /// A straight edge on a block boundary: averaging the linear field at 4x gives exactly
    /// the field of the coarse mask, the property that makes downsampling trustworthy.
    #[test]
    fn downsampled_half_plane_matches_coarse() {
        let (w, h, k) = (8u32, 4u32, 3u32);
        let mut coarse = Mask::new(w, h).unwrap();
        for y in 0..h {
            for x in 0..k {
                coarse.set(x, y, true);
            }
        }
        let fine = coarse.resize_nearest(w * 4, h * 4).unwrap();
        let spread = 2.5;
        let want = distance_field(&coarse, spread, [1, 2, 3, 0]).unwrap();
        let got = distance_field_downsampled(&fine, 4, spread, [1, 2, 3, 0]).unwrap();
        assert_eq!(got, want);
        assert_eq!(distance_field_downsampled(&coarse, 1, spread, [1, 2, 3, 0]).unwrap(), want);
    }

    /// Sub-texel edge positions survive downsampling: an edge at fine x = 4*k + 2 (half
    /// way through a coarse texel) gives that coarse texel d = 0 -> T = 128.
    #[test]
    fn downsampled_keeps_subtexel_edge() {
        let mut fine = Mask::new(32, 4).unwrap();
        for y in 0..4 {
            for x in 0..14 {
                fine.set(x, y, true);
            }
        }
        let t = distance_field_downsampled(&fine, 4, 2.0, [0; 4]).unwrap();
        // Coarse texel 3 covers fine 12..16, centre 14 = the edge.
        assert_eq!(t.get(3, 0)[3], 128);
        assert!(t.get(2, 0)[3] > 128);
        assert!(t.get(4, 0)[3] < 128);
    }

    #[test]
    fn from_texture_threshold_rule() {
        let tex = Texture {
            width: 5,
            height: 1,
            texels: vec![
                [128, 128, 128, 255], // luma 128, opaque: inside at threshold 128
                [127, 127, 127, 255], // luma 127: outside
                [255, 255, 255, 128], // white at alpha 128: 255*128/255 = 128: inside
                [255, 255, 255, 127], // 127: outside
                [0, 255, 0, 255],     // pure green: luma 149.685: inside
            ],
        };
        let m = Mask::from_texture(&tex, 128).unwrap();
        assert_eq!(m.bits, vec![true, false, true, false, true]);
        assert!(Mask::from_texture(&tex, 0).unwrap().bits.iter().all(|&b| b));
        assert_eq!(Mask::from_texture(&tex, 150).unwrap().bits, vec![false; 5]);
    }

    #[test]
    fn mask_png_round_trip_and_errors() {
        let dir = crate::test_util::temp_dir("mask");
        let path = dir.join("glyph.png");
        let m = crate::font::text_mask("Ag", 2);
        m.to_texture([255; 4], [0, 0, 0, 255]).unwrap().save_png(&path).unwrap();
        assert_eq!(Mask::from_png(&path, 128).unwrap(), m);
        let e = Mask::from_png(dir.join("nope.png"), 128).unwrap_err();
        assert!(e.to_string().contains("nope.png"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn pad_resize_invert() {
        let m = mask_from(2, 1, vec![true, false]);
        let p = m.pad(1).unwrap();
        assert_eq!((p.width, p.height), (4, 3));
        assert_eq!(p.bits, vec![false, false, false, false, false, true, false, false, false, false, false, false]);
        let r = m.resize_nearest(4, 2).unwrap();
        assert_eq!(r.bits, vec![true, true, false, false, true, true, false, false]);
        let r = m.resize_nearest(1, 1).unwrap(); // centre 0.5 of 1 -> source x 1
        assert_eq!(r.bits, vec![false]);
        assert_eq!(m.inverted().bits, vec![false, true]);
        assert_eq!(m.count_inside(), 1);
    }

    #[test]
    fn glyph_contour_texture() {
        // The intended workflow end to end: a glyph at 8x, downsampled to font scale 1...
        let fine = crate::font::text_mask("A", 16);
        let t = distance_field_downsampled(&fine, 16, 1.5, [255, 255, 255, 0]).unwrap();
        let coarse = crate::font::text_mask("A", 1);
        assert_eq!((t.width, t.height), (coarse.width, coarse.height));
        // ...agrees in sign with the coarse glyph everywhere.
        for (texel, &inside) in t.texels.iter().zip(&coarse.bits) {
            assert_eq!(texel[3] >= 128, inside);
        }
    }

    /// Manual timing of the brief's target size: `cargo test -p tex_texture --release --
    /// --ignored --nocapture distance_field_4096`.
    #[test]
    #[ignore]
    fn distance_field_4096() {
        let fine = crate::font::text_mask("Ag", 64);
        let fine = fine.resize_nearest(4096, 4096).unwrap();
        let start = std::time::Instant::now();
        let t = distance_field(&fine, 32.0, [0; 4]).unwrap();
        println!("4096x4096 distance_field: {:?}", start.elapsed());
        let start = std::time::Instant::now();
        let d = distance_field_downsampled(&fine, 16, 2.0, [0; 4]).unwrap();
        println!("4096x4096 -> 256x256 downsampled: {:?}", start.elapsed());
        assert_eq!((t.width, d.width), (4096, 256));
    }

    #[test]
    fn large_mask_is_fast() {
        // 2048^2 with a disc; brute force would take hours, the EDT well under a second
        // in the test profile. The assertion is loose so a loaded machine does not fail it.
        let n = 2048u32;
        let mut m = Mask::new(n, n).unwrap();
        for y in 0..n {
            for x in 0..n {
                let dx = f64::from(x) - 1000.0;
                let dy = f64::from(y) - 1100.0;
                m.set(x, y, dx * dx + dy * dy < 700.0 * 700.0);
            }
        }
        let start = std::time::Instant::now();
        let t = distance_field(&m, 16.0, [0; 4]).unwrap();
        assert!(start.elapsed().as_secs() < 30);
        assert_eq!(t.get(1000, 1100)[3], 255);
        assert_eq!(t.get(0, 0)[3], 0);
    }
}
