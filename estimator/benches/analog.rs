//! One analog sample: normalise, atan2, merge with the count, table correction, checks.
//!
//! ```text
//! cargo bench -p estimator --bench analog
//! ```

#![allow(clippy::unwrap_used)]

use std::f64::consts::TAU;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use estimator::{AnalogConfig, AnalogInterpolator, CalibrationTable};

/// ADC samples and counts of an encoder sweeping 0.013 lines a sample.
fn samples(n: usize) -> Vec<([u16; 2], i64)> {
    (0..n)
        .map(|k| {
            let p = 0.013 * k as f64;
            let adc = [
                (2048.0 + 1800.0 * (TAU * p).sin()).round() as u16,
                (2048.0 + 1800.0 * (TAU * p + 0.05).cos()).round() as u16,
            ];
            (adc, (4.0 * p).floor() as i64)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let input = samples(4096);
    let points: Vec<f64> = (0..600).map(|k| 0.01 * (TAU * k as f64 / 600.0).sin()).collect();
    for (name, table) in [
        ("analog_update/uncalibrated", CalibrationTable::none()),
        ("analog_update/table_600", CalibrationTable::new(&points).unwrap()),
    ] {
        let mut it = AnalogInterpolator::new(AnalogConfig::default(), table).unwrap();
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                let (adc, count) = input[k % input.len()];
                k += 1;
                black_box(it.update(black_box(adc), black_box(count)))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
