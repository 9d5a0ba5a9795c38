//! Several things known at one tick: a count read at a freeze in the tick of the newest
//! stored transition, an edge that bounces within one tick, and two edges in one tick
//! under a fit whose next order that window cannot determine.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{
    Direction, FitConfig, Flags, PolyFit, PositionEstimator, Sample, Stamp, StampHistory,
    TimeStampEstimator, Transition, TriggerMode,
};
use support::*;

#[test]
fn a_count_read_in_the_tick_of_the_newest_stored_transition_is_the_newer_one() {
    // The edge into 4 is stored at tick 100 and bounces on into 5 in the same tick (not
    // stored: within the delay, or the first of two skipped); the freeze at tick 100 reads
    // 5, which it latched after that tick's transitions. The next stored transition is the
    // bounce back, 6 -> 5: known from 5, back at 5 is a reversal of the last direction (up),
    // downward, its edge at 5.5. Kept at the stored 4, it would be taken upward, at 4.5.
    for (mode, back_at) in [(TriggerMode::Delay(100), 250), (TriggerMode::Skip(2), 300)] {
        let mut h: StampHistory<8> = StampHistory::new(mode);
        h.observe_count(0, 3);
        h.push(Transition { t: 100, count: 4 }).unwrap();
        h.observe_count(100, 5);
        assert_eq!(h.reference().unwrap(), Transition { t: 100, count: 5 }, "{mode:?}");
        let out = h.push(Transition { t: back_at, count: 5 }).unwrap();
        let s = h.newest(0).unwrap();
        assert!(out.guessed, "{mode:?}");
        assert_eq!(s.direction, Direction::Down, "{mode:?}");
        assert_eq!(s.position(), 5.5, "{mode:?}");
    }
}

/// The adaptive default's estimates of a shaft at `v0 ± dv` rad/s rippling at `f` Hz,
/// sampled at 10 kHz: of its exact edges, and of the same edges with every tenth bouncing
/// back and forth within its own tick (two more stored transitions at the same stamp).
fn with_and_without_bounces(v0: f64, dv: f64, f: f64) -> (Vec<Row>, Vec<Row>) {
    let (x, v) = ripple(v0, dv, f);
    let all = exact_transitions(&x, 0.0, 0.3, 2e-6);
    let mut bounced = Vec::with_capacity(all.len() + all.len() / 5);
    for (k, e) in all.iter().enumerate() {
        bounced.push(*e);
        if k % 10 == 5 {
            // Upward edges only (dv < v0): back into the cell below and up again.
            bounced.extend([Exact { t: e.t, count: e.count - 1 }, *e]);
        }
    }
    let times = sample_times(0.05, 10_000.0, 2500);
    let [clean, bounced] = [&all, &bounced].map(|edges| {
        let st = stored(edges, TriggerMode::Normal, 1 << 30);
        let mut est: TimeStampEstimator<16> =
            TimeStampEstimator::new(FitConfig::default()).unwrap();
        run(&mut est, &x, &v, edges, &st, &times, 5, 1 << 30)
    });
    (clean, bounced)
}

#[test]
fn an_edge_bouncing_within_one_tick_does_not_send_the_estimate_to_the_centre() {
    // Between a bounce and the next edge the newest interval is 0 ticks: no time scale
    // over which a miss of the fit could grow, so none is counted, and the estimate stays
    // the fit's. Measured (16 Dec 2026): the bounces move it by at most 0.0007 and 0.0014
    // counts (the duplicated stamps weigh in the fit); scaling the miss by age / 0 instead
    // gives the whole cell, its centre, up to 0.49 counts off.
    for (v0, dv, f) in [(50.0, 10.0, 20.0), (20.0, 5.0, 10.0)] {
        let (clean, bounced) = with_and_without_bounces(v0, dv, f);
        let moved = clean
            .iter()
            .zip(&bounced)
            .map(|(a, b)| (a.estimate.position - b.estimate.position).abs())
            .fold(0.0, f64::max);
        assert!(moved < 0.01, "{v0} ± {dv} rad/s: a bounce moved the estimate by {moved}");
        let worst = bounced.iter().map(|r| (r.estimate.position - r.x_true).abs());
        let worst = worst.fold(0.0, f64::max);
        assert!(worst < 0.01, "{v0} ± {dv} rad/s: error {worst} counts with bounces");
    }
}

#[test]
fn a_next_order_the_window_cannot_determine_adds_no_uncertainty() {
    // A quadratic through the three newest stamps of a shaft at one count per 1000 ticks
    // (an exact line: 3.5, 4.5, 5.5 at ticks 1000, 2000, 3000), whose fourth newest edge
    // (into 3, at 2.5) came in the same tick as the third. The cubic through four stamps
    // at three ticks is not determined: it says nothing of what order 2 truncates, so rule
    // 4 has no uncertainty and the line's prediction stands (6.3 at tick 3800). Taking the
    // window's quadratic instead (0.27 counts off there) as "the next order" would make an
    // uncertainty of 0.54 and move the estimate to 6.04.
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(2, 3)).unwrap();
    est.estimate(Sample::at_freeze(0, 2));
    for (t, count) in [(1000, 3), (1000, 4), (2000, 5), (3000, 6)] {
        est.push(Transition { t, count }).unwrap();
    }
    for (t, want) in [(3100, 5.6), (3500, 6.0), (3800, 6.3)] {
        let e = est.estimate(Sample::at_freeze(t, 6));
        assert!((e.position - want).abs() < 1e-9, "tick {t}: {} (want {want})", e.position);
        assert_eq!(e.quality.flags, Flags::NONE, "tick {t}");
        assert_eq!(e.quality.order, 2, "tick {t}");
    }
}

#[test]
fn after_an_edge_bouncing_within_one_tick_the_adaptive_spread_counts_no_miss() {
    // The adaptive default on a shaft whose every interval halves: its fits miss each new
    // stamp, no edge noise explains it, and the spread holds the misses (0.13 counts 16,000
    // ticks after the newest stamp). Then the newest edge bounces within its own tick (two
    // more stored transitions at the same stamp): the newest interval is 0 ticks, no time
    // scale over which a miss could grow, so none is counted. What is left, with no noise
    // and a next order the window cannot determine, is the fits' learned Taylor bias carried
    // to the freeze's age (it grows as age^3 for order 2: 8e-14 counts 1 tick after the
    // newest stamp, 0.005 after 4000, 0.33 after 16,000). Counting the whole rms miss there
    // instead (as if a full interval had passed) gives about 0.33 counts at every age and
    // moves the position to within 0.05 of the centre.
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
    let mut t = 1u64 << 33;
    est.push(Transition { t, count: 0 }).unwrap();
    for (k, dt) in [320_000u64, 160_000, 80_000, 40_000, 20_000].iter().enumerate() {
        t += dt;
        est.push(Transition { t, count: k as i64 + 1 }).unwrap();
        est.estimate(Sample::at_freeze(t + 1, k as i64 + 1));
    }
    est.estimate(Sample::at_freeze(t + 16_000, 5));
    let before = est.prediction_spread();
    assert!(before > 0.1, "spread {before} before the bounce");
    est.push(Transition { t, count: 4 }).unwrap();
    est.push(Transition { t, count: 5 }).unwrap();
    for age in [1, 4000] {
        let e = est.estimate(Sample::at_freeze(t + age, 5));
        assert_eq!(e.quality.age, age, "{e:?}");
        let (spread, noise) = (est.prediction_spread(), est.edge_noise());
        assert!(noise < 1e-12, "age {age}: noise {noise}");
        assert!(spread < 0.01, "age {age}: spread {spread}");
    }
}

#[test]
fn after_an_edge_bouncing_within_one_tick_a_fixed_fit_counts_no_miss() {
    // The shaft whose intervals halve, under a fixed quadratic through five stamps: each
    // new stamp is missed, and the miss, grown to the freeze, is rule 4's uncertainty.
    // After the newest edge bounces within its own tick the newest interval is 0 ticks: no
    // miss is counted (none can grow over no time). The estimate stays near the fit's own
    // prediction, moved inward only by the next order's change (0.06 counts here), not to
    // the cell centre that a miss grown by age / 0 (infinite) gives.
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(2, 5)).unwrap();
    let mut t = 1u64 << 33;
    est.push(Transition { t, count: 0 }).unwrap();
    let intervals = [2_560_000u64, 1_280_000, 640_000, 320_000, 160_000, 80_000, 40_000, 20_000];
    for (k, dt) in intervals.iter().enumerate() {
        t += dt;
        est.push(Transition { t, count: k as i64 + 1 }).unwrap();
        est.estimate(Sample::at_freeze(t + 1, k as i64 + 1));
    }
    est.push(Transition { t, count: 7 }).unwrap();
    est.push(Transition { t, count: 8 }).unwrap();
    let stamps: Vec<Stamp> = (0..5).map(|k| *est.history().newest(k).unwrap()).collect();
    let fit = PolyFit::fit(&stamps, 2).unwrap();
    for age in [1000, 4000] {
        let e = est.estimate(Sample::at_freeze(t + age, 8));
        let want = fit.eval(t + age).x;
        assert!((7.5..8.5).contains(&want), "age {age}: the fit at {want}");
        assert!((e.position - want).abs() < 0.1, "age {age}: {e:?} (the fit {want})");
        assert!((e.position - 8.0).abs() > 0.3, "age {age}: {e:?} (the fit {want})");
    }
}
