//! Procedural textures for tests and demos: their texels are known in closed form, so a
//! test can predict what the sampler must return, and a viewer can see at a glance which
//! part of a texture lands where (aliasing, wrong LOD, swapped axes).
//!
//! Sizes of [`checkerboard`] and [`labelled_grid`] are given as log2 because MIP mapping
//! needs powers of two; [`solid`] and [`gradient`] take any size, so tests can also make
//! the non-power-of-two textures that must be rejected.
//!
//! The infallible constructors panic on out-of-range parameters, which in practice are
//! constants in test and scene code; the `try_` forms return an error instead, for
//! parameters that come from a user.

use crate::font::{self, CELL_W, GLYPH_H};
use crate::{Rgbt, Texture, TextureError};

fn side(log2: u32, what: &str) -> Result<u32, TextureError> {
    if log2 > 14 {
        return Err(TextureError::Invalid(format!("{what} is 2^{log2}: at most 2^14 = {} texels", crate::MAX_SIDE)));
    }
    Ok(1 << log2)
}

fn unwrap_or_panic(what: &str, r: Result<Texture, TextureError>) -> Texture {
    match r {
        Ok(t) => t,
        Err(e) => panic!("{what}: {e}"),
    }
}

/// A `2^size_log2_w` x `2^size_log2_h` checkerboard of `cell_texels`-square cells, cell
/// (0, 0) in `colour_a`. The classic aliasing probe: under minification without MIP
/// mapping it turns to moiré, with correct trilinear filtering to a flat average.
///
/// # Panics
/// If a side exceeds 2^14, the texture exceeds the texel limit, or `cell_texels` is 0
/// (see [`try_checkerboard`]).
pub fn checkerboard(size_log2_w: u32, size_log2_h: u32, cell_texels: u32, colour_a: Rgbt, colour_b: Rgbt) -> Texture {
    unwrap_or_panic("checkerboard", try_checkerboard(size_log2_w, size_log2_h, cell_texels, colour_a, colour_b))
}

/// [`checkerboard`] returning an error for bad parameters.
pub fn try_checkerboard(
    size_log2_w: u32,
    size_log2_h: u32,
    cell_texels: u32,
    colour_a: Rgbt,
    colour_b: Rgbt,
) -> Result<Texture, TextureError> {
    if cell_texels == 0 {
        return Err(TextureError::Invalid("checkerboard cell size must be at least 1 texel".into()));
    }
    let w = side(size_log2_w, "checkerboard width")?;
    let h = side(size_log2_h, "checkerboard height")?;
    let mut t = Texture::new(w, h, colour_a)?;
    for y in 0..h {
        for x in 0..w {
            if (x / cell_texels + y / cell_texels) % 2 == 1 {
                t.texels[(y * w + x) as usize] = colour_b;
            }
        }
    }
    Ok(t)
}

/// A `2^w_log2` x `2^h_log2` grid: `background`, one-texel lines in `line` at every
/// multiple of `cell` texels (x or y), and each cell labelled "column,row" (cell units,
/// from 0 at the top left) in `text_colour` with the built-in font.
///
/// Why: on a textured face the labels show which texel region lands where, and whether
/// u, v or the row order got flipped; the lines show the texel grid under magnification.
/// Labels use one integer font scale for the whole texture, the largest at which the
/// longest label fits inside a cell with a texel of clearance; cells too small for even
/// scale 1 (a 3-character label needs `cell >= 20`) get no labels. Labels of cells cut
/// off by the texture edge are clipped.
///
/// # Panics
/// As [`checkerboard`], for bad sizes or `cell == 0` (see [`try_labelled_grid`]).
pub fn labelled_grid(w_log2: u32, h_log2: u32, cell: u32, background: Rgbt, line: Rgbt, text_colour: Rgbt) -> Texture {
    unwrap_or_panic("labelled_grid", try_labelled_grid(w_log2, h_log2, cell, background, line, text_colour))
}

/// [`labelled_grid`] returning an error for bad parameters.
pub fn try_labelled_grid(
    w_log2: u32,
    h_log2: u32,
    cell: u32,
    background: Rgbt,
    line: Rgbt,
    text_colour: Rgbt,
) -> Result<Texture, TextureError> {
    if cell == 0 {
        return Err(TextureError::Invalid("grid cell size must be at least 1 texel".into()));
    }
    let w = side(w_log2, "grid width")?;
    let h = side(h_log2, "grid height")?;
    let mut t = Texture::new(w, h, background)?;
    for y in 0..h {
        for x in 0..w {
            if x % cell == 0 || y % cell == 0 {
                t.texels[(y * w + x) as usize] = line;
            }
        }
    }
    let cols = w.div_ceil(cell);
    let rows = h.div_ceil(cell);
    let scale = label_scale(cols, rows, cell);
    if scale == 0 {
        return Ok(t);
    }
    let interior = u64::from(cell - 1);
    let s = u64::from(scale);
    for row in 0..rows {
        for col in 0..cols {
            let label = format!("{col},{row}");
            let tw = (label.len() as u64 * u64::from(CELL_W) - 1) * s;
            let th = u64::from(GLYPH_H) * s;
            let ox = u64::from(col * cell) + 1 + (interior - tw) / 2;
            let oy = u64::from(row * cell) + 1 + (interior - th) / 2;
            font::for_each_ink(&label, scale, |x, y| {
                let (x, y) = (x + ox, y + oy);
                if x < u64::from(w) && y < u64::from(h) {
                    t.texels[(y * u64::from(w) + x) as usize] = text_colour;
                }
            });
        }
    }
    Ok(t)
}

/// Largest font scale at which the longest label ("cols-1,rows-1") fits in a cell's
/// interior (`cell - 1` texels, the line excluded) with one texel to spare on each side;
/// 0 when none does.
fn label_scale(cols: u32, rows: u32, cell: u32) -> u32 {
    let longest = format!("{},{}", cols - 1, rows - 1).len() as u32;
    let tw = longest * CELL_W - 1; // the last glyph's blank column is not needed
    let avail = cell.saturating_sub(3);
    (avail / tw).min(avail / GLYPH_H)
}

/// A `width` x `height` texture of one colour: the basic invariant probe (every filter
/// must return exactly `colour`). Same limits as [`Texture::new`].
pub fn solid(width: u32, height: u32, colour: Rgbt) -> Result<Texture, TextureError> {
    Texture::new(width, height, colour)
}

/// R ramps 0..=255 left to right, G 0..=255 top to bottom, B = 0, T = 255, each rounded
/// to nearest: `R = round(255 x / (width - 1))` (0 when `width == 1`), likewise G.
/// Every texel differs from its neighbours, so a test can tell from a filtered value
/// which texels and weights were used, and swapped axes show immediately.
pub fn gradient(width: u32, height: u32) -> Result<Texture, TextureError> {
    let mut t = Texture::new(width, height, [0, 0, 0, 255])?;
    let ramp = |i: u32, n: u32| -> u8 {
        if n <= 1 {
            0
        } else {
            let (i, d) = (u64::from(i), u64::from(n - 1));
            ((i * 255 * 2 + d) / (2 * d)) as u8
        }
    };
    for y in 0..height {
        let g = ramp(y, height);
        for x in 0..width {
            t.texels[(y * width + x) as usize] = [ramp(x, width), g, 0, 255];
        }
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MipPyramid;

    const A: Rgbt = [255, 0, 0, 255];
    const B: Rgbt = [0, 0, 255, 255];

    #[test]
    fn checkerboard_layout() {
        let t = checkerboard(3, 2, 2, A, B);
        assert_eq!((t.width, t.height), (8, 4));
        assert_eq!(t.get(0, 0), A);
        assert_eq!(t.get(1, 1), A);
        assert_eq!(t.get(2, 0), B);
        assert_eq!(t.get(0, 2), B);
        assert_eq!(t.get(2, 2), A);
        assert_eq!(t.get(7, 3), A);
    }

    #[test]
    fn checkerboard_mip_averages() {
        // Cells of one texel: level 1 is the exact average, (255 + 0 + 255 + 0 + 2) >> 2.
        let p = MipPyramid::build(checkerboard(4, 4, 1, A, B)).unwrap();
        assert!(p.levels[1].texels.iter().all(|&t| t == [128, 0, 128, 255]));
    }

    #[test]
    fn checkerboard_bad_parameters() {
        assert!(try_checkerboard(15, 0, 1, A, B).is_err());
        assert!(try_checkerboard(14, 14, 1, A, B).is_err()); // 2^28 texels
        assert!(try_checkerboard(2, 2, 0, A, B).is_err());
        assert!(try_checkerboard(40, 2, 1, A, B).is_err());
    }

    #[test]
    fn labelled_grid_lines_and_labels() {
        let bg = [0, 0, 0, 255];
        let line = [255, 255, 255, 255];
        let text = [255, 255, 0, 255];
        let t = labelled_grid(6, 6, 32, bg, line, text);
        assert_eq!((t.width, t.height), (64, 64));
        for i in 0..64 {
            assert_eq!(t.get(0, i), line);
            assert_eq!(t.get(32, i), line);
            assert_eq!(t.get(i, 32), line);
        }
        // Each cell holds text, and cell (1,0) reads "1,0": compare with the font.
        let ink = |x0: u32, y0: u32| {
            (y0 + 1..y0 + 32)
                .flat_map(|y| (x0 + 1..x0 + 32).map(move |x| (x, y)))
                .filter(|&(x, y)| t.get(x, y) == text)
                .count()
        };
        for (cx, cy) in [(0, 0), (32, 0), (0, 32), (32, 32)] {
            assert!(ink(cx, cy) > 0);
        }
        let label_ink: usize = "1,0"
            .chars()
            .map(|c| {
                (0..7).flat_map(|y| (0..5).map(move |x| (x, y))).filter(|&(x, y)| font::glyph_pixel(c, x, y)).count()
            })
            .sum();
        // 32-texel cells: interior 31, label 17 wide -> scale 1.
        assert_eq!(ink(32, 0), label_ink);
        // Nothing but the three colours.
        assert!(t.texels.iter().all(|&x| x == bg || x == line || x == text));
    }

    #[test]
    fn labelled_grid_scales_up_and_drops_labels() {
        let (bg, line, text) = ([0; 4], [1; 4], [2; 4]);
        // 128-texel cells: (128 - 3) / 17 = 7, 125 / 7 = 17 -> scale 7.
        assert_eq!(label_scale(2, 2, 128), 7);
        let big = labelled_grid(8, 8, 128, bg, line, text);
        assert!(big.texels.contains(&text));
        // Too small for any label.
        assert_eq!(label_scale(8, 8, 8), 0);
        let small = labelled_grid(6, 6, 8, bg, line, text);
        assert!(!small.texels.contains(&text));
        assert!(try_labelled_grid(6, 6, 0, bg, line, text).is_err());
        assert!(try_labelled_grid(15, 6, 8, bg, line, text).is_err());
    }

    #[test]
    fn solid_and_gradient() {
        let s = solid(3, 5, [1, 2, 3, 4]).unwrap();
        assert!(s.texels.iter().all(|&t| t == [1, 2, 3, 4]));
        assert!(solid(0, 5, [0; 4]).is_err());
        let g = gradient(4, 3).unwrap();
        assert_eq!(g.get(0, 0), [0, 0, 0, 255]);
        assert_eq!(g.get(1, 0), [85, 0, 0, 255]);
        assert_eq!(g.get(3, 2), [255, 255, 0, 255]);
        assert_eq!(g.get(2, 1), [170, 128, 0, 255]); // 127.5 rounds up
        assert_eq!(gradient(1, 1).unwrap().texels, vec![[0, 0, 0, 255]]);
    }
}
