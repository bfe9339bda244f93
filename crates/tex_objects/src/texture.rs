//! Texture objects (section 5): "an object that modifies the properties of another object
//! and is not itself displayed". One names a mapping (section 16's linear, cylindrical or
//! spherical parametrisation), its frame in the textured object's model space, and the
//! size of the array it addresses; it turns a hit's model point into texel coordinates
//! and a level of detail.
//!
//! # The LOD of a curved surface
//! - **Voxel rule** (what the subdivision knows without more work): the pixel's voxel has
//!   edge `s = z / f` in world units at depth `z`; its footprint on the texture is `s`
//!   times the largest stretch of the map (texels per world unit) over the surface's
//!   tangent plane, and `LOD = log2` of that. It ignores how obliquely the pixel sees the
//!   surface.
//! - **Exact footprint** (ray differentials): the next pixel's rays in x and in y meet the
//!   tangent plane at `dP_x`, `dP_y` from the hit; `LOD = log2(max(|J dP_x|, |J dP_y|))`,
//!   `J` the map's Jacobian in texels: the rule eq. 3 applies to planes, on the tangent
//!   plane. At a grazing angle `theta` (between the normal and the ray) the footprint
//!   stretches by `1 / cos(theta)` along the slope, so the voxel rule is lower by up to
//!   `log2(1 / cos(theta))` levels (sharper, and aliased, at the silhouette).

use crate::quadric::{dot, normalise, Affine};
use crate::render::{Hit, View};
use tex_mapping::reference::{map, Mapping};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureObject {
    /// The texture object's frame in the textured object's model space: a model point `p`
    /// is mapped at `frame.to_model(p)`.
    pub frame: Affine,
    pub mapping: Mapping,
    /// Level-0 texels along U, V and W (W: slices of a 3-D texture; 1 for a 2-D one).
    pub texels: [f64; 3],
}

impl TextureObject {
    /// `(U, V, W)` of a model point, in `[0, 1]` on the texture (U wraps).
    pub fn coords(&self, model: [f64; 3]) -> [f64; 3] {
        map(self.mapping, self.frame.to_model(model))
    }

    /// The Jacobian of the texel coordinates with respect to world position at `hit`
    /// (columns: d/dx, d/dy, d/dz), by central differences a thousandth of a voxel apart;
    /// U's difference is taken across the seam the short way.
    fn jacobian(&self, hit: &Hit, object: &Affine, step: f64) -> [[f64; 3]; 3] {
        let mut j = [[0.0; 3]; 3];
        for a in 0..3 {
            let mut p = hit.point;
            let mut m = hit.point;
            p[a] += step;
            m[a] -= step;
            let (cp, cm) = (self.coords(object.to_model(p)), self.coords(object.to_model(m)));
            for r in 0..3 {
                let mut d = cp[r] - cm[r];
                if r == 0 && self.mapping != Mapping::Linear {
                    d -= d.round();
                }
                j[r][a] = d * self.texels[r] / (2.0 * step);
            }
        }
        j
    }

    /// The voxel rule of the module docs; `focal` in pixels, `object` the textured object's
    /// transform.
    pub fn voxel_lod(&self, hit: &Hit, object: &Affine, focal: f64) -> f64 {
        let s = hit.z / focal;
        let j = self.jacobian(hit, object, s * 1e-3);
        let n = normalise(hit.normal);
        // Two tangent directions, orthonormal.
        let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let t1 = normalise(cross(n, helper));
        let t2 = cross(n, t1);
        let (a, b) = (apply(&j, t1), apply(&j, t2));
        // Largest singular value of [a b]: the root of the Gram matrix's larger eigenvalue.
        let (p, q, r) = (dot(a, a), dot(a, b), dot(b, b));
        let big = 0.5 * (p + r) + (0.25 * (p - r) * (p - r) + q * q).sqrt();
        (s * big.sqrt()).log2()
    }

    /// The exact footprint of the module docs: the rays of the pixels right of and below
    /// pixel `(i, j)` (whose hit this is) on the tangent plane at the hit.
    pub fn exact_lod(&self, hit: &Hit, object: &Affine, view: &View, i: u32, j: u32) -> f64 {
        let f = view.focal();
        let jac = self.jacobian(hit, object, hit.z / f * 1e-3);
        let d = view.ray(i, j);
        let n = normalise(hit.normal);
        let on_plane = |d: [f64; 3]| {
            let t = dot(n, hit.point) / dot(n, d);
            [t * d[0] - hit.point[0], t * d[1] - hit.point[1], t * d[2] - hit.point[2]]
        };
        let (dx, dy) = (on_plane([d[0] + 1.0 / f, d[1], 1.0]), on_plane([d[0], d[1] - 1.0 / f, 1.0]));
        let (a, b) = (apply(&jac, dx), apply(&jac, dy));
        dot(a, a).max(dot(b, b)).sqrt().log2()
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn apply(j: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| j[r][0] * v[0] + j[r][1] * v[1] + j[r][2] * v[2])
}
