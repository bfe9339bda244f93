//! A height grid rendered as terrain without triangulation (an array object of section 5):
//! the subdivision asks the grid, not a mesh, whether a cell may hold the surface.
//!
//! Model space: sample `(i, j)` of an `nx x ny` grid is at `(x, y) = (i, j)` with height
//! `h[j * nx + i]`; between samples the height `H(x, y)` is bilinear. The solid is the
//! column `0 <= x <= nx - 1`, `0 <= y <= ny - 1`, `base <= z <= H(x, y)`, with `base` the
//! lowest sample minus `thickness`; its surface is the top, the four walls and the floor.
//!
//! Bounds: a bilinear patch lies between the least and greatest of its four corners, so a
//! min/max pyramid over the grid's cells (level k: blocks of 2^k x 2^k cells) answers "the
//! heights over this range of cells lie in [lo, hi]" exactly for the range of cells a box's
//! footprint meets. A footprint within 4 x 4 cells is bounded tighter still: over its own
//! rectangle, piece by piece (a bilinear patch's extremes over a rectangle are at the
//! rectangle's corners).

use crate::interval::Aabb;
use crate::quadric::{normalise, Affine};
use crate::ObjectError;

#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    pub nx: usize,
    pub ny: usize,
    pub heights: Vec<f64>,
    pub base: f64,
    /// levels[k][(j >> k) * bw_k + (i >> k)] = (min, max) over the cells of that block.
    levels: Vec<(usize, Vec<(f64, f64)>)>,
    top: f64,
}

impl Terrain {
    /// `heights` row-major (`nx` per row), at least 2 x 2 samples, every one finite;
    /// `thickness > 0` below the lowest sample.
    pub fn new(nx: usize, ny: usize, heights: Vec<f64>, thickness: f64) -> Result<Terrain, ObjectError> {
        if nx < 2 || ny < 2 || nx > 1 << 16 || ny > 1 << 16 {
            return Err(ObjectError::GridSize(nx, ny));
        }
        if heights.len() != nx * ny {
            return Err(ObjectError::GridLength(heights.len(), nx * ny));
        }
        if heights.iter().any(|h| !h.is_finite()) {
            return Err(ObjectError::NonFinite("height"));
        }
        if !(thickness > 0.0 && thickness.is_finite()) {
            return Err(ObjectError::NotPositive("terrain thickness", thickness));
        }
        let (cx, cy) = (nx - 1, ny - 1);
        let mut cells = Vec::with_capacity(cx * cy);
        for j in 0..cy {
            for i in 0..cx {
                let c = [
                    heights[j * nx + i],
                    heights[j * nx + i + 1],
                    heights[(j + 1) * nx + i],
                    heights[(j + 1) * nx + i + 1],
                ];
                cells.push((
                    c.iter().copied().fold(f64::INFINITY, f64::min),
                    c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                ));
            }
        }
        let mut levels = vec![(cx, cells)];
        let (mut w, mut h) = (cx, cy);
        while w > 1 || h > 1 {
            let (pw, prev) = levels.last().unwrap();
            let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
            let mut next = vec![(f64::INFINITY, f64::NEG_INFINITY); nw * nh];
            for y in 0..h {
                for x in 0..w {
                    let (a, b) = prev[y * pw + x];
                    let n = &mut next[(y / 2) * nw + x / 2];
                    n.0 = n.0.min(a);
                    n.1 = n.1.max(b);
                }
            }
            levels.push((nw, next));
            (w, h) = (nw, nh);
        }
        let lowest = heights.iter().copied().fold(f64::INFINITY, f64::min);
        let top = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Ok(Terrain { nx, ny, heights, base: lowest - thickness, levels, top })
    }

    /// The model box of the whole solid.
    pub fn model_box(&self) -> Aabb {
        Aabb { lo: [0.0, 0.0, self.base], hi: [(self.nx - 1) as f64, (self.ny - 1) as f64, self.top] }
    }

    /// (min, max) of the heights over cells `i0..=i1`, `j0..=j1` (cell indices), exactly:
    /// the pyramid's blocks wholly inside the range are taken whole, the others split,
    /// which visits O((width + height) log n) blocks.
    pub fn range(&self, i0: usize, i1: usize, j0: usize, j1: usize) -> (f64, f64) {
        let top = self.levels.len() - 1;
        let mut r = (f64::INFINITY, f64::NEG_INFINITY);
        self.range_in(top, 0, 0, [i0, i1, j0, j1], &mut r);
        r
    }

    fn range_in(&self, k: usize, bx: usize, by: usize, q: [usize; 4], r: &mut (f64, f64)) {
        let (w, blocks) = &self.levels[k];
        let rows = blocks.len() / w;
        if bx >= *w || by >= rows {
            return;
        }
        let (x0, x1) = (bx << k, ((bx + 1) << k) - 1);
        let (y0, y1) = (by << k, ((by + 1) << k) - 1);
        if x1 < q[0] || x0 > q[1] || y1 < q[2] || y0 > q[3] {
            return;
        }
        if k == 0 || (q[0] <= x0 && x1 <= q[1] && q[2] <= y0 && y1 <= q[3]) {
            let (a, b) = blocks[by * w + bx];
            *r = (r.0.min(a), r.1.max(b));
            return;
        }
        for (cx, cy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            self.range_in(k - 1, 2 * bx + cx, 2 * by + cy, q, r);
        }
    }

    /// (min, max) of `H` over the box's footprint clipped to the grid, exactly, for a
    /// footprint within cells `i0..=i1` x `j0..=j1` (at most 4 x 4): a bilinear patch is
    /// linear along each axis, so over a rectangle its extremes are at the rectangle's
    /// corners, and the footprint's piece of each cell is a rectangle.
    fn exact_range(&self, m: &Aabb, i0: usize, i1: usize, j0: usize, j1: usize) -> (f64, f64) {
        let mut r = (f64::INFINITY, f64::NEG_INFINITY);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (x0, x1) = (m.lo[0].max(i as f64), m.hi[0].min((i + 1) as f64));
                let (y0, y1) = (m.lo[1].max(j as f64), m.hi[1].min((j + 1) as f64));
                if x0 > x1 || y0 > y1 {
                    continue;
                }
                for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
                    let h = self.bilinear_in(i, j, x, y);
                    r = (r.0.min(h), r.1.max(h));
                }
            }
        }
        r
    }

    /// The bilinear patch of cell (i, j) at (x, y) (x in [i, i+1], y in [j, j+1]).
    fn bilinear_in(&self, i: usize, j: usize, x: f64, y: f64) -> f64 {
        let (fx, fy) = ((x - i as f64).clamp(0.0, 1.0), (y - j as f64).clamp(0.0, 1.0));
        let h = |a: usize, b: usize| self.heights[b * self.nx + a];
        h(i, j) * (1.0 - fx) * (1.0 - fy)
            + h(i + 1, j) * fx * (1.0 - fy)
            + h(i, j + 1) * (1.0 - fx) * fy
            + h(i + 1, j + 1) * fx * fy
    }

    /// `H(x, y)`, bilinear, `(x, y)` clamped to the grid.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let (g, _, _) = self.patch(x, y);
        g
    }

    /// `(H, dH/dx, dH/dy)` at `(x, y)` clamped to the grid.
    fn patch(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let x = x.clamp(0.0, (self.nx - 1) as f64);
        let y = y.clamp(0.0, (self.ny - 1) as f64);
        let i = (x.floor() as usize).min(self.nx - 2);
        let j = (y.floor() as usize).min(self.ny - 2);
        let (fx, fy) = (x - i as f64, y - j as f64);
        let h = |a: usize, b: usize| self.heights[b * self.nx + a];
        let (h00, h10, h01, h11) = (h(i, j), h(i + 1, j), h(i, j + 1), h(i + 1, j + 1));
        let v = h00 * (1.0 - fx) * (1.0 - fy) + h10 * fx * (1.0 - fy) + h01 * (1.0 - fx) * fy + h11 * fx * fy;
        let dx = (h10 - h00) * (1.0 - fy) + (h11 - h01) * fy;
        let dy = (h01 - h00) * (1.0 - fx) + (h11 - h10) * fx;
        (v, dx, dy)
    }

    /// May the model box `m` hold part of the surface (top, walls or floor)?
    pub fn may_cross(&self, m: &Aabb) -> bool {
        let (xmax, ymax) = ((self.nx - 1) as f64, (self.ny - 1) as f64);
        if m.hi[0] < 0.0
            || m.lo[0] > xmax
            || m.hi[1] < 0.0
            || m.lo[1] > ymax
            || m.lo[2] > self.top
            || m.hi[2] < self.base
        {
            return false;
        }
        let cell = |v: f64, n: usize| (v.max(0.0).floor() as usize).min(n - 2);
        let (i0, i1) = (cell(m.lo[0], self.nx), cell(m.hi[0], self.nx));
        let (j0, j1) = (cell(m.lo[1], self.ny), cell(m.hi[1], self.ny));
        let (lo, hi) =
            if i1 - i0 <= 3 && j1 - j0 <= 3 { self.exact_range(m, i0, i1, j0, j1) } else { self.range(i0, i1, j0, j1) };
        if m.lo[2] > hi {
            return false; // above every height here
        }
        if m.hi[2] >= lo {
            return true; // the top may cross
        }
        // Wholly below the top: only a wall or the floor.
        let wall = m.lo[0] <= 0.0 || m.hi[0] >= xmax || m.lo[1] <= 0.0 || m.hi[1] >= ymax;
        wall || m.lo[2] <= self.base
    }

    /// Signed distance estimate at model point `p` (vertical for the top, Euclidean for
    /// the walls and floor) and the outward model normal of the nearer boundary.
    pub fn estimate(&self, p: [f64; 3]) -> (f64, [f64; 3]) {
        let (h, dx, dy) = self.patch(p[0], p[1]);
        let top = (p[2] - h) / (1.0 + dx * dx + dy * dy).sqrt();
        let (xmax, ymax) = ((self.nx - 1) as f64, (self.ny - 1) as f64);
        let faces = [
            (-p[0], [-1.0, 0.0, 0.0]),
            (p[0] - xmax, [1.0, 0.0, 0.0]),
            (-p[1], [0.0, -1.0, 0.0]),
            (p[1] - ymax, [0.0, 1.0, 0.0]),
            (self.base - p[2], [0.0, 0.0, -1.0]),
        ];
        let mut best = (top, normalise([-dx, -dy, 1.0]));
        for (d, n) in faces {
            if d > best.0 {
                best = (d, n);
            }
        }
        best
    }
}

/// A terrain placed in the world.
#[derive(Clone, Debug)]
pub struct PlacedTerrain {
    pub grid: Terrain,
    pub transform: Affine,
    /// The world box of the grid's model box (kept: the descent and the refinement ask).
    pub world: Aabb,
}

impl PlacedTerrain {
    pub fn may_cross(&self, v: &[[f64; 3]; 8]) -> bool {
        self.grid.may_cross(&Aabb::of_points(&v.map(|c| self.transform.to_model(c))))
    }
}
