//! The baselines behave as their definitions say, and the fit beats them where it should.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{
    CountEstimator, FiniteDifference, FitConfig, Flags, Hostmot2, InverseTime, KalmanConfig,
    KalmanEstimator, PositionEstimator, Sample, TimeStampEstimator, Transition, TriggerMode,
};
use support::*;

fn cruise_rows(est: &mut dyn PositionEstimator) -> Vec<Row> {
    let (x, v) = ripple(100.0, 10.0, 200.0);
    let all = exact_transitions(&x, 0.0, 0.03, 2e-6);
    let st = stored(&all, TriggerMode::Normal, 0);
    let times = sample_times(0.01, 10_000.0, 200);
    run(est, &x, &v, &all, &st, &times, 5, 0)
}

#[test]
fn count_is_the_cell_centre_without_velocity() {
    let mut c = CountEstimator;
    let e = c.estimate(Sample::at_freeze(5, -7));
    assert_eq!((e.position, e.velocity), (-7.0, 0.0));
    assert!(e.quality.flags.contains(Flags::NO_VELOCITY));
}

#[test]
fn finite_difference_is_count_change_over_sample_time() {
    let mut fd = FiniteDifference::new(20e6).unwrap();
    fd.estimate(Sample::at_freeze(0, 10));
    let e = fd.estimate(Sample::at_freeze(20_000, 13));
    assert!((e.velocity - 3000.0).abs() < 1e-9);
    assert_eq!(e.position, 13.0);
}

#[test]
fn inverse_time_is_one_count_over_the_last_interval() {
    let mut it = InverseTime::new(20e6, TriggerMode::Normal).unwrap();
    it.estimate(Sample::at_freeze(0, 0));
    it.push(Transition { t: 1000, count: 1 }).unwrap();
    it.push(Transition { t: 5000, count: 2 }).unwrap();
    let e = it.estimate(Sample::at_freeze(6000, 2));
    assert!((e.velocity - 5000.0).abs() < 1e-9);
    // Down: negative.
    it.push(Transition { t: 9000, count: 1 }).unwrap();
    let e = it.estimate(Sample::at_freeze(9500, 1));
    // 1.5 -> 1.5 (a reversal): zero distance.
    assert_eq!(e.velocity, 0.0);
}

#[test]
fn hostmot2_velocity_decays_as_one_count_over_the_time_since_the_last_transition() {
    let mut h = Hostmot2::new(20e6, TriggerMode::Normal).unwrap();
    h.estimate(Sample::at_freeze(0, 0));
    for k in 1..=5u64 {
        h.push(Transition { t: 2000 * k, count: k as i64 }).unwrap();
        h.estimate(Sample::at_freeze(2000 * k + 100, k as i64));
    }
    let moving = h.estimate(Sample::at_freeze(10_500, 5));
    assert!((moving.velocity - 10_000.0).abs() < 1e-6);
    // One second later with no transition: at most 1 count/s.
    let still = h.estimate(Sample::at_freeze(10_000 + 20_000_000, 5));
    assert!(still.velocity.abs() <= 1.0 + 1e-9, "{}", still.velocity);
    assert!(still.quality.flags.contains(Flags::VELOCITY_BOUNDED));
}

#[test]
fn kalman_tracks_a_rippled_cruise_and_the_fit_beats_every_baseline_but_it() {
    let cfg = FitConfig { order: 3, stamps: 5, ..FitConfig::fixed(2, 3) };
    let fit = rms_position(&cruise_rows(&mut TimeStampEstimator::<5>::new(cfg).unwrap()));
    let kcfg = KalmanConfig { jerk_psd: 1e16, ..KalmanConfig::default() };
    let kalman_rows = cruise_rows(&mut KalmanEstimator::new(kcfg).unwrap());
    let kalman = rms_position(&kalman_rows);
    assert!(kalman < 0.01, "kalman rms {kalman}");
    assert!(rms_velocity(&kalman_rows) < 100.0);
    let count = rms_position(&cruise_rows(&mut CountEstimator));
    let hm2 = rms_position(&cruise_rows(&mut Hostmot2::new(20e6, TriggerMode::Normal).unwrap()));
    assert!(fit < 0.01 * count, "fit {fit} vs count {count}");
    assert!(fit < hm2, "fit {fit} vs hostmot2 {hm2}");
}

#[test]
fn kalman_refuses_bad_tuning() {
    let bad = KalmanConfig { jerk_psd: -1.0, ..KalmanConfig::default() };
    assert!(KalmanEstimator::new(bad).is_err());
    assert!(FiniteDifference::new(f64::NAN).is_err());
}
