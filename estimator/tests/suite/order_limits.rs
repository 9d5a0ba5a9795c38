//! What the estimator publishes at the edges of its configuration: order 0 (the newest
//! edge, as configured), a window that cannot carry the order asked for (fitted lower and
//! flagged), and a prediction horizon (position and velocity ahead, guarded in the cell).

#![allow(clippy::unwrap_used)]

use estimator::{FitConfig, Flags, PositionEstimator, Sample, TimeStampEstimator, Transition};

#[test]
fn order_zero_configured_publishes_the_newest_edge() {
    // Asked for order 0, the constant through the newest stamp is the answer (it is the
    // count only when more was asked for and the stamps could not give it).
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(0, 1)).unwrap();
    est.push(Transition { t: 1000, count: 4 }).unwrap();
    est.push(Transition { t: 3000, count: 5 }).unwrap();
    let e = est.estimate(Sample::at_freeze(3500, 5));
    assert_eq!(e.position, 4.5);
    assert_eq!((e.velocity, e.quality.order, e.quality.stamps_used), (0.0, 0, 1));
    assert_eq!(e.quality.flags, Flags::NONE);
}

#[test]
fn a_window_that_cannot_carry_the_order_is_fitted_lower_and_flagged() {
    // Three stamps, the newest two latched in the same tick: no quadratic through them,
    // the line is fitted and the estimate says so.
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(2, 3)).unwrap();
    for (t, count) in [(0, 0), (1000, 1), (3000, 2), (3000, 3)] {
        est.push(Transition { t, count }).unwrap();
    }
    let e = est.estimate(Sample::at_freeze(3100, 3));
    assert_eq!((e.quality.order, e.quality.stamps_used), (1, 3));
    assert!(e.quality.flags.contains(Flags::REDUCED_ORDER), "{:?}", e.quality.flags);
    assert!((2.5..=3.5).contains(&e.position), "{}", e.position);
}

#[test]
fn a_horizon_gives_the_position_and_velocity_ahead() {
    // A line at 4000 counts/s (an edge every 5000 ticks), frozen 1000 ticks after the
    // newest stamp with a horizon of 1000 ticks: 0.2 counts in now, 0.4 ahead.
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(1, 3)).unwrap();
    for k in 0..6u64 {
        est.push(Transition { t: 10_000 + 5000 * k, count: k as i64 }).unwrap();
    }
    let now = Sample::at_freeze(36_000, 5);
    let ahead = Sample { horizon: 1000, ..now };
    let mut twin = est;
    let e_now = est.estimate(now);
    let e_ahead = twin.estimate(ahead);
    assert!((e_now.position - 4.7).abs() < 1e-9, "{}", e_now.position);
    assert!((e_ahead.position - 4.9).abs() < 1e-9, "{}", e_ahead.position);
    assert!((e_ahead.velocity - 4000.0).abs() < 1e-6, "{}", e_ahead.velocity);
    assert_eq!(e_ahead.quality.age, 1000);
}

#[test]
fn fewer_stamps_than_configured_are_flagged_even_at_the_full_order() {
    // A line through 5 stamps, asked with 3: still a line, but through fewer stamps than
    // configured, and flagged so; with 5 the flag goes.
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(1, 5)).unwrap();
    for k in 0..6u64 {
        est.push(Transition { t: 10_000 + 5000 * k, count: k as i64 }).unwrap();
        let e = est.estimate(Sample::at_freeze(11_000 + 5000 * k, k as i64));
        let held = est.history().len();
        if held < 2 {
            continue;
        }
        assert_eq!(e.quality.order, 1, "{held} stamps");
        assert_eq!(usize::from(e.quality.stamps_used), held.min(5));
        assert_eq!(
            e.quality.flags.contains(Flags::REDUCED_ORDER),
            held < 5,
            "{held} stamps: {:?}",
            e.quality.flags
        );
    }
}

#[test]
fn the_estimator_is_named_fit() {
    // A short stable name, used in tables and JSON (the trait says so; lab compare lists it).
    let est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
    assert_eq!(est.name(), "fit");
}
