//! What the estimator publishes beyond the position: acceleration, flags and quality
//! fields; large counts; least squares on a real polynomial; reset; the history's
//! direction and ordering rules; the corrected estimate's dynamic and delay terms.

#![allow(clippy::unwrap_used)]

use estimator::{
    Corrections, Direction, FitConfig, Flags, Operating, PolyFit, PositionEstimator, Sample, Stamp,
    StampHistory, TimeStampEstimator, Transition, TriggerMode,
};
use nalgebra::{DMatrix, DVector};

const LATE: u64 = 20_000_000_000_000;

/// Transitions of `x(t) = c0 + v t + a t² / 2` (counts, t in ticks / 20 MHz) from `c0`
/// upward: count `k` is entered when `x` crosses `k - 0.5`.
fn accelerating(c0: i64, v: f64, a: f64, n: i64) -> Vec<Transition> {
    (1..=n)
        .map(|k| {
            // Solve c0 - 0.5 + ... : x(t) - c0 = k - 0.5 for t (seconds).
            let d = k as f64 - 0.5;
            let t = (-v + (v * v + 2.0 * a * d).sqrt()) / a;
            Transition { t: LATE + (t * 20e6).round() as u64, count: c0 + k }
        })
        .collect()
}

#[test]
fn acceleration_of_a_uniformly_accelerating_shaft() {
    let (v, a) = (2000.0, 4e5);
    for (order, stamps) in [(2u8, 3u8), (2, 5), (3, 5)] {
        let mut est: TimeStampEstimator<16> =
            TimeStampEstimator::new(FitConfig::fixed(order, stamps)).unwrap();
        let trs = accelerating(0, v, a, 40);
        for tr in &trs {
            est.push(*tr).unwrap();
        }
        let last = trs.last().unwrap();
        let t_s = (last.t - LATE + 300) as f64 / 20e6;
        let e = est.estimate(Sample::at_freeze(last.t + 300, last.count));
        // The latch rounds to 50 ns, ~9e-5 counts of position at 6000 counts/s; over a
        // window of ~0.3-0.7 ms that is up to ~2e3 counts/s² of acceleration.
        // A cubic's acceleration carries its jerk term's noise too: ten times that.
        let tolerance = if order == 2 { 5e-3 } else { 5e-2 };
        assert!(
            (e.acceleration - a).abs() < tolerance * a,
            "{order}/{stamps}: a {}",
            e.acceleration
        );
        // Latching to ±25 ns over ~170 µs intervals: ~1.5e-4 of the speed.
        assert!((e.velocity - (v + a * t_s)).abs() < 2.0, "v {}", e.velocity);
        assert_eq!(e.quality.order, order);
        assert_eq!(e.quality.stamps_used, stamps);
        assert_eq!(e.quality.age, 300);
        assert_eq!(e.quality.flags, Flags::NONE);
        assert!(e.quality.residual < 1e-3, "residual {}", e.quality.residual);
    }
}

#[test]
fn published_residual_is_the_rms_distance_of_the_stamps() {
    // Order 1 through 4 stamps of an accelerating shaft: a real residual.
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(1, 4)).unwrap();
    let trs = accelerating(0, 500.0, 2e6, 12);
    for tr in &trs {
        est.push(*tr).unwrap();
    }
    let last = trs.last().unwrap();
    let e = est.estimate(Sample::at_freeze(last.t + 10, last.count));
    let window: Vec<Stamp> = (0..4).map(|k| *est.history().newest(k).unwrap()).collect();
    let fit = PolyFit::fit(&window, 1).unwrap();
    let direct =
        (window.iter().map(|s| (fit.eval(s.t).x - s.position()).powi(2)).sum::<f64>() / 4.0).sqrt();
    assert!(direct > 1e-3, "no residual to check: {direct}");
    assert!((e.quality.residual - direct).abs() < 1e-12);
    assert!((fit.residual() - direct).abs() < 1e-12);
}

#[test]
fn too_few_stamps_reduce_the_order_and_a_lone_stamp_gives_the_count() {
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(2, 3)).unwrap();
    est.push(Transition { t: 1000, count: 0 }).unwrap(); // primes only
    est.push(Transition { t: 3000, count: 1 }).unwrap();
    let e = est.estimate(Sample::at_freeze(3500, 1));
    // One stamp: a constant through an edge, worse than the count.
    assert_eq!(e.position, 1.0);
    assert_eq!(e.quality.flags, Flags::REDUCED_ORDER);
    est.push(Transition { t: 5000, count: 2 }).unwrap();
    let e = est.estimate(Sample::at_freeze(5500, 2));
    assert_eq!(e.quality.order, 1);
    assert_eq!(e.quality.stamps_used, 2);
    assert!(e.quality.flags.contains(Flags::REDUCED_ORDER));
    assert!((e.position - 1.75).abs() < 1e-9);
    est.push(Transition { t: 7000, count: 3 }).unwrap();
    let e = est.estimate(Sample::at_freeze(7500, 3));
    assert_eq!((e.quality.order, e.quality.stamps_used), (2, 3));
    assert!(!e.quality.flags.contains(Flags::REDUCED_ORDER));
}

#[test]
fn counts_near_and_beyond_two_to_the_32_lose_nothing_but_f64_spacing() {
    for base in [(1i64 << 32) - 3, 1 << 36, 1 << 40, -(1i64 << 40)] {
        let mut est: TimeStampEstimator<16> =
            TimeStampEstimator::new(FitConfig::fixed(3, 5)).unwrap();
        let trs = accelerating(base, 3000.0, 1e5, 30);
        for tr in &trs {
            est.push(*tr).unwrap();
        }
        // Four stamps: the cubic passes through them exactly, so any miss is precision.
        let window: Vec<Stamp> = (0..4).map(|k| *est.history().newest(k).unwrap()).collect();
        let fit = PolyFit::fit(&window, 3).unwrap();
        let ulp = (base.unsigned_abs() as f64) * f64::EPSILON;
        for s in &window {
            let miss = (fit.eval(s.t).x - s.position()).abs();
            assert!(miss <= 2.0 * ulp + 1e-9, "base {base}: missed by {miss}");
        }
        assert!(fit.residual() < 1e-6, "base {base}: residual {}", fit.residual());
        let last = trs.last().unwrap();
        let e = est.estimate(Sample::at_freeze(last.t + 100, last.count));
        let t_s = (last.t - LATE + 100) as f64 / 20e6;
        assert!((e.velocity - (3000.0 + 1e5 * t_s)).abs() < 2.0, "base {base}: v {}", e.velocity);
    }
}

#[test]
fn least_squares_recovers_a_quadratic_through_more_stamps_than_terms() {
    // Seven stamps at irregular times whose positions (by their offsets) lie on
    // y = 2 + 3e-4 dt - 2e-8 dt² (dt ticks from the newest); then with a known
    // perturbation, against an independent least-squares solve.
    let dts = [0u64, 900, 2100, 2800, 4400, 5100, 7000];
    let q = |dt: f64| 2.0 - 3e-4 * dt - 2e-8 * dt * dt;
    let bump = [0.0, 0.01, -0.02, 0.015, 0.0, -0.01, 0.02];
    for noisy in [false, true] {
        let stamps: Vec<Stamp> = dts
            .iter()
            .enumerate()
            .map(|(k, &dt)| {
                let y = q(dt as f64) + if noisy { bump[k] } else { 0.0 };
                Stamp {
                    t: LATE - dt,
                    count: 7 - k as i64,
                    direction: Direction::Up,
                    guessed: false,
                    offset: y - (6.5 - k as f64),
                }
            })
            .collect();
        let fit = PolyFit::fit(&stamps, 2).unwrap();
        // Independent reference: least squares by SVD, in ticks over 7000.
        let h = 7000.0;
        let a = DMatrix::from_fn(7, 3, |i, j| (-(dts[i] as f64) / h).powi(j as i32));
        let b = DVector::from_fn(7, |i, _| stamps[i].position());
        let c = a.svd(true, true).solve(&b, 1e-15).unwrap();
        for probe in [0.0f64, 500.0, -3000.0] {
            let t = (LATE as f64 + probe) as u64;
            let u = probe / h;
            let want = c[0] + c[1] * u + c[2] * u * u;
            let got = fit.eval(t);
            assert!((got.x - want).abs() < 1e-11, "noisy {noisy}: {} vs {want}", got.x);
            assert!((got.dx - (c[1] + 2.0 * c[2] * u) / h).abs() < 1e-14);
            assert!((got.ddx - 2.0 * c[2] / (h * h)).abs() < 1e-17);
        }
        if noisy {
            assert!(fit.residual() > 1e-3);
        } else {
            assert!(fit.residual() < 1e-12);
            assert!((fit.eval(LATE).ddx + 4e-8).abs() < 1e-15);
        }
    }
}

#[test]
fn reset_forgets_everything() {
    let trs = accelerating(0, 2000.0, 1e5, 30);
    let mut used: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
    for tr in &trs[..20] {
        used.push(*tr).unwrap();
        used.estimate(Sample::at_freeze(tr.t + 100, tr.count));
    }
    used.reset();
    assert!(used.history().is_empty());
    assert!(used.history().reference().is_none());
    let s = Sample::at_freeze(trs[20].t, 50);
    assert_eq!(used.estimate(s).quality.flags, Flags::NO_STAMPS);
    // From then on exactly as a new estimator fed the same.
    used.reset();
    let mut fresh: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
    for tr in &trs[20..] {
        used.push(*tr).unwrap();
        fresh.push(*tr).unwrap();
        let s = Sample::at_freeze(tr.t + 100, tr.count);
        assert_eq!(used.estimate(s), fresh.estimate(s));
    }
}

#[test]
fn returning_to_the_same_count_is_guessed_a_reversal_of_the_last_direction() {
    for (first, want) in [(6, Direction::Down), (4, Direction::Up)] {
        let mut h: StampHistory<8> = StampHistory::new(TriggerMode::Normal);
        h.observe_count(0, 5);
        h.push(Transition { t: 10, count: first }).unwrap();
        // Back at `first` as the next stored count: the shaft turned once in between.
        let out = h.push(Transition { t: 20, count: first }).unwrap();
        assert!(out.guessed);
        let s = h.newest(0).unwrap();
        assert!(s.guessed);
        assert_eq!(s.direction, want, "after {first}");
    }
    let mut est: TimeStampEstimator<8> = TimeStampEstimator::new(FitConfig::fixed(1, 2)).unwrap();
    est.push(Transition { t: 10, count: 1 }).unwrap();
    est.push(Transition { t: 20, count: 2 }).unwrap();
    est.push(Transition { t: 30, count: 2 }).unwrap();
    let e = est.estimate(Sample::at_freeze(35, 2));
    assert!(e.quality.flags.contains(Flags::DIRECTION_GUESSED));
}

#[test]
fn a_small_step_in_skip_mode_is_no_loss() {
    // Skip 3: stored steps of 4 are normal; 2 (a reversal between stored transitions) is
    // no loss either, and must not underflow.
    let mut h: StampHistory<8> = StampHistory::new(TriggerMode::Skip(3));
    h.observe_count(0, 0);
    assert_eq!(h.push(Transition { t: 10, count: 4 }).unwrap().lost, 0);
    assert_eq!(h.push(Transition { t: 20, count: 2 }).unwrap().lost, 0);
    assert_eq!(h.push(Transition { t: 30, count: 14 }).unwrap().lost, 2);
}

#[test]
fn an_older_count_observation_never_replaces_a_newer_one() {
    for mode in [TriggerMode::Skip(3), TriggerMode::Delay(100)] {
        let mut h: StampHistory<8> = StampHistory::new(mode);
        h.observe_count(0, 0);
        h.push(Transition { t: 100, count: 4 }).unwrap();
        h.observe_count(200, 9);
        // A stale observation (time 150) of count 3 must be ignored: the next stored
        // transition into 7 is then downward from 9.
        h.observe_count(150, 3);
        assert_eq!(h.reference().unwrap(), Transition { t: 200, count: 9 });
        h.push(Transition { t: 300, count: 7 }).unwrap();
        assert_eq!(h.newest(0).unwrap().direction, Direction::Down, "{mode:?}");
        assert_eq!(h.newest(0).unwrap().position(), 7.5);
    }
}

#[test]
fn corrected_estimate_adds_the_dynamic_and_delay_terms() {
    let trs = accelerating(0, 3000.0, 2e5, 30);
    let plain = Corrections::new(400).unwrap();
    let mut dynamic = Corrections::new(400).unwrap();
    dynamic.set_torsion(0.02, 1e-7).unwrap();
    dynamic.set_backlash(0.3).unwrap();
    dynamic.set_delay(2e-5).unwrap();
    let op = Operating { command: 1.5, acceleration: 4e5, side: -1.0, ..Operating::default() };
    let mut a: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(2, 4)).unwrap();
    let mut b = a;
    for tr in &trs {
        a.push(*tr).unwrap();
        b.push(*tr).unwrap();
        let s = Sample::at_freeze(tr.t + 700, tr.count);
        let base = a.estimate_corrected(s, &plain, &Operating::default());
        let moved = b.estimate_corrected(s, &dynamic, &op);
        let want = 0.02 * 1.5 + 1e-7 * 4e5 + -0.3 + base.velocity * 2e-5;
        assert!(
            (moved.position - base.position - want).abs() < 1e-9,
            "moved by {} not {want}",
            moved.position - base.position
        );
        // The velocity gets the lead's rate, delay × acceleration (no command rate here).
        assert!((moved.velocity - base.velocity - 2e-5 * 4e5).abs() < 1e-9);
    }
}

#[test]
fn the_history_reports_its_mode_and_contents_and_accepts_equal_time_stamps() {
    let mut h: StampHistory<4> = StampHistory::new(TriggerMode::Skip(2));
    assert_eq!(h.mode(), TriggerMode::Skip(2));
    assert!(h.is_empty());
    // The first transition only primes the history: no direction is known yet.
    let first = h.push(Transition { t: 100, count: 0 }).unwrap();
    assert!(first.primed_only, "{first:?}");
    assert!(h.is_empty());
    let second = h.push(Transition { t: 200, count: 3 }).unwrap();
    assert!(!second.primed_only, "{second:?}");
    assert!(!h.is_empty());
    assert_eq!(h.len(), 1);
    // Two transitions latched in the same tick (a fast shaft, a coarse clock) are in time
    // order: both kept, the newest first.
    h.push(Transition { t: 200, count: 6 }).unwrap();
    assert_eq!(h.len(), 2);
    assert_eq!((h.newest(0).unwrap().t, h.newest(0).unwrap().count), (200, 6));
    assert!(h.push(Transition { t: 199, count: 9 }).is_err());
    h.clear();
    assert_eq!(h.mode(), TriggerMode::Skip(2));
    assert!(h.is_empty());
}

#[test]
fn a_fit_needs_more_stamps_than_it_has_coefficients_and_one_stamp_fits_a_constant() {
    let stamps: Vec<Stamp> = (0..4u64)
        .map(|k| Stamp {
            t: LATE - 1000 * k - k * k * 13,
            count: 10 - k as i64,
            direction: Direction::Up,
            guessed: false,
            offset: 0.0,
        })
        .collect();
    for order in 1..=3u8 {
        let n = usize::from(order);
        assert!(PolyFit::fit(&stamps[..n], order).is_none(), "order {order} through {n} stamps");
        assert!(PolyFit::fit(&stamps[..n + 1], order).is_some());
    }
    // The fit remembers which stamp its local time is relative to.
    let fit = PolyFit::fit(&stamps, 2).unwrap();
    assert_eq!(fit.t_newest(), LATE);
    // A single stamp (no time span): the constant through it.
    let fit = PolyFit::fit(&stamps[..1], 0).unwrap();
    let at = fit.eval(LATE + 500);
    assert_eq!((at.x, at.dx), (stamps[0].position(), 0.0));
}

#[test]
fn an_estimator_reports_the_configuration_it_runs() {
    let config = FitConfig::fixed(2, 4);
    let est: TimeStampEstimator<16> = TimeStampEstimator::new(config).unwrap();
    assert_eq!(*est.config(), config);
    assert_ne!(config, FitConfig::default());
    // A fixed estimator does not estimate the edge noise.
    assert_eq!(est.edge_noise(), 0.0);
}
