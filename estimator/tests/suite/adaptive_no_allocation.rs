//! The adaptive default at its 32-stamp window, with every candidate scored, allocates
//! nothing per update (10^5 updates, counted on this thread by testkit's allocator).

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, PositionEstimator, Sample, TimeStampEstimator, TriggerMode};
use support::*;

#[test]
fn adaptive_updates_allocate_nothing() {
    let (x, _) = ripple(1000.0, 100.0, 200.0);
    let all = exact_transitions(&x, 0.0, 1.6, 2e-6);
    let exact_v = |_t: f64| 1000.0 * COUNTS_PER_RAD;
    let noisy = jittered(&all, &exact_v, 0.01, 3);
    let st = stored(&noisy, TriggerMode::Normal, 1 << 40);
    let st = &st[..100_000];
    let mut est: TimeStampEstimator = TimeStampEstimator::new(FitConfig::default()).unwrap();
    let mut checksum = 0.0;
    let before = testkit::Tally::current().allocs;
    for tr in st {
        est.push(*tr).unwrap();
        let e = est.estimate(Sample::at_freeze(tr.t + 100, tr.count));
        checksum += e.position + e.velocity;
    }
    let after = testkit::Tally::current().allocs;
    assert!(checksum.is_finite());
    // The window really was chosen among the long ones at some point (the candidates ran).
    assert!(est.edge_noise() > 0.0);
    assert_eq!(after - before, 0, "adaptive updates allocated {} times", after - before);
}
