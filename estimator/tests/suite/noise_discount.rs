//! The adaptive estimator's spread discounts what the edges' own noise explains: under
//! edge jitter the model error it adds to the prediction's noise is the miss beyond the
//! noise, so a smooth shaft's estimate is not pulled toward the cell centre by noise alone.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, TimeStampEstimator, TriggerMode};
use support::*;

/// The rms position error, counts, of the adaptive default on a shaft at 50 rad/s
/// (3183 counts/s) rippling by `dv` rad/s at 20 Hz, edges jittered by `sigma` counts (the
/// count at each freeze from the same jittered edges as the stamps, as a device counts),
/// with the edge noise it estimated.
fn position_error(dv: f64, sigma: f64, seed: u64) -> (f64, f64) {
    let (x, v) = ripple(50.0, dv, 20.0);
    let all = jittered(&exact_transitions(&x, 0.0, 0.5, 2e-6), &v, sigma, seed);
    let st = stored(&all, TriggerMode::Normal, 1 << 30);
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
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
