//! Chapter 4's first simulation (case a): the fit's RMS error must come out as an
//! independent implementation found it, within 20 %.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, TimeStampEstimator, TriggerMode};
use support::*;

fn case_a(order: u8, stamps: u8) -> (f64, f64) {
    let (x, v) = ripple(100.0, 10.0, 200.0);
    let all = exact_transitions(&x, 0.0, 0.06, 2e-6);
    let st = stored(&all, TriggerMode::Normal, 0);
    let times = sample_times(0.01, 10_000.0, 500);
    let cfg = FitConfig { order, stamps, ..FitConfig::fixed(2, 3) };
    let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
    let rows = run(&mut est, &x, &v, &all, &st, &times, 5, 0);
    (rms_position(&rows), rms_quantized(&rows))
}

#[test]
fn case_a_reproduces_the_reference_figures() {
    let reference = [(1u8, 5u8, 0.032), (2, 3, 0.0014), (2, 5, 0.0044), (3, 5, 0.0006)];
    let (_, q) = case_a(1, 5);
    println!("quantized {q:.4}");
    assert!((q - 0.289).abs() < 0.2 * 0.289, "quantized rms {q}");
    for (order, stamps, expected) in reference {
        let (rms, _) = case_a(order, stamps);
        println!("order {order} stamps {stamps}: {rms:.5} (reference {expected})");
        assert!(
            (rms - expected).abs() <= 0.2 * expected,
            "order {order}, {stamps} stamps: rms {rms} vs reference {expected}"
        );
    }
}
