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

    /// The sums without the newest stamp (at `u = 0`, `y = 0`, it adds only to `s[0]`).
    #[inline]
    pub fn without_newest(&self) -> Moments {
        let mut out = *self;
        out.s[0] -= 1.0;
        out
    }
}

/// The factored normal matrix of a window, `G = L D Lᵀ` (`L` unit lower triangular, `D`
/// diagonal: Cholesky without its square roots), for every order at once.
///
/// The normal matrix of order `m` is the leading `(m + 1)²` block of that of order `m + 1`,
/// so its factors are the leading blocks of the larger ones, and so is the forward
/// substitution `L⁻¹ r`: one factorization up to the highest order a cycle needs serves
/// every lower order, each then one back substitution ([`solve`](Self::solve)) or, for a
/// value, a residual or a slope, a running sum ([`each_value_at`](Self::each_value_at),
/// [`next_slope_step`](Self::next_slope_step)). The numbers are the same, operation for
/// operation, as a separate factorization per order. One division per term and no square
/// root: those are what a factorization of this size waits on.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Factor {
    /// Unit lower factor `L`, row-major (rows `..terms`, below the diagonal).
    l: [[f64; MAX_TERMS]; MAX_TERMS],
    /// `1 / d[i]`.
    dinv: [f64; MAX_TERMS],
    /// `L⁻¹ r` (beyond `terms`, whatever an earlier factorization left: every reader of a
    /// factor stops at `terms`).
    z: [f64; MAX_TERMS],
    /// `slope[k]`: `(G⁻¹)₁₁` of the fit with `k + 1` terms (0 for one term).
    slope: [f64; MAX_TERMS],
    /// `L⁻¹ e₁` (with [`factor_slope`](Self::factor_slope)): `slope` is its running sum of
    /// squares over `D`, and the slope of every order its running product with `D⁻¹ z`.
    slope_w: [f64; MAX_TERMS],
    yy: f64,
    /// Leading terms that are not degenerate.
    terms: usize,
}

/// The forward substitutions made row by row with a factorization: `L⁻¹ r`, `L⁻¹ e₁`
/// and the running sum of `(L⁻¹ e₁)² / d` (each row also stored in the factor as it is
/// made: no copy of the arrays after the last row).
#[derive(Default)]
struct Forward {
    /// `D`, the pivots (only the rows below read them: the factor keeps `1 / d`).
    d: [f64; MAX_TERMS],
    z: [f64; MAX_TERMS],
    w: [f64; MAX_TERMS],
    acc: f64,
}

/// One order's least-squares polynomial from a [`Factor`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coeffs {
    /// Coefficients of `u^j` (0 beyond the order).
    pub c: [f64; MAX_TERMS],
}

/// A pivot smaller than this share of its diagonal means the window cannot tell the
/// polynomial's terms apart (too few distinct times).
const DEGENERATE: f64 = 1e-12;

impl Factor {
    /// Factors the normal matrix of `m` up to `max_terms` terms (at most [`MAX_TERMS`]),
    /// stopping before the first degenerate pivot.
    pub fn new(m: &Moments, max_terms: usize) -> Factor {
        let mut f = Factor::EMPTY;
        f.refactor(m, max_terms);
        f.factor_slope();
        f
    }

    /// No terms factored.
    pub const EMPTY: Factor = Factor {
        l: [[0.0; MAX_TERMS]; MAX_TERMS],
        dinv: [0.0; MAX_TERMS],
        z: [0.0; MAX_TERMS],
        slope: [0.0; MAX_TERMS],
        slope_w: [0.0; MAX_TERMS],
        yy: 0.0,
        terms: 0,
    };

    /// [`new`](Self::new) in place (a factor is some 400 bytes: not worth moving), without
    /// the slope's variance factors ([`factor_slope`](Self::factor_slope)).
    pub fn refactor(&mut self, m: &Moments, max_terms: usize) {
        self.refactor_with(m, max_terms, false);
    }

    /// [`refactor`](Self::refactor) and, if `slopes`, [`factor_slope`](Self::factor_slope)
    /// in one pass: both unrolled for the number of terms, the forward substitutions of
    /// `r` and `e₁` made row by row with the factor (each row needs only the rows above),
    /// so that a loop of them over several windows overlaps one window's divisions with the
    /// next one's sums. The same operations in the same order as the two apart, so the
    /// same bits (`factors_made_with_their_slopes_are_bit_for_bit_those_made_apart`).
    #[inline]
    pub fn refactor_with(&mut self, m: &Moments, max_terms: usize, slopes: bool) {
        match (max_terms.min(MAX_TERMS), slopes) {
            (0, false) => self.factor_terms::<0, false>(m),
            (0, true) => self.factor_terms::<0, true>(m),
            (1, false) => self.factor_terms::<1, false>(m),
            (2, false) => self.factor_terms::<2, false>(m),
            (3, false) => self.factor_terms::<3, false>(m),
            (4, false) => self.factor_terms::<4, false>(m),
            (_, false) => self.factor_terms::<MAX_TERMS, false>(m),
            (1, true) => self.factor_terms::<1, true>(m),
            (2, true) => self.factor_terms::<2, true>(m),
            (3, true) => self.factor_terms::<3, true>(m),
            (4, true) => self.factor_terms::<4, true>(m),
            (_, true) => self.factor_terms::<MAX_TERMS, true>(m),
        }
    }

    /// `G = L D Lᵀ` of `m` up to `T` terms, stopping before the first degenerate pivot,
    /// `z = L⁻¹ r` and, if `SLOPES`, `L⁻¹ e₁` with its running sum of squares over `D`.
    #[inline(always)]
    fn factor_terms<const T: usize, const SLOPES: bool>(&mut self, m: &Moments) {
        self.yy = m.yy;
        let mut fw = Forward::default();
        // Row by row, each a loop of constant length (unrolled), up to the first degenerate
        // pivot; the terms stored once.
        self.terms = if !(T > 0 && self.factor_row::<0, SLOPES>(m, &mut fw)) {
            0
        } else if !(T > 1 && self.factor_row::<1, SLOPES>(m, &mut fw)) {
            1
        } else if !(T > 2 && self.factor_row::<2, SLOPES>(m, &mut fw)) {
            2
        } else if !(T > 3 && self.factor_row::<3, SLOPES>(m, &mut fw)) {
            3
        } else if !(T > 4 && self.factor_row::<4, SLOPES>(m, &mut fw)) {
            4
        } else {
            5
        };
    }

    /// Row `I` of `L` and `D`, and of the forward substitutions `L⁻¹ r` and (if `SLOPES`)
    /// `L⁻¹ e₁` with the running sum of its squares over `D`; `false` (nothing stored but
    /// the row of `L`) if the pivot is degenerate.
    #[inline(always)]
    fn factor_row<const I: usize, const SLOPES: bool>(
        &mut self,
        m: &Moments,
        fw: &mut Forward,
    ) -> bool {
        let f = self;
        for j in 0..I {
            let mut sum = m.s[I + j];
            for p in 0..j {
                sum -= f.l[I][p] * fw.d[p] * f.l[j][p];
            }
            f.l[I][j] = sum * f.dinv[j];
        }
        let mut sum = m.s[2 * I];
        for p in 0..I {
            sum -= f.l[I][p] * fw.d[p] * f.l[I][p];
        }
        // Not above the bound, or not a number: one comparison (`NaN` compares false).
        let pivot_holds = sum > DEGENERATE * m.s[2 * I];
        if !pivot_holds {
            return false;
        }
        fw.d[I] = sum;
        let dinv = 1.0 / sum;
        f.dinv[I] = dinv;
        let mut zi = m.r[I];
        for k in 0..I {
            zi -= f.l[I][k] * fw.z[k];
        }
        fw.z[I] = zi;
        f.z[I] = zi;
        if SLOPES {
            // `L⁻¹ e₁` has `w[0] = 0` and `w[1] = 1` exactly (the pivots are positive and
            // the factor finite), so its products with them are left out: `x − l · 0` is
            // `x` for `x = +0`, the only value the sum has there, and `l · 1` is `l`; row 0
            // adds `0 · 0 / d = +0` to a sum of `+0`. The same bits as the full sums
            // (`factors_made_with_their_slopes_are_bit_for_bit_those_made_apart`).
            let wi = match I {
                0 => 0.0,
                1 => 1.0,
                _ => {
                    let mut wi = 0.0 - f.l[I][1];
                    for k in 2..I {
                        wi -= f.l[I][k] * fw.w[k];
                    }
                    wi
                }
            };
            fw.w[I] = wi;
            f.slope_w[I] = wi;
            fw.acc = match I {
                0 => 0.0,
                1 => dinv,
                _ => fw.acc + wi * wi * dinv,
            };
            f.slope[I] = fw.acc;
        }
        true
    }

    /// Computes the slope's variance factors of every order
    /// ([`slope_variance_factor`](Self::slope_variance_factor)).
    #[inline]
    pub fn factor_slope(&mut self) {
        let f = self;
        let mut e1 = [0.0; MAX_TERMS];
        e1[1] = 1.0;
        // G = L D Lᵀ, so eᵀ G⁻¹ e = wᵀ D⁻¹ w for w = L⁻¹ e, and L⁻¹ e of fewer terms is a
        // prefix.
        let w = f.forward(&e1);
        f.slope_w = w;
        let mut acc = 0.0;
        for k in 0..f.terms {
            acc += w[k] * w[k] * f.dinv[k];
            f.slope[k] = acc;
        }
    }

    /// The non-degenerate terms factored.
    #[cfg(test)]
    pub fn terms(&self) -> usize {
        self.terms
    }

    /// `L⁻¹ b` (forward substitution, `L` unit lower) over the factored terms.
    #[inline(always)]
    fn forward(&self, b: &[f64; MAX_TERMS]) -> [f64; MAX_TERMS] {
        let mut z = [0.0; MAX_TERMS];
        // Unrolled to the most terms, stopping at the factored ones.
        for i in 0..MAX_TERMS {
            if i >= self.terms {
                break;
            }
            let mut sum = b[i];
            for k in 0..i {
                sum -= self.l[i][k] * z[k];
            }
            z[i] = sum;
        }
        z
    }

    /// The least-squares polynomial of `order`; `None` when degenerate or not finite.
    pub fn solve(&self, order: u8) -> Option<Coeffs> {
        let terms = usize::from(order) + 1;
        if terms > self.terms {
            return None;
        }
        // c = L⁻ᵀ D⁻¹ z.
        let mut z = [0.0; MAX_TERMS];
        for i in 0..MAX_TERMS {
            if i < terms {
                z[i] = self.z[i] * self.dinv[i];
            }
        }
        for i in (0..MAX_TERMS).rev() {
            if i >= terms {
                continue;
            }
            let mut sum = z[i];
            for k in i + 1..MAX_TERMS {
                if k < terms {
                    sum -= self.l[k][i] * z[k];
                }
            }
            z[i] = sum;
        }
        z.iter().all(|v| v.is_finite()).then_some(Coeffs { c: z })
    }

    /// [`each_value_at`](Self::each_value_at) collected: `out[o]` is `None` where the order
    /// has no value (the tests' form).
    #[cfg(test)]
    pub fn values_at(&self, u: f64, max_order: usize) -> [Option<(f64, f64)>; MAX_TERMS] {
        let mut out = [None; MAX_TERMS];
        self.each_value_at(u, max_order, |i, value, rss| out[i] = Some((value, rss)));
        out
    }

    /// The value at `u` and the residual sum of squares of the fit of every order up to
    /// `max_order`, handed to `f` order by order, `f(order, value, rss)`, orders ascending,
    /// for the orders whose value is finite; without a back substitution: the value is
    /// `zᵀ D⁻¹ L⁻¹ p(u)` (`p(u)` the powers of `u`) and `rss = yy − zᵀ D⁻¹ z`, both
    /// running sums over the terms, since every order's `z` and `L⁻¹ p(u)` are prefixes of
    /// the highest's. No array of them is made and read back: the caller's work on each
    /// order is inlined into the sums' loop.
    #[inline(always)]
    pub fn each_value_at(&self, u: f64, max_order: usize, mut f: impl FnMut(usize, f64, f64)) {
        let terms = (max_order + 1).min(self.terms);
        // L⁻¹ p(u) over the terms used.
        let mut w = [0.0; MAX_TERMS];
        let (mut power, mut value, mut fitted) = (1.0, 0.0, 0.0);
        // Unrolled to the most terms, stopping at those used.
        for i in 0..MAX_TERMS {
            if i >= terms {
                break;
            }
            let mut sum = power;
            for k in 0..i {
                sum -= self.l[i][k] * w[k];
            }
            w[i] = sum;
            let zd = self.z[i] * self.dinv[i];
            value += w[i] * zd;
            fitted += self.z[i] * zd;
            if value.is_finite() {
                f(i, value, (self.yy - fitted).max(0.0));
            }
            power *= u;
        }
    }

    /// The variance factor of the fitted value at `u` of every order (`out[o]`, 0 beyond
    /// the factored terms): `p(u)ᵀ G⁻¹ p(u)`, the variance of the value per unit variance
    /// of the positions (the leverage of the point `u`), as the running sum of `w² / d`
    /// over the terms for `w = L⁻¹ p(u)` (every order's is a prefix).
    pub fn value_variance_factors(&self, u: f64) -> [f64; MAX_TERMS] {
        let mut out = [0.0; MAX_TERMS];
        let mut w = [0.0; MAX_TERMS];
        let (mut power, mut acc) = (1.0, 0.0);
        // Unrolled to the most terms, stopping at the factored ones.
        for i in 0..MAX_TERMS {
            if i >= self.terms {
                break;
            }
            let mut sum = power;
            for k in 0..i {
                sum -= self.l[i][k] * w[k];
            }
            w[i] = sum;
            acc += w[i] * w[i] * self.dinv[i];
            out[i] = acc;
            power *= u;
        }
        out
    }

    /// The slope (the coefficient of `u`) of the fit of `order + 1` minus that of `order`,
    /// and the difference of their variance factors
    /// ([`slope_variance_factor`](Self::slope_variance_factor)): `w z / d` and `w² / d`
    /// for `w = (L⁻¹ e₁)[order + 1]` and that term's `z` and pivot `d` (the slope is
    /// `zᵀ D⁻¹ L⁻¹ e₁` over a prefix of the terms), with no back substitution (needs
    /// [`factor_slope`](Self::factor_slope)). `None` where `solve(order + 1)` is.
    pub fn next_slope_step(&self, order: u8) -> Option<(f64, f64)> {
        let k = usize::from(order) + 1;
        if k >= self.terms {
            return None;
        }
        let w = self.slope_w[k];
        let step = w * self.z[k] * self.dinv[k];
        step.is_finite().then_some((step, w * w * self.dinv[k]))
    }

    /// `(G⁻¹)₁₁` of `order`: the variance of the slope coefficient per unit variance of the
    /// positions (0 for order 0 or beyond the factored terms).
    pub fn slope_variance_factor(&self, order: u8) -> f64 {
        let k = usize::from(order);
        if k >= self.terms {
            return 0.0;
        }
        self.slope[k]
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
        let f = Factor::new(&m, 4);
        let sol = f.solve(3).unwrap();
        let want = [0.0, 0.3, -0.2, 0.05];
        for j in 0..4 {
            assert!((sol.c[j] - want[j]).abs() < 1e-12, "c{j} = {}", sol.c[j]);
        }
        assert!(f.values_at(0.0, 3)[3].unwrap().1 < 1e-14);
        // Order 1 through two stamps: G = [[2, u1], [u1, u1²]], G⁻¹_11 = 2 / u1².
        let mut two = Moments::default();
        two.add(0.0, 0.0);
        two.add(-0.5, -1.0);
        let f = Factor::new(&two, 2);
        let sol = f.solve(1).unwrap();
        assert!((f.slope_variance_factor(1) - 8.0).abs() < 1e-12);
        assert!((sol.c[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn one_factor_gives_every_order_exactly_as_its_own_factorization() {
        let us = [0.0, -0.1, -0.27, -0.4, -0.58, -0.71, -1.0];
        let mut m = Moments::default();
        for (k, &u) in us.iter().enumerate() {
            m.add(u, 1.7 * u + 0.4 * u * u - 0.9 * u * u * u + 0.01 * (k % 3) as f64);
        }
        let all = Factor::new(&m, MAX_TERMS);
        assert_eq!(all.terms(), MAX_TERMS);
        for order in 0..MAX_ORDER {
            let own = Factor::new(&m, usize::from(order) + 1);
            let (a, b) = (all.solve(order).unwrap(), own.solve(order).unwrap());
            assert_eq!(a.c, b.c, "order {order}");
            let rss = |f: &Factor, o: u8| f.values_at(0.0, usize::from(o))[usize::from(o)];
            assert_eq!(rss(&all, order), rss(&own, order), "order {order}");
            assert_eq!(all.slope_variance_factor(order), own.slope_variance_factor(order));
            // Lower orders fit worse, and their slope is less uncertain.
            assert!(rss(&all, order + 1).unwrap().1 < rss(&all, order).unwrap().1);
            assert!(all.slope_variance_factor(order + 1) > all.slope_variance_factor(order));
        }
        assert!(own_cannot_solve_beyond_its_terms(&m));
    }

    #[test]
    fn factors_made_with_their_slopes_are_bit_for_bit_those_made_apart() {
        let us = [0.0, -0.1, -0.27, -0.4, -0.58, -0.71, -1.0];
        let mut prefix = [Moments::default(); 8];
        for (k, &u) in us.iter().enumerate() {
            let mut m = prefix[k];
            m.add(u, 1.7 * u + 0.4 * u * u - 0.9 * u * u * u + 0.01 * (k % 3) as f64);
            prefix[k + 1] = m;
        }
        // Windows of 1 to 7 stamps (the shortest degenerate beyond their stamps), some
        // asked for fewer terms, and one of two equal times (degenerate at once).
        let mut same = Moments::default();
        same.add(0.0, 0.0);
        same.add(0.0, 1.0);
        let mut ms = [Moments::default(); 8];
        let mut jobs = [(0usize, 0usize); 8];
        for n in 1..=7 {
            ms[n - 1] = prefix[n];
            jobs[n - 1] = (n, if n == 4 { 2 } else { MAX_TERMS });
        }
        ms[7] = same;
        jobs[7] = (0, MAX_TERMS);
        let mut fs = [Factor::EMPTY; 8];
        for (q, &(k, t)) in jobs.iter().enumerate() {
            fs[k].refactor_with(&ms[q], t, true);
        }
        for (q, &(k, t)) in jobs.iter().enumerate() {
            let one = Factor::new(&ms[q], t);
            assert_eq!(fs[k].terms, one.terms, "window {k}");
            assert_eq!(fs[k].z, one.z, "window {k}");
            assert_eq!(fs[k].slope, one.slope, "window {k}");
            assert_eq!(fs[k].slope_w, one.slope_w, "window {k}");
            for i in 0..one.terms {
                assert_eq!(fs[k].l[i][..i], one.l[i][..i], "window {k} row {i}");
                assert_eq!(fs[k].dinv[i], one.dinv[i], "window {k} row {i}");
            }
        }
        assert_eq!(fs[0].terms, 1);
        assert_eq!(fs[4].terms, 2);
        assert_eq!(fs[7].terms, MAX_TERMS);
    }

    #[test]
    fn running_sums_give_each_orders_value_residual_and_slope_step_as_its_solve() {
        let pts = [(0.0, 0.0), (-0.1, -0.31), (-0.27, -0.7), (-0.4, -1.2), (-0.58, -1.6)];
        let mut m = Moments::default();
        for &(u, y) in &pts {
            m.add(u, y);
        }
        let f = Factor::new(&m, MAX_TERMS);
        for u in [0.0, 0.13, -0.5] {
            let values = f.values_at(u, 4);
            for order in 0..=4u8 {
                let c = f.solve(order).unwrap().c;
                let want = c.iter().rev().fold(0.0, |acc, &cj| acc * u + cj);
                let (value, rss) = values[usize::from(order)].unwrap();
                assert!((value - want).abs() < 1e-9, "order {order} at {u}: {value} vs {want}");
                let direct: f64 = pts
                    .iter()
                    .map(|&(t, y)| y - c.iter().rev().fold(0.0, |acc, &cj| acc * t + cj))
                    .map(|r| r * r)
                    .sum();
                assert!((rss - direct).abs() < 1e-9, "order {order}: {rss} vs {direct}");
            }
        }
        for order in 0..4u8 {
            let (step, dq) = f.next_slope_step(order).unwrap();
            let (lo, hi) = (f.solve(order).unwrap(), f.solve(order + 1).unwrap());
            assert!((step - (hi.c[1] - lo.c[1])).abs() < 1e-9, "order {order}");
            let want = f.slope_variance_factor(order + 1) - f.slope_variance_factor(order);
            assert!((dq - want).abs() < 1e-9 * want.abs().max(1.0), "order {order}");
        }
        // Five stamps hold no sixth term.
        assert!(f.next_slope_step(4).is_none());
    }

    fn own_cannot_solve_beyond_its_terms(m: &Moments) -> bool {
        let two = Factor::new(m, 2);
        two.solve(1).is_some() && two.solve(2).is_none()
    }

    #[test]
    fn dropping_the_newest_matches_sums_made_without_it() {
        let pts = [(0.0, 0.0), (-0.25, -0.6), (-0.5, -1.1), (-1.0, -2.3)];
        let mut m = Moments::default();
        let mut older = Moments::default();
        for (k, &(u, y)) in pts.iter().enumerate() {
            m.add(u, y);
            if k > 0 {
                older.add(u, y);
            }
        }
        assert_eq!(m.without_newest().s, older.s);
        assert_eq!(m.without_newest().r, older.r);
    }

    #[test]
    fn value_variance_factors_are_the_leverage_of_each_order() {
        // A line through u = -1, -0.5, 0: Var(a + b u) / σ² = 1/3 + (u + 0.5)² / 0.5.
        let mut m = Moments::default();
        for u in [-1.0, -0.5, 0.0] {
            m.add(u, 0.0);
        }
        let f = Factor::new(&m, 3);
        for u in [0.0, 0.3, -0.5] {
            let h = f.value_variance_factors(u);
            assert!((h[0] - 1.0 / 3.0).abs() < 1e-12, "{h:?}");
            assert!((h[1] - (1.0 / 3.0 + (u + 0.5) * (u + 0.5) / 0.5)).abs() < 1e-12, "{h:?}");
            // Three points, three terms: the quadratic interpolates; at a stamp its
            // leverage is 1.
            if u == 0.0 || u == -0.5 {
                assert!((h[2] - 1.0).abs() < 1e-12, "{h:?}");
            }
            assert_eq!(h[3], 0.0);
        }
    }

    #[test]
    fn a_window_without_distinct_times_is_degenerate() {
        let mut m = Moments::default();
        m.add(0.0, 0.0);
        m.add(0.0, 1.0);
        let f = Factor::new(&m, 2);
        assert_eq!(f.terms(), 1);
        assert!(f.solve(1).is_none());
        assert!(f.solve(0).is_some());
    }
}
