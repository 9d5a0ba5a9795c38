//! A piece of one encoder's true path over an integration step, and the exact times at
//! which it crosses given levels.

/// A smooth path over one integration step: position (in counts of one channel) and its
/// time derivatives at time `t`.
///
/// The crossing finder only evaluates a trajectory inside the step it was built for.
pub(crate) trait Trajectory {
    /// Position and velocity at `t`.
    fn eval(&self, t: f64) -> (f64, f64);
}

/// The cubic Hermite interpolant of a path over `[t0, t0 + h]` from position and velocity
/// at both ends: exact at the ends, C1 across steps.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Cubic {
    t0: f64,
    c: [f64; 4],
}

impl Cubic {
    /// The Hermite cubic through `(x0, v0)` at `t0` and `(x1, v1)` at `t0 + h`.
    pub(crate) fn hermite(t0: f64, h: f64, x0: f64, v0: f64, x1: f64, v1: f64) -> Self {
        Self::hermite_inv(t0, 1.0 / h, x0, v0, x1, v1)
    }

    /// [`Cubic::hermite`] given `1 / h` (one division per step instead of three per cubic).
    #[inline]
    pub(crate) fn hermite_inv(t0: f64, inv_h: f64, x0: f64, v0: f64, x1: f64, v1: f64) -> Self {
        let slope = (x1 - x0) * inv_h;
        let c2 = (3.0 * slope - 2.0 * v0 - v1) * inv_h;
        let c3 = (v0 + v1 - 2.0 * slope) * (inv_h * inv_h);
        Self { t0, c: [x0, v0, c2, c3] }
    }

    /// The times in `(t0, t0 + h)` where the velocity changes sign, in order.
    #[inline]
    pub(crate) fn turning_points(&self, h: f64) -> ([f64; 2], usize) {
        // v(τ) = c1 + 2 c2 τ + 3 c3 τ²
        let (a, b, c) = (3.0 * self.c[3], 2.0 * self.c[2], self.c[1]);
        let v1 = c + h * (b + h * a);
        // Quick exit, the common case: v keeps its sign at both ends and at its extremum
        // τ* = -b / 2a (interior when 0 < -b·sgn(a) < 2|a|h; tested without dividing).
        let same_sign = |v: f64| (v > 0.0) == (c > 0.0) && v != 0.0;
        let nb = -b * a.signum();
        let interior = a != 0.0 && nb > 0.0 && nb < 2.0 * a.abs() * h;
        // v(τ*) = (4ac - b²) / 4a: its sign without the division.
        let at_vertex = (4.0 * a * c - b * b) * a.signum();
        if c != 0.0 && same_sign(v1) && (!interior || same_sign(at_vertex)) {
            return ([0.0; 2], 0);
        }
        self.turning_points_slow(h, a, b, c)
    }

    fn turning_points_slow(&self, h: f64, a: f64, b: f64, c: f64) -> ([f64; 2], usize) {
        let mut out = [0.0; 2];
        let mut n = 0;
        let mut push = |tau: f64| {
            if tau > 0.0 && tau < h {
                out[n] = self.t0 + tau;
                n += 1;
            }
        };
        let scale = b.abs().max(c.abs() / h);
        if a.abs() * h <= 1e-12 * scale {
            if b != 0.0 {
                push(-c / b);
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc > 0.0 {
                // The numerically stable pair of roots.
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                let (r1, r2) = if q != 0.0 { (q / a, c / q) } else { (0.0, 0.0) };
                let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
                push(lo);
                push(hi);
            }
        }
        (out, n)
    }
}

impl Trajectory for Cubic {
    #[inline]
    fn eval(&self, t: f64) -> (f64, f64) {
        let tau = t - self.t0;
        let [c0, c1, c2, c3] = self.c;
        let x = c0 + tau * (c1 + tau * (c2 + tau * c3));
        let v = c1 + tau * (2.0 * c2 + tau * 3.0 * c3);
        (x, v)
    }
}

/// The time in `(lo, hi)` at which a path that is monotone over the bracket reaches
/// `level`, given `f_lo = x(lo) - level` and `f_hi = x(hi) - level` of opposite signs
/// (`f_hi` may be zero). Bracketed Newton with bisection fallback, from the secant guess.
#[inline]
pub(crate) fn crossing_time<T: Trajectory>(
    path: &T,
    level: f64,
    lo: f64,
    hi: f64,
    f_lo: f64,
    f_hi: f64,
) -> f64 {
    // Secant first guess: for short steps it is already close.
    let inv_slope = (hi - lo) / (f_hi - f_lo);
    let t = lo - f_lo * inv_slope;
    crossing_from(path, level, lo, hi, f_lo < 0.0, t, inv_slope)
}

/// Like [`crossing_time`], starting at `start` (clamped into the bracket); `rising` says
/// whether the path goes up through `level`, `inv_slope` is the inverse chord slope of the
/// bracket (s per count).
///
/// The first two corrections use the chord slope (no division: on a short, nearly straight
/// piece they converge as fast as Newton's), then Newton's method, always kept inside the
/// shrinking bracket (bisection when a step would leave it).
#[inline]
pub(crate) fn crossing_from<T: Trajectory>(
    path: &T,
    level: f64,
    mut lo: f64,
    mut hi: f64,
    rising: bool,
    start: f64,
    inv_slope: f64,
) -> f64 {
    let mut t = if start > lo && start < hi { start } else { 0.5 * (lo + hi) };
    // Far below the 50 ns stamp tick; relative part for long runs.
    let tol = 1e-12 + 4.0 * f64::EPSILON * hi.abs();
    for iter in 0..64 {
        let (x, v) = path.eval(t);
        let f = x - level;
        if f == 0.0 {
            return t;
        }
        // Shrink the bracket so the root stays inside.
        if (f < 0.0) == rising {
            lo = t;
        } else {
            hi = t;
        }
        if hi - lo <= tol {
            break;
        }
        let newton = if iter < 2 { t - f * inv_slope } else { t - f / v };
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - t).abs() <= tol {
            return next;
        }
        t = next;
    }
    0.5 * (lo + hi)
}

/// One monotone piece `[lo, hi]` of a cubic, expanded around `lo`:
/// `x(lo + s) = x_lo + a1 s + a2 s² + a3 s³`, for roots by series reversion.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    lo: f64,
    hi: f64,
    x_lo: f64,
    x_hi: f64,
    inv_a1: f64,
    p: f64,
    q: f64,
}

impl Piece {
    /// The root for `level` by reverting the series, when its truncation error is provably
    /// below 1e-13 s; `None` sends the caller to the iterative solver.
    #[inline(always)]
    fn series_root(&self, level: f64) -> Option<f64> {
        let u = (level - self.x_lo) * self.inv_a1;
        let (pu, qu2) = (self.p * u, self.q * u * u);
        // s = u - p u² + (2p² - q) u³ + (5pq - 5p³) u⁴ + ...: keep three terms when the
        // fourth is negligible and the series converges fast.
        let next = 5.0 * pu.abs() * (pu * pu + qu2.abs()) * u.abs();
        if !(pu.abs() < 0.05 && qu2.abs() < 0.05 && next < 1e-13) {
            return None;
        }
        let s = u * (1.0 - pu + (2.0 * pu * pu - qu2));
        let t = self.lo + s;
        (t > self.lo && t <= self.hi).then_some(t)
    }

    /// The root for `level` on `cubic`: series reversion, or bracketed iteration.
    #[inline(always)]
    fn cubic_root(&self, cubic: &Cubic, level: f64) -> f64 {
        match self.series_root(level) {
            Some(t) => t,
            None => self.iterate(cubic, level),
        }
    }

    #[cold]
    #[inline(never)]
    fn iterate(&self, cubic: &Cubic, level: f64) -> f64 {
        crossing_time(cubic, level, self.lo, self.hi, self.x_lo - level, self.x_hi - level)
    }
}

impl Cubic {
    /// The piece `[lo, hi]` of this cubic, on which it is monotone from `x_lo` to `x_hi`.
    #[inline]
    pub(crate) fn piece(&self, lo: f64, hi: f64, x_lo: f64, x_hi: f64) -> Piece {
        let tau = lo - self.t0;
        let [_, c1, c2, c3] = self.c;
        let a1 = c1 + tau * (2.0 * c2 + tau * 3.0 * c3);
        let a2 = c2 + 3.0 * c3 * tau;
        let inv_a1 = if a1 != 0.0 { 1.0 / a1 } else { 0.0 };
        Piece {
            lo,
            hi,
            x_lo,
            x_hi,
            inv_a1,
            // A piece starting at a turning point (a1 = 0) always takes the iterative path.
            p: if a1 != 0.0 { a2 * inv_a1 } else { f64::INFINITY },
            q: c3 * inv_a1,
        }
    }
}

/// A path over one monotone piece that can locate its level crossings.
pub(crate) trait Crossings {
    /// The piece `[lo, hi]`, monotone from `x_lo` to `x_hi`.
    fn piece(&self, lo: f64, hi: f64, x_lo: f64, x_hi: f64) -> Piece;
    /// The time in the piece where the path reaches `level` (strictly between its ends'
    /// positions, or at `x_hi`).
    fn crossing(&self, piece: &Piece, level: f64) -> f64;
    /// Velocity at `t`, counts/s.
    fn velocity(&self, t: f64) -> f64;
}

impl Crossings for Cubic {
    #[inline]
    fn piece(&self, lo: f64, hi: f64, x_lo: f64, x_hi: f64) -> Piece {
        Cubic::piece(self, lo, hi, x_lo, x_hi)
    }

    #[inline]
    fn crossing(&self, piece: &Piece, level: f64) -> f64 {
        piece.cubic_root(self, level)
    }

    #[inline]
    fn velocity(&self, t: f64) -> f64 {
        self.eval(t).1
    }
}

/// An analytic path with its Hermite cubic over the piece: the cubic's (cheap) root is the
/// starting point of Newton's iteration on the analytic function, which gives the answer.
pub(crate) struct Polished<'a, T> {
    /// Hermite interpolant of `exact` over the piece.
    pub(crate) cubic: Cubic,
    /// The analytic path.
    pub(crate) exact: &'a T,
}

impl<T: Trajectory> Crossings for Polished<'_, T> {
    #[inline]
    fn piece(&self, lo: f64, hi: f64, x_lo: f64, x_hi: f64) -> Piece {
        self.cubic.piece(lo, hi, x_lo, x_hi)
    }

    #[inline]
    fn crossing(&self, piece: &Piece, level: f64) -> f64 {
        let guess = piece.cubic_root(&self.cubic, level);
        let (f_lo, f_hi) = (piece.x_lo - level, piece.x_hi - level);
        let inv_slope = (piece.hi - piece.lo) / (f_hi - f_lo);
        crossing_from(self.exact, level, piece.lo, piece.hi, f_lo < 0.0, guess, inv_slope)
    }

    #[inline]
    fn velocity(&self, t: f64) -> f64 {
        self.exact.eval(t).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_matches_ends() {
        let c = Cubic::hermite(1.0, 0.5, 2.0, 3.0, 4.0, -1.0);
        let (x0, v0) = c.eval(1.0);
        let (x1, v1) = c.eval(1.5);
        assert!((x0 - 2.0).abs() < 1e-12 && (v0 - 3.0).abs() < 1e-12);
        assert!((x1 - 4.0).abs() < 1e-12 && (v1 + 1.0).abs() < 1e-12);
    }

    #[test]
    fn turning_point_of_a_parabola() {
        // x = 10 τ - 10 τ² on [0, 1]: v = 0 at τ = 0.5.
        let c = Cubic::hermite(0.0, 1.0, 0.0, 10.0, 0.0, -10.0);
        let (tp, n) = c.turning_points(1.0);
        assert_eq!(n, 1);
        assert!((tp[0] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn crossing_of_a_line() {
        let c = Cubic::hermite(0.0, 1.0, 0.0, 2.0, 2.0, 2.0);
        let t = crossing_time(&c, 0.5, 0.0, 1.0, -0.5, 1.5);
        assert!((t - 0.25).abs() < 1e-13);
    }
}
