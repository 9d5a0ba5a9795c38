//! Freeze timing: the device clock measured against the servo rate, which shows clock drift.

use crate::data::Cycles;

/// Freeze times against the model's stamp clock.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FreezeTiming {
    /// Stamp clock error measured from the freeze times, ppm.
    pub measured_ppm: f64,
    /// The model's clock drift, ppm.
    pub model_ppm: f64,
    /// RMS of the freeze times about the model's clock, ticks (offset removed).
    pub rms_ticks: f64,
}

/// Least-squares slope and intercept of `tick` against the cycle number, in ticks per cycle.
fn line(cycles: &Cycles, range: std::ops::Range<usize>) -> Option<(f64, f64)> {
    let n = range.len();
    if n < 2 {
        return None;
    }
    let (c0, t0) = (cycles.cycle[0] as f64, cycles.tick[0]);
    let xs = || range.clone().map(|k| cycles.cycle[k] as f64 - c0);
    let ys = || range.clone().map(|k| cycles.tick[k].wrapping_sub(t0) as f64);
    let mx = xs().sum::<f64>() / n as f64;
    let my = ys().sum::<f64>() / n as f64;
    let sxx: f64 = xs().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: f64 = xs().zip(ys()).map(|(x, y)| (x - mx) * (y - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}

/// True seconds per device tick: the servo period over the measured ticks per cycle
/// (`1 / clock_hz` when that cannot be measured).
pub fn seconds_per_tick(cycles: &Cycles, servo_hz: f64, clock_hz: f64) -> f64 {
    match line(cycles, 0..cycles.tick.len()) {
        Some((slope, _)) if slope > 0.0 => 1.0 / (servo_hz * slope),
        _ => 1.0 / clock_hz,
    }
}

/// The nominal ticks per cycle.
fn nominal(servo_hz: f64, clock_hz: f64) -> f64 {
    clock_hz / servo_hz
}

/// Sum of squared deviations over `range` of the freeze times from a line of `slope`
/// through `intercept` (ticks).
fn sse(cycles: &Cycles, range: std::ops::Range<usize>, slope: f64, intercept: f64) -> f64 {
    let (c0, t0) = (cycles.cycle[0] as f64, cycles.tick[0]);
    range
        .map(|k| {
            let d = cycles.tick[k].wrapping_sub(t0) as f64
                - intercept
                - slope * (cycles.cycle[k] as f64 - c0);
            d * d
        })
        .sum()
}

/// The freeze timing with a model clock error of `model_ppm`.
pub fn timing(cycles: &Cycles, servo_hz: f64, clock_hz: f64, model_ppm: f64) -> FreezeTiming {
    let n = cycles.tick.len();
    let nom = nominal(servo_hz, clock_hz);
    let measured = line(cycles, 0..n).map(|(s, _)| (s / nom - 1.0) * 1e6).unwrap_or(0.0);
    let slope = nom * (1.0 + model_ppm * 1e-6);
    let intercept = mean_offset(cycles, 0..n, slope);
    let rms = (sse(cycles, 0..n, slope, intercept) / n.max(1) as f64).sqrt();
    FreezeTiming { measured_ppm: measured, model_ppm, rms_ticks: rms }
}

fn mean_offset(cycles: &Cycles, range: std::ops::Range<usize>, slope: f64) -> f64 {
    let n = range.len().max(1) as f64;
    let (c0, t0) = (cycles.cycle[0] as f64, cycles.tick[0]);
    range
        .map(|k| cycles.tick[k].wrapping_sub(t0) as f64 - slope * (cycles.cycle[k] as f64 - c0))
        .sum::<f64>()
        / n
}

/// Cross-validated fraction of the freeze-time variance about the model's clock that a
/// fitted clock drift explains (first half against second half and back), and the drift
/// fitted on all cycles, ppm.
pub fn drift_candidate(
    cycles: &Cycles,
    servo_hz: f64,
    clock_hz: f64,
    model_ppm: f64,
) -> Option<(f64, f64)> {
    let n = cycles.tick.len();
    if n < 8 {
        return None;
    }
    let nom = nominal(servo_hz, clock_hz);
    let base_slope = nom * (1.0 + model_ppm * 1e-6);
    let halves = [(0..n / 2, n / 2..n), (n / 2..n, 0..n / 2)];
    let (mut before, mut after) = (0.0, 0.0);
    for (fit, eval) in halves {
        let b = mean_offset(cycles, fit.clone(), base_slope);
        before += sse(cycles, eval.clone(), base_slope, b);
        let (s, i) = line(cycles, fit)?;
        after += sse(cycles, eval, s, i);
    }
    let (slope, _) = line(cycles, 0..n)?;
    let explained = if before > 0.0 { 1.0 - after / before } else { 0.0 };
    Some((explained, (slope / nom - 1.0) * 1e6))
}
