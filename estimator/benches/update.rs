//! One update (push one transition) plus one estimate, per fit setting, the adaptive
//! default, and the Kalman baseline. Each transition is new, so the adaptive estimator
//! scores all its candidates every update (its worst case); one case measures estimates
//! with no new stamp (the adaptive estimator keeps its fits and only evaluates them).
//!
//! ```text
//! cargo bench -p estimator --bench update
//! ```

#![allow(clippy::unwrap_used)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use estimator::{
    FitConfig, KalmanConfig, KalmanEstimator, PositionEstimator, Sample, TimeStampEstimator,
    Transition,
};

/// Transitions of a rippled cruise at ~6000 counts/s, far from time zero.
fn transitions(n: usize) -> Vec<Transition> {
    let mut out = Vec::with_capacity(n);
    let mut t = 20_000_000_000_000u64;
    for k in 0..n {
        t += 3000 + (k % 7) as u64 * 150;
        out.push(Transition { t, count: k as i64 + 1 });
    }
    out
}

fn bench_one(c: &mut Criterion, name: &str, est: &mut dyn PositionEstimator) {
    let trs = transitions(4096);
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let i = k % trs.len();
            k += 1;
            if i == 0 {
                est.reset();
            }
            let tr = trs[i];
            est.push(black_box(tr)).unwrap();
            black_box(est.estimate(Sample::at_freeze(tr.t + 1200, tr.count)))
        })
    });
}

/// Estimates between transitions: the history is filled once, then every estimate is at
/// a later freeze with no new stamp (a slow shaft, or a cycle shorter than its intervals).
fn bench_between(c: &mut Criterion, name: &str, est: &mut dyn PositionEstimator) {
    let trs = transitions(64);
    for tr in &trs {
        est.push(*tr).unwrap();
    }
    let last = trs[trs.len() - 1];
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            let t = last.t + 1 + k % 2000;
            black_box(est.estimate(Sample::at_freeze(black_box(t), last.count)))
        })
    });
}

fn update(c: &mut Criterion) {
    for (order, stamps) in [(1u8, 3u8), (2, 3), (2, 5), (3, 5)] {
        let cfg = FitConfig { order, stamps, ..FitConfig::fixed(2, 3) };
        let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
        bench_one(c, &format!("fit order {order}, {stamps} stamps"), &mut est);
    }
    let mut fixed16: TimeStampEstimator<16> =
        TimeStampEstimator::new(FitConfig::fixed(3, 5)).unwrap();
    bench_one(c, "fit order 3, 5 stamps, history 16", &mut fixed16);
    for window in [5u8, 16] {
        let cfg = FitConfig { stamps: window, ..FitConfig::default() };
        let mut adaptive: TimeStampEstimator<16> = TimeStampEstimator::new(cfg).unwrap();
        bench_one(c, &format!("adaptive, up to {window} stamps"), &mut adaptive);
    }
    let cfg = FitConfig { stamps: 16, ..FitConfig::default() };
    let mut between: TimeStampEstimator<16> = TimeStampEstimator::new(cfg).unwrap();
    bench_between(c, "adaptive, up to 16 stamps, no new stamp", &mut between);
    // The default: every window up to the 32 stamps kept.
    let mut default: TimeStampEstimator = TimeStampEstimator::new(FitConfig::default()).unwrap();
    bench_one(c, "adaptive default, up to 32 stamps", &mut default);
    let mut kalman = KalmanEstimator::new(KalmanConfig::default()).unwrap();
    bench_one(c, "kalman", &mut kalman);
}

criterion_group!(benches, update);
criterion_main!(benches);
