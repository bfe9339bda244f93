//! Quadrics `F(X) <= 0` (inside) and the model transforms that place them.
//!
//! A quadric is kept as the symmetric 4x4 matrix `Q` with `F(X) = p^T Q p`, `p = (x, y, z, 1)`,
//! so a transform is a congruence (`Q_world = H^T Q H`, `H` the world-to-model matrix) and
//! stays exact in form. Its ten coefficients, as a scene gives them, are
//! `F = a x^2 + b y^2 + c z^2 + d xy + e yz + f xz + g x + h y + i z + j`.

use crate::interval::{Aabb, Interval};
use crate::ObjectError;

/// A model-to-world affine map `X = m p + t`, `m` row-major, invertible.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    pub m: [[f64; 3]; 3],
    pub t: [f64; 3],
    /// `m^-1`, kept so every world-to-model map uses the same rounding.
    pub inv: [[f64; 3]; 3],
    /// `cbrt(|det m|)`, kept: the distance estimates of a terrain ask for it at every step.
    mean: f64,
}

fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

fn mul3(m: &[[f64; 3]; 3], p: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2])
}

impl Affine {
    pub const IDENTITY: Affine = Affine {
        m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        t: [0.0; 3],
        inv: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        mean: 1.0,
    };

    /// Fails on a non-finite entry or a matrix whose determinant is below `1e-12` times
    /// the cube of its largest entry (a transform that flattens the object).
    pub fn new(m: [[f64; 3]; 3], t: [f64; 3]) -> Result<Affine, ObjectError> {
        if m.iter().flatten().chain(t.iter()).any(|x| !x.is_finite()) {
            return Err(ObjectError::NonFinite("transform"));
        }
        let big = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        let d = det3(&m);
        if big == 0.0 || d.abs() < 1e-12 * big.powi(3) {
            return Err(ObjectError::Singular(d));
        }
        let mut inv = [[0.0; 3]; 3];
        for (r, row) in inv.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                // Cofactor of (c, r) over the determinant.
                let (r0, r1) = ((c + 1) % 3, (c + 2) % 3);
                let (c0, c1) = ((r + 1) % 3, (r + 2) % 3);
                *x = (m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]) / d;
            }
        }
        Ok(Affine { m, t, inv, mean: d.abs().cbrt() })
    }

    /// Scale per axis, then rotate about the axes in the order x, y, z (degrees), then
    /// translate: the form a scene writes.
    pub fn from_parts(scale: [f64; 3], rotate_deg: [f64; 3], translate: [f64; 3]) -> Result<Affine, ObjectError> {
        let [ax, ay, az] = rotate_deg.map(f64::to_radians);
        let rx = [[1.0, 0.0, 0.0], [0.0, ax.cos(), -ax.sin()], [0.0, ax.sin(), ax.cos()]];
        let ry = [[ay.cos(), 0.0, ay.sin()], [0.0, 1.0, 0.0], [-ay.sin(), 0.0, ay.cos()]];
        let rz = [[az.cos(), -az.sin(), 0.0], [az.sin(), az.cos(), 0.0], [0.0, 0.0, 1.0]];
        let r = matmul(&rz, &matmul(&ry, &rx));
        let mut m = r;
        for row in m.iter_mut() {
            for (c, x) in row.iter_mut().enumerate() {
                *x *= scale[c];
            }
        }
        Affine::new(m, translate)
    }

    /// The cube root of `|det m|`: the transform's mean length scale (model units to world).
    pub fn mean_scale(&self) -> f64 {
        self.mean
    }

    pub fn to_world(&self, p: [f64; 3]) -> [f64; 3] {
        let q = mul3(&self.m, p);
        [q[0] + self.t[0], q[1] + self.t[1], q[2] + self.t[2]]
    }

    pub fn to_model(&self, x: [f64; 3]) -> [f64; 3] {
        mul3(&self.inv, [x[0] - self.t[0], x[1] - self.t[1], x[2] - self.t[2]])
    }

    /// A model-space normal to world space (the inverse transpose), unit length.
    pub fn normal_to_world(&self, n: [f64; 3]) -> [f64; 3] {
        let w = [0, 1, 2].map(|c| self.inv[0][c] * n[0] + self.inv[1][c] * n[1] + self.inv[2][c] * n[2]);
        normalise(w)
    }

    /// The world box of a model box (its eight corners mapped).
    pub fn box_to_world(&self, b: &Aabb) -> Aabb {
        Aabb::of_points(&b.corners().map(|c| self.to_world(c)))
    }

    /// The model box of a world box.
    pub fn box_to_model(&self, b: &Aabb) -> Aabb {
        Aabb::of_points(&b.corners().map(|c| self.to_model(c)))
    }
}

fn matmul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

pub fn normalise(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 && n.is_finite() {
        v.map(|x| x / n)
    } else {
        [0.0, 0.0, 0.0]
    }
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Relative slack added to every bound: the f64 rounding of the centred form's terms
/// (about 20 products and sums, each within 2^-53 relative) is far below 1e-13 of the
/// sum of their magnitudes.
pub const BOUND_SLACK: f64 = 1e-13;

/// `F(X) = p^T q p`, `q` symmetric.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadric {
    pub q: [[f64; 4]; 4],
}

impl Quadric {
    /// From the ten coefficients `[a, b, c, d, e, f, g, h, i, j]` of
    /// `a x^2 + b y^2 + c z^2 + d xy + e yz + f xz + g x + h y + i z + j`.
    pub fn from_coefficients(k: [f64; 10]) -> Result<Quadric, ObjectError> {
        if k.iter().any(|x| !x.is_finite()) {
            return Err(ObjectError::NonFinite("quadric coefficient"));
        }
        if k[..6].iter().all(|&x| x == 0.0) {
            return Err(ObjectError::NotQuadric);
        }
        let [a, b, c, d, e, f, g, h, i, j] = k;
        Ok(Quadric {
            q: [
                [a, d / 2.0, f / 2.0, g / 2.0],
                [d / 2.0, b, e / 2.0, h / 2.0],
                [f / 2.0, e / 2.0, c, i / 2.0],
                [g / 2.0, h / 2.0, i / 2.0, j],
            ],
        })
    }

    /// The ten coefficients back (for reports and round trips).
    pub fn coefficients(&self) -> [f64; 10] {
        let q = &self.q;
        [
            q[0][0],
            q[1][1],
            q[2][2],
            2.0 * q[0][1],
            2.0 * q[1][2],
            2.0 * q[0][2],
            2.0 * q[0][3],
            2.0 * q[1][3],
            2.0 * q[2][3],
            q[3][3],
        ]
    }

    /// `x^2/rx^2 + y^2/ry^2 + z^2/rz^2 - 1`.
    pub fn ellipsoid(r: [f64; 3]) -> Result<Quadric, ObjectError> {
        positive(&r, "ellipsoid radius")?;
        Quadric::from_coefficients([
            1.0 / (r[0] * r[0]),
            1.0 / (r[1] * r[1]),
            1.0 / (r[2] * r[2]),
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            -1.0,
        ])
    }

    /// Along z, unbounded: `x^2/rx^2 + y^2/ry^2 - 1`.
    pub fn cylinder(rx: f64, ry: f64) -> Result<Quadric, ObjectError> {
        positive(&[rx, ry], "cylinder radius")?;
        Quadric::from_coefficients([1.0 / (rx * rx), 1.0 / (ry * ry), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0])
    }

    /// Double cone along z with apex at the origin: `x^2 + y^2 - k^2 z^2`, `k` the radius at
    /// `|z| = 1`.
    pub fn cone(k: f64) -> Result<Quadric, ObjectError> {
        positive(&[k], "cone slope")?;
        Quadric::from_coefficients([1.0, 1.0, -k * k, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    }

    /// Opening towards +z: `x^2 + y^2 - a z`.
    pub fn paraboloid(a: f64) -> Result<Quadric, ObjectError> {
        positive(&[a], "paraboloid coefficient")?;
        Quadric::from_coefficients([1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -a, 0.0])
    }

    /// One sheet (`sheets = 1`: `x^2 + y^2 - z^2 - 1`, waist radius 1) or two
    /// (`x^2 + y^2 - z^2 + 1`, inside where `|z| > sqrt(1 + x^2 + y^2)`).
    pub fn hyperboloid(sheets: u8) -> Result<Quadric, ObjectError> {
        let j = match sheets {
            1 => -1.0,
            2 => 1.0,
            _ => return Err(ObjectError::Sheets(sheets)),
        };
        Quadric::from_coefficients([1.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, j])
    }

    /// The same surface in world coordinates: `F_world(X) = F(model(X))`.
    pub fn to_world(&self, t: &Affine) -> Quadric {
        // H: world -> model, homogeneous; Q_world = H^T Q H.
        let mut h = [[0.0; 4]; 4];
        for r in 0..3 {
            for c in 0..3 {
                h[r][c] = t.inv[r][c];
            }
            h[r][3] = -(0..3).map(|c| t.inv[r][c] * t.t[c]).sum::<f64>();
        }
        h[3][3] = 1.0;
        let mut qh = [[0.0; 4]; 4];
        for (r, row) in qh.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = (0..4).map(|k| self.q[r][k] * h[k][c]).sum();
            }
        }
        let mut out = [[0.0; 4]; 4];
        for (r, row) in out.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = (0..4).map(|k| h[k][r] * qh[k][c]).sum();
            }
        }
        // Exactly symmetric (the products above round each half on its own).
        for r in 0..4 {
            for c in r + 1..4 {
                let m = 0.5 * (out[r][c] + out[c][r]);
                out[r][c] = m;
                out[c][r] = m;
            }
        }
        Quadric { q: out }
    }

    pub fn eval(&self, p: [f64; 3]) -> f64 {
        let q = &self.q;
        let v = [p[0], p[1], p[2], 1.0];
        let mut s = 0.0;
        for r in 0..4 {
            let mut row = 0.0;
            for c in 0..4 {
                row += q[r][c] * v[c];
            }
            s += v[r] * row;
        }
        s
    }

    /// `grad F = 2 (A p + b)`.
    pub fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        let q = &self.q;
        [0, 1, 2].map(|r| 2.0 * (q[r][0] * p[0] + q[r][1] * p[1] + q[r][2] * p[2] + q[r][3]))
    }

    /// A sound enclosure of `F` over the box: [`Quadric::bound_hull`] of its corners.
    pub fn bound(&self, b: &Aabb) -> Interval {
        self.bound_hull(&b.corners(), b)
    }

    /// A sound enclosure of `F` over the convex hull of `vertices` (`hull` their box): the
    /// centred form `F(c + h) = F(c) + g.h + h^T A h`, `c` the box's centre,
    /// - `g.h` exactly: a linear function takes its extremes over a polytope at vertices;
    /// - `h^T A h` over the box (`|h_i| <= r_i`), each term exactly: `A_ii h_i^2` in
    ///   `A_ii [0, r_i^2]`, `2 A_ij h_i h_j` in `+-2 |A_ij| r_i r_j`,
    ///
    /// then widened by [`BOUND_SLACK`] of the terms' magnitudes. The linear part is exact on
    /// the cell, not its box, which matters for the renderer's cells (frusta, whose boxes
    /// are wider by the skew of the off-axis rays); the quadratic part is second order.
    pub fn bound_hull(&self, vertices: &[[f64; 3]], hull: &Aabb) -> Interval {
        let c = hull.centre();
        let r = hull.half_extent();
        let q = &self.q;
        let f = self.eval(c);
        let g = self.gradient(c);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in vertices {
            let l = g[0] * (v[0] - c[0]) + g[1] * (v[1] - c[1]) + g[2] * (v[2] - c[2]);
            lo = lo.min(l);
            hi = hi.max(l);
        }
        let mut mag = f.abs() + (0..3).map(|a| g[a].abs() * r[a]).sum::<f64>();
        let mut quad = Interval::point(0.0);
        for i in 0..3 {
            let t = Interval::new(0.0, r[i] * r[i]).scale(q[i][i]);
            mag += t.lo.abs().max(t.hi.abs());
            quad = quad.plus(t);
            for j in i + 1..3 {
                let m = 2.0 * q[i][j].abs() * r[i] * r[j];
                mag += m;
                quad = quad.plus(Interval::symmetric(m));
            }
        }
        // F(c)'s own rounding is relative to its terms' magnitudes, not to |F(c)|.
        let cm: f64 = (0..4).map(|i| (0..4).map(|j| (q[i][j] * hom(c, i) * hom(c, j)).abs()).sum::<f64>()).sum();
        Interval::point(f).plus(Interval::new(lo, hi)).plus(quad).widen(BOUND_SLACK * (mag + cm))
    }
}

impl Quadric {
    /// An enclosure of each component of `grad F = 2 (A x + b)` over the box (linear in
    /// `x`, so exact but for rounding: `2 (A c + b)_i +- 2 sum_j |A_ij| r_j`).
    pub fn gradient_bound(&self, b: &Aabb) -> [Interval; 3] {
        let c = b.centre();
        let r = b.half_extent();
        let g = self.gradient(c);
        [0, 1, 2].map(|i| {
            let w: f64 = (0..3).map(|j| 2.0 * self.q[i][j].abs() * r[j]).sum();
            let e = BOUND_SLACK * (g[i].abs() + w + 2.0 * self.q[i][3].abs());
            Interval::point(g[i]).plus(Interval::symmetric(w)).widen(e)
        })
    }
}

fn hom(c: [f64; 3], i: usize) -> f64 {
    if i < 3 {
        c[i]
    } else {
        1.0
    }
}

fn positive(v: &[f64], what: &'static str) -> Result<(), ObjectError> {
    for &x in v {
        if !x.is_finite() {
            return Err(ObjectError::NonFinite(what));
        }
        if x <= 0.0 {
            return Err(ObjectError::NotPositive(what, x));
        }
    }
    Ok(())
}
