//! Free forms (BRIEF.md, "Free forms and volumes"; our reading of the paper's refs. 6-7):
//! a base quadric perturbed by functions of compact support,
//! `F'(X) = F(X) + sum_i f_i R_i(X)`, `R_i = Q_i^3` where `Q_i >= 0` and 0 elsewhere.
//!
//! Each `Q_i` here is an ellipsoidal cap `1 - sum_a ((X_a - c_a) / r_a)^2` in model space:
//! positive inside the ellipsoid of centre `c` and radii `r`, so `R_i` has that ellipsoid
//! as its support, peaks at `f_i` at the centre and is C^2 at the border. A positive
//! strength pushes `F'` up (a dent into the solid), a negative one down (a bump out of it).

use crate::interval::{Aabb, Interval};
use crate::quadric::{Affine, Quadric};
use crate::ObjectError;

/// One perturbation, in model coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    pub centre: [f64; 3],
    pub radius: [f64; 3],
    pub strength: f64,
}

impl Bump {
    pub fn new(centre: [f64; 3], radius: [f64; 3], strength: f64) -> Result<Bump, ObjectError> {
        if centre.iter().chain(radius.iter()).chain([strength].iter()).any(|x| !x.is_finite()) {
            return Err(ObjectError::NonFinite("perturbation"));
        }
        if let Some(&r) = radius.iter().find(|&&r| r <= 0.0) {
            return Err(ObjectError::NotPositive("perturbation radius", r));
        }
        let b = Bump { centre, radius, strength };
        // A radius so small or so large (or a centre so far) that the cap's coefficients
        // leave f64 or vanish.
        let k = b.cap_coefficients();
        if k.iter().any(|x| !x.is_finite()) || k[..3].contains(&0.0) {
            return Err(ObjectError::NonFinite("perturbation cap (radius out of f64's range or centre too far)"));
        }
        Ok(b)
    }

    /// `1 - sum k_a (x_a - c_a)^2`, `k_a = 1/r_a^2`, expanded into the ten coefficients.
    fn cap_coefficients(&self) -> [f64; 10] {
        let [cx, cy, cz] = self.centre;
        let k = self.radius.map(|r| 1.0 / (r * r));
        let j = 1.0 - (k[0] * cx * cx + k[1] * cy * cy + k[2] * cz * cz);
        [-k[0], -k[1], -k[2], 0.0, 0.0, 0.0, 2.0 * k[0] * cx, 2.0 * k[1] * cy, 2.0 * k[2] * cz, j]
    }

    /// `Q_i` as a quadric of model space.
    fn cap(&self) -> Quadric {
        Quadric::from_coefficients(self.cap_coefficients())
            .expect("Bump::new checked the coefficients finite and -k_a nonzero: a quadric")
    }

    /// The support's model box.
    fn support(&self) -> Aabb {
        Aabb {
            lo: [0, 1, 2].map(|a| self.centre[a] - self.radius[a]),
            hi: [0, 1, 2].map(|a| self.centre[a] + self.radius[a]),
        }
    }
}

/// A perturbation placed in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
struct WorldBump {
    cap: Quadric,
    support: Aabb,
    strength: f64,
}

/// A free form (or a plain quadric: no bumps) in world coordinates, ready for the
/// subdivision: every query is one evaluation, no transform.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeForm {
    pub base: Quadric,
    bumps: Vec<WorldBump>,
}

impl FreeForm {
    /// `base` and `bumps` in model coordinates, placed by `t`.
    pub fn new(base: &Quadric, bumps: &[Bump], t: &Affine) -> FreeForm {
        FreeForm {
            base: base.to_world(t),
            bumps: bumps
                .iter()
                .map(|b| WorldBump {
                    cap: b.cap().to_world(t),
                    support: t.box_to_world(&b.support()),
                    strength: b.strength,
                })
                .collect(),
        }
    }

    pub fn eval(&self, p: [f64; 3]) -> f64 {
        let mut f = self.base.eval(p);
        for b in &self.bumps {
            let q = b.cap.eval(p);
            if q > 0.0 {
                f += b.strength * q * q * q;
            }
        }
        f
    }

    pub fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        let mut g = self.base.gradient(p);
        for b in &self.bumps {
            let q = b.cap.eval(p);
            if q > 0.0 {
                let gq = b.cap.gradient(p);
                let k = 3.0 * b.strength * q * q;
                for a in 0..3 {
                    g[a] += k * gq[a];
                }
            }
        }
        g
    }

    /// A sound enclosure of `F'` over the box: the base's centred form plus, for each
    /// bump whose support meets the box, `f_i` times the enclosure of `max(Q_i, 0)^3`
    /// (monotone in `Q_i`, so the cube of `Q_i`'s enclosure clipped at 0).
    pub fn bound(&self, b: &Aabb) -> Interval {
        self.bound_hull(&b.corners(), b)
    }

    /// The same over the convex hull of `vertices` (`hull` their box), as
    /// [`Quadric::bound_hull`].
    ///
    /// With perturbations, the sum of the terms' enclosures does not see the terms cancel
    /// (a dent that flattens the quadric: each term's slope is large, their sum's is not).
    /// So the mean value form of the whole `F'` is also taken,
    /// `F'(c) + sum_i [dF'/dx_i](box) [-r_i, r_i]` with
    /// `grad F' = grad F + sum_i 3 f_i max(Q_i, 0)^2 grad Q_i` enclosed term by term, and the
    /// result is the intersection of the two (both hold, so it does).
    pub fn bound_hull(&self, vertices: &[[f64; 3]], hull: &Aabb) -> Interval {
        let mut f = self.base.bound_hull(vertices, hull);
        let mut grad = self.base.gradient_bound(hull);
        let mut any = false;
        for w in &self.bumps {
            if w.support.overlaps(hull) {
                any = true;
                let q = w.cap.bound_hull(vertices, hull);
                f = f.plus(q.positive_cube().scale(w.strength));
                let k = q.positive_square().scale(3.0 * w.strength);
                let gq = w.cap.gradient_bound(hull);
                for a in 0..3 {
                    grad[a] = grad[a].plus(k.times(gq[a]));
                }
            }
        }
        if !any {
            return f;
        }
        let c = hull.centre();
        let r = hull.half_extent();
        let fc = self.eval(c);
        let spread: f64 = (0..3).map(|a| grad[a].mag() * r[a]).sum();
        // Rounding: F'(c) is a sum of terms each within BOUND_SLACK of their magnitudes
        // (as the quadric's bound assumes); f's own width bounds those magnitudes here.
        let slack = crate::quadric::BOUND_SLACK * (fc.abs() + spread + (f.hi - f.lo) + f.mag());
        let mv = Interval::point(fc).plus(Interval::symmetric(spread)).widen(slack);
        Interval { lo: f.lo.max(mv.lo), hi: f.hi.min(mv.hi) }
    }
}
