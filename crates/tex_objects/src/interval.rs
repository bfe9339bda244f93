//! Closed intervals of f64 and axis-aligned boxes: what the subdivision knows about a
//! function over a cell.

/// `[lo, hi]`, `lo <= hi`. Sums and products are the exact interval operations on the
/// endpoints; the rounding of f64 is covered by the slack the callers add
/// ([`crate::quadric::Quadric::bound`]), not here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub fn new(lo: f64, hi: f64) -> Self {
        debug_assert!(lo <= hi, "interval [{lo}, {hi}]");
        Interval { lo, hi }
    }

    pub fn point(x: f64) -> Self {
        Interval { lo: x, hi: x }
    }

    /// `[-r, r]`.
    pub fn symmetric(r: f64) -> Self {
        Interval { lo: -r, hi: r }
    }

    pub fn plus(self, o: Interval) -> Interval {
        Interval { lo: self.lo + o.lo, hi: self.hi + o.hi }
    }

    pub fn scale(self, k: f64) -> Interval {
        if k >= 0.0 {
            Interval { lo: self.lo * k, hi: self.hi * k }
        } else {
            Interval { lo: self.hi * k, hi: self.lo * k }
        }
    }

    pub fn times(self, o: Interval) -> Interval {
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        Interval {
            lo: p.iter().copied().fold(f64::INFINITY, f64::min),
            hi: p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }

    /// The largest magnitude in the interval.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The interval of `max(x, 0)^2` for `x` in `self` (monotone).
    pub fn positive_square(self) -> Interval {
        let c = |x: f64| x.max(0.0).powi(2);
        Interval { lo: c(self.lo), hi: c(self.hi) }
    }

    /// Widened by `e >= 0` on both sides.
    pub fn widen(self, e: f64) -> Interval {
        Interval { lo: self.lo - e, hi: self.hi + e }
    }

    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// The interval of `max(x, 0)^3` for `x` in `self`: monotone, so the endpoints'.
    pub fn positive_cube(self) -> Interval {
        let c = |x: f64| x.max(0.0).powi(3);
        Interval { lo: c(self.lo), hi: c(self.hi) }
    }
}

/// An axis-aligned box `[lo, hi]` per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

impl Aabb {
    /// The smallest box holding every point of `pts` (at least one).
    pub fn of_points(pts: &[[f64; 3]]) -> Aabb {
        let mut b = Aabb { lo: pts[0], hi: pts[0] };
        for p in &pts[1..] {
            for a in 0..3 {
                b.lo[a] = b.lo[a].min(p[a]);
                b.hi[a] = b.hi[a].max(p[a]);
            }
        }
        b
    }

    pub fn centre(&self) -> [f64; 3] {
        [0, 1, 2].map(|a| 0.5 * (self.lo[a] + self.hi[a]))
    }

    pub fn half_extent(&self) -> [f64; 3] {
        [0, 1, 2].map(|a| 0.5 * (self.hi[a] - self.lo[a]))
    }

    pub fn corners(&self) -> [[f64; 3]; 8] {
        let mut c = [[0.0; 3]; 8];
        for (k, p) in c.iter_mut().enumerate() {
            for a in 0..3 {
                p[a] = if (k >> a) & 1 == 1 { self.hi[a] } else { self.lo[a] };
            }
        }
        c
    }

    pub fn overlaps(&self, o: &Aabb) -> bool {
        (0..3).all(|a| self.lo[a] <= o.hi[a] && o.lo[a] <= self.hi[a])
    }

    /// `o` lies in the interior of `self`: a face of `self` touching `o` does not count,
    /// so "the boundary may cross `o`" (`!holds`) is the conservative answer.
    pub fn holds(&self, o: &Aabb) -> bool {
        (0..3).all(|a| self.lo[a] < o.lo[a] && o.hi[a] < self.hi[a])
    }

    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|a| self.lo[a] <= p[a] && p[a] <= self.hi[a])
    }
}
