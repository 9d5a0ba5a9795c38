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

/// The root of the mean of `edge_noise()²` over the second half of `edges` edges of a
/// shaft at 6366 counts/s with a 10 % ripple at 50 Hz (the study's cruise), its edges
/// jittered by `sigma` counts rms, sampled at every edge.
fn mean_measured(sigma: f64, seed: u64, edges: usize) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    let x = move |t: f64| 0.3 + 6366.0 * t + 636.6 / (tau * 50.0) * (tau * 50.0 * t).sin();
    let v = move |t: f64| 6366.0 + 636.6 * (tau * 50.0 * t).cos();
    let all = exact_transitions(&x, 0.0, edges as f64 / 6366.0, 2e-6);
    let st = stored(&jittered(&all, &v, sigma, seed), TriggerMode::Normal, 1 << 30);
    let mut est: TimeStampEstimator = TimeStampEstimator::new(FitConfig::default()).unwrap();
    let (mut sum, mut n) = (0.0, 0usize);
    for (k, tr) in st.iter().enumerate() {
        est.push(*tr).unwrap();
        est.estimate(Sample::at_freeze(tr.t + 100, tr.count));
        if k >= st.len() / 2 {
            sum += est.edge_noise().powi(2);
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

#[test]
fn edge_noise_is_unbiased_on_a_curving_shaft() {
    // Over some 2500 edges the estimate's own scatter is a few per cent; its bias must be
    // smaller than that. The least residual variance over every candidate of 8 stamps or
    // more (the estimate before) gave 0.79-0.85 of sigma here and on every noisy row of
    // the study: the minimum of many estimates is biased low.
    for (sigma, seed) in [(0.01, 3), (0.02, 4), (0.05, 5)] {
        let ratio = mean_measured(sigma, seed, 5000) / sigma;
        assert!((0.93..=1.07).contains(&ratio), "sigma {sigma}: edge noise / sigma = {ratio}");
    }
}
