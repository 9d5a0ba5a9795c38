//! The adaptive estimator's measure of its edges' timing noise (`edge_noise`, what the
//! daemon reports and what rule 4 discounts from a prediction's miss) follows the jitter
//! the edges really have.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, PositionEstimator, Sample, TimeStampEstimator, TriggerMode};
use support::*;

/// `edge_noise` after 1000 edges of a shaft at 2000 counts/s jittered by `sigma` counts.
fn measured(sigma: f64, seed: u64) -> f64 {
    let x = |t: f64| 0.3 + 2000.0 * t;
    let v = |_t: f64| 2000.0;
    let all = exact_transitions(&x, 0.0, 0.5, 1e-5);
    let st = stored(&jittered(&all, &v, sigma, seed), TriggerMode::Normal, 1 << 30);
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
    for tr in &st {
        est.push(*tr).unwrap();
        est.estimate(Sample::at_freeze(tr.t + 100, tr.count));
    }
    est.edge_noise()
}

#[test]
fn edge_noise_follows_the_edges_jitter() {
    for (sigma, seed) in [(0.01, 1), (0.04, 2)] {
        let got = measured(sigma, seed);
        // A residual through 16 jittered stamps, smoothed: close to sigma, not off by the
        // latch's 1e-5 counts or by a count.
        assert!((0.5 * sigma..=1.5 * sigma).contains(&got), "sigma {sigma}: edge noise {got}");
    }
    // Exact edges: only the latch's rounding (25 ns, 5e-5 counts at this speed) is left.
    assert!(measured(0.0, 0) < 1e-4);
}
