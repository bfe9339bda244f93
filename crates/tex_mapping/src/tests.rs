use super::*;
use proptest::prelude::*;
use reference::{map, turn_distance};

fn cfg() -> MapConfig {
    MapConfig::default()
}

/// The fixed-point result's error against the f64 mapping of the same (quantised) point:
/// U on the circle (turns), V and W plainly.
fn errors(c: &MapConfig, m: Mapping, p: [f64; 3]) -> [f64; 3] {
    let inp = MapIn::quantise(c, m, p).unwrap();
    let q = inp.p.map(|x| x as f64 / 2f64.powi(c.in_frac as i32));
    let want = map(m, q);
    let got = map_fixed_f64(c, &inp);
    let du = if m == Mapping::Linear { (got[0] - want[0]).abs() } else { turn_distance(got[0], want[0]) };
    [du, (got[1] - want[1]).abs(), (got[2] - want[2]).abs()]
}

/// Max errors over `n` random points with `rmin <= |p| < 7.9` (and, for the turn of U,
/// `|(X, Y)| >= rmin`).
fn max_errors(c: &MapConfig, m: Mapping, n: usize, rmin: f64, seed: u64) -> [f64; 3] {
    let mut rng = tex_sim::SplitMix64::new(seed);
    let mut worst = [0.0f64; 3];
    let mut k = 0;
    while k < n {
        let p: [f64; 3] = std::array::from_fn(|_| (rng.below(1 << 24) as f64 / (1u64 << 24) as f64 - 0.5) * 11.0);
        let r = p[0].hypot(p[1]);
        if r < rmin || r.hypot(p[2]) >= 7.9 {
            continue;
        }
        for (w, e) in worst.iter_mut().zip(errors(c, m, p)) {
            *w = w.max(e);
        }
        k += 1;
    }
    worst
}

#[test]
fn linear_is_exact() {
    let c = cfg();
    let mut rng = tex_sim::SplitMix64::new(3);
    for _ in 0..10_000 {
        let p = [0; 3].map(|_: i64| rng.bits(c.in_bits) as i64);
        let got = map_fixed(&c, &MapIn { p, mode: 0 });
        for (g, x) in got.iter().zip(p) {
            let x = sext(x as i128, c.in_bits) as i64;
            // (1 + X) / 2 with out_frac fraction bits: exact.
            assert_eq!(*g, ((1i64 << c.in_frac) + x) << (c.out_frac - c.in_frac - 1));
        }
    }
}

#[test]
fn cylindrical_and_spherical_meet_their_bounds() {
    let c = cfg();
    // Measured at the commit that added the test (default config, 20 iterations):
    // printed by `cargo test -p tex_mapping -- --nocapture`.
    for (m, bound) in [(Mapping::Cylindrical, [3.5e-7, 0.0, 3.2e-7]), (Mapping::Spherical, [3.5e-7, 6.7e-7, 5.9e-7])] {
        let e = max_errors(&c, m, 50_000, 1.0 / 16.0, 5);
        println!("{m:?}: max |dU| {:.3e} turn, |dV| {:.3e}, |dW| {:.3e}", e[0], e[1], e[2]);
        for a in 0..3 {
            assert!(e[a] <= bound[a], "{m:?} axis {a}: {} > {}", e[a], bound[a]);
        }
    }
}

#[test]
fn the_poles_and_the_axis_are_defined() {
    let c = cfg();
    // A vector of length r carries an angle error of about 2^-F / r on top of the
    // iterations' (the unit does not normalise): at the poles |Z| >= 1/64 is within 1e-6.
    for z in [-7.5, -1.0, -1.0 / 64.0, 0.0, 1.0 / 64.0, 1.0, 7.5] {
        let cy = MapIn::quantise(&c, Mapping::Cylindrical, [0.0, 0.0, z]).unwrap();
        let [_, v, w] = map_fixed_f64(&c, &cy);
        assert_eq!(v, (1.0 + cy.p[2] as f64 / 2f64.powi(c.in_frac as i32)) / 2.0);
        assert!(w.abs() < 1e-6, "on the axis W = {w}");
        let sp = MapIn::quantise(&c, Mapping::Spherical, [0.0, 0.0, z]).unwrap();
        let [_, v, w] = map_fixed_f64(&c, &sp);
        let want = if z > 0.0 {
            0.0
        } else if z < 0.0 {
            1.0
        } else {
            v
        };
        assert!((v - want).abs() < 1e-6, "pole z={z}: V = {v}");
        assert!((-1e-6..=1.0 + 1e-6).contains(&v));
        assert!((w - z.abs()).abs() < 1e-6, "pole z={z}: W = {w}");
    }
}

#[test]
fn the_seam_has_no_crack() {
    // Across the -X axis U runs through 1/2; across +X it wraps from just below 1 to
    // just above 0: on the circle both steps are as small as the points' turn apart.
    let c = cfg();
    for m in [Mapping::Cylindrical, Mapping::Spherical] {
        for x in [-3.0, 3.0] {
            for k in 1..50 {
                let y = k as f64 * 2f64.powi(-(c.in_frac as i32));
                let a = map_fixed_f64(&c, &MapIn::quantise(&c, m, [x, y, 0.5]).unwrap())[0];
                let b = map_fixed_f64(&c, &MapIn::quantise(&c, m, [x, -y, 0.5]).unwrap())[0];
                let want = 2.0 * (y / 3.0).atan() / std::f64::consts::TAU;
                // Two points, each within the U bound of cylindrical_and_spherical_meet_their_bounds.
                assert!((turn_distance(a, b) - want).abs() < 7e-7, "{m:?} x={x} y={y}: {a} {b}");
                assert!((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b));
            }
        }
    }
}

#[test]
fn the_ports_extremes_do_not_overflow() {
    let c = cfg();
    let lo = -(1i64 << (c.in_bits - 1));
    let hi = (1i64 << (c.in_bits - 1)) - 1;
    for m in [Mapping::Cylindrical, Mapping::Spherical] {
        for p in [[lo, lo, lo], [hi, hi, hi], [lo, hi, lo], [hi, lo, hi], [lo, 0, 0], [0, lo, hi]] {
            let inp = MapIn { p, mode: m as u32 };
            let q = p.map(|x| x as f64 / 2f64.powi(c.in_frac as i32));
            let want = map(m, q);
            let got = map_fixed_f64(&c, &inp);
            assert!(turn_distance(got[0], want[0]) < 1e-6, "{m:?} {p:?}: U {} want {}", got[0], want[0]);
            assert!((got[1] - want[1]).abs() < 1e-6, "{m:?} {p:?}: V {} want {}", got[1], want[1]);
            assert!((got[2] - want[2]).abs() < 1e-5, "{m:?} {p:?}: W {} want {}", got[2], want[2]);
        }
    }
}

#[test]
fn configs_are_validated_and_quantise_refuses_nan() {
    assert!(cfg().validate().is_ok());
    for bad in [
        MapConfig { in_frac: 24, ..cfg() },
        MapConfig { out_frac: 20, ..cfg() },
        MapConfig { iters: 0, ..cfg() },
        MapConfig { iters: 28, ..cfg() },
        MapConfig { guard_bits: 0, ..cfg() },
        MapConfig { in_bits: 32, in_frac: 2, out_frac: 32, guard_bits: 8, ..cfg() },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
    assert!(MapIn::quantise(&cfg(), Mapping::Spherical, [f64::NAN, 0.0, 0.0]).is_none());
    assert!(MapIn::quantise(&cfg(), Mapping::Linear, [0.0, f64::INFINITY, 0.0]).is_none());
    let s = MapIn::quantise(&cfg(), Mapping::Linear, [1e9, -1e9, 0.5]).unwrap();
    assert_eq!(s.p, [(1 << 23) - 1, -(1 << 23), 1 << 19]);
}

#[test]
fn the_error_falls_with_the_iterations() {
    let mut last = f64::INFINITY;
    for iters in [8, 12, 16, 20, 24] {
        let c = MapConfig { iters, ..cfg() };
        let e = max_errors(&c, Mapping::Spherical, 5_000, 1.0 / 16.0, 9);
        let worst = e.iter().cloned().fold(0.0, f64::max);
        println!("N = {iters}: max |dU| {:.3e}, |dV| {:.3e}, |dW| {:.3e}", e[0], e[1], e[2]);
        assert!(worst < last, "N = {iters}: {worst} not below {last}");
        last = worst;
    }
}

/// Bounds on the cylinder's U (turns) and W errors at a point whose quantised `(X, Y)` has
/// radius at least `r`, summed from the vectoring CORDIC's error terms. They are derived,
/// not sampled: the property test below draws new points every run, and sampled maxima
/// (3.5e-7 and 3.2e-7 here before) were exceeded in a CI run (3.54e-7 at r = 0.169, the
/// seed in the regression file). The sampled figure is
/// `cylindrical_and_spherical_meet_their_bounds`'s, on fixed points.
///
/// - U: the angle left after N steps, at most the last step's `atan(2^-(N-1))`; the N
///   angle constants, each rounded to nearest (half an F-bit LSB); N - 1 floor shifts of
///   `x` and `y` (step 0's are exact), each moving the vector by under `sqrt 2` LSB and so
///   its angle by under `sqrt 2 2^-F / r` radians (the steps never shorten the vector);
///   the output's rounding to `out_frac` bits, half its LSB.
/// - W: the gain constant's own rounding, `|round(2^g / K) - 2^g / K| 2^-g` times `K r`;
///   the same N - 1 shifts, under `sqrt 2` LSB each on the vector's length, grown by at
///   most K over the later steps and divided by K again; `x` is the length times the cosine
///   of the angle left, `r (1 - cos t) <= r t^2 / 2`; the radius's floor (an F-bit LSB)
///   and the output's rounding.
///
/// Both add `2^-40` for the f64 reference's own rounding.
fn cylinder_bounds(c: &MapConfig, r: f64) -> [f64; 2] {
    let (n, f) = (c.iters as f64, 2f64.powi(-(c.frac() as i32)));
    let half_out = 2f64.powi(-(c.out_frac as i32 + 1));
    let k = cordic_gain(c);
    let g = 2f64.powi(c.gain_bits as i32);
    let shifts = (n - 1.0) * std::f64::consts::SQRT_2 * f;
    // The angle left after the last step (radians).
    let left = 2f64.powi(-(c.iters as i32 - 1)).atan();
    let u = left / std::f64::consts::TAU + n * f / 2.0 + shifts / (std::f64::consts::TAU * r) + half_out;
    let w = k * r * (inv_gain(c) as f64 - g / k).abs() / g
        + shifts * k * (inv_gain(c) as f64 / g)
        + r * left * left / 2.0
        + f
        + half_out;
    [u, w].map(|b| b + 2f64.powi(-40))
}

/// The bounds over 3 million points of the property test's range, half of them at radii
/// below 0.1125, where U's bound is loosest relative to the errors: every error within its
/// bound, and the worst within 2.5x of it, since a bound loose enough to pass a unit with a
/// step fewer is no bound (N = 19 gives U errors up to 6.4e-7 at r = 5.45, against N = 20's
/// bound of 4.1e-7 there, and this test checks that it is caught). Prints the worst error
/// over its bound (docs section 16.4: `cargo test --release -p tex_mapping --
/// --nocapture cylinder_bounds`).
#[test]
fn cylinder_bounds_hold_and_are_near_the_errors() {
    let c = cfg();
    let mut rng = tex_sim::SplitMix64::new(99);
    let mut worst = [0.0f64; 2];
    for k in 0..3_000_000 {
        let a = rng.unit_f64() * std::f64::consts::TAU;
        let r = 0.0625 + rng.unit_f64() * if k % 2 == 0 { 0.05 } else { 5.4375 };
        let z = (rng.unit_f64() - 0.5) * 14.0;
        let e = errors(&c, Mapping::Cylindrical, [r * a.cos(), r * a.sin(), z]);
        let b = cylinder_bounds(&c, r - 2f64.powi(-19));
        assert!(e[0] <= b[0] && e[2] <= b[1], "r {r}, a {a}, z {z}: {e:?} against {b:?}");
        worst[0] = worst[0].max(e[0] / b[0]);
        worst[1] = worst[1].max(e[2] / b[1]);
    }
    for r in [0.0625, 1.0, 5.5] {
        let [u, w] = cylinder_bounds(&c, r - 2f64.powi(-19));
        println!("bounds at r {r}: U {u:.3e} turn, W {w:.3e}");
    }
    println!("worst error / bound over 3 million points: U {:.3}, W {:.3}", worst[0], worst[1]);
    assert!(worst.iter().all(|&w| w > 0.4), "{worst:?}");
    let fewer = MapConfig { iters: c.iters - 1, ..c };
    let worst_fewer = (0..2000)
        .map(|j| {
            let a = j as f64 / 2000.0 * std::f64::consts::TAU;
            errors(&fewer, Mapping::Cylindrical, [5.45 * a.cos(), 5.45 * a.sin(), 0.0])[0]
        })
        .fold(0.0, f64::max);
    let b = cylinder_bounds(&c, 5.45 - 2f64.powi(-19))[0];
    println!("N - 1 steps at r 5.45: U error {worst_fewer:e}, the N-step bound {b:e}");
    assert!(worst_fewer > b, "N - 1 steps: {worst_fewer:e} within {b:e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// On a cylinder of radius >= 1/16 the turn and the radius are within their derived
    /// bounds and a constant V along the axis is exact.
    #[test]
    fn cylinder_error_is_bounded(a in 0.0f64..std::f64::consts::TAU, r in 0.0625f64..5.5, z in -7.0f64..7.0) {
        let c = cfg();
        let e = errors(&c, Mapping::Cylindrical, [r * a.cos(), r * a.sin(), z]);
        // The quantised radius is within 2^-19 of r (each coordinate rounds to 2^-20).
        let [bu, bw] = cylinder_bounds(&c, r - 2f64.powi(-19));
        prop_assert!(e[0] <= bu && e[1] == 0.0 && e[2] <= bw, "{e:?} against {bu:e}, {bw:e}");
    }
}

#[test]
fn tiny_vectors_stay_defined() {
    // One LSB from the pole or the axis: the angle is poorly defined (the fragment covers
    // every turn there) but the results are finite and in range, W within a few LSB.
    let c = cfg();
    let lsb = 2f64.powi(-(c.in_frac as i32));
    for m in [Mapping::Cylindrical, Mapping::Spherical] {
        for p in [[lsb, 0.0, 0.0], [0.0, -lsb, lsb], [-lsb, -lsb, -lsb], [0.0, 0.0, 0.0]] {
            let got = map_fixed_f64(&c, &MapIn::quantise(&c, m, p).unwrap());
            assert!((0.0..=1.0).contains(&got[0]) && (-1e-6..=1.0 + 1e-6).contains(&got[1]), "{m:?} {p:?}: {got:?}");
            assert!(got[2] >= 0.0 && got[2] < 4.0 * lsb, "{m:?} {p:?}: {got:?}");
        }
    }
}
