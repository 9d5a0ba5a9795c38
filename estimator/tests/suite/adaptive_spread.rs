//! The adaptive estimator's prediction spread: the edge noise through the fit's leverage at
//! the freeze, and the fit's recent misses: on a shaft whose every interval is `r` times
//! the one before, a line through the two newest stamps misses each new one by exactly
//! `r - 1` counts, and no edge noise explains it.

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

#[test]
fn the_spread_holds_the_edge_noise_through_the_lines_leverage_at_the_freeze() {
    // A shaft at one count per 1000 ticks whose edges come up to 50 ticks early or late
    // (0.05 counts), lines only. A least-squares line through n stamps at times u_i has
    // the variance σ² (1/n + (u - ū)² / Σ(u_i - ū)²) at u: at every freeze the spread is at
    // least the estimated edge noise σ through that leverage, and it is exactly that
    // wherever no model error is seen (most cycles: the motion is a line).
    let config = FitConfig { adaptive: true, ..FitConfig::fixed(1, 8) };
    let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(config).unwrap();
    let t0 = 1u64 << 33;
    let edge = |k: u64| t0 + 1000 * k + (k * 7919 % 101) - 50;
    let (mut checked, mut exact) = (0, 0);
    for k in 1..400u64 {
        est.push(Transition { t: edge(k), count: k as i64 }).unwrap();
        let freeze = t0 + 1000 * k + 500;
        let e = est.estimate(Sample::at_freeze(freeze, k as i64));
        let (noise, spread) = (est.edge_noise(), est.prediction_spread());
        if k < 40 || e.quality.order != 1 {
            continue;
        }
        let n = usize::from(e.quality.stamps_used);
        let u: Vec<f64> =
            (0..n).map(|i| est.history().newest(i).unwrap().t as f64 - freeze as f64).collect();
        let mean = u.iter().sum::<f64>() / n as f64;
        let spread_u: f64 = u.iter().map(|x| (x - mean).powi(2)).sum();
        let h = 1.0 / n as f64 + mean * mean / spread_u;
        let through = noise * h.sqrt();
        assert!(noise > 0.01, "cycle {k}: noise {noise}");
        assert!(spread >= through * (1.0 - 1e-9), "cycle {k}: spread {spread} < {through}");
        checked += 1;
        if (spread - through).abs() <= 1e-9 * through {
            exact += 1;
        }
    }
    assert!(checked > 300, "{checked} cycles of order 1");
    assert!(exact * 2 > checked, "the noise alone in {exact} of {checked} cycles");
}
