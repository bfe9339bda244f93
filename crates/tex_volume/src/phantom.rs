//! The 3-D Shepp-Logan head phantom, computed (no download): a volume whose every voxel
//! is known exactly, so a renderer's errors can be told from the data's.
//!
//! **Which phantom.** The geometry is the 10-ellipsoid 3-D phantom of Kak & Slaney,
//! *Principles of Computerized Tomographic Imaging* (1988), table 3.2, with the
//! corrections of the book's published errata (ellipsoid e has `C = 0.50`, g and h sit at
//! `y0 = -0.65`, ellipsoid i has `A = 0.056`), as every current implementation uses it.
//! The densities are not the book's (skull 2.0, brain 1.02, features +-0.02: 8 bits would
//! show the skull and nothing inside) but the high-contrast "modified" values: Toft's
//! skull 1.0 / brain 0.2 / ventricles 0.0 (*The Radon Transform*, 1996), with the small
//! features' book values scaled by ten so each keeps its sign; this is the 3-D variant of
//! Yu, Ye & Wang, "Katsevich-type algorithms for variable radius spiral cone-beam CT",
//! Proc. SPIE 5535 (2004), the default of several tomography packages.
//!
//! | | x0 | y0 | z0 | A | B | C | phi (deg) | book density | used density |
//! |---|---|---|---|---|---|---|---|---|---|
//! | a | 0 | 0 | 0 | 0.69 | 0.92 | 0.90 | 0 | 2.00 | 1.0 |
//! | b | 0 | 0 | 0 | 0.6624 | 0.874 | 0.88 | 0 | -0.98 | -0.8 |
//! | c | -0.22 | 0 | -0.25 | 0.41 | 0.16 | 0.21 | 108 | -0.02 | -0.2 |
//! | d | 0.22 | 0 | -0.25 | 0.31 | 0.11 | 0.22 | 72 | -0.02 | -0.2 |
//! | e | 0 | 0.35 | -0.25 | 0.21 | 0.25 | 0.50 | 0 | 0.02 | 0.2 |
//! | f | 0 | 0.10 | -0.25 | 0.046 | 0.046 | 0.046 | 0 | 0.02 | 0.2 |
//! | g | -0.08 | -0.65 | -0.25 | 0.046 | 0.023 | 0.02 | 0 | 0.01 | 0.1 |
//! | h | 0.06 | -0.65 | -0.25 | 0.046 | 0.023 | 0.02 | 90 | 0.01 | 0.1 |
//! | i | 0.06 | -0.105 | 0.625 | 0.056 | 0.04 | 0.10 | 90 | 0.02 | 0.2 |
//! | j | 0 | 0.10 | 0.625 | 0.056 | 0.056 | 0.10 | 0 | -0.02 | -0.2 |
//!
//! A point `p` is inside an ellipsoid when, with `d = p - (x0, y0, z0)` and `phi` the
//! rotation of the ellipsoid about the z axis, `x' = d.x cos phi + d.y sin phi`,
//! `y' = -d.x sin phi + d.y cos phi`: `(x'/A)^2 + (y'/B)^2 + (d.z/C)^2 <= 1`.
//!
//! Because the big ellipsoids are centred and the small ones are not (c and d differ in
//! size, g, h and i are off-centre), the phantom is **not** mirror-symmetric about
//! `x = 0`; only the slices that cut none of c, d, g, h, i are
//! (`z` outside `[-0.47, -0.03]` and `[0.525, 0.725]`).

use crate::volume::{ClassTable, Volume, VolumeError};

/// One ellipsoid of the table: centre, semi-axes, rotation about z in degrees, and the
/// density in tenths, so that sums of densities are exact integers (a voxel whose
/// density is 0.3 must give the same 8-bit value whatever order the sum is taken in).
struct Ellipsoid {
    centre: [f64; 3],
    axes: [f64; 3],
    phi_deg: f64,
    tenths: i32,
}

const fn e(centre: [f64; 3], axes: [f64; 3], phi_deg: f64, tenths: i32) -> Ellipsoid {
    Ellipsoid { centre, axes, phi_deg, tenths }
}

/// The table of the module documentation, rows a to j.
const ELLIPSOIDS: [Ellipsoid; 10] = [
    e([0.0, 0.0, 0.0], [0.69, 0.92, 0.90], 0.0, 10),
    e([0.0, 0.0, 0.0], [0.6624, 0.874, 0.88], 0.0, -8),
    e([-0.22, 0.0, -0.25], [0.41, 0.16, 0.21], 108.0, -2),
    e([0.22, 0.0, -0.25], [0.31, 0.11, 0.22], 72.0, -2),
    e([0.0, 0.35, -0.25], [0.21, 0.25, 0.50], 0.0, 2),
    e([0.0, 0.10, -0.25], [0.046, 0.046, 0.046], 0.0, 2),
    e([-0.08, -0.65, -0.25], [0.046, 0.023, 0.02], 0.0, 1),
    e([0.06, -0.65, -0.25], [0.046, 0.023, 0.02], 90.0, 1),
    e([0.06, -0.105, 0.625], [0.056, 0.04, 0.10], 90.0, 2),
    e([0.0, 0.10, 0.625], [0.056, 0.056, 0.10], 0.0, -2),
];

/// Centre of voxel `i` of `n` along an axis, in the object's `[-1, 1]`:
/// `(i + 0.5) / n * 2 - 1`, computed as `(2i + 1 - n) / n` so that the numerator is an
/// exact integer and voxels `i` and `n - 1 - i` land on exactly opposite coordinates (the
/// symmetry of the centred ellipsoids then holds bit for bit).
fn centre(i: u32, n: u32) -> f64 {
    (2.0 * f64::from(i) + 1.0 - f64::from(n)) / f64::from(n)
}

/// The voxel indices along an axis whose centres may lie in `[lo, hi]`: a superset (one
/// voxel of margin each side), as only the exact inside test decides.
fn index_range(lo: f64, hi: f64, n: u32) -> std::ops::Range<u32> {
    // c = (2i + 1 - n) / n  <=>  i = (c n + n - 1) / 2
    let to_i = |c: f64| (c * f64::from(n) + f64::from(n) - 1.0) / 2.0;
    let first = (to_i(lo).floor() - 1.0).max(0.0);
    let last = (to_i(hi).ceil() + 1.0).min(f64::from(n) - 1.0);
    if last < first {
        return 0..0;
    }
    first as u32..last as u32 + 1
}

/// The 8-bit value of a density given in tenths: `round_half_up(255 * d)` with `d`
/// clamped to `[0, 1]` (the phantom's range: outside 0, skull 1.0), in integers so that
/// the ties (`d = 0.1` is 25.5) round up exactly: 0.1 -> 26, 0.2 -> 51, 0.3 -> 77,
/// 0.4 -> 102, 0.6 -> 153, 1.0 -> 255.
fn to_u8(tenths: i32) -> u8 {
    let t = tenths.clamp(0, 10);
    ((255 * t + 5) / 10) as u8
}

/// The phantom sampled at the voxel centres of a `n[0] x n[1] x n[2]` grid spanning the
/// cube `[-1, 1]^3` (x fastest; the cube is stretched to the grid, so non-cubic dims
/// give a squashed head), as 8-bit scalars (see [`to_u8`]) with the grey table
/// ([`ClassTable::grey`]: the scalars themselves are what a test compares, and a scene
/// that wants colours supplies its own table).
///
/// Each ellipsoid is only tested on the voxels of its bounding box, which keeps a
/// 256^3 phantom fast; the result is the same as testing every voxel.
pub fn shepp_logan(n: [u32; 3]) -> Result<Volume, VolumeError> {
    if n.iter().any(|&s| s == 0 || s > crate::volume::MAX_SIDE) {
        // Let Volume give the error naming the axis, before allocating anything.
        return Volume::new_scalar(n, &[], ClassTable::grey());
    }
    let [nx, ny, nz] = n;
    let (ux, uy) = (nx as usize, ny as usize);
    let mut tenths = vec![0i32; ux * uy * nz as usize];
    for el in &ELLIPSOIDS {
        let (s, c) = el.phi_deg.to_radians().sin_cos();
        // Half-extents in x and y of the ellipse rotated by phi: sqrt((A c)^2 + (B s)^2)
        // and sqrt((A s)^2 + (B c)^2); index_range widens them by a voxel each side.
        let [a, b, cz] = el.axes;
        let hx = (a * c).hypot(b * s);
        let hy = (a * s).hypot(b * c);
        let [x0, y0, z0] = el.centre;
        let rx = index_range(x0 - hx, x0 + hx, nx);
        let ry = index_range(y0 - hy, y0 + hy, ny);
        let rz = index_range(z0 - cz, z0 + cz, nz);
        for z in rz {
            let dz = (centre(z, nz) - z0) / cz;
            for y in ry.clone() {
                let dy = centre(y, ny) - y0;
                let row = (z as usize * uy + y as usize) * ux;
                for x in rx.clone() {
                    let dx = centre(x, nx) - x0;
                    let xr = (dx * c + dy * s) / a;
                    let yr = (-dx * s + dy * c) / b;
                    if xr * xr + yr * yr + dz * dz <= 1.0 {
                        tenths[row + x as usize] += el.tenths;
                    }
                }
            }
        }
    }
    let values: Vec<u8> = tenths.into_iter().map(to_u8).collect();
    Volume::new_scalar(n, &values, ClassTable::grey())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct definition: every ellipsoid tested on the one point.
    fn density_tenths_at(p: [f64; 3]) -> i32 {
        let mut t = 0;
        for el in &ELLIPSOIDS {
            let (s, c) = el.phi_deg.to_radians().sin_cos();
            let d = [0, 1, 2].map(|k| p[k] - el.centre[k]);
            let xr = (d[0] * c + d[1] * s) / el.axes[0];
            let yr = (-d[0] * s + d[1] * c) / el.axes[1];
            let zr = d[2] / el.axes[2];
            if xr * xr + yr * yr + zr * zr <= 1.0 {
                t += el.tenths;
            }
        }
        t
    }

    #[test]
    fn the_value_map_rounds_ties_up_and_clamps() {
        assert_eq!([-3, 0, 1, 2, 3, 4, 6, 10, 12].map(to_u8), [0, 0, 26, 51, 77, 102, 153, 255, 255]);
    }

    #[test]
    fn outside_the_skull_is_zero_and_the_skull_is_bright() {
        let v = shepp_logan([32, 32, 32]).unwrap();
        for (x, y, z) in [(0, 0, 0), (31, 31, 31), (0, 16, 16), (31, 16, 16), (16, 0, 16), (16, 16, 0), (16, 16, 31)] {
            assert_eq!(v.scalar_at(x, y, z), Some(0), "({x}, {y}, {z})");
        }
        // Along the x axis through the centre: 0 outside, 255 in the skull's shell (x
        // between 0.6624 and 0.69: voxel centre 0.6640625 at n = 128), 51 in the brain.
        let v = shepp_logan([128, 1, 1]).unwrap();
        let at = |x| v.scalar_at(x, 0, 0).unwrap();
        assert_eq!(centre(106, 128), 0.6640625);
        assert_eq!((at(127), at(106), at(100), at(64)), (0, 255, 51, 51));
    }

    #[test]
    fn the_centre_voxel_is_brain_matter_as_the_table_gives() {
        // At the origin only a (1.0) and b (-0.8) contain the point: 0.2 -> 51.
        assert_eq!(density_tenths_at([0.0; 3]), 2);
        for n in [1, 3, 65] {
            let v = shepp_logan([n; 3]).unwrap();
            assert_eq!(centre(n / 2, n), 0.0);
            assert_eq!(v.scalar_at(n / 2, n / 2, n / 2), Some(51), "n = {n}");
        }
        let v = shepp_logan([1, 1, 1]).unwrap();
        assert_eq!((v.dims(), v.sides(), v.scalar_at(0, 0, 0)), ([1, 1, 1], [1, 1, 1], Some(51)));
    }

    #[test]
    fn matches_the_direct_definition_on_every_voxel() {
        // The bounding-box shortcut must not lose a voxel: compare with the plain sum over
        // all ellipsoids, on a grid fine enough to resolve the small ones.
        let n = [40, 48, 56];
        let v = shepp_logan(n).unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let t = density_tenths_at([centre(x, n[0]), centre(y, n[1]), centre(z, n[2])]);
                    assert_eq!(v.scalar_at(x, y, z), Some(to_u8(t)), "({x}, {y}, {z})");
                    seen.insert(t);
                }
            }
        }
        // Air, brain, skull, ventricles, and the brighter features all appear.
        for t in [0, 2, 10, 4] {
            assert!(seen.contains(&t), "density {t} tenths missing from {seen:?}");
        }
    }

    #[test]
    fn mirror_symmetric_about_x_only_where_no_asymmetric_ellipsoid_reaches() {
        let n = [64, 64, 64];
        let v = shepp_logan(n).unwrap();
        let s = |x, y, z| v.scalar_at(x, y, z).unwrap();
        let mut asymmetric_voxels = 0;
        for z in 0..n[2] {
            let zc = centre(z, n[2]);
            let clear = !(-0.48..=-0.02).contains(&zc) && !(0.52..=0.73).contains(&zc);
            for y in 0..n[1] {
                for x in 0..n[0] / 2 {
                    let (a, b) = (s(x, y, z), s(n[0] - 1 - x, y, z));
                    if clear {
                        assert_eq!(a, b, "slice z = {z} ({zc}) should be symmetric at x = {x}, y = {y}");
                    } else if a != b {
                        asymmetric_voxels += 1;
                    }
                }
            }
        }
        // Ventricles c and d differ in size: the phantom as a whole is not symmetric.
        assert!(asymmetric_voxels > 100, "{asymmetric_voxels}");
    }

    #[test]
    fn non_power_of_two_dims_are_padded_with_zeros() {
        let v = shepp_logan([5, 7, 3]).unwrap();
        assert_eq!((v.dims(), v.sides()), ([5, 7, 3], [8, 8, 4]));
        assert_eq!(v.scalar_at(2, 3, 1), Some(51));
        for (x, y, z) in [(5, 3, 1), (7, 7, 3), (2, 7, 1), (2, 3, 3)] {
            assert_eq!(v.scalar_at(x, y, z), Some(0));
        }
        assert!(v.is_scalar() && v.table() == Some(&ClassTable::grey()));
    }

    #[test]
    fn deterministic_and_bad_sizes_are_errors() {
        assert_eq!(shepp_logan([17, 9, 12]).unwrap(), shepp_logan([17, 9, 12]).unwrap());
        let e = shepp_logan([4, 0, 4]).unwrap_err().to_string();
        assert!(e.contains("side y is 0"), "{e}");
        let e = shepp_logan([513, 4, 4]).unwrap_err().to_string();
        assert!(e.contains("side x is 513"), "{e}");
    }
}
