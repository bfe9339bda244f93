//! The mappings of a texture object in f64 (docs/ARCHITECTURE.md 16.1, BRIEF.md "Free
//! forms and volumes"): model space `(X, Y, Z)` of the texture object to texture space
//! `(U, V, W)`, in the sound forms the project builds and in the forms the paper prints.

use serde::{Deserialize, Serialize};

/// How a texture object parametrises space.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mapping {
    /// `U = (1+X)/2, V = (1+Y)/2, W = (1+Z)/2`: the cube `[-1, 1]^3` onto `[0, 1]^3`.
    #[default]
    Linear = 0,
    /// About the Z axis: `U` the turn of `(X, Y)`, `V = (1+Z)/2` along the axis, `W` the
    /// distance from the axis.
    Cylindrical = 1,
    /// About the origin: `U` the turn of `(X, Y)`, `V` the polar angle from +Z over the full
    /// half turn, `W` the distance from the origin.
    Spherical = 2,
}

impl Mapping {
    /// The 2-bit code of the unit's `mode_i` (3 is taken as linear).
    pub fn from_code(c: u32) -> Mapping {
        match c & 3 {
            1 => Mapping::Cylindrical,
            2 => Mapping::Spherical,
            _ => Mapping::Linear,
        }
    }
}

/// `atan2(y, x)` in turns, in `[0, 1)` (`0` at `x = y = 0`, where every turn is the same
/// point: the axis of a cylinder, the poles of a sphere).
pub fn turn(y: f64, x: f64) -> f64 {
    let t = y.atan2(x) / std::f64::consts::TAU;
    let t = if t < 0.0 { t + 1.0 } else { t };
    // atan2 of (-0, negative x) is -pi: t + 1 rounds to 1.0 for the tiniest negative t.
    if t >= 1.0 {
        0.0
    } else {
        t
    }
}

/// The sound mapping (what the unit computes, in f64): `U` by atan2 over the full turn,
/// the cylinder's `V` along its axis, the sphere's `V = theta / pi` over the full half
/// turn, `theta` the angle from +Z.
pub fn map(m: Mapping, p: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = p;
    match m {
        Mapping::Linear => [(1.0 + x) / 2.0, (1.0 + y) / 2.0, (1.0 + z) / 2.0],
        Mapping::Cylindrical => [turn(y, x), (1.0 + z) / 2.0, x.hypot(y)],
        Mapping::Spherical => {
            let rho = x.hypot(y);
            [turn(y, x), rho.atan2(z) / std::f64::consts::PI, rho.hypot(z)]
        }
    }
}

/// The forms as printed (BRIEF.md): `U = atan(Y/X)/(2 pi)` (half a turn, a division by
/// zero at X = 0), the cylinder's `V = (1+Y)/2`, the sphere's
/// `V = atan(sqrt(X^2+Y^2)/Z)/(2 pi)` (a quarter turn at most). Kept for the hard cases:
/// they show why the sound forms are built.
pub fn map_printed(m: Mapping, p: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = p;
    let tau = std::f64::consts::TAU;
    match m {
        Mapping::Linear => map(m, p),
        Mapping::Cylindrical => [(y / x).atan() / tau, (1.0 + y) / 2.0, x.hypot(y)],
        Mapping::Spherical => {
            let rho = x.hypot(y);
            [(y / x).atan() / tau, (rho / z).atan() / tau, rho.hypot(z)]
        }
    }
}

/// The distance from `a` to `b` on a circle of circumference 1 (U wraps at the seam).
pub fn turn_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sound_forms_cover_the_full_turn_and_half_turn() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        // The four axes and the diagonals of the XY plane: U = k/8 turns.
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::TAU / 8.0;
            let [u, v, w] = map(Mapping::Cylindrical, [2.0 * a.cos(), 2.0 * a.sin(), 0.5]);
            assert!((u - k as f64 / 8.0).abs() < 1e-15, "k={k}: u={u}");
            assert_eq!(v, 0.75);
            assert!((w - 2.0).abs() < 1e-15);
        }
        // Sphere: +Z pole V = 0, equator 1/2, -Z pole 1.
        assert_eq!(map(Mapping::Spherical, [0.0, 0.0, 3.0]), [0.0, 0.0, 3.0]);
        let e = map(Mapping::Spherical, [s, s, 0.0]);
        assert!((e[0] - 0.125).abs() < 1e-15 && (e[1] - 0.5).abs() < 1e-15 && (e[2] - 1.0).abs() < 1e-15);
        assert_eq!(map(Mapping::Spherical, [0.0, 0.0, -1.0]), [0.0, 1.0, 1.0]);
        assert_eq!(map(Mapping::Linear, [-1.0, 1.0, 0.0]), [0.0, 1.0, 0.5]);
    }

    #[test]
    fn the_seam_is_continuous_on_the_circle() {
        // Just above and just below the -X axis: U near 1/2 on both sides; just above and
        // below +X: U near 0 and near 1, one texel apart on a wrapped texture.
        for eps in [1e-3, 1e-9] {
            assert!(turn_distance(turn(eps, -1.0), turn(-eps, -1.0)) < eps);
            assert!(turn_distance(turn(eps, 1.0), turn(-eps, 1.0)) < eps);
            assert!(turn(-eps, 1.0) > 0.99);
        }
        assert_eq!(turn(0.0, 0.0), 0.0);
        assert_eq!(turn(-0.0, -1.0), 0.5);
        assert_eq!(turn(-1e-300, 1.0), 0.0);
    }

    #[test]
    fn the_printed_forms_fail_where_the_brief_says() {
        // Half a turn: opposite points get the same U.
        let a = map_printed(Mapping::Cylindrical, [1.0, 1.0, 0.0])[0];
        let b = map_printed(Mapping::Cylindrical, [-1.0, -1.0, 0.0])[0];
        assert_eq!(a, b);
        // X = 0: atan(inf) is a quarter turn for +Y and -Y alike... and 0/0 is NaN.
        assert!(map_printed(Mapping::Cylindrical, [0.0, 0.0, 0.0])[0].is_nan());
        // The sphere's printed V spans a quarter of [0, 1] and folds the south half back.
        let north = map_printed(Mapping::Spherical, [1.0, 0.0, 1e-12])[1];
        let south = map_printed(Mapping::Spherical, [1.0, 0.0, -1e-12])[1];
        assert!((north - 0.25).abs() < 1e-9 && (south + 0.25).abs() < 1e-9);
        // The printed cylinder's V runs across the axis (Y), not along it (Z).
        assert_eq!(map_printed(Mapping::Cylindrical, [1.0, 0.0, 0.9])[1], 0.5);
    }
}
