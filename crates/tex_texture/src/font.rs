//! A small built-in bitmap font, so labelled test textures and contour-texture glyphs can
//! be made without shipping or locating font files.
//!
//! Glyphs are 5x7 pixels in a 6x8 cell (one blank column on the right, one blank row
//! below), the classic character-LCD layout: small enough to label every cell of a
//! 32-texel grid, and with strokes one pixel wide, so that each font pixel blown up by a
//! scale factor gives a mask whose distance field has clean, straight edges.

use crate::contour::Mask;
use crate::TextureError;

/// Glyph width in font pixels.
pub const GLYPH_W: u32 = 5;
/// Glyph height in font pixels.
pub const GLYPH_H: u32 = 7;
/// Horizontal advance per character (glyph plus one blank column).
pub const CELL_W: u32 = 6;
/// Line advance (glyph plus one blank row).
pub const CELL_H: u32 = 8;
/// First character with a glyph.
pub const FIRST: char = ' ';
/// Last character with a glyph.
pub const LAST: char = '~';
/// Drawn in place of characters without a glyph, so a missing character is visible
/// instead of silently vanishing.
pub const REPLACEMENT: char = '?';

/// Glyphs for ASCII 32..=126, column-major: five bytes per glyph, left column first,
/// bit `y` of a byte set when row `y` (0 = top) of that column is ink. Column-major is
/// the layout of the widespread 5x7 LCD fonts this table follows, which keeps it easy to
/// check against them.
const GLYPHS: [[u8; 5]; 95] = [
    [0x00, 0x00, 0x00, 0x00, 0x00], // space
    [0x00, 0x00, 0x5F, 0x00, 0x00], // !
    [0x00, 0x07, 0x00, 0x07, 0x00], // "
    [0x14, 0x7F, 0x14, 0x7F, 0x14], // #
    [0x24, 0x2A, 0x7F, 0x2A, 0x12], // $
    [0x23, 0x13, 0x08, 0x64, 0x62], // %
    [0x36, 0x49, 0x55, 0x22, 0x50], // &
    [0x00, 0x05, 0x03, 0x00, 0x00], // '
    [0x00, 0x1C, 0x22, 0x41, 0x00], // (
    [0x00, 0x41, 0x22, 0x1C, 0x00], // )
    [0x08, 0x2A, 0x1C, 0x2A, 0x08], // *
    [0x08, 0x08, 0x3E, 0x08, 0x08], // +
    [0x00, 0x50, 0x30, 0x00, 0x00], // ,
    [0x08, 0x08, 0x08, 0x08, 0x08], // -
    [0x00, 0x60, 0x60, 0x00, 0x00], // .
    [0x20, 0x10, 0x08, 0x04, 0x02], // /
    [0x3E, 0x51, 0x49, 0x45, 0x3E], // 0
    [0x00, 0x42, 0x7F, 0x40, 0x00], // 1
    [0x42, 0x61, 0x51, 0x49, 0x46], // 2
    [0x21, 0x41, 0x45, 0x4B, 0x31], // 3
    [0x18, 0x14, 0x12, 0x7F, 0x10], // 4
    [0x27, 0x45, 0x45, 0x45, 0x39], // 5
    [0x3C, 0x4A, 0x49, 0x49, 0x30], // 6
    [0x01, 0x71, 0x09, 0x05, 0x03], // 7
    [0x36, 0x49, 0x49, 0x49, 0x36], // 8
    [0x06, 0x49, 0x49, 0x29, 0x1E], // 9
    [0x00, 0x36, 0x36, 0x00, 0x00], // :
    [0x00, 0x56, 0x36, 0x00, 0x00], // ;
    [0x00, 0x08, 0x14, 0x22, 0x41], // <
    [0x14, 0x14, 0x14, 0x14, 0x14], // =
    [0x41, 0x22, 0x14, 0x08, 0x00], // >
    [0x02, 0x01, 0x51, 0x09, 0x06], // ?
    [0x32, 0x49, 0x79, 0x41, 0x3E], // @
    [0x7E, 0x11, 0x11, 0x11, 0x7E], // A
    [0x7F, 0x49, 0x49, 0x49, 0x36], // B
    [0x3E, 0x41, 0x41, 0x41, 0x22], // C
    [0x7F, 0x41, 0x41, 0x22, 0x1C], // D
    [0x7F, 0x49, 0x49, 0x49, 0x41], // E
    [0x7F, 0x09, 0x09, 0x01, 0x01], // F
    [0x3E, 0x41, 0x41, 0x51, 0x32], // G
    [0x7F, 0x08, 0x08, 0x08, 0x7F], // H
    [0x00, 0x41, 0x7F, 0x41, 0x00], // I
    [0x20, 0x40, 0x41, 0x3F, 0x01], // J
    [0x7F, 0x08, 0x14, 0x22, 0x41], // K
    [0x7F, 0x40, 0x40, 0x40, 0x40], // L
    [0x7F, 0x02, 0x04, 0x02, 0x7F], // M
    [0x7F, 0x04, 0x08, 0x10, 0x7F], // N
    [0x3E, 0x41, 0x41, 0x41, 0x3E], // O
    [0x7F, 0x09, 0x09, 0x09, 0x06], // P
    [0x3E, 0x41, 0x51, 0x21, 0x5E], // Q
    [0x7F, 0x09, 0x19, 0x29, 0x46], // R
    [0x46, 0x49, 0x49, 0x49, 0x31], // S
    [0x01, 0x01, 0x7F, 0x01, 0x01], // T
    [0x3F, 0x40, 0x40, 0x40, 0x3F], // U
    [0x1F, 0x20, 0x40, 0x20, 0x1F], // V
    [0x7F, 0x20, 0x18, 0x20, 0x7F], // W
    [0x63, 0x14, 0x08, 0x14, 0x63], // X
    [0x03, 0x04, 0x78, 0x04, 0x03], // Y
    [0x61, 0x51, 0x49, 0x45, 0x43], // Z
    [0x00, 0x00, 0x7F, 0x41, 0x41], // [
    [0x02, 0x04, 0x08, 0x10, 0x20], // \
    [0x41, 0x41, 0x7F, 0x00, 0x00], // ]
    [0x04, 0x02, 0x01, 0x02, 0x04], // ^
    [0x40, 0x40, 0x40, 0x40, 0x40], // _
    [0x00, 0x01, 0x02, 0x04, 0x00], // `
    [0x20, 0x54, 0x54, 0x54, 0x78], // a
    [0x7F, 0x48, 0x44, 0x44, 0x38], // b
    [0x38, 0x44, 0x44, 0x44, 0x20], // c
    [0x38, 0x44, 0x44, 0x48, 0x7F], // d
    [0x38, 0x54, 0x54, 0x54, 0x18], // e
    [0x08, 0x7E, 0x09, 0x01, 0x02], // f
    [0x08, 0x14, 0x54, 0x54, 0x3C], // g
    [0x7F, 0x08, 0x04, 0x04, 0x78], // h
    [0x00, 0x44, 0x7D, 0x40, 0x00], // i
    [0x20, 0x40, 0x44, 0x3D, 0x00], // j
    [0x00, 0x7F, 0x10, 0x28, 0x44], // k
    [0x00, 0x41, 0x7F, 0x40, 0x00], // l
    [0x7C, 0x04, 0x18, 0x04, 0x78], // m
    [0x7C, 0x08, 0x04, 0x04, 0x78], // n
    [0x38, 0x44, 0x44, 0x44, 0x38], // o
    [0x7C, 0x14, 0x14, 0x14, 0x08], // p
    [0x08, 0x14, 0x14, 0x18, 0x7C], // q
    [0x7C, 0x08, 0x04, 0x04, 0x08], // r
    [0x48, 0x54, 0x54, 0x54, 0x20], // s
    [0x04, 0x3F, 0x44, 0x40, 0x20], // t
    [0x3C, 0x40, 0x40, 0x20, 0x7C], // u
    [0x1C, 0x20, 0x40, 0x20, 0x1C], // v
    [0x3C, 0x40, 0x30, 0x40, 0x3C], // w
    [0x44, 0x28, 0x10, 0x28, 0x44], // x
    [0x0C, 0x50, 0x50, 0x50, 0x3C], // y
    [0x44, 0x64, 0x54, 0x4C, 0x44], // z
    [0x00, 0x08, 0x36, 0x41, 0x00], // {
    [0x00, 0x00, 0x7F, 0x00, 0x00], // |
    [0x00, 0x41, 0x36, 0x08, 0x00], // }
    [0x08, 0x04, 0x08, 0x10, 0x08], // ~
];

/// The five column bytes of `c`, or `None` when `c` has no glyph: left column first,
/// bit `y` set when row `y` (0 = top) is ink.
pub fn glyph_columns(c: char) -> Option<[u8; 5]> {
    if (FIRST..=LAST).contains(&c) {
        Some(GLYPHS[c as usize - FIRST as usize])
    } else {
        None
    }
}

/// True when pixel (`x`, `y`) of `c`'s glyph is ink. Characters without a glyph draw as
/// [`REPLACEMENT`]; pixels outside the 5x7 glyph are blank.
pub fn glyph_pixel(c: char, x: u32, y: u32) -> bool {
    if x >= GLYPH_W || y >= GLYPH_H {
        return false;
    }
    let cols = glyph_columns(c).or_else(|| glyph_columns(REPLACEMENT)).expect("replacement has a glyph");
    (cols[x as usize] >> y) & 1 == 1
}

/// Splits `text` into lines of characters. A trailing `'\r'` is dropped so CRLF text
/// read from a file lays out like LF text.
fn lines(text: &str) -> impl Iterator<Item = &str> {
    text.split('\n').map(|l| l.strip_suffix('\r').unwrap_or(l))
}

/// Layout of `text` in character cells: (longest line in characters, number of lines).
/// The empty string is one empty line.
pub fn text_cells(text: &str) -> (u32, u32) {
    let mut cols = 0u32;
    let mut rows = 0u32;
    for line in lines(text) {
        cols = cols.max(u32::try_from(line.chars().count()).unwrap_or(u32::MAX));
        rows = rows.saturating_add(1);
    }
    (cols, rows)
}

/// Calls `plot(x, y)` for every ink pixel of `text` at `scale`, with the top-left of the
/// first glyph at (0, 0). Shared by [`text_mask`] and the labelled grid so both lay text
/// out identically.
pub(crate) fn for_each_ink(text: &str, scale: u32, mut plot: impl FnMut(u64, u64)) {
    let s = u64::from(scale);
    for (row, line) in lines(text).enumerate() {
        for (col, ch) in line.chars().enumerate() {
            for gy in 0..GLYPH_H {
                for gx in 0..GLYPH_W {
                    if !glyph_pixel(ch, gx, gy) {
                        continue;
                    }
                    let x0 = (col as u64 * u64::from(CELL_W) + u64::from(gx)) * s;
                    let y0 = (row as u64 * u64::from(CELL_H) + u64::from(gy)) * s;
                    for dy in 0..s {
                        for dx in 0..s {
                            plot(x0 + dx, y0 + dy);
                        }
                    }
                }
            }
        }
    }
}

/// Renders `text` into a mask, each font pixel becoming `scale` x `scale` mask pixels.
///
/// The mask has a margin of one character cell (6x8 font pixels, times `scale`) on every
/// side, so the glyphs never touch the border: the distance field then sees outside
/// texels all round each glyph, and a contour texture made from it is clean to its edge.
/// Size: `(cols + 2) * 6 * scale` by `(lines + 2) * 8 * scale`, `cols` the longest line.
///
/// # Panics
/// If `scale` is 0 or the mask would exceed the texture size limits; use
/// [`try_text_mask`] when those come from user input.
pub fn text_mask(text: &str, scale: u32) -> Mask {
    match try_text_mask(text, scale) {
        Ok(m) => m,
        Err(e) => panic!("text_mask: {e}"),
    }
}

/// [`text_mask`] returning an error for `scale == 0` or an oversized mask.
pub fn try_text_mask(text: &str, scale: u32) -> Result<Mask, TextureError> {
    if scale == 0 {
        return Err(TextureError::Invalid("text scale must be at least 1".into()));
    }
    let (cols, rows) = text_cells(text);
    let too_big =
        || TextureError::Invalid(format!("text of {cols}x{rows} characters at scale {scale} is too large for a mask"));
    let w = (u64::from(cols) + 2) * u64::from(CELL_W) * u64::from(scale);
    let h = (u64::from(rows) + 2) * u64::from(CELL_H) * u64::from(scale);
    let w = u32::try_from(w).map_err(|_| too_big())?;
    let h = u32::try_from(h).map_err(|_| too_big())?;
    let mut mask = Mask::new(w, h).map_err(|_| too_big())?;
    let ox = u64::from(CELL_W * scale);
    let oy = u64::from(CELL_H * scale);
    let width = u64::from(w);
    for_each_ink(text, scale, |x, y| {
        mask.bits[((y + oy) * width + x + ox) as usize] = true;
    });
    Ok(mask)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ASCII art of a glyph, for failure messages and for eyeballing the table.
    fn art(c: char) -> String {
        let mut s = String::new();
        for y in 0..GLYPH_H {
            for x in 0..GLYPH_W {
                s.push(if glyph_pixel(c, x, y) { '#' } else { '.' });
            }
            s.push('\n');
        }
        s
    }

    #[test]
    fn every_printable_glyph_has_ink_except_space() {
        for c in FIRST..=LAST {
            let ink = (0..GLYPH_H)
                .flat_map(|y| (0..GLYPH_W).map(move |x| (x, y)))
                .filter(|&(x, y)| glyph_pixel(c, x, y))
                .count();
            if c == ' ' {
                assert_eq!(ink, 0);
            } else {
                assert!(ink > 0, "glyph {c:?} is blank");
            }
        }
    }

    #[test]
    fn glyphs_stay_in_7_rows() {
        for g in GLYPHS {
            for col in g {
                assert_eq!(col & 0x80, 0);
            }
        }
    }

    #[test]
    fn glyphs_are_distinct() {
        // Legibility floor: no two characters may look the same.
        for a in FIRST..=LAST {
            for b in FIRST..a {
                assert_ne!(art(a), art(b), "{a:?} and {b:?} render identically");
            }
        }
    }

    #[test]
    fn some_glyphs_look_right() {
        assert_eq!(art('H'), "#...#\n#...#\n#...#\n#####\n#...#\n#...#\n#...#\n");
        assert_eq!(art('T'), "#####\n..#..\n..#..\n..#..\n..#..\n..#..\n..#..\n");
        assert_eq!(art('L'), "#....\n#....\n#....\n#....\n#....\n#....\n#####\n");
        assert_eq!(art('1'), "..#..\n.##..\n..#..\n..#..\n..#..\n..#..\n.###.\n");
        assert_eq!(art(','), ".....\n.....\n.....\n.....\n.##..\n..#..\n.#...\n");
    }

    #[test]
    fn unknown_characters_draw_replacement() {
        assert_eq!(art('\u{e9}'), art(REPLACEMENT));
        assert_eq!(art('\t'), art(REPLACEMENT));
        assert!(glyph_columns('\u{7f}').is_none());
    }

    #[test]
    fn text_mask_size() {
        let m = text_mask("3,5", 1);
        assert_eq!((m.width, m.height), (5 * 6, 3 * 8));
        let m = text_mask("ab\nlonger\r\nc", 3);
        assert_eq!((m.width, m.height), (8 * 6 * 3, 5 * 8 * 3));
        let m = text_mask("", 2);
        assert_eq!((m.width, m.height), (2 * 6 * 2, 3 * 8 * 2));
        assert!(m.bits.iter().all(|&b| !b));
    }

    #[test]
    fn text_mask_places_scaled_pixels() {
        let m = text_mask("I", 2);
        // 'I' row 0 is ".###.": glyph x 1..=3 -> mask x (6+1)*2 .. (6+4)*2, y 8*2 .. 8*2+2.
        let inside = |x: u32, y: u32| m.bits[(y * m.width + x) as usize];
        assert!(!inside(13, 16));
        for x in 14..20 {
            assert!(inside(x, 16) && inside(x, 17), "x={x}");
        }
        assert!(!inside(20, 16));
        assert!(!inside(14, 15));
        // Margin is blank.
        assert!((0..m.width).all(|x| !inside(x, 0) && !inside(x, m.height - 1)));
        let ink = m.bits.iter().filter(|&&b| b).count();
        let glyph_ink =
            (0..7).flat_map(|y| (0..5).map(move |x| (x, y))).filter(|&(x, y)| glyph_pixel('I', x, y)).count();
        assert_eq!(ink, glyph_ink * 4);
    }

    #[test]
    fn text_mask_rejects_bad_scale() {
        assert!(try_text_mask("x", 0).is_err());
        assert!(try_text_mask("x", u32::MAX).is_err());
        assert!(try_text_mask(&"x".repeat(5000), 1).is_err());
    }
}
