//! Rule 4 discounts what the edges' own noise explains: under edge jitter the adaptive
//! estimator's uncertainty is the miss beyond the noise, so a smooth shaft's estimate is
//! not pulled toward the cell centre by noise alone.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, TimeStampEstimator, TriggerMode};
use support::*;

/// The rms position error, counts, of the adaptive default on a shaft at 50 rad/s
/// (3183 counts/s) rippling by `dv` rad/s at 20 Hz, edges jittered by `sigma` counts.
fn position_error(dv: f64, sigma: f64, seed: u64) -> (f64, f64) {
    let (x, v) = ripple(50.0, dv, 20.0);
    let all = exact_transitions(&x, 0.0, 0.5, 2e-6);
    let st = stored(&jittered(&all, &v, sigma, seed), TriggerMode::Normal, 1 << 30);
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
    let times = sample_times(0.05, 10_000.0, 4000);
    let rows = run(&mut est, &x, &v, &all, &st, &times, 5, 1 << 30);
    (rms_position(&rows), est.edge_noise())
}

#[test]
fn noise_alone_does_not_pull_the_estimate_to_the_centre() {
    // Measured (16 Dec 2026): 0.119, 0.161 and 0.130 counts rms, against the count's 0.289.
    // Counting the noise as a miss of the prediction (no discount) gives 0.142, 0.185 and
    // 0.150: the bounds sit between, a regression bound, not a derived one.
    for (dv, sigma, seed, bound) in
        [(0.0, 0.05, 1, 0.13), (0.0, 0.1, 2, 0.172), (5.0, 0.05, 3, 0.14)]
    {
        let (error, noise) = position_error(dv, sigma, seed);
        assert!(noise > 0.5 * sigma, "sigma {sigma}: no noise measured ({noise})");
        assert!(error < bound, "ripple {dv}, sigma {sigma}: rms error {error} (bound {bound})");
    }
}
