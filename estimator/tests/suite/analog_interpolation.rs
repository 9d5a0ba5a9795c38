//! The analog interpolator against analytic sin/cos signals: exact interpolation of an
//! ideal encoder, unwrapping across lines both ways, a misaligned counter, the calibration
//! table's correction, every bad-input flag, and no allocation per sample.

#![allow(clippy::unwrap_used)]

use std::f64::consts::TAU;

use estimator::{
    lines_to_counts, rough_tau, AnalogConfig, AnalogFlags, AnalogInterpolator, CalibrationTable,
    MAX_CALIBRATION_POINTS,
};

/// This thread's allocations (the other tests of this file run on threads of their own).
fn allocations() -> u64 {
    testkit::Tally::current().allocs
}

const AMP: f64 = 1800.0;
const MID: f64 = 2048.0;
/// Half an ADC code on both signals of 1800 codes moves the angle by at most this, lines.
const QUANT: f64 = 1.0 / (TAU * AMP);

/// An encoder's signals at line position `p`, with a phase error of `phi` rad on `b`.
fn signals(p: f64, phi: f64) -> [f64; 2] {
    [(TAU * p).sin(), (TAU * p + phi).cos()]
}

fn adc(s: [f64; 2]) -> [u16; 2] {
    s.map(|v| (MID + AMP * v).round() as u16)
}

/// The count of an ideal thresholded counter at `p` lines, reading `k` in the first quadrant.
fn count_at(p: f64, k: u8) -> i64 {
    (4.0 * p).floor() as i64 + i64::from(k)
}

fn interp(k: u8, table: CalibrationTable) -> AnalogInterpolator {
    let cfg = AnalogConfig { first_quadrant_count: k, ..AnalogConfig::default() };
    AnalogInterpolator::new(cfg, table).unwrap()
}

/// Positions from `from` to `to` lines in steps of `step`, inclusive of `from`.
fn sweep(from: f64, to: f64, step: f64) -> impl Iterator<Item = f64> {
    let n = ((to - from) / step).abs().floor() as i64;
    let dir = (to - from).signum();
    (0..=n).map(move |i| from + dir * step * i as f64)
}

#[test]
fn an_ideal_encoder_interpolates_exactly_to_the_adc_resolution() {
    let mut it = interp(0, CalibrationTable::none());
    let mut worst: f64 = 0.0;
    for p in sweep(-3.7, 5.2, 0.000_73) {
        let e = it.update(adc(signals(p, 0.0)), count_at(p, 0));
        assert_eq!(e.flags, AnalogFlags::UNCALIBRATED, "at {p}");
        assert_eq!(e.position, e.rough);
        worst = worst.max((e.position - p).abs());
    }
    assert!(worst < QUANT, "worst error {worst} lines");
    assert!(worst > 0.0);
}

#[test]
fn unwrapping_follows_the_lines_up_and_down_with_a_late_counter() {
    // The comparators switch 0.1 line late in the direction of motion (hysteresis): the
    // counter lags the signals across every line boundary, and the merge still holds.
    for (from, to, lag) in [(-2.3, 7.9, 0.1), (7.9, -2.3, -0.1)] {
        let mut it = interp(0, CalibrationTable::none());
        let mut crossed = 0;
        let mut prev_line = None;
        for p in sweep(from, to, 0.003_1) {
            let e = it.update(adc(signals(p, 0.0)), count_at(p - lag, 0));
            assert!(e.flags.contains(AnalogFlags::UNCALIBRATED));
            assert!(!e.flags.contains(AnalogFlags::INVALID), "at {p}: {:?}", e.flags);
            assert!((e.position - p).abs() < QUANT, "at {p}: {}", e.position);
            let line = p.floor();
            if prev_line.is_some_and(|l| l != line) {
                crossed += 1;
            }
            prev_line = Some(line);
        }
        assert_eq!(crossed, 10);
    }
}

#[test]
fn a_misaligned_counter_is_compensated_by_its_alignment() {
    for k in 0..4 {
        let mut it = interp(k, CalibrationTable::none());
        for p in sweep(-1.9, 2.9, 0.004_3) {
            let e = it.update(adc(signals(p, 0.0)), count_at(p, k));
            assert!((e.position - p).abs() < QUANT, "k = {k}, at {p}: {}", e.position);
            // In the counter's counts the position lies in the current count's cell.
            let c = count_at(p, k) as f64;
            let x = lines_to_counts(e.position, k);
            assert!(x >= c - 0.5 - 1e-3 && x < c + 0.5 + 1e-3, "k = {k}: {x} for count {c}");
        }
    }
}

#[test]
fn assuming_the_wrong_alignment_is_flagged_not_passed_off() {
    // The counter reads 2 in the first quadrant; the interpolator is told 0: half a line off.
    let mut it = interp(0, CalibrationTable::none());
    let mut flagged = 0;
    for p in sweep(0.01, 3.0, 0.01) {
        let e = it.update(adc(signals(p, 0.0)), count_at(p, 2));
        if e.flags.contains(AnalogFlags::INVALID) {
            flagged += 1;
            assert!(e.flags.contains(AnalogFlags::DISAGREES_WITH_COUNT));
        } else {
            assert!((e.position - p).abs() < 0.01 || (e.position - p).abs() > 0.9);
        }
    }
    assert!(flagged > 100, "{flagged}");
}

/// `τ − τa` of the encoder with phase error `phi` at `n` points of `τa`, by bisection.
fn true_table(phi: f64, n: usize) -> Vec<f64> {
    let tau_a = |t: f64| {
        let s = signals(t, phi);
        rough_tau(s[0], s[1])
    };
    testkit::calibration_by_bisection(tau_a, n)
}

#[test]
fn the_calibration_table_removes_the_rough_error() {
    let phi = 10f64.to_radians();
    let table = CalibrationTable::new(&true_table(phi, 600)).unwrap();
    let mut it = interp(0, table);
    let (mut rough, mut corrected): (f64, f64) = (0.0, 0.0);
    for p in sweep(-1.3, 2.6, 0.001_7) {
        let e = it.update(adc(signals(p, phi)), count_at(p, 0));
        assert!(e.flags.is_empty(), "at {p}: {:?}", e.flags);
        rough = rough.max((e.rough - p).abs());
        corrected = corrected.max((e.position - p).abs());
    }
    // A 10° phase error makes the rough position wrong by ~0.014 line; the table's linear
    // interpolation over 600 points and the ADC's codes leave well under 0.001.
    assert!(rough > 0.01, "rough {rough}");
    assert!(corrected < 5e-4, "corrected {corrected}");
}

#[test]
fn the_table_interpolates_linearly_around_the_circle() {
    let t = CalibrationTable::new(&[0.0, 0.01, 0.02, -0.01]).unwrap();
    assert_eq!(t.len(), 4);
    assert!((t.correction(0.125) - 0.005).abs() < 1e-15);
    assert!((t.correction(0.5) - 0.02).abs() < 1e-15);
    // Between the last point (τa = 0.75) and the first (τa = 1 ≡ 0).
    assert!((t.correction(0.875) + 0.005).abs() < 1e-15);
    assert!((t.correction(1.0 - 1e-17) - 0.0).abs() < 1e-12);
    assert_eq!(CalibrationTable::none().correction(0.3), 0.0);
    for bad in [&[][..], &[f64::NAN][..], &[0.6][..], &vec![0.0; MAX_CALIBRATION_POINTS + 1][..]] {
        assert!(CalibrationTable::new(bad).is_err(), "{bad:?}");
    }
    assert!(CalibrationTable::new(&vec![0.0; MAX_CALIBRATION_POINTS]).is_ok());
}

/// Asserts that a flagged sample carries the digital position and `INVALID`.
fn assert_invalid(e: &estimator::AnalogEstimate, flag: AnalogFlags, count: i64) {
    assert!(e.flags.contains(flag | AnalogFlags::INVALID), "{:?}", e.flags);
    assert_eq!(e.position, count as f64 / 4.0 + 0.125);
}

#[test]
fn saturated_samples_are_flagged() {
    let mut it = interp(0, CalibrationTable::none());
    for raw in [[4095, 2048], [2048, 0], [0, 4095]] {
        let e = it.update(raw, 5);
        assert_invalid(&e, AnalogFlags::SATURATED, 5);
    }
    // A good sample after them is not.
    let p = 1.3;
    let e = it.update(adc(signals(p, 0.0)), count_at(p, 0));
    assert!(!e.flags.contains(AnalogFlags::INVALID), "{:?}", e.flags);
}

#[test]
fn signals_at_the_centre_are_flagged() {
    let mut it = interp(0, CalibrationTable::none());
    for raw in [[2048, 2048], [2100, 2000], [2048 + 300, 2048]] {
        let e = it.update(raw, -7);
        assert_invalid(&e, AnalogFlags::ZERO_RADIUS, -7);
        assert!(e.radius < 0.25);
    }
}

#[test]
fn a_distorted_radius_is_flagged() {
    let mut it = interp(0, CalibrationTable::none());
    // Track a at 1.5 times its amplitude (a mis-scaled channel), b at zero.
    let e = it.update([(MID + 1.5 * AMP).round() as u16, MID as u16], 2);
    assert_invalid(&e, AnalogFlags::BAD_RADIUS, 2);
    assert!((e.radius - 1.5).abs() < 1e-3);
    // Within the band (a 30% mismatch) it is a position.
    let p = 0.6;
    let s = signals(p, 0.0);
    let e = it.update(adc([0.7 * s[0], s[1]]), count_at(p, 0));
    assert!(!e.flags.contains(AnalogFlags::INVALID), "{:?}", e.flags);
}

#[test]
fn a_dead_channel_is_flagged_once_the_counter_moves_or_time_passes() {
    // Channel b stuck at 3000 while the shaft turns: flagged once the counter has moved two
    // counts since b last changed.
    let mut it = interp(0, CalibrationTable::none());
    let mut first_flag = None;
    for (i, p) in sweep(0.02, 1.0, 0.01).enumerate() {
        let mut raw = adc(signals(p, 0.0));
        raw[1] = 3000;
        let e = it.update(raw, count_at(p, 0));
        if e.flags.contains(AnalogFlags::DEAD_CHANNEL) {
            assert_invalid(&e, AnalogFlags::DEAD_CHANNEL, count_at(p, 0));
            first_flag.get_or_insert(i);
        } else {
            assert!(first_flag.is_none(), "the flag went away at {p}");
        }
    }
    // Two counts are half a line: 50 samples at 0.01 line.
    assert!(first_flag.is_some_and(|i| i <= 50), "{first_flag:?}");

    // At standstill a channel without any noise for `stuck_samples` samples is dead too.
    let cfg = AnalogConfig { stuck_samples: 20, ..AnalogConfig::default() };
    let mut it = AnalogInterpolator::new(cfg, CalibrationTable::none()).unwrap();
    let raw = adc(signals(0.1, 0.0));
    for i in 0..30 {
        // Channel a has noise, channel b reads the same code every time.
        let e = it.update([raw[0] + (i % 2), raw[1]], 0);
        assert_eq!(e.flags.contains(AnalogFlags::DEAD_CHANNEL), i >= 20, "sample {i}");
    }
    // It comes back to life when the code changes.
    let e = it.update([raw[0], raw[1] + 1], 0);
    assert!(!e.flags.contains(AnalogFlags::DEAD_CHANNEL));
}

#[test]
fn bad_configurations_are_refused() {
    let table = CalibrationTable::none;
    for cfg in [
        AnalogConfig { amplitude: [0.0, 1.0], ..AnalogConfig::default() },
        AnalogConfig { first_quadrant_count: 4, ..AnalogConfig::default() },
        AnalogConfig { center: [f64::NAN, 0.0], ..AnalogConfig::default() },
        AnalogConfig { max_disagreement: 0.5, ..AnalogConfig::default() },
    ] {
        assert!(AnalogInterpolator::new(cfg, table()).is_err(), "{cfg:?}");
    }
}

#[test]
fn one_hundred_thousand_samples_allocate_nothing() {
    let phi = 5f64.to_radians();
    let table = CalibrationTable::new(&true_table(phi, 1000)).unwrap();
    let mut it = interp(1, table);
    let samples: Vec<([u16; 2], i64, f64)> =
        sweep(-40.0, 40.0, 0.000_8).map(|p| (adc(signals(p, phi)), count_at(p, 1), p)).collect();
    assert!(samples.len() >= 100_000);
    let before = allocations();
    let mut worst: f64 = 0.0;
    for &(raw, count, p) in &samples {
        let e = it.update(raw, count);
        worst = worst.max((e.position - p).abs());
    }
    let after = allocations();
    assert_eq!(after - before, 0, "the interpolator allocated");
    // The counter does see this thread's allocations.
    drop(std::hint::black_box(Vec::<u8>::with_capacity(8)));
    assert_eq!(allocations(), after + 1);
    assert!(worst < 5e-4, "{worst}");
}
