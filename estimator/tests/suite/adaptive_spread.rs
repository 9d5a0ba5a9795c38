//! The adaptive estimator's prediction spread counts the fit's recent misses: on a shaft
//! whose every interval is `r` times the one before, a line through the two newest stamps
//! misses each new one by exactly `r - 1` counts, and no edge noise explains it.

#![allow(clippy::unwrap_used)]

use estimator::{
    FitConfig, PolyFit, PositionEstimator, Sample, Stamp, TimeStampEstimator, Transition,
};

#[test]
fn the_spread_holds_the_lines_miss_grown_to_the_freeze() {
    // Intervals halve: the line misses each stamp by 0.5 counts, and no noise explains it.
    // At 0.8 of the newest interval the miss has grown to 0.5 · 0.8² = 0.32 counts (as the
    // order's next power of age / interval), more than the quadratic through three stamps
    // moves the line there (0.24): the spread is the miss.
    let config = FitConfig { adaptive: true, ..FitConfig::fixed(1, 2) };
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(config).unwrap();
    let mut t = 1u64 << 33;
    est.push(Transition { t, count: 0 }).unwrap();
    let intervals = [320_000u64, 160_000, 80_000, 40_000, 20_000];
    for (k, dt) in intervals.iter().enumerate() {
        t += dt;
        est.push(Transition { t, count: k as i64 + 1 }).unwrap();
        est.estimate(Sample::at_freeze(t + 1, k as i64 + 1));
    }
    let freeze = t + 16_000;
    est.estimate(Sample::at_freeze(freeze, 5));
    let s: Vec<Stamp> = (0..3).map(|k| *est.history().newest(k).unwrap()).collect();
    let line = PolyFit::fit(&s[..2], 1).unwrap().eval(freeze).x;
    let quadratic = PolyFit::fit(&s[..3], 2).unwrap().eval(freeze).x;
    assert!(((quadratic - line).abs() - 0.24).abs() < 0.01, "{quadratic} vs {line}");
    let (spread, noise) = (est.prediction_spread(), est.edge_noise());
    assert!(noise < 1e-9, "noise {noise}");
    assert!((spread - 0.32).abs() < 1e-9, "spread {spread}");
}
