//! The bricked texel-memory layout of a volume (docs/ARCHITECTURE.md 15.2).
//!
//! A cache line of `4^T` texels holds a *half-brick*: voxels of one slice parity, laid out
//! by a 3-D Morton interleave of `(x, y, z >> 1)`. Keeping a line to one parity is what
//! lets the cache stay as it is for 2-D: a sample's two slices `z0`, `z0 + 1` play the
//! fine and coarse levels, always in different halves, and the Morton bank function
//! `{o[1], o[0]} = {y0, x0}` keeps each slice's 2x2 quad conflict free.
//!
//! The wrap rules of the f64 samplers live here ([`Wrap`], [`wrap_index`]): the volume
//! crate sits below `tex_scene` and `tex_ref`, which use these same definitions for 2-D
//! textures (the scene format's `wrap` values are this type).

use crate::volume::{Volume, VolumeError};

/// Wrap mode of one texture axis, applied to integer texel (voxel) indices; the scene
/// format's `"repeat"`, `"mirror"`, `"clamp"` (`tex_scene::Wrap` is this type).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wrap {
    /// `i mod side` (Euclidean).
    #[default]
    Repeat,
    /// Mirrored repeat with period `2 * side`: ..., 1, 0, 0, 1, ..., side-1, side-1, ...
    Mirror,
    /// `clamp(i, 0, side - 1)`.
    Clamp,
}

impl Wrap {
    /// Every mode, for tests and sweeps that must not miss one.
    pub const ALL: [Wrap; 3] = [Wrap::Repeat, Wrap::Mirror, Wrap::Clamp];
}

/// Wraps one integer voxel index onto `0..side` (a side of 0 is taken as 1, so a bad
/// size cannot divide by zero).
pub fn wrap_index(i: i64, side: u32, mode: Wrap) -> u32 {
    let n = i64::from(side.max(1));
    match mode {
        Wrap::Repeat => i.rem_euclid(n) as u32,
        Wrap::Mirror => {
            let m = i.rem_euclid(2 * n);
            (if m < n { m } else { 2 * n - 1 - m }) as u32
        }
        Wrap::Clamp => i.clamp(0, n - 1) as u32,
    }
}

/// Smallest `TILE_BITS` the layout supports: below 2 a line has no room for the two bank
/// bits and a slice bit.
pub const MIN_TILE_BITS: u32 = 2;
/// Largest `TILE_BITS` the cache is built for (1 KB lines, 13.1).
pub const MAX_TILE_BITS: u32 = 4;
/// Largest log2 of a stored side (512, [`crate::volume::MAX_SIDE`]).
pub const MAX_LOG2: u32 = 9;

/// Where a volume's voxels sit in texel memory at one `TILE_BITS`.
///
/// The fields are public so a layout can be written as a literal, but only a layout that
/// passes [`BrickLayout::validate`] (every constructor checks) has defined results: the
/// methods shift by these values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BrickLayout {
    /// `T`, 2..=4: a line is `4^T` voxels.
    pub tile_bits: u32,
    /// log2 of the stored sides, each <= 9.
    pub log2: [u32; 3],
}

impl BrickLayout {
    /// A checked layout: a bad `TILE_BITS` or side is an error naming it, not a panic.
    pub fn new(tile_bits: u32, log2: [u32; 3]) -> Result<BrickLayout, VolumeError> {
        let l = BrickLayout { tile_bits, log2 };
        l.validate()?;
        Ok(l)
    }

    /// The layout of `vol`'s stored cube.
    pub fn for_volume(vol: &Volume, tile_bits: u32) -> Result<BrickLayout, VolumeError> {
        BrickLayout::new(tile_bits, vol.log2())
    }

    /// Checks the fields, for layouts written as literals.
    pub fn validate(&self) -> Result<(), VolumeError> {
        if !(MIN_TILE_BITS..=MAX_TILE_BITS).contains(&self.tile_bits) {
            return Err(VolumeError::Invalid(format!(
                "brick layout: TILE_BITS is {}, must be {MIN_TILE_BITS}..={MAX_TILE_BITS}",
                self.tile_bits
            )));
        }
        for (a, &l) in self.log2.iter().enumerate() {
            if l > MAX_LOG2 {
                return Err(VolumeError::Invalid(format!(
                    "brick layout: log2 of stored side {} is {l}, must be <= {MAX_LOG2} (sides up to {})",
                    ["x", "y", "z"][a],
                    1u32 << MAX_LOG2
                )));
            }
        }
        Ok(())
    }

    /// The stored sides.
    pub fn sides(&self) -> [u32; 3] {
        self.log2.map(|l| 1u32 << l)
    }

    /// Voxels per line, `4^T`: the same line size as the 2-D tiles, so the cache and
    /// the fill path need no volume mode.
    pub fn line_texels(&self) -> u32 {
        1 << (2 * self.tile_bits)
    }

    /// How many of the line's `2T` offset bits go to `x`, `y` and `zp = z >> 1`: the
    /// interleave `x0, y0, zp0, x1, y1, zp1, ...` hands them out in turn.
    fn offset_bits(&self) -> [u32; 3] {
        let n = 2 * self.tile_bits;
        [0, 1, 2].map(|a| (n + 2 - a) / 3)
    }

    /// The line's shape `[bx, by, bz']` in voxels of one parity (4x2x2, 4x4x4, 8x8x4 at
    /// T = 2, 3, 4).
    pub fn half_brick(&self) -> [u32; 3] {
        self.offset_bits().map(|b| 1u32 << b)
    }

    /// The two half-bricks of one `(x, y)` block and slice pairs, `[bx, by, 2 bz']`: the
    /// unit the line index counts in.
    pub fn brick(&self) -> [u32; 3] {
        let [bx, by, bz] = self.half_brick();
        [bx, by, 2 * bz]
    }

    /// Bricks per axis, `[NBX, NBY, NBZ]`, at least 1: a side smaller than the brick still
    /// takes a whole brick (the voxels beyond it are never addressed).
    pub fn bricks(&self) -> [u32; 3] {
        let s = self.sides();
        let b = self.brick();
        [0, 1, 2].map(|a| (s[a] / b[a]).max(1))
    }

    /// Lines the volume occupies, both parities (`2 * NBX * NBY * NBZ`): the span of
    /// memory a driver reserves from `base`. A one-slice volume never touches its odd
    /// half, and a side smaller than the brick leaves part of each line unused.
    pub fn lines(&self) -> u64 {
        2 * self.bricks().iter().map(|&n| u64::from(n)).product::<u64>()
    }

    /// The cache half of slice `z`: its parity, as a 2-D level's is.
    pub fn half(z: u32) -> u32 {
        z & 1
    }

    /// Line index within the volume and offset within the line of stored voxel
    /// `(x, y, z)`. Even half-bricks of the whole volume come first, then odd ones (each
    /// parity a 3-D array of lines, as each MIP level is a 2-D array of tiles), bricks in
    /// 3-D Morton order within a parity.
    ///
    /// # Panics
    /// Outside the stored sides: wrapping is the caller's job ([`BrickLayout::footprint`]),
    /// and an unwrapped index here would silently alias another line.
    pub fn offset(&self, x: u32, y: u32, z: u32) -> (u64, u32) {
        let s = self.sides();
        assert!(
            x < s[0] && y < s[1] && z < s[2],
            "voxel ({x}, {y}, {z}) outside the stored {}x{}x{}",
            s[0],
            s[1],
            s[2]
        );
        let coord = [x, y, z >> 1];
        let mut used = [0u32; 3];
        let mut o = 0u32;
        for k in 0..2 * self.tile_bits {
            let a = (k % 3) as usize;
            o |= (coord[a] >> used[a] & 1) << k;
            used[a] += 1;
        }
        let b = [0, 1, 2].map(|a| coord[a] >> used[a]);
        let p = u64::from(Self::half(z));
        (p * self.lines() / 2 + self.brick_index(b), o)
    }

    /// The index of brick `b` among its parity's bricks: the 3-D Morton interleave of the
    /// brick coordinates, `bx0, by0, bz0, bx1, ...`, an axis dropping out when its bits run
    /// out (as the 2-D Morton layout's longer axis keeps its remaining bits on top).
    /// The cache's set is the low bits of the line, so every axis-aligned slice spreads
    /// over the sets of the two axes it varies: in row-major brick order a slice normal
    /// to x would keep bx fixed and fall into one set or two.
    fn brick_index(&self, b: [u32; 3]) -> u64 {
        let nbits = self.bricks().map(|n| n.trailing_zeros());
        let mut idx = 0u64;
        let mut k = 0;
        for bit in 0..nbits.iter().copied().max().unwrap_or(0) {
            for a in 0..3 {
                if bit < nbits[a] {
                    idx |= u64::from(b[a] >> bit & 1) << k;
                    k += 1;
                }
            }
        }
        idx
    }

    /// Texel address of stored voxel `(x, y, z)`: `(base + line * 4^T + o) mod
    /// 2^addr_bits`. `base` must be a multiple of `4^T` for the volume's lines to be the
    /// cache's lines (and its offsets the ones the bank function sees); that is the
    /// driver's promise, not checked here.
    ///
    /// # Panics
    /// Outside the stored sides, as [`BrickLayout::offset`].
    pub fn address(&self, base: u64, x: u32, y: u32, z: u32, addr_bits: u32) -> u64 {
        let (line, o) = self.offset(x, y, z);
        let a = base.wrapping_add(line << (2 * self.tile_bits)).wrapping_add(u64::from(o));
        if addr_bits >= 64 {
            a
        } else {
            a & ((1u64 << addr_bits) - 1)
        }
    }

    /// The eight voxels of a sample whose floor indices are `c`: `x, x+1`, `y, y+1`,
    /// `z, z+1`, each wrapped on its stored side. Order: slice `z0` (the "fine" quad, in
    /// section 2 order x0y0, x1y0, x0y1, x1y1), then slice `z1` (the "coarse" quad), so the
    /// quads map onto the two levels of the 2-D datapath.
    pub fn footprint(&self, c: [i64; 3], wrap: [Wrap; 3]) -> [[u32; 3]; 8] {
        footprint(self.sides(), c, wrap)
    }
}

/// The eight voxels of a sample with floor indices `c` on a volume of stored `sides`, in
/// [`BrickLayout::footprint`]'s order. Wrapping depends on the sides alone, so the f64
/// sampler and the traffic of any layout share this one definition.
pub fn footprint(sides: [u32; 3], c: [i64; 3], wrap: [Wrap; 3]) -> [[u32; 3]; 8] {
    let w = |a: usize| [wrap_index(c[a], sides[a], wrap[a]), wrap_index(c[a].saturating_add(1), sides[a], wrap[a])];
    let (xs, ys, zs) = (w(0), w(1), w(2));
    std::array::from_fn(|k| [xs[k & 1], ys[k >> 1 & 1], zs[k >> 2]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use tex_cache::unit::bank_of;

    const ADDR_BITS: u32 = 32;

    fn wraps() -> impl Iterator<Item = [Wrap; 3]> {
        (0..27).map(|k| [Wrap::ALL[k % 3], Wrap::ALL[k / 3 % 3], Wrap::ALL[k / 9]])
    }

    #[test]
    fn wrap_index_follows_the_2d_rules() {
        let r: Vec<u32> = (-5..9).map(|i| wrap_index(i, 4, Wrap::Repeat)).collect();
        assert_eq!(r, [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0]);
        let m: Vec<u32> = (-5..9).map(|i| wrap_index(i, 4, Wrap::Mirror)).collect();
        assert_eq!(m, [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0]);
        let c: Vec<u32> = (-5..9).map(|i| wrap_index(i, 4, Wrap::Clamp)).collect();
        assert_eq!(c, [0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3]);
        for mode in Wrap::ALL {
            assert_eq!(wrap_index(i64::MIN, 1, mode), 0);
            assert_eq!(wrap_index(i64::MAX, 1, mode), 0);
            assert!(wrap_index(i64::MAX, 512, mode) < 512);
            assert!(wrap_index(i64::MIN, 512, mode) < 512);
        }
    }

    #[test]
    fn bad_layouts_are_errors_naming_the_field() {
        for t in [0, 1, 5, 99] {
            let e = BrickLayout::new(t, [3, 3, 3]).unwrap_err().to_string();
            assert!(e.contains(&format!("TILE_BITS is {t}")), "{e}");
        }
        let e = BrickLayout::new(3, [9, 10, 0]).unwrap_err().to_string();
        assert!(e.contains("side y is 10"), "{e}");
        assert!(BrickLayout::new(2, [9, 9, 9]).is_ok());
        assert!(BrickLayout { tile_bits: 4, log2: [0, 0, 12] }.validate().is_err());
    }

    #[test]
    fn half_brick_and_brick_shapes() {
        let shape = |t| BrickLayout::new(t, [4, 4, 4]).unwrap();
        assert_eq!(shape(2).half_brick(), [4, 2, 2]);
        assert_eq!(shape(3).half_brick(), [4, 4, 4]);
        assert_eq!(shape(4).half_brick(), [8, 8, 4]);
        assert_eq!(shape(2).brick(), [4, 2, 4]);
        assert_eq!(shape(3).brick(), [4, 4, 8]);
        assert_eq!(shape(4).brick(), [8, 8, 8]);
        for t in 2..=4 {
            let l = shape(t);
            assert_eq!(l.half_brick().iter().product::<u32>(), l.line_texels());
        }
    }

    #[test]
    fn offset_is_the_morton_interleave_of_x_y_and_the_slice_pair() {
        // T = 3: o = x0 y0 zp0 x1 y1 zp1 from bit 0 up.
        let l = BrickLayout::new(3, [5, 5, 5]).unwrap();
        for (x, y, z) in [(1, 0, 0), (0, 1, 0), (0, 0, 2), (2, 0, 0), (0, 2, 0), (0, 0, 4), (3, 3, 6)] {
            let want =
                (x & 1) | (y & 1) << 1 | (z >> 1 & 1) << 2 | (x >> 1 & 1) << 3 | (y >> 1 & 1) << 4 | (z >> 2 & 1) << 5;
            assert_eq!(l.offset(x, y, z), (0, want), "({x}, {y}, {z})");
            assert_eq!(l.offset(x, y, z + 1), (l.lines() / 2, want), "odd slice ({x}, {y}, {z})");
        }
        // T = 2: 4 bits x0 y0 zp0 x1; T = 4: 8 bits, x2 and y2 on top.
        let l2 = BrickLayout::new(2, [3, 3, 3]).unwrap();
        assert_eq!(l2.offset(2, 0, 0).1, 8);
        assert_eq!(l2.offset(0, 2, 0).0, 2, "y bit 1 is a brick index at T = 2 (NBX = 2)");
        let l4 = BrickLayout::new(4, [4, 4, 4]).unwrap();
        assert_eq!(l4.offset(4, 4, 0).1, 0b1100_0000);
        assert_eq!(l4.offset(0, 0, 4).1, 0b0010_0000);
    }

    /// 15.2's order of lines: `line = p * lines/2 + morton3(bxi, byi, bzi)`, checked by
    /// walking (p, bz, by, bx) and computing the interleave independently.
    #[test]
    fn lines_are_even_half_bricks_then_odd_in_brick_morton_order() {
        for t in 2..=4 {
            for log2 in [[4, 3, 5], [5, 4, 3], [2, 1, 0], [0, 0, 1], [3, 5, 4], [6, 6, 6]] {
                let l = BrickLayout::new(t, log2).unwrap();
                let [bx, by, bz] = l.half_brick();
                let [nbx, nby, nbz] = l.bricks();
                let s = l.sides();
                let nb = [nbx, nby, nbz].map(|n| n.trailing_zeros());
                // Interleave by a different route: the bit positions each axis owns.
                let mut pos: [Vec<u32>; 3] = Default::default();
                let mut k = 0;
                for bit in 0..*nb.iter().max().unwrap() {
                    for a in 0..3 {
                        if bit < nb[a] {
                            pos[a].push(k);
                            k += 1;
                        }
                    }
                }
                let spread = |v: u32, a: usize| -> u64 {
                    pos[a].iter().enumerate().map(|(i, &q)| u64::from(v >> i & 1) << q).sum()
                };
                let mut seen = std::collections::HashSet::new();
                for p in 0..2u32 {
                    for bzi in 0..nbz {
                        for byi in 0..nby {
                            for bxi in 0..nbx {
                                let want =
                                    u64::from(p) * l.lines() / 2 + spread(bxi, 0) + spread(byi, 1) + spread(bzi, 2);
                                assert!(seen.insert(want));
                                // Every stored voxel of the half-brick is on line `want`.
                                for dz in 0..bz {
                                    for dy in 0..by {
                                        for dx in 0..bx {
                                            let (x, y, z) = (bxi * bx + dx, byi * by + dy, 2 * (bzi * bz + dz) + p);
                                            if x < s[0] && y < s[1] && z < s[2] {
                                                assert_eq!(l.offset(x, y, z).0, want, "T={t} {log2:?} ({x},{y},{z})");
                                            }
                                        }
                                    }
                                }
                                let o = (bxi * bx, byi * by, 2 * bzi * bz + p);
                                if o.2 < s[2] {
                                    assert_eq!(l.offset(o.0, o.1, o.2), (want, 0), "brick origin T={t} {log2:?}");
                                }
                            }
                        }
                    }
                }
                assert_eq!(seen.len() as u64, l.lines());
                assert!(seen.iter().all(|&x| x < l.lines()));
            }
        }
    }

    /// No two stored voxels share an address and all fall in `[base, base + lines * 4^T)`;
    /// when every side holds whole bricks the map is onto that range, and a one-slice
    /// volume uses only the even half.
    #[test]
    fn offset_is_injective_into_the_volume_lines() {
        let base = 7u64 << 10; // a multiple of 4^T for every T <= 4 (and of 1 KB lines)
        for t in 2..=4 {
            for lx in 0..=5 {
                for ly in 0..=5 {
                    for lz in 0..=5 {
                        let l = BrickLayout::new(t, [lx, ly, lz]).unwrap();
                        let s = l.sides();
                        let span = l.lines() * u64::from(l.line_texels());
                        let mut seen = vec![false; span as usize];
                        let mut max_line = 0;
                        for z in 0..s[2] {
                            for y in 0..s[1] {
                                for x in 0..s[0] {
                                    let a = l.address(base, x, y, z, ADDR_BITS);
                                    assert!(a >= base && a < base + span, "T={t} {s:?} ({x},{y},{z}) -> {a}");
                                    let k = (a - base) as usize;
                                    assert!(!seen[k], "T={t} {s:?}: ({x},{y},{z}) shares address {a}");
                                    seen[k] = true;
                                    max_line = max_line.max(l.offset(x, y, z).0);
                                }
                            }
                        }
                        let whole = (0..3).all(|a| s[a] >= l.brick()[a]);
                        let used = seen.iter().filter(|&&b| b).count();
                        assert_eq!(used as u64, s.iter().map(|&n| u64::from(n)).product::<u64>());
                        if whole {
                            assert!(seen.iter().all(|&b| b), "T={t} {s:?}: whole bricks but a hole");
                        }
                        let used_lines = if s[2] == 1 { l.lines() / 2 } else { l.lines() };
                        assert_eq!(max_line + 1, used_lines, "T={t} {s:?}");
                    }
                }
            }
        }
        // The largest volume fills exactly 2^27 texel addresses, so 32-bit addresses hold it.
        for t in 2..=4 {
            let l = BrickLayout::new(t, [9, 9, 9]).unwrap();
            assert_eq!(l.lines() * u64::from(l.line_texels()), 1 << 27);
            assert_eq!(l.address(0, 511, 511, 511, ADDR_BITS), (1 << 27) - 1);
        }
    }

    #[test]
    fn address_wraps_modulo_2_to_the_addr_bits() {
        let l = BrickLayout::new(3, [3, 3, 3]).unwrap();
        let (line, o) = l.offset(5, 6, 7);
        let top = (1u64 << 20) - 64;
        assert_eq!(l.address(top, 5, 6, 7, 20), (top + line * 64 + u64::from(o)) % (1 << 20));
        assert_eq!(l.address(u64::MAX - 63, 5, 6, 7, 64), (line * 64 + u64::from(o)).wrapping_sub(64));
    }

    #[test]
    fn footprint_order_is_fine_quad_then_coarse() {
        let l = BrickLayout::new(3, [3, 3, 3]).unwrap();
        let f = l.footprint([2, 5, 6], [Wrap::Repeat; 3]);
        assert_eq!(f, [[2, 5, 6], [3, 5, 6], [2, 6, 6], [3, 6, 6], [2, 5, 7], [3, 5, 7], [2, 6, 7], [3, 6, 7]]);
        let f = l.footprint([7, -1, 7], [Wrap::Repeat, Wrap::Mirror, Wrap::Clamp]);
        assert_eq!(f[0], [7, 0, 7]);
        assert_eq!(f[3], [0, 0, 7]);
        assert_eq!(f[7], [0, 0, 7]);
    }

    #[test]
    fn every_memory_beat_hits_four_banks() {
        for t in 2..=4 {
            for j in 0..1u32 << (2 * t - 2) {
                let mut banks: Vec<u32> = (4 * j..4 * j + 4).map(|o| bank_of(o, true, t)).collect();
                banks.sort_unstable();
                assert_eq!(banks, [0, 1, 2, 3], "T={t} beat {j}");
            }
        }
    }

    /// 15.2's conflict-free claim, exhaustively: every footprint position `c` in
    /// `[-2, side + 1]^3` of every wrap combination on volumes of every side 1..=16 per
    /// axis (smaller than, equal to and larger than each brick shape), at T = 2, 3, 4, with
    /// the cache's own Morton bank function applied to the offset the cache sees (the low
    /// 2T address bits). Checks: the quads are in different halves unless they are the
    /// same slice; within a quad, two voxels in one bank are at one bank entry (the same
    /// address, so the same voxel); the bank is `{y0, x0}` of the voxel.
    #[test]
    fn footprints_are_conflict_free_exhaustively() {
        let mut footprints = 0u64;
        for t in 2..=4 {
            let ob = 2 * t;
            let base = 3u64 << ob;
            for lx in 0..=4 {
                for ly in 0..=4 {
                    for lz in 0..=4 {
                        let l = BrickLayout::new(t, [lx, ly, lz]).unwrap();
                        let s = l.sides().map(i64::from);
                        // Every stored voxel's address, once per shape (the sweep reads
                        // each about 27 * 8 times).
                        let addr = voxel_addresses(&l, base);
                        for wrap in wraps() {
                            for cz in -2..=s[2] + 1 {
                                for cy in -2..=s[1] + 1 {
                                    for cx in -2..=s[0] + 1 {
                                        let f = l.footprint([cx, cy, cz], wrap);
                                        check_footprint(&l, &addr, &f, (t, [cx, cy, cz], wrap));
                                        footprints += 1;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        // 27 wrap combinations x 3 T x (sum over sides 1..=16 of side + 4)^3.
        assert_eq!(footprints, 27 * 3 * 51u64.pow(3));
    }

    /// `l.address` of every stored voxel, x fastest.
    fn voxel_addresses(l: &BrickLayout, base: u64) -> Vec<u64> {
        let s = l.sides();
        let mut a = Vec::with_capacity((s[0] * s[1] * s[2]) as usize);
        for z in 0..s[2] {
            for y in 0..s[1] {
                for x in 0..s[0] {
                    a.push(l.address(base, x, y, z, ADDR_BITS));
                }
            }
        }
        a
    }

    fn check_footprint(l: &BrickLayout, addr: &[u64], f: &[[u32; 3]; 8], what: (u32, [i64; 3], [Wrap; 3])) {
        let t = l.tile_bits;
        let s = l.sides();
        let ob = 2 * t;
        let (z0, z1) = (f[0][2], f[4][2]);
        if z0 != z1 {
            assert_ne!(BrickLayout::half(z0), BrickLayout::half(z1), "{what:?}: quads in one half");
        }
        for quad in f.chunks(4) {
            let z = quad[0][2];
            let mut seen: [Option<(u64, u64, [u32; 3])>; 4] = [None; 4];
            for v in quad {
                assert_eq!(v[2], z, "{what:?}: a quad spans slices");
                let a = addr[((v[2] * s[1] + v[1]) * s[0] + v[0]) as usize];
                let (line, o) = (a >> ob, (a & ((1 << ob) - 1)) as u32);
                let b = bank_of(o, true, t);
                assert_eq!(b, (v[1] & 1) << 1 | (v[0] & 1), "{what:?}: bank of {v:?} is not {{y0, x0}}");
                let entry = (line, u64::from(o >> 2));
                match seen[b as usize] {
                    None => seen[b as usize] = Some((entry.0, entry.1, *v)),
                    Some((sl, se, sv)) => {
                        assert_eq!((sl, se), entry, "{what:?}: {sv:?} and {v:?} conflict in bank {b}");
                        assert_eq!(sv, *v, "{what:?}: one address, two voxels");
                    }
                }
            }
        }
    }
}
