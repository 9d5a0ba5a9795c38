//! The servo loop may not allocate: 10^5 updates of every estimator, counted by a global
//! allocator, must make no heap allocation.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{
    CountEstimator, FiniteDifference, FitConfig, Hostmot2, InverseTime, KalmanConfig,
    KalmanEstimator, PositionEstimator, RawPair, RegisterDecoder, Sample, TimeStampEstimator,
    Transition, TriggerMode, REGISTER_DEPTH,
};
use support::*;

#[test]
fn one_hundred_thousand_updates_allocate_nothing() {
    // Prepared before counting: 10^5 transitions of a rippled cruise, latched.
    let (x, _) = ripple(1000.0, 100.0, 200.0);
    let all = exact_transitions(&x, 0.0, 1.6, 2e-6);
    let st = stored(&all, TriggerMode::Normal, 1 << 40);
    assert!(st.len() >= 100_000, "only {} transitions", st.len());
    let st = &st[..100_000];

    let cfg = FitConfig { order: 3, stamps: 5, ..FitConfig::default() };
    let mut estimators: [&mut dyn PositionEstimator; 6] = [
        &mut TimeStampEstimator::<16>::new(cfg).unwrap(),
        &mut CountEstimator,
        &mut FiniteDifference::new(20e6).unwrap(),
        &mut InverseTime::new(20e6, TriggerMode::Normal).unwrap(),
        &mut Hostmot2::new(20e6, TriggerMode::Normal).unwrap(),
        &mut KalmanEstimator::new(KalmanConfig::default()).unwrap(),
    ];
    let mut decoder = RegisterDecoder::new();
    let mut regs = [RawPair::default(); REGISTER_DEPTH];
    let mut out = [Transition::default(); REGISTER_DEPTH];
    let mut checksum = 0.0;

    let before = testkit::Tally::current().allocs;
    for tr in st {
        regs.copy_within(0..REGISTER_DEPTH - 1, 1);
        regs[0] = RawPair { count: tr.count as u32, stamp: tr.t & ((1 << 50) - 1) };
        let decoded = decoder.decode(&regs, &mut out).unwrap();
        let sample = Sample::at_freeze(tr.t + 100, tr.count);
        for e in estimators.iter_mut() {
            for new in &out[..decoded.new] {
                e.push(*new).unwrap();
            }
            checksum += e.estimate(sample).position;
        }
    }
    let after = testkit::Tally::current().allocs;
    assert!(checksum.is_finite());
    assert_eq!(after - before, 0, "the update loop allocated {} times", after - before);
}
