//! The driver: what software computes once per plane before the hardware runs.
//!
//! # Eq. 1: the plane matrix
//!
//! Pixel `(i, j)` (integers, column `i` from the left, row `j` from the top) has the centre
//! ray `d(i, j) = (i + cx, cy - j, f)` with `cx = 0.5 - width/2`, `cy = height/2 - 0.5`
//! and `f` the focal length in pixels ([`crate::Camera::focal`]). So
//! `d = i*ex + j*ey + c` with `ex = (1, 0, 0)`, `ey = (0, -1, 0)`, `c = (cx, cy, f)`.
//!
//! A plane has unit, orthogonal texture axes `U`, `V`, anchor `A` and `s` level-0 texels
//! per unit length; `N = U x V`. The ray point `P = t*d` lies on the plane when
//! `N.(t*d - A) = 0`, i.e. `t = (N.A)/(N.d)`. Define `W = 1/t = (N.d)/(N.A)`: linear in
//! `(i, j)`, and because `P_z = t*f`, `W = f/Z` with `Z` the depth of the hit point.
//!
//! The texture coordinate is `u = s * U.(P - A) = s*(t*U.d - U.A)`, so
//! `u*W = u/t = s*(U.d - (U.A)*W) = s * (U - (U.A)/(N.A) * N) . d`, also linear in
//! `(i, j)`. With `gu = s*(U - (U.A)/(N.A)*N)`, `gv = s*(V - (V.A)/(N.A)*N)`,
//! `gw = N/(N.A)`, the matrix of eq. 1 for `[UW, VW, W] = [i, j, 1] * m` is
//!
//! ```text
//! m = | gu.ex  gv.ex  gw.ex |   =  |  gu_x   gv_x   gw_x |
//!     | gu.ey  gv.ey  gw.ey |      | -gu_y  -gv_y  -gw_y |
//!     | gu.c   gv.c   gw.c  |      |  gu.c   gv.c   gw.c |
//! ```
//!
//! and eq. 2 gives `u = UW/W`, `v = VW/W` in level-0 texels. The result does not depend on
//! the sign of `N` (flipping `N` flips both `N` and `N.A`). `W <= 0` means the ray meets
//! the plane behind the eye (or never): no fragment.
//!
//! A plane through the eye (`N.A = 0`) is seen edge-on: every ray either misses it or lies
//! in it, it covers no pixel area, and it produces no fragments. **Decision**: a plane is
//! treated as edge-on when `|N.A| <= 1e-12 * max(|A|, 1)`; its matrix is all zeros.
//!
//! # Eq. 3: the LOD constants
//!
//! `d_plane = |N.A|` is the distance from the eye to the plane. With the sampling interval
//! `delta = 1/f` (one pixel spacing at unit distance from the eye), the major axis of a
//! pixel's footprint (eq. 3) is `2*delta*D^2/d_plane` world units, `D = |P|`, i.e.
//! `2*s*D^2/(f*d_plane)` level-0 texels.
//!
//! **Decision**: `LOD = log2(major axis in texels / 2)`: the log2 of the footprint of one
//! pixel spacing, so that LOD 0 means one texel per pixel (the texel spacing of level
//! `lambda` is `2^lambda`). Hence
//!
//! - exact form: `lod_exact = log2(s * D^2 / (f * d_plane))`;
//! - the paper's form replaces `D` by `Z = f/W`:
//!   `lod_z2 = log2(s * Z^2 / (f * d_plane)) = log2(s*f/d_plane) - 2*log2(W) = L0 - 2*log2(W)`
//!   with the per-plane constant `L0 = log2(s * f / d_plane)`;
//! - `D = t*|d|` and `Z = t*f`, so `D^2 = Z^2 * |d|^2/f^2` and
//!   `lod_exact = lod_z2 + log2(|d(i,j)|^2 / f^2)`: a correction that depends on the pixel
//!   position only (0 at the principal point, growing towards the corners), not on the
//!   plane.
//!
//! The scene's `lod_bias` is added to either form. Check: a fronto-parallel plane at depth
//! `Z` seen at the screen centre has `W = f/Z` and `lod = log2(s*Z/f)`: one pixel spans
//! `Z/f` units there, i.e. `s*Z/f` texels.
//!
//! # General affine maps (mesh triangles)
//!
//! A plane may carry a `texel_map` (`PlaneSpec::texel_map`): two arbitrary vectors
//! `a_u`, `a_v` (times `s`) whose in-plane parts are not parallel, with
//! `u = s * a_u.(P - A)`, `v = s * a_v.(P - A)`. The derivation above holds word for word
//! with `s*U`, `s*V` replaced by `s*a_u`, `s*a_v` (it never used that `U`, `V` are unit or
//! orthogonal: only that `P` lies on the plane, whose normal is still `N = U x V`):
//! `gu = s*(a_u - (a_u.A)/(N.A) * N)`, likewise `gv`, and `gw` unchanged. A mesh triangle's
//! UV map is such a map (skewed and anisotropic in general): [`crate::mesh`].
//!
//! **Decision (LOD of an anisotropic map)**: eq. 3 is for an isotropic scale `s`. A
//! general map stretches texels differently along different directions; the driver takes
//! for `s` the largest singular value of the map's 2x2 Jacobian in an orthonormal in-plane
//! frame ([`lod_scale`]): the texels per unit length along the most stretched direction,
//! so that the LOD never undersamples (the rule of hardware that takes the larger of the
//! axis footprints; blurrier along the other axis). `L0 = log2(s_max * f / d_plane)`;
//! everything else of eq. 3 is unchanged. For `a_u = U`, `a_v = V` it is exactly `s`.
//! Planes without a `texel_map` use the code path above, unchanged bit for bit.
//!
//! # Planes through a volume: eq. 1 with a fourth column
//!
//! A volume (`VolumeSpec`) places stored voxel coordinates in viewer space: axis `a` has
//! the unit direction `E_a`, `s_a` voxels per unit length and the origin `O` (the corner
//! of voxel (0, 0, 0)), so the coordinate of a point `P` is `c_a = s_a * E_a.(P - O)`.
//! On a plane (normal `N`, through its anchor `A`) the hit point is `P = d/W`, and exactly
//! as for `u` above, `c_a*W = s_a * (E_a - (E_a.O)/(N.A) * N) . d`: linear in `(i, j)`.
//! The 3x4 matrix [`PlaneSetup::vol`] has these three columns (u, v, r = x, y, z) and the
//! plane's `W` column as its fourth. The plane's own `U`, `V`, `s` still give the polygon's
//! coordinates for the coverage test (and the LOD, which a volume does not use: section
//! 15.1 of docs/ARCHITECTURE.md).

use crate::format::{Camera, LodMode, PlaneSpec, VolumeSpec};

/// 3-vector helpers (f64).
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Per-plane constants the driver computes (eq. 1 matrix, eq. 3 constants) plus the
/// polygon in texture coordinates for the coverage test.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneSetup {
    /// Eq. 1: `[UW, VW, W] = [i, j, 1] * m` for integer pixel indices; rows i, j, 1;
    /// columns UW, VW, W. u, v in level-0 texels, `W = f/Z`.
    pub m: [[f64; 3]; 3],
    /// `|N.A|`, distance from the eye to the plane.
    pub d_plane: f64,
    /// `log2(texels_per_unit * f / d_plane)`; `lod_z2 = l0 - 2*log2(W)`.
    pub l0: f64,
    /// Focal length in pixels.
    pub focal: f64,
    /// `0.5 - width/2`: x of the centre ray of column 0.
    pub cx: f64,
    /// `height/2 - 0.5`: y of the centre ray of row 0.
    pub cy: f64,
    pub lod_mode: LodMode,
    pub lod_bias: f64,
    /// The plane passes through the eye: no fragments.
    pub edge_on: bool,
    /// The polygon's vertices in level-0 texel coordinates (u, v), as given.
    pub polygon_uv: Vec<[f64; 2]>,
    /// +1 if `polygon_uv` winds counter-clockwise in (u, v), -1 otherwise.
    pub winding: f64,
    /// A plane on a volume: `[UW, VW, RW, W] = [i, j, 1] * vol` with u, v, r in stored
    /// voxels (see the module docs); all zeros when edge-on. `None` on a 2-D plane.
    pub vol: Option<[[f64; 4]; 3]>,
}

impl PlaneSetup {
    /// Computes the setup of one plane. The inputs must have passed validation (unit,
    /// orthogonal axes; finite values); the function itself never panics.
    pub fn new(camera: &Camera, lod_mode: LodMode, lod_bias: f64, plane: &PlaneSpec) -> PlaneSetup {
        let (u_axis, v_axis, anchor) = (plane.u_axis, plane.v_axis, plane.anchor);
        let s = plane.texels_per_unit;
        // The map's gradients `a`, `b` and a factor applied after them: `s` outside the
        // unit axes, as the orthonormal form always had it; a general map (module docs)
        // carries `s` inside and the factor is 1 (exact). The LOD's scale: `s`, or the
        // general map's largest singular value.
        let (a, b, scale, lod_s) = match plane.texel_map {
            None => (u_axis, v_axis, s, s),
            Some(map) => {
                let (au, av) = (map.u.map(|x| s * x), map.v.map(|x| s * x));
                (au, av, 1.0, lod_scale(u_axis, v_axis, au, av))
            }
        };
        let focal = camera.focal();
        let cx = 0.5 - camera.width as f64 / 2.0;
        let cy = camera.height as f64 / 2.0 - 0.5;
        let n = cross(u_axis, v_axis);
        let na = dot(n, anchor);
        let d_plane = na.abs();
        let edge_on = d_plane.is_nan() || d_plane <= 1e-12 * norm(anchor).max(1.0);
        let polygon_uv: Vec<[f64; 2]> = plane
            .polygon
            .iter()
            .map(|&p| {
                let r = sub(p, anchor);
                [scale * dot(a, r), scale * dot(b, r)]
            })
            .collect();
        let area2 = signed_area2(&polygon_uv);
        let winding = if area2 < 0.0 { -1.0 } else { 1.0 };
        let (m, l0) = if edge_on {
            ([[0.0; 3]; 3], f64::INFINITY)
        } else {
            let ua = dot(a, anchor) / na;
            let va = dot(b, anchor) / na;
            let mut gu = [0.0; 3];
            let mut gv = [0.0; 3];
            let mut gw = [0.0; 3];
            for k in 0..3 {
                gu[k] = scale * (a[k] - ua * n[k]);
                gv[k] = scale * (b[k] - va * n[k]);
                gw[k] = n[k] / na;
            }
            let c = [cx, cy, focal];
            let m = [[gu[0], gv[0], gw[0]], [-gu[1], -gv[1], -gw[1]], [dot(gu, c), dot(gv, c), dot(gw, c)]];
            (m, (lod_s * focal / d_plane).log2())
        };
        PlaneSetup { m, d_plane, l0, focal, cx, cy, lod_mode, lod_bias, edge_on, polygon_uv, winding, vol: None }
    }

    /// Makes this the setup of `plane` sampling volume `v`: computes [`Self::vol`].
    pub fn set_volume(&mut self, plane: &PlaneSpec, v: &VolumeSpec) {
        let mut m = [[0.0; 4]; 3];
        if !self.edge_on {
            let n = cross(plane.u_axis, plane.v_axis);
            let na = dot(n, plane.anchor);
            let c = [self.cx, self.cy, self.focal];
            for (a, (&e, &s)) in v.axes.iter().zip(&v.voxels_per_unit).enumerate() {
                let eo = dot(e, v.origin) / na;
                let g = [s * (e[0] - eo * n[0]), s * (e[1] - eo * n[1]), s * (e[2] - eo * n[2])];
                m[0][a] = g[0];
                m[1][a] = -g[1];
                m[2][a] = dot(g, c);
            }
            for (row, src) in m.iter_mut().zip(&self.m) {
                row[3] = src[2];
            }
        }
        self.vol = Some(m);
    }

    /// `[UW, VW, RW, W]` at pixel `(i, j)` of a volume plane (zeros on a 2-D plane).
    #[inline]
    pub fn uvrw(&self, i: f64, j: f64) -> [f64; 4] {
        let m = self.vol.unwrap_or_default();
        let col = |c: usize| i * m[0][c] + j * m[1][c] + m[2][c];
        [col(0), col(1), col(2), col(3)]
    }

    /// Eq. 1: `[UW, VW, W]` at pixel `(i, j)` (pixel indices; fractional values address
    /// points inside the pixel, `(i, j)` itself is the pixel centre).
    #[inline]
    pub fn uvw(&self, i: f64, j: f64) -> [f64; 3] {
        let m = &self.m;
        [i * m[0][0] + j * m[1][0] + m[2][0], i * m[0][1] + j * m[1][1] + m[2][1], i * m[0][2] + j * m[1][2] + m[2][2]]
    }

    /// The centre ray `d(i, j) = (i + cx, cy - j, f)` (not normalised).
    #[inline]
    pub fn ray(&self, i: f64, j: f64) -> [f64; 3] {
        [i + self.cx, self.cy - j, self.focal]
    }

    /// `log2(|d(i,j)|^2 / f^2)`: `lod_exact - lod_z2` at pixel `(i, j)`.
    #[inline]
    pub fn lod_correction(&self, i: f64, j: f64) -> f64 {
        let d = self.ray(i, j);
        (dot(d, d) / (self.focal * self.focal)).log2()
    }

    /// The paper's form `L0 - 2*log2(W)`, without bias.
    #[inline]
    pub fn lod_z2(&self, w: f64) -> f64 {
        self.l0 - 2.0 * w.log2()
    }

    /// The exact (D^2) form at pixel (i, j) with `W` from [`Self::uvw`], without bias.
    #[inline]
    pub fn lod_exact(&self, i: f64, j: f64, w: f64) -> f64 {
        self.lod_z2(w) + self.lod_correction(i, j)
    }

    /// The LOD the scene selects (`lod_mode`) plus `lod_bias`.
    #[inline]
    pub fn lod(&self, i: f64, j: f64, w: f64) -> f64 {
        let base = match self.lod_mode {
            LodMode::Exact => self.lod_exact(i, j, w),
            LodMode::Z2 => self.lod_z2(w),
        };
        base + self.lod_bias
    }

    /// Point-in-convex-polygon test in level-0 texel coordinates; points on an edge are
    /// inside.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        let p = &self.polygon_uv;
        let n = p.len();
        if n < 3 {
            return false;
        }
        for k in 0..n {
            let a = p[k];
            let b = p[(k + 1) % n];
            let c = (b[0] - a[0]) * (v - a[1]) - (b[1] - a[1]) * (u - a[0]);
            if c * self.winding < 0.0 {
                return false;
            }
        }
        true
    }
}

/// The LOD's texel scale of a general affine map (module docs): the largest singular
/// value of the 2x2 Jacobian `J = [[au.U, au.V], [av.U, av.V]]` (level-0 texels per unit
/// length along the most stretched in-plane direction; `U`, `V` orthonormal in-plane).
/// For `au = s*U`, `av = s*V` it is `s`.
pub fn lod_scale(u: [f64; 3], v: [f64; 3], au: [f64; 3], av: [f64; 3]) -> f64 {
    let (a, b, c, d) = (dot(au, u), dot(au, v), dot(av, u), dot(av, v));
    let t = a * a + b * b + c * c + d * d;
    let det = a * d - b * c;
    let disc = (t * t - 4.0 * det * det).max(0.0).sqrt();
    ((t + disc) / 2.0).sqrt()
}

/// Twice the signed area of a 2-D polygon (positive when counter-clockwise).
pub(crate) fn signed_area2(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let mut a = 0.0;
    for k in 0..n {
        let p0 = p[k];
        let p1 = p[(k + 1) % n];
        a += p0[0] * p1[1] - p1[0] * p0[1];
    }
    a
}
