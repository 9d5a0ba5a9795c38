//! The normal equations of a polynomial fit as power sums, so that every window of a
//! history (the newest `n` stamps, any `n`) is one prefix of a single pass, and a fixed-size
//! Cholesky solve turns a prefix into a fit.

// Small fixed-size triangular solves read best as index loops.
#![allow(clippy::needless_range_loop)]

use crate::MAX_ORDER;

/// Terms of the highest-order polynomial.
pub(crate) const MAX_TERMS: usize = MAX_ORDER as usize + 1;
const POWERS: usize = 2 * MAX_TERMS - 1;

/// Power sums over stamps in a local time `u = (t - t_newest) / scale` and position
/// `y = x - x_newest`: `s[j] = Σ u^j`, `r[j] = Σ u^j y`, `yy = Σ y²`.
///
/// Every time and position is relative to the newest stamp, so the sums hold small numbers
/// whatever the absolute time or count; for a fixed `j` every term has the same sign (all
/// `u ≤ 0`), so no sum cancels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Moments {
    pub s: [f64; POWERS],
    pub r: [f64; MAX_TERMS],
    pub yy: f64,
}

impl Moments {
    /// Adds one stamp at local time `u` and relative position `y`.
    #[inline]
    pub fn add(&mut self, u: f64, y: f64) {
        let mut p = 1.0;
        for j in 0..POWERS {
            self.s[j] += p;
            if j < MAX_TERMS {
                self.r[j] += p * y;
            }
            p *= u;
        }
        self.yy += y * y;
    }

    /// The same sums in the time `u · k` (a window's own scale from the history's).
    #[inline]
    pub fn scaled(&self, k: f64) -> Moments {
        let mut out = *self;
        let mut p = 1.0;
        for j in 0..POWERS {
            out.s[j] *= p;
            if j < MAX_TERMS {
                out.r[j] *= p;
            }
            p *= k;
        }
        out
    }

    /// The sums without the newest stamp (at `u = 0`, `y = 0`, it adds only to `s[0]`).
    #[inline]
    pub fn without_newest(&self) -> Moments {
        let mut out = *self;
        out.s[0] -= 1.0;
        out
    }
}

/// The least-squares polynomial of one order from [`Moments`], with the Cholesky factor of
/// its normal matrix (for the variance of what it predicts).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Solution {
    /// Coefficients of `u^j`.
    pub c: [f64; MAX_TERMS],
    /// Lower Cholesky factor of the normal matrix, row-major.
    l: [[f64; MAX_TERMS]; MAX_TERMS],
    /// `1 / l[i][i]`.
    inv: [f64; MAX_TERMS],
    terms: usize,
    /// Sum of squared residuals (from the sums; round-off of order `yy · 1e-15`).
    pub rss: f64,
}

/// A pivot smaller than this share of its diagonal means the window cannot tell the
/// polynomial's terms apart (too few distinct times).
const DEGENERATE: f64 = 1e-12;

impl Solution {
    /// Solves the normal equations of `order` from `m`; `None` when degenerate.
    pub fn new(m: &Moments, order: u8) -> Option<Solution> {
        let terms = usize::from(order) + 1;
        if terms > MAX_TERMS {
            return None;
        }
        let mut l = [[0.0; MAX_TERMS]; MAX_TERMS];
        let mut inv = [0.0; MAX_TERMS];
        for i in 0..terms {
            for j in 0..=i {
                let mut sum = m.s[i + j];
                for k in 0..j {
                    sum -= l[i][k] * l[j][k];
                }
                if i == j {
                    if sum.is_nan() || sum <= DEGENERATE * m.s[2 * i] {
                        return None;
                    }
                    l[i][i] = sum.sqrt();
                    inv[i] = 1.0 / l[i][i];
                } else {
                    l[i][j] = sum * inv[j];
                }
            }
        }
        let mut sol = Solution {
            c: [0.0; MAX_TERMS],
            l,
            inv,
            terms,
            rss: 0.0,
        };
        let mut z = sol.forward(&m.r);
        for i in (0..terms).rev() {
            let mut sum = z[i];
            for k in i + 1..terms {
                sum -= sol.l[k][i] * z[k];
            }
            z[i] = sum * sol.inv[i];
        }
        sol.c = z;
        let fitted: f64 = (0..terms).map(|j| sol.c[j] * m.r[j]).sum();
        sol.rss = (m.yy - fitted).max(0.0);
        sol.c.iter().all(|v| v.is_finite()).then_some(sol)
    }

    /// `L⁻¹ b` (forward substitution).
    fn forward(&self, b: &[f64; MAX_TERMS]) -> [f64; MAX_TERMS] {
        let mut z = [0.0; MAX_TERMS];
        for i in 0..self.terms {
            let mut sum = b[i];
            for k in 0..i {
                sum -= self.l[i][k] * z[k];
            }
            z[i] = sum * self.inv[i];
        }
        z
    }

    /// `(G⁻¹)_jj`: the variance of coefficient `j` per unit variance of the positions.
    pub fn variance_factor(&self, j: usize) -> f64 {
        if j >= self.terms {
            return 0.0;
        }
        let mut e = [0.0; MAX_TERMS];
        e[j] = 1.0;
        // G = L Lᵀ, so eᵀ G⁻¹ e = ‖L⁻¹ e‖².
        self.forward(&e).iter().map(|z| z * z).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_cubic_and_its_variance_factors() {
        // y = 0.3 u - 0.2 u² + 0.05 u³ at six irregular times in [-1, 0].
        let us = [0.0, -0.13, -0.31, -0.5, -0.77, -1.0];
        let mut m = Moments::default();
        for &u in &us {
            m.add(u, 0.3 * u - 0.2 * u * u + 0.05 * u * u * u);
        }
        let sol = Solution::new(&m, 3).unwrap();
        let want = [0.0, 0.3, -0.2, 0.05];
        for j in 0..4 {
            assert!((sol.c[j] - want[j]).abs() < 1e-12, "c{j} = {}", sol.c[j]);
        }
        assert!(sol.rss < 1e-20);
        // Order 1 through two stamps: G = [[2, u1], [u1, u1²]], G⁻¹_00 = 1 (the fit passes
        // through the stamp at u = 0), G⁻¹_11 = 2 / u1².
        let mut two = Moments::default();
        two.add(0.0, 0.0);
        two.add(-0.5, -1.0);
        let sol = Solution::new(&two, 1).unwrap();
        assert!((sol.variance_factor(0) - 1.0).abs() < 1e-12);
        assert!((sol.variance_factor(1) - 8.0).abs() < 1e-12);
        assert!((sol.c[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn scaling_and_dropping_the_newest_match_sums_made_that_way() {
        let pts = [(0.0, 0.0), (-0.25, -0.6), (-0.5, -1.1), (-1.0, -2.3)];
        let mut m = Moments::default();
        let mut scaled = Moments::default();
        let mut older = Moments::default();
        for (k, &(u, y)) in pts.iter().enumerate() {
            m.add(u, y);
            scaled.add(2.0 * u, y);
            if k > 0 {
                older.add(u, y);
            }
        }
        let s = m.scaled(2.0);
        for j in 0..POWERS {
            assert!((s.s[j] - scaled.s[j]).abs() < 1e-12);
        }
        assert_eq!(m.without_newest().s, older.s);
        assert_eq!(m.without_newest().r, older.r);
    }

    #[test]
    fn a_window_without_distinct_times_is_degenerate() {
        let mut m = Moments::default();
        m.add(0.0, 0.0);
        m.add(0.0, 1.0);
        assert!(Solution::new(&m, 1).is_none());
        assert!(Solution::new(&m, 0).is_some());
    }
}
