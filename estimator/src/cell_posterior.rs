//! The published position of the adaptive estimator: the mean of where the shaft can be,
//! given the fit's prediction with its uncertainty and the count, moved no further from
//! the count than the estimator's promise allows.
//!
//! Two pieces of evidence say where the shaft is at the freeze:
//!
//! - the fit's prediction `a` with a standard deviation `s` the estimator knows each cycle
//!   ([`Spread`]: the edge noise through the fit's leverage at the freeze, plus the model
//!   error of the fit's order, estimated from the next order and from how well the fit
//!   foresaw its recent stamps);
//! - the count: the shaft is inside the count's cell `[low, high]`, whose edges carry the
//!   same timing noise `σ` as the stamps (the count is `c` with probability
//!   `Φ((x − low)/σ) − Φ((x − high)/σ)`).
//!
//! With a flat prior the posterior mean of the position is in closed form
//! ([`soft_cell_mean`]): with `r = √(s² + σ²)`, `α = (a − low)/r`, `β = (a − high)/r`,
//! `E[x] = a + (s²/r)(φ(α) − φ(β)) / (Φ(α) − Φ(β))`. It is the least-mean-square estimate:
//! it stays at the prediction deep inside the cell and moves inward near an edge as far
//! as the prediction's uncertainty says, up to the cell centre (the count) when the fit
//! knows nothing. It replaces the cell guard's rule 4 (the middle of prediction ± a
//! multiple of the uncertainty) for the adaptive estimator.
//!
//! The promise: in every cycle, the chance (under the same posterior) that the position
//! is more than [`PROMISE_MARGIN`] counts worse than the count is at most
//! [`PROMISE_RISK`]. With the count's centre `c` and an output `y > c + δ`, the output is
//! worse than the count by more than `δ` exactly when the truth `x` lies below
//! `c + (y − c − δ)/2` (for `|y − c| ≤ δ` never, by the triangle inequality); so the
//! promise holds when that point is at or below the posterior's `PROMISE_RISK` quantile
//! `a − z s`, i.e. `y − c ≤ 2(a − c − z s) + δ` (mirrored below the centre). The posterior
//! mean is clamped to that interval ([`promised`]): the least-square-error estimate under
//! the constraint, since the expected square error is a parabola in `y`. It moves only
//! estimates within `2 z s` of the centre, and only when `s` is large enough to matter.

use crate::selector::SCORE_GAIN;
use crate::taylor_bias::TaylorBias;
use crate::time_stamp_estimator::NOISE_K;

/// How much worse than the count the position may be, counts, at most
/// [`PROMISE_RISK`] of the time (issue 12: "never more than 0.05 counts worse than the plain
/// count in more than 0.1 % of cycles").
pub(crate) const PROMISE_MARGIN: f64 = 0.05;
/// The chance per cycle, under the estimator's own posterior, that the position breaks
/// [`PROMISE_MARGIN`].
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) const PROMISE_RISK: f64 = 1e-3;
/// Kept inside the margin, counts: at `|y − c| = δ` exactly a truth on the other side
/// of the centre is worse by `δ` to the last bit, and round-off decides.
const ROUND_OFF: f64 = 1e-9;
/// The standard normal quantile of `1 - PROMISE_RISK`.
const PROMISE_Z: f64 = 3.090_232_306_167_813;

/// What the adaptive estimator knows of its prediction's error at the freeze.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Spread {
    /// Standard deviation of the prediction, counts.
    pub prediction: f64,
    /// Timing noise of a cell edge, counts rms.
    pub edge: f64,
}

impl Spread {
    /// The spread of a prediction of order `p` at the freeze, from the edge noise `noise`
    /// (counts rms), the fit's leverage there (`leverage.0`, the variance factor of its
    /// value; `leverage.1`, that of order `p + 1` through the same window when it can be
    /// fitted), the change `order_change` that order `p + 1` makes to the prediction, and
    /// `misses`: the fit's mean square one-stamp miss, counts², with the freeze's distance
    /// from the newest stamp in newest intervals raised to `p + 1` (`None` before a miss).
    ///
    /// Variance `noise² · h` (`h` the leverage) plus the square model error, the largest of
    /// three estimates of it:
    ///
    /// - the next order's change beyond what noise explains: the change of nested
    ///   least-squares fits has the noise variance `noise² (h_{p+1} − h_p)`, and only a
    ///   change beyond [`NOISE_K`] times its root counts (a single draw of it is too noisy
    ///   to subtract from). It is the error of truncating the motion at order `p`, the
    ///   next term `c_{p+1} u^{p+1}` taken at the freeze: it grows with the time since the
    ///   newest stamp;
    /// - the recent misses beyond what noise explains (a miss of a new stamp holds its own
    ///   noise and the fit's, `noise² (1 + h)`), scaled to the freeze as the truncation
    ///   term grows, at most to the one full interval the misses were measured over;
    /// - `trend`: the misses' Taylor bias `(sums, age in ticks, order)`, their next term
    ///   `β I^(p+1)` fitted over the recent intervals `I` and carried to the freeze's age,
    ///   its square less its noise ([`TaylorBias::square_at`]): unlike the scaled misses
    ///   it follows the freeze beyond the newest interval, where a turn puts it.
    pub fn new(
        noise: f64,
        leverage: (f64, Option<f64>),
        order_change: f64,
        misses: Option<(f64, f64)>,
        trend: Option<(TaylorBias, f64, u8)>,
    ) -> Spread {
        let n2 = noise * noise;
        let h = leverage.0.max(0.0);
        let extra = leverage.1.map_or(0.0, |h1| (h1 - h).max(0.0));
        let truncation = (order_change.abs() - NOISE_K * noise * extra.sqrt()).max(0.0);
        let missed = misses.map_or(0.0, |(score, reach)| {
            (score - n2 * (1.0 + h)).max(0.0).sqrt() * reach.min(1.0)
        });
        let trended = trend.map_or(0.0, |(bias, age, order)| {
            bias.square_at(age, order, n2 * (1.0 + h), SCORE_GAIN).sqrt()
        });
        let model = truncation.max(missed).max(trended);
        let var = n2 * h + model * model;
        Spread { prediction: if var.is_finite() { var.sqrt() } else { f64::INFINITY }, edge: noise }
    }
}

/// The published position in the cell `[low, high]` (centre `centre`) from the prediction
/// `a` (in the cell) and its `spread`: the posterior mean ([`soft_cell_mean`]) within the
/// interval the promise allows ([`promised`]), and in the cell.
pub(crate) fn position(a: f64, spread: Spread, low: f64, high: f64, centre: f64) -> f64 {
    let mean = soft_cell_mean(a, spread, low, high);
    let (lo, hi) = promised(a - centre, spread.prediction);
    (mean - centre).clamp(lo, hi).clamp(low - centre, high - centre) + centre
}

/// The interval `[lo, hi]`, relative to the cell centre, in which a position keeps the
/// promise for a prediction `a` (relative to the centre) of standard deviation `s`.
pub(crate) fn promised(a: f64, s: f64) -> (f64, f64) {
    let zs = if s.is_finite() && s > 0.0 { PROMISE_Z * s } else { 0.0 };
    let m = PROMISE_MARGIN - ROUND_OFF;
    let hi = (2.0 * (a - zs) + m).max(m);
    let lo = (2.0 * (a + zs) - m).min(-m);
    (lo, hi)
}

/// The mean of the position given a prediction `a` with standard deviation
/// `spread.prediction` and a count whose cell `[low, high]` has edges with timing noise
/// `spread.edge` (flat prior). `a` itself when neither is uncertain; the prediction clamped
/// to the cell if the numbers leave no posterior.
pub(crate) fn soft_cell_mean(a: f64, spread: Spread, low: f64, high: f64) -> f64 {
    let s2 = spread.prediction * spread.prediction;
    let r = (s2 + spread.edge * spread.edge).sqrt();
    if !(r.is_finite() && r > 1e-12 && s2.is_finite()) {
        return a;
    }
    let (alpha, beta) = ((a - low) / r, (a - high) / r);
    // Both edges beyond DEEP r: the correction is below e^(-DEEP²/2) s, far below a
    // count's f64 spacing; skip the four exponentials (most cycles).
    if alpha >= DEEP && beta <= -DEEP {
        return a;
    }
    // Φ(α) − Φ(β) in whichever form keeps its digits.
    let mass = if beta > 0.0 {
        upper_tail(beta) - upper_tail(alpha)
    } else if alpha < 0.0 {
        upper_tail(-alpha) - upper_tail(-beta)
    } else {
        1.0 - upper_tail(alpha) - upper_tail(-beta)
    };
    let mean = a + s2 / r * (density(alpha) - density(beta)) / mass;
    if mass > 1e-300 && mean.is_finite() {
        mean
    } else {
        a.clamp(low, high)
    }
}

/// Standardised distance from both edges beyond which the posterior mean is the prediction.
const DEEP: f64 = 9.0;

/// The standard normal density.
fn density(z: f64) -> f64 {
    const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_7;
    INV_SQRT_2PI * (-0.5 * z * z).exp()
}

/// The standard normal upper tail `Q(z) = 1 − Φ(z)`.
fn upper_tail(z: f64) -> f64 {
    0.5 * erfc(z * core::f64::consts::FRAC_1_SQRT_2)
}

/// The complementary error function, relative error below 1.2e-7 everywhere (the
/// Chebyshev fit of Numerical Recipes' `erfcc`): one `exp`, no allocation, no branch on
/// the size of `x`.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let tail = t * (-z * z + poly).exp();
    if x >= 0.0 {
        tail
    } else {
        2.0 - tail
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spread_adds_the_model_error_beyond_noise_to_the_noise_through_the_leverage() {
        // Noise 0.02 through a leverage of 0.25: 0.01; no model error.
        let s = Spread::new(0.02, (0.25, Some(0.5)), 0.0, None, None);
        assert!((s.prediction - 0.01).abs() < 1e-12 && s.edge == 0.02, "{s:?}");
        // A next-order change within 3 sd of its noise (0.02 · √0.25 = 0.01) adds nothing;
        // beyond, the excess: 0.05 − 0.03 = 0.02.
        let s = Spread::new(0.02, (0.25, Some(0.5)), 0.029, None, None);
        assert!((s.prediction - 0.01).abs() < 1e-12, "{s:?}");
        let s = Spread::new(0.02, (0.25, Some(0.5)), -0.05, None, None);
        assert!((s.prediction - (1e-4f64 + 4e-4).sqrt()).abs() < 1e-12, "{s:?}");
        // Without a next order the change counts whole.
        let s = Spread::new(0.0, (0.25, None), 0.03, None, None);
        assert!((s.prediction - 0.03).abs() < 1e-12);
        // Misses of mean square 0.02² · 1.25 are noise alone; 0.02² · 1.25 + 0.03² leave
        // 0.03 of model error, at the freeze scaled by the reach, at most 1.
        let s = Spread::new(0.02, (0.25, Some(0.5)), 0.0, Some((5e-4, 1.0)), None);
        assert!((s.prediction - 0.01).abs() < 1e-12, "{s:?}");
        let score = 5e-4 + 9e-4;
        let s = Spread::new(0.02, (0.25, Some(0.5)), 0.0, Some((score, 0.5)), None);
        assert!((s.prediction - (1e-4f64 + 0.015f64.powi(2)).sqrt()).abs() < 1e-12, "{s:?}");
        let s = Spread::new(0.02, (0.25, Some(0.5)), 0.0, Some((score, 8.0)), None);
        assert!((s.prediction - (1e-4f64 + 9e-4).sqrt()).abs() < 1e-12, "{s:?}");
        // The larger of the two model errors, not their sum.
        let s = Spread::new(0.02, (0.25, Some(0.5)), -0.05, Some((score, 1.0)), None);
        assert!((s.prediction - (1e-4f64 + 9e-4).sqrt()).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn the_spread_takes_the_taylor_bias_at_the_freeze_when_it_is_the_largest() {
        // Misses of 0.01 counts over intervals of 1e4 ticks by a quadratic: at a freeze
        // 2e4 ticks on, 0.01 · 2³ = 0.08 counts of bias, well above the misses scaled to
        // one interval (0.01) and the next order's change (0).
        let mut bias = TaylorBias::default();
        for _ in 0..50 {
            bias.add(0.01, 1e4, 2, SCORE_GAIN);
        }
        let trend = Some((bias, 2e4, 2));
        let s = Spread::new(0.0, (0.25, Some(0.5)), 0.0, Some((1e-4, 8.0)), trend);
        assert!((s.prediction - 0.08).abs() < 1e-12, "{s:?}");
        // With noise 0.02 its square loses the noise of the estimate carried as far:
        // 0.02² · 1.25 · 0.1 / 1.9 · 2⁶.
        let s = Spread::new(0.02, (0.25, Some(0.5)), 0.0, None, trend);
        let model2 = 0.08f64.powi(2) - 4e-4 * 1.25 * 0.1 / 1.9 * 64.0;
        assert!((s.prediction - (1e-4 + model2).sqrt()).abs() < 1e-12, "{s:?}");
        // Smaller than another estimate of the model error: that one.
        let s = Spread::new(0.0, (0.25, Some(0.5)), 0.3, None, trend);
        assert!((s.prediction - 0.3).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn the_position_lies_between_the_prediction_and_the_centre() {
        // What the guard's guarantees rest on: never further from the truth than both the
        // prediction and the count are.
        for k in 0..=40 {
            let a = 9.5 + k as f64 / 40.0;
            for s in [0.0, 1e-4, 0.01, 0.03, 0.1, 0.3, 1.0, 30.0] {
                for edge in [0.0, 0.005, 0.05, 0.2] {
                    let y = position(a, Spread { prediction: s, edge }, 9.5, 10.5, 10.0);
                    let (lo, hi) = if a < 10.0 { (a, 10.0) } else { (10.0, a) };
                    assert!(y >= lo - 1e-12 && y <= hi + 1e-12, "a {a} s {s} edge {edge}: {y}");
                }
            }
        }
    }

    #[test]
    fn erfc_matches_reference_values() {
        // erfc at 0, 0.5, 1, 2, 3 and -1 (Abramowitz and Stegun, table 7.1).
        for (x, want) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
            (-1.0, 1.842_700_792_949_715),
        ] {
            assert!(((erfc(x) - want) / want).abs() < 1.2e-7, "erfc({x}) = {} not {want}", erfc(x));
        }
        // The quantile the promise uses: Q(z) = 0.001.
        assert!((upper_tail(PROMISE_Z) - PROMISE_RISK).abs() < 1e-9);
    }

    /// The posterior mean by brute-force quadrature of `φ((x − a)/s) · P(count | x)`.
    fn quadrature(a: f64, sp: Spread, low: f64, high: f64) -> f64 {
        let cdf = |z: f64| 1.0 - upper_tail(z);
        let (mut w, mut wx) = (0.0, 0.0);
        let steps = 200_000;
        let (from, to) = (low - 10.0 * sp.edge - 1.0, high + 10.0 * sp.edge + 1.0);
        for k in 0..steps {
            let x = from + (to - from) * (k as f64 + 0.5) / steps as f64;
            let like = density((x - a) / sp.prediction)
                * (cdf((x - low) / sp.edge) - cdf((x - high) / sp.edge));
            w += like;
            wx += like * x;
        }
        wx / w
    }

    #[test]
    fn the_closed_form_mean_is_the_posterior_mean() {
        for (a, s, e) in [
            (10.2, 0.1, 0.02),
            (10.45, 0.1, 0.05),
            (9.55, 0.3, 0.01),
            (10.0, 0.05, 0.05),
            (10.49, 0.02, 0.001),
            (9.5, 1.0, 0.05),
        ] {
            let sp = Spread { prediction: s, edge: e };
            let got = soft_cell_mean(a, sp, 9.5, 10.5);
            let want = quadrature(a, sp, 9.5, 10.5);
            assert!((got - want).abs() < 1e-4, "a {a} s {s} e {e}: {got} vs {want}");
        }
    }

    #[test]
    fn the_mean_keeps_a_sure_prediction_and_gives_the_centre_for_none() {
        let sure = Spread { prediction: 1e-3, edge: 1e-3 };
        assert!((soft_cell_mean(10.3, sure, 9.5, 10.5) - 10.3).abs() < 1e-12);
        // Near an edge it moves inward, and more for a less certain prediction.
        let (a, b) =
            (Spread { prediction: 0.05, edge: 0.01 }, Spread { prediction: 0.1, edge: 0.01 });
        let (ma, mb) = (soft_cell_mean(10.45, a, 9.5, 10.5), soft_cell_mean(10.45, b, 9.5, 10.5));
        assert!(mb < ma && ma < 10.45, "{ma} {mb}");
        let lost = Spread { prediction: 1e3, edge: 0.01 };
        assert!((soft_cell_mean(10.45, lost, 9.5, 10.5) - 10.0).abs() < 1e-3);
        // No uncertainty at all: the prediction.
        let none = Spread { prediction: 0.0, edge: 0.0 };
        assert_eq!(soft_cell_mean(10.45, none, 9.5, 10.5), 10.45);
    }

    #[test]
    fn the_promise_moves_only_what_could_break_it() {
        let m = PROMISE_MARGIN - ROUND_OFF;
        // Within the margin of the centre nothing is ever worse than the count by more.
        assert_eq!(promised(0.04, 0.1), (-m, m));
        // A prediction 0.2 above the centre with s = 0.02: 2 (0.2 − 0.0618) + 0.05 = 0.326.
        let (lo, hi) = promised(0.2, 0.02);
        assert!((hi - 0.326_390_7).abs() < 1e-6 && lo == -m, "{lo} {hi}");
        let y = position(10.2, Spread { prediction: 0.02, edge: 0.0 }, 9.5, 10.5, 10.0);
        assert!((y - 10.2).abs() < 1e-12, "{y}");
        // The same prediction with s = 0.08 could be the centre's: held to 0.05 from it.
        let y = position(10.2, Spread { prediction: 0.08, edge: 0.0 }, 9.5, 10.5, 10.0);
        assert!((y - 10.05).abs() < 1e-8, "{y}");
        // Mirrored below the centre.
        let y = position(9.8, Spread { prediction: 0.08, edge: 0.0 }, 9.5, 10.5, 10.0);
        assert!((y - 9.95).abs() < 1e-8, "{y}");
        // Checked at its edge: a truth at the posterior quantile a − z s breaks the margin
        // by nothing (but round-off).
        let (a, s) = (0.3, 0.05);
        let (_, hi) = promised(a, s);
        let x = a - PROMISE_Z * s;
        assert!(((hi - x) - (x + PROMISE_MARGIN)).abs() < 1e-8);
        // Never out of the cell, whatever the spread.
        for s in [0.0, 0.01, 0.3, 10.0, f64::INFINITY, f64::NAN] {
            let y = position(10.49, Spread { prediction: s, edge: 0.05 }, 9.5, 10.5, 10.0);
            assert!((9.5..=10.5).contains(&y), "s {s}: {y}");
        }
    }
}
