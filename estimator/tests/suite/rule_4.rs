//! Rule 4 end to end: a fit that has been missing its stamps is trusted only as far as its
//! measured miss allows. The published position is the middle of what the prediction's
//! uncertainty and the cell leave, where the uncertainty is twice the larger of the rms
//! miss (grown with the distance from the newest stamp as the order's next power of
//! `age / interval`) and how far the next higher order moves the prediction.
//!
//! The shafts here change speed geometrically: every interval between edges is `r` times
//! the one before, so a line through the two stamps before each new one misses it by
//! exactly `r - 1` counts, every time (the rms miss is known exactly), and the line and the
//! quadratic through the stamps are known in closed form.

#![allow(clippy::unwrap_used)]

use estimator::{
    Corrections, FitConfig, Flags, Operating, PolyFit, PositionEstimator, Sample, Stamp,
    TimeStampEstimator, Transition,
};

/// A line through two stamps, fed the transitions after `first` at the intervals given;
/// each estimate is asked half way through the next interval, as a servo loop would.
fn fed(first: u64, intervals: &[u64]) -> TimeStampEstimator<16> {
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::fixed(1, 2)).unwrap();
    let mut t = first;
    est.push(Transition { t, count: 0 }).unwrap();
    for (k, dt) in intervals.iter().enumerate() {
        t += dt;
        let count = k as i64 + 1;
        est.push(Transition { t, count }).unwrap();
        est.estimate(Sample::at_freeze(t + 1, count));
    }
    est
}

/// What rule 4 gives at `age` ticks after the newest stamp, from the stamps themselves, in
/// a cell one count wide.
fn expected(est: &TimeStampEstimator<16>, age: u64, miss: f64) -> f64 {
    expected_in(est, age, miss, 1.0)
}

/// As [`expected`], in a cell `width` counts wide from the newest stamp's edge.
fn expected_in(est: &TimeStampEstimator<16>, age: u64, miss: f64, width: f64) -> f64 {
    let s: Vec<Stamp> = (0..3).map(|k| *est.history().newest(k).unwrap()).collect();
    let t = s[0].t + age;
    let line = PolyFit::fit(&s[..2], 1).unwrap().eval(t).x;
    let quadratic = PolyFit::fit(&s[..3], 2).unwrap().eval(t).x;
    let interval = (s[0].t - s[1].t) as f64;
    let missed = miss.abs() * (age as f64 / interval).powi(2);
    let u = 2.0 * missed.max((quadratic - line).abs());
    let (low, high) = (s[0].position(), s[0].position() + width);
    0.5 * ((line - u).max(low) + (line + u).min(high))
}

/// Feeds a shaft with `intervals`, asks for the estimate `age` ticks after its newest stamp
/// at `count`, and checks it against rule 4's closed form for a line that misses each stamp
/// by `miss` counts (the closed form itself held to `closed`), flagged CLAMPED.
fn rule_4_moves_the_estimate_to(intervals: &[u64], count: i64, age: u64, miss: f64, closed: f64) {
    let est = fed(1 << 33, intervals);
    let mut e_est = est;
    let e = e_est.estimate(Sample::at_freeze(est.history().newest(0).unwrap().t + age, count));
    let want = expected(&est, age, miss);
    assert!((want - closed).abs() < 1e-9, "closed form: {want}");
    assert!((e.position - want).abs() < 1e-9, "{} vs {want}", e.position);
    assert!(e.quality.flags.contains(Flags::CLAMPED), "{:?}", e.quality.flags);
}

#[test]
fn a_speeding_shaft_the_line_underestimates_is_moved_by_its_miss() {
    // Intervals halve: the line misses each stamp by 0.5 counts. At 0.8 of the last
    // interval the line is 0.8 into the cell; the miss grown to 0.32 counts (twice: 0.64)
    // outweighs the quadratic's 0.24, and the cell cuts [0.16, 1.44] to [0.16, 1].
    rule_4_moves_the_estimate_to(&[320_000, 160_000, 80_000, 40_000, 20_000], 5, 16_000, 0.5, 5.08);
}

#[test]
fn a_slowing_shaft_is_moved_by_what_the_next_order_sees() {
    // Intervals double: the line misses each stamp by a count. At 0.3 of the last interval
    // the line is 0.3 into the cell; the quadratic is 0.26 counts away (twice: 0.52),
    // more than the grown miss of 0.09, and the cell cuts [-0.22, 0.82] to [0, 0.82].
    rule_4_moves_the_estimate_to(&[10_000, 20_000, 40_000, 80_000], 4, 24_000, 1.0, 3.91);
}

#[test]
fn in_a_narrower_corrected_cell_the_uncertainty_is_in_corrected_counts() {
    // The speeding shaft above with count 5's upper edge really 0.2 counts lower (a cell
    // 0.8 wide; the stamps' edges are where they say). At 0.7 of the last interval the line
    // is at 5.2 of a cell [4.5, 5.3]; the uncertainty of 0.49 counts cuts it to
    // [4.71, 5.3]: 5.005, the same rule in the corrected counts.
    let mut corrections = Corrections::new(8).unwrap();
    corrections.set_edges(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.2, 0.0]).unwrap();
    let est = fed(1 << 33, &[320_000, 160_000, 80_000, 40_000, 20_000]);
    let mut e_est = est;
    let e = e_est.estimate_corrected(
        Sample::at_freeze(est.history().newest(0).unwrap().t + 14_000, 5),
        &corrections,
        &Operating::default(),
    );
    let want = expected_in(&est, 14_000, 0.5, 0.8);
    assert!((want - 5.005).abs() < 1e-9, "closed form: {want}");
    assert!((e.position - want).abs() < 1e-9, "{} vs {want}", e.position);
}
