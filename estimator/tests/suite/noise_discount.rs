//! The estimator discounts what the edges' own noise explains: under edge jitter the
//! adaptive spread's model error is the miss beyond the noise, and a fixed window long
//! enough to estimate the noise counts only the next order's change beyond it as
//! uncertainty, so a smooth shaft's estimate is not pulled toward the cell centre by noise
//! alone.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, TimeStampEstimator, TriggerMode};
use support::*;

/// The rms position error, counts, of the adaptive default on a shaft at 50 rad/s
/// (3183 counts/s) rippling by `dv` rad/s at 20 Hz, edges jittered by `sigma` counts (the
/// count at each freeze from the same jittered edges as the stamps, as a device counts),
/// with the edge noise it estimated.
fn position_error(dv: f64, sigma: f64, seed: u64) -> (f64, f64) {
    position_error_of(FitConfig::default(), dv, sigma, seed)
}

/// [`position_error`] of the estimator `config`.
fn position_error_of(config: FitConfig, dv: f64, sigma: f64, seed: u64) -> (f64, f64) {
    let (x, v) = ripple(50.0, dv, 20.0);
    let all = jittered(&exact_transitions(&x, 0.0, 0.5, 2e-6), &v, sigma, seed);
    let st = stored(&all, TriggerMode::Normal, 1 << 30);
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(config).unwrap();
    let times = sample_times(0.05, 10_000.0, 4000);
    let rows = run(&mut est, &x, &v, &all, &st, &times, 5, 1 << 30);
    (rms_position(&rows), est.edge_noise())
}

#[test]
fn noise_alone_does_not_pull_the_estimate_to_the_centre() {
    // Measured (16 Dec 2026, the posterior position): 0.0345, 0.0889 and 0.0478 counts
    // rms, against the count's 0.289. Counting the whole miss as model error (no noise
    // discount, tried once locally) gives 0.0373, 0.1271 and 0.0529: the bounds sit
    // between, a regression bound, not a derived one. (Before, the count came from the
    // exact edges and the stamps from the jittered ones: the history then saw stamps of
    // counts already read, guessed reversals, and estimated 2.7 times the noise.)
    for (dv, sigma, seed, bound) in
        [(0.0, 0.05, 1, 0.036), (0.0, 0.1, 2, 0.105), (5.0, 0.05, 3, 0.05)]
    {
        let (error, noise) = position_error(dv, sigma, seed);
        assert!(noise > 0.5 * sigma && noise < 1.5 * sigma, "sigma {sigma}: noise {noise}");
        assert!(error < bound, "ripple {dv}, sigma {sigma}: rms error {error} (bound {bound})");
    }
}

#[test]
fn a_fixed_window_long_enough_to_see_the_noise_adds_no_uncertainty_for_it() {
    // A fixed line through 12 stamps estimates the edge noise too (from its own residual:
    // 8 stamps or more). On a cruising shaft it then has no model error, and its error is
    // its own noise: a least-squares line through n equally spaced stamps has the variance
    // σ² (1/n + (u + (n - 1)/2)² / (n (n² - 1) / 12)) at u intervals past the newest, at
    // most at u = 1 over a freeze's interval; 30 % is left for the jitter's uneven spacing.
    // Measured (16 Dec 2026): 0.031 and 0.070 counts rms for σ = 0.05 and 0.1. Taking the
    // noise for model error instead (the next order's change plus 3σ, not minus) makes
    // rule 4 pull estimates near the edges inward: 0.092 and 0.239, tried once locally.
    let n = 12.0f64;
    let worst_leverage = 1.0 / n + (1.0 + (n - 1.0) / 2.0).powi(2) / (n * (n * n - 1.0) / 12.0);
    for (sigma, seed) in [(0.05, 1), (0.1, 2)] {
        let (error, noise) = position_error_of(FitConfig::fixed(1, 12), 0.0, sigma, seed);
        assert!(noise > 0.5 * sigma && noise < 1.5 * sigma, "sigma {sigma}: noise {noise}");
        let bound = 1.3 * sigma * worst_leverage.sqrt();
        assert!(error < bound, "sigma {sigma}: rms error {error} (bound {bound})");
    }
}
