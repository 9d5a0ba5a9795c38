//! The behaviours the thesis got wrong, each tested where it went wrong.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{
    FitConfig, Flags, PolyFit, PositionEstimator, Sample, Stamp, StampHistory, TimeStampEstimator,
    Transition, TriggerMode,
};
use support::*;

/// 10^6 s of device clock, in ticks.
const LATE: u64 = 20_000_000_000_000;

#[test]
fn exact_fit_passes_through_every_stamp_after_a_million_seconds() {
    for epoch in [0, LATE, (1u64 << 50) - 7_000] {
        for order in 1..=4u8 {
            let n = usize::from(order) + 1;
            // Irregularly spaced transitions of an accelerating shaft.
            let (x, _) = ripple(60.0, 25.0, 90.0);
            let all = exact_transitions(&x, 0.0, 0.01, 1e-6);
            let st = stored(&all, TriggerMode::Normal, epoch);
            let mut h: StampHistory<5> = StampHistory::new(TriggerMode::Normal);
            for tr in &st {
                h.push(*tr).unwrap();
            }
            let window: Vec<Stamp> = (0..n).map(|k| *h.newest(k).unwrap()).collect();
            let fit = PolyFit::fit(&window, order).unwrap();
            for s in &window {
                let miss = (fit.eval(s.t).x - s.position()).abs();
                assert!(miss < 1e-9, "epoch {epoch}, order {order}: missed a stamp by {miss}");
            }
            assert!(fit.residual() < 1e-9);
        }
    }
}

#[test]
fn least_squares_fit_recovers_a_polynomial_exactly() {
    // Five stamps whose positions (by their offsets, not on half-integers: PolyFit must
    // not care) lie on a real quadratic x = 1.5 + 4e-4 dt - 3e-8 dt² (dt from LATE).
    let x = |dt: f64| 1.5 + 4e-4 * dt - 3e-8 * dt * dt;
    let stamps: Vec<Stamp> = (0..5u64)
        .map(|k| {
            let t = LATE + 1000 * (4 - k) + k * k * 37;
            let dt = (t - LATE) as f64;
            Stamp {
                t,
                count: 0,
                direction: estimator::Direction::Up,
                guessed: false,
                offset: x(dt) + 0.5,
            }
        })
        .collect();
    let fit = PolyFit::fit(&stamps, 2).unwrap();
    for dt in [0.0, 2500.0, 10_000.0] {
        let v = fit.eval(LATE + dt as u64);
        assert!((v.x - x(dt)).abs() < 1e-10, "x at {dt}: {}", v.x);
        assert!((v.dx - (4e-4 - 6e-8 * dt)).abs() < 1e-13, "dx at {dt}: {}", v.dx);
        assert!((v.ddx + 6e-8).abs() < 1e-15, "ddx: {}", v.ddx);
    }
    assert!(fit.residual() < 1e-10);
}

#[test]
fn stamps_are_placed_right_in_both_directions_and_at_reversals() {
    let mut h: StampHistory<8> = StampHistory::new(TriggerMode::Normal);
    h.observe_count(0, 5);
    // 5 -> 6 -> 7 -> 6 -> 5 -> 6: up, up, down (reversal), down, up (reversal).
    let counts = [6, 7, 6, 5, 6];
    for (k, c) in counts.iter().enumerate() {
        h.push(Transition { t: 100 * (k as u64 + 1), count: *c }).unwrap();
    }
    let positions: Vec<f64> = (0..5).rev().map(|k| h.newest(k).unwrap().position()).collect();
    assert_eq!(positions, vec![5.5, 6.5, 6.5, 5.5, 5.5]);
}

/// Samples a cosine reversal of `amplitude` counts at 5 Hz for each fit setting and
/// returns (order, stamps, rms fit, rms count, worst error), asserting the estimate never
/// leaves the cell.
fn reversal(amplitude: f64) -> Vec<(u8, u8, f64, f64, f64)> {
    let w = 2.0 * std::f64::consts::PI * 5.0;
    let x = move |t: f64| 10.2 + amplitude * (w * t).cos();
    let v = move |t: f64| -amplitude * w * (w * t).sin();
    let all = exact_transitions(&x, 0.0, 0.45, 1e-6);
    let st = stored(&all, TriggerMode::Normal, LATE);
    // From the first stamps on: before them the count is all there is.
    let times = sample_times(0.05, 10_000.0, 4000);
    let mut out = Vec::new();
    for (order, stamps) in [(1, 3), (2, 3), (2, 5), (3, 5)] {
        let cfg = FitConfig { order, stamps, ..FitConfig::fixed(2, 3) };
        let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
        let rows = run(&mut est, &x, &v, &all, &st, &times, 5, LATE);
        for r in &rows {
            let c = r.count as f64;
            assert!((c - 0.5..=c + 0.5).contains(&r.estimate.position), "left the cell at {}", r.t);
        }
        // Through a turn inside a cell the guard must act: the fit runs on past the turn
        // and is clamped (flagged) there.
        let peak = amplitude * w;
        assert!(
            amplitude > 10.0
                || rows.iter().any(|r| r.estimate.quality.flags.contains(Flags::CLAMPED)
                    && r.v_true.abs() < 0.2 * peak),
            "order {order}/{stamps}: never clamped at a turn"
        );
        let worst = rows.iter().map(|r| (r.x_true - r.estimate.position).abs()).fold(0.0, f64::max);
        out.push((order, stamps, rms_position(&rows), rms_quantized(&rows), worst));
    }
    out
}

#[test]
fn through_a_fast_reversal_the_estimate_beats_the_count_everywhere() {
    // 200 counts at 5 Hz: up to 6300 counts/s, through zero velocity twice a period.
    for (order, stamps, fit, quant, worst) in reversal(200.0) {
        let (rms_ratio, worst_limit) = match (order, stamps) {
            (1, _) => (0.5, 1.0),
            (2, 5) => (0.1, 0.55),
            _ => (0.1, 0.4),
        };
        assert!(fit < rms_ratio * quant, "order {order}/{stamps}: rms {fit} vs count {quant}");
        assert!(worst < worst_limit, "order {order}/{stamps}: worst {worst}");
    }
}

#[test]
fn through_a_slow_reversal_the_estimate_stays_in_the_cell_and_beats_the_count() {
    // 3 counts at 5 Hz: under 100 counts/s, turning inside a cell, where no stamp can show
    // where the turn is (a parabola through the approach bottoms out ~0.3 counts off).
    for (order, stamps, fit, quant, worst) in reversal(3.0) {
        if order > 1 {
            assert!(worst < 0.8, "order {order}/{stamps}: worst {worst}");
        }
        // A straight line cannot decelerate into a turn: order 1 is within 20 % of the
        // count here (and may err by the whole cell), orders 2 and 3 beat it.
        let limit = if order == 1 { 1.2 * quant } else { quant };
        assert!(fit < limit, "order {order}/{stamps}: rms {fit} vs count {quant}");
        // More stamps reach further into the past: worse at low speed, as the thesis found.
        if order > 1 && stamps == order + 1 {
            assert!(fit < 0.6 * quant, "order {order}/{stamps}: rms {fit} vs count {quant}");
        }
    }
}

#[test]
fn at_standstill_velocity_decays_to_zero_and_position_stays_in_the_cell() {
    // Decelerate uniformly from 2000 counts/s to rest at t = 0.05 s, then stand still.
    let stop = 0.05;
    let x = move |t: f64| {
        let t = t.min(stop);
        0.2 + 2000.0 * t - 0.5 * (2000.0 / stop) * t * t
    };
    let v = move |t: f64| {
        if t < stop {
            2000.0 - (2000.0 / stop) * t
        } else {
            0.0
        }
    };
    let all = exact_transitions(&x, 0.0, 0.6, 1e-6);
    let st = stored(&all, TriggerMode::Normal, 0);
    let times = sample_times(0.001, 1000.0, 599);
    let cfg = FitConfig { order: 2, stamps: 3, ..FitConfig::fixed(2, 3) };
    let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
    let rows = run(&mut est, &x, &v, &all, &st, &times, 5, 0);
    let last_stamp_t = all.last().unwrap().t;
    for r in rows.iter().filter(|r| r.t > last_stamp_t + 0.01) {
        let age = r.t - last_stamp_t;
        assert!(r.estimate.velocity.abs() <= 1.0 / age + 1e-9, "unbounded velocity at {}", r.t);
        let c = r.count as f64;
        assert!((c - 0.5..=c + 0.5).contains(&r.estimate.position));
        assert!(r.estimate.quality.flags.contains(Flags::VELOCITY_BOUNDED));
    }
    let end = rows.last().unwrap();
    assert!(end.estimate.velocity.abs() < 2.0, "still moving: {}", end.estimate.velocity);
    assert!((end.x_true - end.estimate.position).abs() <= 0.5);
}

#[test]
fn at_high_speed_with_lost_stamps_the_newest_are_used() {
    // The thesis' 35,000 counts/s sampled at ~100 Hz: 350 transitions a cycle, 5 kept.
    let x = |t: f64| 35_000.0 * t + 0.3 * (2.0 * std::f64::consts::PI * 3.0 * t).sin();
    let v = |t: f64| {
        35_000.0
            + 0.3 * 2.0 * std::f64::consts::PI * 3.0 * (2.0 * std::f64::consts::PI * 3.0 * t).cos()
    };
    let all = exact_transitions(&x, 0.0, 0.5, 1e-6);
    let st = stored(&all, TriggerMode::Normal, LATE);
    let times = sample_times(0.013, 100.0, 45);
    let cfg = FitConfig { order: 2, stamps: 5, ..FitConfig::fixed(2, 3) };
    let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
    let rows = run(&mut est, &x, &v, &all, &st, &times, 5, LATE);
    for r in &rows[1..] {
        let err = (r.x_true - r.estimate.position).abs();
        assert!(err < 0.02, "off by {err} counts at {}", r.t);
        assert!((r.v_true - r.estimate.velocity).abs() < 0.005 * 35_000.0);
        assert!(r.estimate.quality.flags.contains(Flags::LOST_TRANSITIONS));
    }
}

#[test]
fn skip_and_delay_modes_decode_and_estimate() {
    let (x, v) = ripple(250.0, 25.0, 50.0);
    let all = exact_transitions(&x, 0.0, 0.08, 1e-6);
    for mode in [TriggerMode::Skip(3), TriggerMode::Delay(5_000)] {
        let st = stored(&all, mode, LATE);
        assert!(st.len() < all.len() / 2, "{mode:?} stored too many");
        let times = sample_times(0.02, 10_000.0, 500);
        let cfg = FitConfig { order: 3, stamps: 5, mode, ..FitConfig::fixed(2, 3) };
        let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
        let rows = run(&mut est, &x, &v, &all, &st, &times, 5, LATE);
        let fit = rms_position(&rows);
        assert!(fit < 0.05, "{mode:?}: rms {fit}");
        assert!(rows.iter().all(|r| !r.estimate.quality.flags.contains(Flags::LOST_TRANSITIONS)));
    }
}

#[test]
fn skip_mode_positions_follow_the_stored_counts() {
    let mut h: StampHistory<4> = StampHistory::new(TriggerMode::Skip(3));
    h.observe_count(0, 0);
    for (k, c) in [4, 8, 12].iter().enumerate() {
        let out = h.push(Transition { t: 10 * (k as u64 + 1), count: *c }).unwrap();
        assert_eq!(out.lost, 0);
    }
    assert_eq!(h.newest(0).unwrap().position(), 11.5);
    // A jump of two stored steps means one stored transition was lost.
    let out = h.push(Transition { t: 50, count: 20 }).unwrap();
    assert_eq!(out.lost, 1);
}

#[test]
fn horizon_predicts_ahead() {
    let cfg = FitConfig { order: 1, stamps: 3, ..FitConfig::fixed(2, 3) };
    let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
    for k in 0..4u64 {
        est.push(Transition { t: 2000 * k, count: k as i64 + 1 }).unwrap();
    }
    let now = est.estimate(Sample::at_freeze(6500, 4));
    let ahead = est.estimate(Sample { t: 6500, count: 4, horizon: 1000 });
    assert!((ahead.position - now.position - 0.5).abs() < 1e-9);
}

#[test]
fn bad_configurations_are_refused() {
    let bad = [
        FitConfig { order: 5, stamps: 6, ..FitConfig::fixed(2, 3) },
        FitConfig { order: 3, stamps: 3, ..FitConfig::fixed(2, 3) },
        FitConfig { order: 1, stamps: 6, ..FitConfig::fixed(2, 3) },
        FitConfig { clock_hz: 0.0, ..FitConfig::fixed(2, 3) },
    ];
    for cfg in bad {
        assert!(TimeStampEstimator::<5>::new(cfg).is_err(), "{cfg:?} accepted");
    }
}

#[test]
fn time_going_backwards_is_an_error() {
    let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(FitConfig::default()).unwrap();
    est.push(Transition { t: 100, count: 1 }).unwrap();
    assert!(est.push(Transition { t: 99, count: 2 }).is_err());
}
