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
        let slope = (x1 - x0) / h;
        let c2 = (3.0 * slope - 2.0 * v0 - v1) / h;
        let c3 = (v0 + v1 - 2.0 * slope) / (h * h);
        Self {
            t0,
            c: [x0, v0, c2, c3],
        }
    }

    /// The times in `(t0, t0 + h)` where the velocity changes sign, in order.
    pub(crate) fn turning_points(&self, h: f64) -> ([f64; 2], usize) {
        // v(τ) = c1 + 2 c2 τ + 3 c3 τ²
        let (a, b, c) = (3.0 * self.c[3], 2.0 * self.c[2], self.c[1]);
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
/// (`f_hi` may be zero). Bracketed Newton with bisection fallback.
#[inline]
pub(crate) fn crossing_time<T: Trajectory>(
    path: &T,
    level: f64,
    mut lo: f64,
    mut hi: f64,
    f_lo: f64,
    f_hi: f64,
) -> f64 {
    let rising = f_lo < 0.0;
    // Secant first guess: for short steps it is already close.
    let mut t = lo + (hi - lo) * (f_lo / (f_lo - f_hi));
    if !(t > lo && t < hi) {
        t = 0.5 * (lo + hi);
    }
    let tol = 1e-13 + 4.0 * f64::EPSILON * hi.abs();
    for _ in 0..64 {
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
        let newton = t - f / v;
        let next = if v != 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - t).abs() <= tol {
            return next;
        }
        t = next;
    }
    hi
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
