//! The f64 volume sampler (docs/ARCHITECTURE.md 15.3): what the fixed-point volume path
//! is measured against, so it is plain trilinear filtering with nothing rounded but the
//! classification index.
//!
//! The order of operations follows the 2-D reference (`tex_ref::bilinear`): per slice, x
//! first as `t0 + f * (t1 - t0)`, then y; then slice `z0` (the "fine" quad) blended with
//! slice `z1` by `f_z`. That form returns a voxel exactly when a fraction is 0 and a
//! constant exactly everywhere, which the tests rely on.

use crate::brick::Wrap;
use crate::volume::{Volume, VolumeError, Voxels};

/// One filtered sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The filtered scalar (0..=255, unrounded) of a scalar volume; `None` for RGBT8.
    pub scalar: Option<f64>,
    /// RGBT: the four filtered channels of an RGBT8 volume, or the classification of
    /// the filtered scalar, `table[round_half_up(scalar)]`, as f64.
    pub rgbt: [f64; 4],
}

/// Floor index and fraction of one coordinate in stored voxels: `c - 1/2 = i + f`, `f`
/// in `[0, 1)`, since voxel centres sit at integer + 1/2 as texel centres do in 2-D.
///
/// Meant for finite `c` ([`sample`] rejects the rest). Beyond `+-2^63` the index
/// saturates (`as` conversion) and the fraction is 0; a NaN gives `(0, NaN)`.
pub fn split(c: f64) -> (i64, f64) {
    let cl = c - 0.5;
    let fl = cl.floor();
    (fl as i64, cl - fl)
}

/// The eight voxels a sample at `c` reads (in [`crate::brick::BrickLayout::footprint`]'s
/// order: slice `z0`'s quad x0y0, x1y0, x0y1, x1y1, then slice `z1`'s) and the fractions
/// `[f_x, f_y, f_z]`. Exposed so the fixed-point path can be compared voxel for voxel,
/// not only in the filtered result.
///
/// Non-finite coordinates are an error: no voxel is "nearest" to them, and a silent
/// default would hide a broken scene.
pub fn footprint(vol: &Volume, c: [f64; 3], wrap: [Wrap; 3]) -> Result<([[u32; 3]; 8], [f64; 3]), VolumeError> {
    if let Some(a) = (0..3).find(|&a| !c[a].is_finite()) {
        return Err(VolumeError::Invalid(format!(
            "volume sample at ({}, {}, {}): coordinate {} is not finite",
            c[0],
            c[1],
            c[2],
            ["u", "v", "r"][a]
        )));
    }
    let parts = c.map(split);
    Ok((crate::brick::footprint(vol.sides(), parts.map(|p| p.0), wrap), parts.map(|p| p.1)))
}

fn lerp(a: f64, b: f64, f: f64) -> f64 {
    a + f * (b - a)
}

/// Trilinear blend of eight values in footprint order.
fn trilinear(t: [f64; 8], f: [f64; 3]) -> f64 {
    let slice = |q: &[f64]| {
        let bottom = lerp(q[0], q[1], f[0]);
        let top = lerp(q[2], q[3], f[0]);
        lerp(bottom, top, f[1])
    };
    lerp(slice(&t[..4]), slice(&t[4..]), f[2])
}

/// The classification index of a filtered scalar: round half up, clamped so an f64
/// excursion past 255 (or below 0) still indexes the table.
pub fn class_index(s: f64) -> u8 {
    (s + 0.5).floor().clamp(0.0, 255.0) as u8
}

/// Samples `vol` at `c = [u, v, r]` in stored voxels with per-axis `wrap`
/// (docs/ARCHITECTURE.md 15.3). A scalar volume is filtered as one channel and then
/// classified (post-classification); an RGBT8 volume is filtered per channel.
///
/// # Errors
/// [`VolumeError::Invalid`] for a non-finite coordinate.
pub fn sample(vol: &Volume, c: [f64; 3], wrap: [Wrap; 3]) -> Result<Sample, VolumeError> {
    let (vox, f) = footprint(vol, c, wrap)?;
    let s = vol.sides();
    let index = |v: [u32; 3]| (v[2] as usize * s[1] as usize + v[1] as usize) * s[0] as usize + v[0] as usize;
    Ok(match vol.voxels() {
        Voxels::Scalar8 { values, table } => {
            let sc = trilinear(vox.map(|v| f64::from(values[index(v)])), f);
            Sample { scalar: Some(sc), rgbt: table.get(class_index(sc)).map(f64::from) }
        }
        Voxels::Rgbt8(texels) => {
            let t = vox.map(|v| texels[index(v)]);
            Sample { scalar: None, rgbt: std::array::from_fn(|ch| trilinear(t.map(|x| f64::from(x[ch])), f)) }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brick::{wrap_index, BrickLayout};
    use crate::volume::ClassTable;
    use proptest::prelude::*;

    /// A deterministic, well-mixed byte per position, so tests need no RNG crate.
    fn hash(k: u64, seed: u64) -> u8 {
        let mut z = k.wrapping_add(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) as u8
    }

    /// A table whose entries differ from the grey ramp, so a wrong index shows.
    fn table() -> ClassTable {
        let mut t = ClassTable::grey();
        for (s, e) in t.0.iter_mut().enumerate() {
            *e = [s as u8, 255 - s as u8, (s as u8).wrapping_mul(7), hash(s as u64, 99)];
        }
        t
    }

    fn scalar_volume(dims: [u32; 3], seed: u64) -> Volume {
        let n = dims.iter().product::<u32>() as u64;
        let values: Vec<u8> = (0..n).map(|k| hash(k, seed)).collect();
        Volume::new_scalar(dims, &values, table()).unwrap()
    }

    fn rgbt_volume(dims: [u32; 3], seed: u64) -> Volume {
        let n = dims.iter().product::<u32>() as u64;
        let texels: Vec<[u8; 4]> = (0..n).map(|k| std::array::from_fn(|c| hash(4 * k + c as u64, seed))).collect();
        Volume::new_rgbt(dims, &texels).unwrap()
    }

    /// The four channels (or the scalar alone) of voxel `v`, as f64.
    fn values_at(vol: &Volume, v: [u32; 3]) -> Vec<f64> {
        match vol.scalar_at(v[0], v[1], v[2]) {
            Some(s) => vec![f64::from(s)],
            None => vol.rgbt_at(v[0], v[1], v[2]).map(f64::from).to_vec(),
        }
    }

    /// The filtered channels of a sample: the scalar alone, or RGBT.
    fn filtered(s: &Sample) -> Vec<f64> {
        match s.scalar {
            Some(x) => vec![x],
            None => s.rgbt.to_vec(),
        }
    }

    fn any_wrap() -> impl Strategy<Value = [Wrap; 3]> {
        let w = || prop::sample::select(Wrap::ALL.to_vec());
        (w(), w(), w()).prop_map(|(a, b, c)| [a, b, c])
    }

    fn any_volume() -> impl Strategy<Value = Volume> {
        ([1u32..=6, 1u32..=6, 1u32..=6], any::<u64>(), any::<bool>()).prop_map(|(d, seed, scalar)| {
            if scalar {
                scalar_volume(d, seed)
            } else {
                rgbt_volume(d, seed)
            }
        })
    }

    #[test]
    fn split_puts_voxel_centres_at_half_integers() {
        assert_eq!(split(0.5), (0, 0.0));
        assert_eq!(split(0.0), (-1, 0.5));
        assert_eq!(split(3.75), (3, 0.25));
        assert_eq!(split(-1.25), (-2, 0.25));
        assert_eq!(split(1e300), (i64::MAX, 0.0));
        assert_eq!(split(-1e300), (i64::MIN, 0.0));
    }

    #[test]
    fn non_finite_coordinates_are_errors() {
        let v = scalar_volume([2, 2, 2], 1);
        for (c, axis) in
            [([f64::NAN, 0.0, 0.0], "u"), ([0.0, f64::INFINITY, 0.0], "v"), ([0.0, 0.0, f64::NEG_INFINITY], "r")]
        {
            let e = sample(&v, c, [Wrap::Repeat; 3]).unwrap_err().to_string();
            assert!(e.contains(&format!("coordinate {axis} is not finite")), "{e}");
        }
        // Huge but finite coordinates are defined: the index saturates and wraps.
        for mode in Wrap::ALL {
            assert!(sample(&v, [1e300, -1e300, 1e18], [mode; 3]).is_ok());
        }
    }

    #[test]
    fn voxel_centres_return_the_voxel_exactly() {
        for vol in [scalar_volume([3, 4, 5], 7), rgbt_volume([4, 3, 2], 8), scalar_volume([1, 1, 1], 9)] {
            let s = vol.sides();
            for wrap in [[Wrap::Repeat; 3], [Wrap::Mirror; 3], [Wrap::Clamp; 3]] {
                for z in 0..s[2] {
                    for y in 0..s[1] {
                        for x in 0..s[0] {
                            let c = [x, y, z].map(|i| f64::from(i) + 0.5);
                            let got = sample(&vol, c, wrap).unwrap();
                            assert_eq!(filtered(&got), values_at(&vol, [x, y, z]), "({x}, {y}, {z}) {wrap:?}");
                            assert_eq!(got.rgbt, vol.rgbt_at(x, y, z).map(f64::from));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn footprint_is_the_brick_layouts() {
        let vol = scalar_volume([5, 3, 8], 3);
        let l = BrickLayout::for_volume(&vol, 3).unwrap();
        for k in 0..2000u64 {
            let c = [0, 1, 2].map(|a| f64::from(hash(3 * k + a, 5)) / 255.0 * 24.0 - 8.0);
            let wrap = [0, 1, 2].map(|a| Wrap::ALL[hash(3 * k + a, 6) as usize % 3]);
            let (vox, f) = footprint(&vol, c, wrap).unwrap();
            assert_eq!(vox, l.footprint(c.map(|x| split(x).0), wrap), "{c:?} {wrap:?}");
            assert_eq!(f, c.map(|x| split(x).1));
        }
    }

    #[test]
    fn scalars_are_classified_after_filtering_rounding_half_up() {
        let vol = Volume::new_scalar([2, 1, 1], &[10, 11], table()).unwrap();
        let at = |u: f64| sample(&vol, [u, 0.5, 0.5], [Wrap::Clamp; 3]).unwrap();
        // u = 1.0: halfway between voxel centres 0.5 and 1.5.
        assert_eq!(at(1.0).scalar, Some(10.5));
        assert_eq!(at(1.0).rgbt, table().get(11).map(f64::from));
        assert_eq!(at(0.99).rgbt, table().get(10).map(f64::from));
        assert_eq!(class_index(-1e-12), 0);
        assert_eq!(class_index(255.000_000_1), 255);
    }

    /// At each face of each axis, what each mode reads: a volume that varies along one
    /// axis only, sampled a quarter voxel inside the face, on it and well beyond.
    #[test]
    fn wrap_modes_at_the_faces() {
        let n = 4u32;
        let vals = [40.0, 80.0, 120.0, 200.0];
        for axis in 0..3 {
            let mut dims = [1u32; 3];
            dims[axis] = n;
            let values: Vec<u8> = vals.iter().map(|&v| v as u8).collect();
            let vol = Volume::new_scalar(dims, &values, table()).unwrap();
            let at = |c: f64, mode: Wrap| {
                let mut p = [0.5; 3];
                p[axis] = c;
                let mut w = [Wrap::Clamp; 3];
                w[axis] = mode;
                sample(&vol, p, w).unwrap().scalar.unwrap()
            };
            let mix = |a: f64, b: f64, f: f64| a + f * (b - a);
            let last = vals[3];
            // Low face: c = 0.25 is i = -1, f = 0.75.
            assert_eq!(at(0.25, Wrap::Repeat), mix(last, vals[0], 0.75), "axis {axis}");
            assert_eq!(at(0.25, Wrap::Mirror), vals[0]);
            assert_eq!(at(0.25, Wrap::Clamp), vals[0]);
            // On the low face (c = 0): halfway to the wrapped neighbour.
            assert_eq!(at(0.0, Wrap::Repeat), mix(last, vals[0], 0.5));
            // High face: c = n - 0.25 is i = n - 1, f = 0.25.
            let hi = f64::from(n) - 0.25;
            assert_eq!(at(hi, Wrap::Repeat), mix(last, vals[0], 0.25));
            assert_eq!(at(hi, Wrap::Mirror), last);
            assert_eq!(at(hi, Wrap::Clamp), last);
            // Well beyond: voxel centres of i = -3 and i = n + 1.
            assert_eq!(at(-2.5, Wrap::Repeat), vals[1]);
            assert_eq!(at(-2.5, Wrap::Mirror), vals[2]);
            assert_eq!(at(-2.5, Wrap::Clamp), vals[0]);
            let far = f64::from(n) + 1.5;
            assert_eq!(at(far, Wrap::Repeat), vals[1]);
            assert_eq!(at(far, Wrap::Mirror), vals[2]);
            assert_eq!(at(far, Wrap::Clamp), last);
            // Mirror is symmetric about the low face: c and -c read the same (up to f64 rounding:
            // the two sides blend with f and 1 - f).
            for k in 0..40 {
                let c = f64::from(k) * 0.1;
                let (a, b) = (at(c, Wrap::Mirror), at(-c, Wrap::Mirror));
                assert!((a - b).abs() < 1e-9, "axis {axis} c {c}: {a} vs {b}");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn a_constant_volume_samples_to_itself(
            dims in [1u32..=8, 1u32..=8, 1u32..=8],
            v in any::<[u8; 4]>(),
            c in [-40.0f64..40.0, -40.0f64..40.0, -40.0f64..40.0],
            wrap in any_wrap(),
        ) {
            // Power-of-two sides only: padding would break the constant.
            let dims = dims.map(|d| d.next_power_of_two());
            let n = dims.iter().product::<u32>() as usize;
            let rgbt = sample(&Volume::new_rgbt(dims, &vec![v; n]).unwrap(), c, wrap).unwrap();
            prop_assert_eq!(rgbt.rgbt, v.map(f64::from));
            prop_assert_eq!(rgbt.scalar, None);
            let sc = sample(&Volume::new_scalar(dims, &vec![v[0]; n], table()).unwrap(), c, wrap).unwrap();
            prop_assert_eq!(sc.scalar, Some(f64::from(v[0])));
            prop_assert_eq!(sc.rgbt, table().get(v[0]).map(f64::from));
        }

        #[test]
        fn samples_lie_within_their_eight_voxels(
            vol in any_volume(),
            c in [-20.0f64..20.0, -20.0f64..20.0, -20.0f64..20.0],
            wrap in any_wrap(),
        ) {
            let (vox, _) = footprint(&vol, c, wrap).unwrap();
            let got = filtered(&sample(&vol, c, wrap).unwrap());
            for (ch, &g) in got.iter().enumerate() {
                let vs = vox.map(|v| values_at(&vol, v)[ch]);
                let lo = vs.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = vs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                prop_assert!(g >= lo - 1e-9 && g <= hi + 1e-9, "channel {} = {} outside [{}, {}]", ch, g, lo, hi);
            }
        }

        #[test]
        fn samples_equal_the_direct_trilinear_formula(
            vol in any_volume(),
            c in [-20.0f64..20.0, -20.0f64..20.0, -20.0f64..20.0],
            wrap in any_wrap(),
        ) {
            // Independent of footprint(): floor, wrap and weights written out afresh.
            let s = vol.sides();
            let mut idx = [[0u32; 2]; 3];
            let mut f = [0.0; 3];
            for a in 0..3 {
                let x = c[a] - 0.5;
                let i = x.floor() as i64;
                f[a] = x - x.floor();
                idx[a] = [wrap_index(i, s[a], wrap[a]), wrap_index(i + 1, s[a], wrap[a])];
            }
            let got = filtered(&sample(&vol, c, wrap).unwrap());
            let mut want = vec![0.0; got.len()];
            for (k, &z) in idx[2].iter().enumerate() {
                for (j, &y) in idx[1].iter().enumerate() {
                    for (i, &x) in idx[0].iter().enumerate() {
                        let w = [i, j, k].iter().zip(f).map(|(&b, fa)| if b == 1 { fa } else { 1.0 - fa }).product::<f64>();
                        for (ch, v) in values_at(&vol, [x, y, z]).into_iter().enumerate() {
                            want[ch] += w * v;
                        }
                    }
                }
            }
            for (g, w) in got.iter().zip(&want) {
                prop_assert!((g - w).abs() < 1e-9, "{:?} vs {:?}", got, want);
            }
            if let Some(sc) = sample(&vol, c, wrap).unwrap().scalar {
                let t = vol.table().unwrap().get(class_index(sc)).map(f64::from);
                prop_assert_eq!(sample(&vol, c, wrap).unwrap().rgbt, t);
            }
        }

        #[test]
        fn a_one_slice_volume_is_the_bilinear_of_its_slice(
            nx in 1u32..=6,
            ny in 1u32..=6,
            seed in any::<u64>(),
            scalar in any::<bool>(),
            c in [-20.0f64..20.0, -20.0f64..20.0, -1e6f64..1e6],
            wrap in any_wrap(),
        ) {
            let vol = if scalar { scalar_volume([nx, ny, 1], seed) } else { rgbt_volume([nx, ny, 1], seed) };
            let s = vol.sides();
            let (ix, fx) = split(c[0]);
            let (iy, fy) = split(c[1]);
            let xs = [ix, ix + 1].map(|i| wrap_index(i, s[0], wrap[0]));
            let ys = [iy, iy + 1].map(|i| wrap_index(i, s[1], wrap[1]));
            let got = filtered(&sample(&vol, c, wrap).unwrap());
            for (ch, &g) in got.iter().enumerate() {
                let t = |x: u32, y: u32| values_at(&vol, [x, y, 0])[ch];
                // tex_ref::bilinear's form, exactly.
                let bottom = t(xs[0], ys[0]) + fx * (t(xs[1], ys[0]) - t(xs[0], ys[0]));
                let top = t(xs[0], ys[1]) + fx * (t(xs[1], ys[1]) - t(xs[0], ys[1]));
                prop_assert_eq!(g, bottom + fy * (top - bottom));
            }
        }
    }
}
