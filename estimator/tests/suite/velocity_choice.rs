//! The adaptive estimator chooses its velocity apart from its position: the slope of the
//! least estimated risk (variance and bias), not the slope of whichever window foresaw the
//! newest stamp best.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, Flags, TimeStampEstimator, TriggerMode};
use support::*;

/// The rms velocity error, counts/s, of the adaptive default on the cycles whose velocity
/// the cell guard left alone (no `VELOCITY_BOUNDED`), on a shaft at `v0` rad/s whose edges
/// are jittered by `sigma` counts, sampled at 10 kHz, pooled over the runs of `seeds`;
/// and the share of such cycles.
fn unbounded_velocity_error(v0: f64, sigma: f64, seeds: &[u64]) -> (f64, f64) {
    let (x, v) = ripple(v0, 0.0, 20.0);
    let all = exact_transitions(&x, 0.0, 0.5, 2e-6);
    let times = sample_times(0.05, 10_000.0, 4000);
    let mut free: Vec<Row> = Vec::new();
    for &seed in seeds {
        let st = stored(&jittered(&all, &v, sigma, seed), TriggerMode::Normal, 1 << 30);
        let mut est: TimeStampEstimator<16> =
            TimeStampEstimator::new(FitConfig::default()).unwrap();
        let rows = run(&mut est, &x, &v, &all, &st, &times, 5, 1 << 30);
        free.extend(
            rows.iter().filter(|r| !r.estimate.quality.flags.contains(Flags::VELOCITY_BOUNDED)),
        );
    }
    (rms_velocity(&free), free.len() as f64 / (seeds.len() * times.len()) as f64)
}

#[test]
fn under_edge_noise_the_velocity_is_not_the_slope_of_the_position_window() {
    // Under jitter the window that best foresees the next stamp is often shorter than the
    // one whose slope is steadiest (a slope's variance falls with the cube of the window,
    // a one-interval prediction's hardly below the noise). Measured (16 Dec 2026), pooled
    // over three seeds, on four sets of seeds: 22.3-24.9, 37.7-40.2 and 56.5-59.7 counts/s
    // rms at 20, 50 and 100 rad/s; the position window's slope gives 36.8-49.0, 56.4-62.0
    // and 85.8-100.3. The bounds sit between: a regression bound, not a derived one. (On
    // the 3 % of cycles the guard bounds, rule 2's shrinking dominates both.)
    for (v0, bound) in [(20.0, 31.0), (50.0, 48.0), (100.0, 72.0)] {
        let (error, share) = unbounded_velocity_error(v0, 0.05, &[1, 2, 3]);
        assert!(share > 0.9, "{v0} rad/s: only {share} of cycles unbounded");
        assert!(error < bound, "{v0} rad/s: {error} counts/s rms (bound {bound})");
    }
}
