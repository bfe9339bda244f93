//! Volume texel traffic for cache studies (ARCHITECTURE.md 15.5): the line references of
//! planar slices through a volume, under the bricked layout of 15.2 or the baseline of a
//! 2-D tiled texture per slice.
//!
//! The samples are placed in f64 (an affine slice, as multi-planar reconstruction draws
//! it); the cache sees only which lines each sample's two quads touch, which depends on
//! the floor indices alone, so the stream is the one the unit would issue for those
//! indices. The study runs in the untimed cache of `tex_cache::assoc`.

use crate::brick::{BrickLayout, Wrap};
use crate::VolumeError;

/// How the voxels are laid out in texel memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeLayout {
    /// 15.2: half-bricks of one slice parity, 3-D Morton inside.
    Bricks(BrickLayout),
    /// The baseline a 2-D unit would use: every slice a tiled 2-D texture of
    /// `2^T x 2^T`-texel tiles (a line is one tile of one slice), slices one after another.
    SliceTiles { tile_bits: u32, log2: [u32; 3] },
}

impl VolumeLayout {
    /// A line of this layout, as the name the study tables print.
    pub fn name(&self) -> String {
        match self {
            VolumeLayout::Bricks(b) => {
                let [x, y, z] = b.brick();
                format!("bricks {x}x{y}x{z}")
            }
            VolumeLayout::SliceTiles { tile_bits, .. } => {
                let s = 1u32 << tile_bits;
                format!("slice tiles {s}x{s}x1")
            }
        }
    }

    pub fn line_texels(&self) -> u64 {
        match self {
            VolumeLayout::Bricks(b) => u64::from(b.line_texels()),
            VolumeLayout::SliceTiles { tile_bits, .. } => 1u64 << (2 * tile_bits),
        }
    }

    fn sides(&self) -> [u32; 3] {
        match self {
            VolumeLayout::Bricks(b) => b.sides(),
            VolumeLayout::SliceTiles { log2, .. } => log2.map(|l| 1u32 << l),
        }
    }

    /// The line holding stored voxel `(x, y, z)`.
    pub fn line(&self, x: u32, y: u32, z: u32) -> u64 {
        match self {
            VolumeLayout::Bricks(b) => b.offset(x, y, z).0,
            VolumeLayout::SliceTiles { tile_bits, log2 } => {
                let t = *tile_bits;
                let tiles_x = 1u64 << log2[0].saturating_sub(t);
                let tiles_y = 1u64 << log2[1].saturating_sub(t);
                (u64::from(z) * tiles_y + u64::from(y >> t)) * tiles_x + u64::from(x >> t)
            }
        }
    }
}

/// An affine slice: sample `(i, j)` of a `width x height` grid is at
/// `origin + (i + 1/2) du + (j + 1/2) dv`, in stored voxels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliceView {
    pub origin: [f64; 3],
    pub du: [f64; 3],
    pub dv: [f64; 3],
    pub width: u32,
    pub height: u32,
}

impl SliceView {
    pub fn at(&self, i: u32, j: u32) -> [f64; 3] {
        let (a, b) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
        [0, 1, 2].map(|k| self.origin[k] + a * self.du[k] + b * self.dv[k])
    }
}

/// The four slices of multi-planar reconstruction through the centre of a cube volume of
/// side `n`, one sample per voxel: normal to x, to y, to z, and an oblique one (normal
/// (1, 1, 1), in-plane axes (1, -1, 0)/sqrt 2 and (1, 1, -2)/sqrt 6) of the same size.
pub fn mpr_views(n: u32) -> [(&'static str, SliceView); 4] {
    let c = f64::from(n) / 2.0;
    let h = c;
    let axis = |du: [f64; 3], dv: [f64; 3]| {
        let origin = [0, 1, 2].map(|k| c - h * du[k] - h * dv[k]);
        SliceView { origin, du, dv, width: n, height: n }
    };
    let (s2, s6) = (2f64.sqrt(), 6f64.sqrt());
    [
        ("normal x", axis([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])),
        ("normal y", axis([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])),
        ("normal z", axis([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])),
        ("oblique", axis([1.0 / s2, -1.0 / s2, 0.0], [1.0 / s6, 1.0 / s6, -2.0 / s6])),
    ]
}

/// Screen order of the samples: raster, or `tile x tile` screen tiles in raster order
/// with raster order inside (the pipeline's tiled rasterisation).
pub fn order(view: &SliceView, tile: u32) -> Vec<(u32, u32)> {
    let tile = tile.max(1);
    let mut out = Vec::with_capacity(view.width as usize * view.height as usize);
    for ty in (0..view.height).step_by(tile as usize) {
        for tx in (0..view.width).step_by(tile as usize) {
            for j in ty..(ty + tile).min(view.height) {
                for i in tx..(tx + tile).min(view.width) {
                    out.push((i, j));
                }
            }
        }
    }
    out
}

/// One cache reference: a line and the half it is looked up in (slice parity).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineRef {
    pub line: u64,
    pub half: u32,
}

/// The distinct lines each quad of the sample at `c` touches, ascending (the order the
/// cache's tag stage makes its references in), slice z0's quad first; the second quad is skipped
/// when both quads are the same slice or its weight is 0, as the unit skips it. Returns
/// the quads read (1 or 2).
pub fn sample_refs(layout: &VolumeLayout, c: [f64; 3], wrap: [Wrap; 3], out: &mut Vec<LineRef>) -> u32 {
    let parts = c.map(crate::reference::split);
    let fz = parts[2].1;
    let fp = crate::brick::footprint(layout.sides(), parts.map(|p| p.0), wrap);
    let same_slice = fp[0][2] == fp[4][2];
    let quads = if same_slice || fz == 0.0 { 1 } else { 2 };
    for q in 0..quads {
        let mut lines: [u64; 4] = std::array::from_fn(|k| {
            let v = fp[4 * q + k];
            layout.line(v[0], v[1], v[2])
        });
        lines.sort_unstable();
        let half = fp[4 * q][2] & 1;
        for (k, &line) in lines.iter().enumerate() {
            if k == 0 || lines[k - 1] != line {
                out.push(LineRef { line, half });
            }
        }
    }
    quads as u32
}

/// The layouts the study compares for a volume of stored log2 sides `log2`: bricks at
/// T = 2, 3, 4 and 2-D slice tiles at T = 3 (8x8, the 2-D default).
pub fn study_layouts(log2: [u32; 3]) -> Result<Vec<VolumeLayout>, VolumeError> {
    let mut v = Vec::new();
    for t in 2..=4 {
        v.push(VolumeLayout::Bricks(BrickLayout::new(t, log2)?));
    }
    v.push(VolumeLayout::SliceTiles { tile_bits: 3, log2 });
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slice_tiles_lines_are_tiles_of_one_slice() {
        let l = VolumeLayout::SliceTiles { tile_bits: 3, log2: [5, 4, 3] };
        assert_eq!(l.line(0, 0, 0), 0);
        assert_eq!(l.line(7, 7, 0), 0);
        assert_eq!(l.line(8, 0, 0), 1);
        assert_eq!(l.line(0, 8, 0), 4);
        assert_eq!(l.line(0, 0, 1), 8);
        assert_eq!(l.line_texels(), 64);
    }

    #[test]
    fn views_sample_inside_the_volume_at_one_sample_per_voxel() {
        for (name, v) in mpr_views(64) {
            for (i, j) in [(0, 0), (63, 0), (0, 63), (63, 63), (32, 32)] {
                let c = v.at(i, j);
                for x in c {
                    // The oblique slice's corners leave the cube: that is what MPR does
                    // (clamp shows the border voxels there).
                    assert!(name == "oblique" || (0.0..=64.0).contains(&x), "{name} ({i}, {j}): {c:?}");
                }
            }
            let d = |a: [f64; 3]| a.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((d(v.du) - 1.0).abs() < 1e-12 && (d(v.dv) - 1.0).abs() < 1e-12, "{name}");
        }
    }

    #[test]
    fn order_visits_every_sample_once() {
        let v = mpr_views(20)[0].1;
        for tile in [1, 8, 16] {
            let mut o = order(&v, tile);
            assert_eq!(o.len(), 400);
            o.sort();
            o.dedup();
            assert_eq!(o.len(), 400, "tile {tile}");
        }
    }

    #[test]
    fn a_sample_inside_one_half_brick_touches_one_line_per_quad() {
        let l = VolumeLayout::Bricks(BrickLayout::new(3, [4, 4, 4]).unwrap());
        let mut refs = Vec::new();
        // Floor indices (1, 1, 2): x 1..2, y 1..2 inside a 4x4 block, slices 2 and 3.
        sample_refs(&l, [1.75, 1.75, 2.75], [Wrap::Clamp; 3], &mut refs);
        assert_eq!(refs.len(), 2);
        assert_eq!((refs[0].half, refs[1].half), (0, 1));
        // On a slice centre the second quad has weight 0 and is skipped.
        refs.clear();
        sample_refs(&l, [1.75, 1.75, 2.5], [Wrap::Clamp; 3], &mut refs);
        assert_eq!(refs.len(), 1);
    }
}
