//! TC1, the compressed texel format of the texel cache (docs/ARCHITECTURE.md section
//! 13.8): 4x4-texel blocks of 8 bytes in the style of BC1, 8:1 against RGBT8.
//!
//! A block is `c0: u16` (RGB565, bytes 0-1 little endian), `c1: u16` (bytes 2-3) and 32 bits
//! of 2-bit indices (bytes 4-7 little endian, texel `(x, y)` of the block at bits
//! `2 * (4y + x)`). The four colours are `c0`, `c1`, `(5 c0 + 3 c1 + 4) >> 3` and
//! `(3 c0 + 5 c1 + 4) >> 3` per 8-bit channel, after expanding 565 to 888 by bit
//! replication; T is always 255 (TC1 holds opaque colour textures, not contour textures).
//! The 3/8-5/8 mixes stand in for BC1's thirds: shifts and adds, no divider, in the
//! cache's fill path. An 8x8 line is four blocks, `(bx, by)` at `8 * (2 by + bx)`: 32 bytes,
//! two 16-byte memory beats (rows 0-3, then rows 4-7).

use crate::Rgbt;

/// Bytes of one 8x8 line in TC1.
pub const LINE_BYTES: usize = 32;

fn expand(c: u16) -> [u32; 3] {
    let r = (c >> 11) as u32 & 31;
    let g = (c >> 5) as u32 & 63;
    let b = c as u32 & 31;
    [(r << 3) | (r >> 2), (g << 2) | (g >> 4), (b << 3) | (b >> 2)]
}

/// The four colours of a block's palette.
pub fn palette(c0: u16, c1: u16) -> [Rgbt; 4] {
    let (a, b) = (expand(c0), expand(c1));
    let mut p = [[0u8, 0, 0, 255]; 4];
    for ch in 0..3 {
        p[0][ch] = a[ch] as u8;
        p[1][ch] = b[ch] as u8;
        p[2][ch] = ((5 * a[ch] + 3 * b[ch] + 4) >> 3) as u8;
        p[3][ch] = ((3 * a[ch] + 5 * b[ch] + 4) >> 3) as u8;
    }
    p
}

/// Texel `(x, y)` (0..4) of an 8-byte block.
pub fn decode_texel(block: &[u8], x: usize, y: usize) -> Rgbt {
    block_texel(&block_palette(block), block, x, y)
}

/// The palette of an 8-byte block: a decoder that writes many texels of one block forms
/// it once ([`block_texel`]).
pub fn block_palette(block: &[u8]) -> [Rgbt; 4] {
    palette(u16::from_le_bytes([block[0], block[1]]), u16::from_le_bytes([block[2], block[3]]))
}

/// Texel `(x, y)` of `block`, whose palette is `pal`.
pub fn block_texel(pal: &[Rgbt; 4], block: &[u8], x: usize, y: usize) -> Rgbt {
    let idx = u32::from_le_bytes([block[4], block[5], block[6], block[7]]);
    pal[((idx >> (2 * (4 * y + x))) & 3) as usize]
}

fn to565(t: [u32; 3]) -> u16 {
    // Round to the nearest 5/6/5-bit code.
    let q = |v: u32, bits: u32| ((v * ((1 << bits) - 1) + 127) / 255) as u16;
    (q(t[0], 5) << 11) | (q(t[1], 6) << 5) | q(t[2], 5)
}

/// Encodes 16 texels (row-major, `4y + x`): end points at the corners of the colour
/// bounding box along the diagonal the colours follow (channels anti-correlated with the
/// widest one reversed), each texel the nearest palette colour (sum of squared channel
/// differences, the lowest index on a tie). Deterministic; T is dropped.
pub fn encode_block(texels: &[Rgbt; 16]) -> [u8; 8] {
    let mut lo = [255u32; 3];
    let mut hi = [0u32; 3];
    for t in texels {
        for ch in 0..3 {
            lo[ch] = lo[ch].min(t[ch] as u32);
            hi[ch] = hi[ch].max(t[ch] as u32);
        }
    }
    // The bounding box's diagonal that follows the colours: channels that fall while the
    // widest channel rises run from high to low.
    let wide = (0..3).max_by_key(|&ch| (hi[ch] - lo[ch], 3 - ch)).expect("three channels");
    let mean = |ch: usize| texels.iter().map(|t| t[ch] as i64).sum::<i64>();
    let (mw, mut a, mut b) = (mean(wide), hi, lo);
    for ch in 0..3 {
        let m = mean(ch);
        let cov: i64 = texels.iter().map(|t| (16 * t[wide] as i64 - mw) * (16 * t[ch] as i64 - m)).sum();
        if cov < 0 {
            a[ch] = lo[ch];
            b[ch] = hi[ch];
        }
    }
    let (c0, c1) = (to565(a), to565(b));
    let p = palette(c0, c1);
    let mut idx = 0u32;
    for (k, t) in texels.iter().enumerate() {
        let d = |q: &Rgbt| (0..3).map(|ch| (q[ch] as i32 - t[ch] as i32).pow(2)).sum::<i32>();
        let best = (0..4).min_by_key(|&i| (d(&p[i]), i)).expect("four colours");
        idx |= (best as u32) << (2 * k);
    }
    let mut out = [0u8; 8];
    out[0..2].copy_from_slice(&c0.to_le_bytes());
    out[2..4].copy_from_slice(&c1.to_le_bytes());
    out[4..8].copy_from_slice(&idx.to_le_bytes());
    out
}

/// Encodes one 8x8 line (64 texels in the tiled layout's order, `8 ty + tx`).
pub fn encode_line(texels: &[Rgbt]) -> [u8; LINE_BYTES] {
    let mut out = [0u8; LINE_BYTES];
    for by in 0..2 {
        for bx in 0..2 {
            let mut blk = [[0u8; 4]; 16];
            for y in 0..4 {
                for x in 0..4 {
                    blk[4 * y + x] = texels[8 * (4 * by + y) + 4 * bx + x];
                }
            }
            let b = 2 * by + bx;
            out[8 * b..8 * b + 8].copy_from_slice(&encode_block(&blk));
        }
    }
    out
}

/// Position `8 ty + tx` in its 8x8 line of the texel at line offset `o` (0..64): the
/// identity in the tiled layout; in the Morton layout `tx = {o4, o2, o0}`,
/// `ty = {o5, o3, o1}`. A TC1 line's blocks are always those of the 8x8 square.
pub fn line_position(o: usize, morton: bool) -> usize {
    if !morton {
        return o;
    }
    let bit = |k: usize| (o >> k) & 1;
    let tx = bit(4) << 2 | bit(2) << 1 | bit(0);
    let ty = bit(5) << 2 | bit(3) << 1 | bit(1);
    8 * ty + tx
}

/// Texel at offset `o = 8 ty + tx` (0..64) of a TC1 line.
pub fn decode_line_texel(line: &[u8], o: usize) -> Rgbt {
    let (tx, ty) = (o % 8, o / 8);
    let b = 2 * (ty / 4) + tx / 4;
    decode_texel(&line[8 * b..8 * b + 8], tx % 4, ty % 4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_and_two_colour_blocks_survive() {
        // Colours that are exact in 565 come back exactly.
        let a = [255u8, 255, 255, 255];
        let b = [0u8, 0, 0, 255];
        let flat = [a; 16];
        let e = encode_block(&flat);
        for k in 0..16 {
            assert_eq!(decode_texel(&e, k % 4, k / 4), a);
        }
        let mut two = [a; 16];
        for (k, t) in two.iter_mut().enumerate() {
            if (k + k / 4) % 2 == 1 {
                *t = b;
            }
        }
        let e = encode_block(&two);
        for (k, t) in two.iter().enumerate() {
            assert_eq!(decode_texel(&e, k % 4, k / 4), *t, "texel {k}");
        }
    }

    #[test]
    fn palette_mixes_are_the_documented_shifts() {
        let p = palette(0xffff, 0x0000);
        assert_eq!(p[0], [255, 255, 255, 255]);
        assert_eq!(p[1], [0, 0, 0, 255]);
        assert_eq!(p[2], [159, 159, 159, 255]); // (5*255 + 4) >> 3
        assert_eq!(p[3], [96, 96, 96, 255]); // (3*255 + 4) >> 3
    }

    #[test]
    fn line_layout_and_error_bound() {
        // A gradient line: every texel within half the palette's widest gap (3/8 of the
        // block's range) plus the 565 quantisation of its source.
        let texels: Vec<Rgbt> = (0..64).map(|o| [(o * 4) as u8, 128, (255 - o * 3) as u8, 255]).collect();
        let line = encode_line(&texels);
        for (o, t) in texels.iter().enumerate() {
            let d = decode_line_texel(&line, o);
            let (tx, ty) = (o % 8, o / 8);
            for ch in 0..3 {
                let block: Vec<i32> =
                    (0..16).map(|k| texels[8 * (ty / 4 * 4 + k / 4) + tx / 4 * 4 + k % 4][ch] as i32).collect();
                let range = block.iter().max().unwrap() - block.iter().min().unwrap();
                let bound = 3 * range / 16 + 5;
                assert!((d[ch] as i32 - t[ch] as i32).abs() <= bound, "texel {o} channel {ch}: {d:?} vs {t:?}");
            }
            assert_eq!(d[3], 255);
        }
    }
}
