//! The calibration's input: the recording's commands and counts with `analog.csv` beside
//! them, checked (saturation, a dead channel, a vanishing radius), and the simulator's truth
//! where it is beside the recording.

use std::collections::HashMap;
use std::f64::consts::TAU;
use std::path::Path;

use super::AnalogError;

/// The largest ADC code and the code of zero volts (the centre of the Lissajous figure τa is
/// measured about): the device's, whose recordings the calibration reads.
pub use microgiant::{ADC_MAX, ADC_MID};
pub use recording::{truth_analog_path, ANALOG_FILE};
/// A channel whose standard deviation is below this (ADC units) is dead.
pub const DEAD_CHANNEL_SD: f64 = 5.0;
/// A sample whose radius is below this fraction of the median radius has no usable angle.
pub const MIN_RADIUS_FRACTION: f64 = 0.2;

/// How the ADC codes are normalised before the angle is taken, as the real-time side's
/// `estimator::AnalogConfig` (`center`, `amplitude`) does: the table is only valid with the
/// same normalisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signals {
    /// ADC code of each signal's zero, `[a, b]`.
    pub center: [f64; 2],
    /// Amplitude of each signal, ADC codes.
    pub amplitude: [f64; 2],
}

impl Default for Signals {
    /// The estimator's default: centred at [`ADC_MID`], amplitudes of 1800 codes.
    fn default() -> Self {
        Signals { center: [f64::from(ADC_MID); 2], amplitude: [1800.0; 2] }
    }
}

impl Signals {
    /// τa = atan2(a', b')/2π in [0, 1) of the normalised codes `a' = (a − center)/amplitude`.
    pub fn tau(&self, a: f64, b: f64) -> f64 {
        let (x, y) = self.normalise(a, b);
        let t = ::model::fract01(x.atan2(y) / TAU);
        if t >= 1.0 {
            0.0
        } else {
            t
        }
    }

    /// The normalised codes.
    pub fn normalise(&self, a: f64, b: f64) -> (f64, f64) {
        ((a - self.center[0]) / self.amplitude[0], (b - self.center[1]) / self.amplitude[1])
    }

    /// Why the settings are unusable, if they are.
    pub fn check(&self) -> Result<(), String> {
        let ok = self.center.iter().all(|c| c.is_finite())
            && self.amplitude.iter().all(|a| a.is_finite() && *a > 0.0);
        if ok {
            Ok(())
        } else {
            Err(format!(
                "signals: centre {:?} and amplitude {:?} must be finite, the amplitudes positive",
                self.center, self.amplitude
            ))
        }
    }
}

/// One analog sample per servo cycle with what the calibration needs beside it.
#[derive(Debug, Clone, Default)]
pub struct AnalogInput {
    /// Encoder lines (channel 1's counts per revolution / 4).
    pub lines: u32,
    /// Sampling interval, s.
    pub ts: f64,
    /// ADC code of signal a (the sine-like one: `a ∝ sin 2πτ`).
    pub a: Vec<f64>,
    /// ADC code of signal b (the cosine-like one).
    pub b: Vec<f64>,
    /// Channel 1's digital count at the sample (quadrature counts).
    pub count: Vec<i64>,
    /// Motor current during the cycle, A (command × current per volt).
    pub current: Vec<f64>,
    /// True position in lines at each sample, when a simulator's truth is beside the recording.
    pub truth: Option<Vec<f64>>,
    /// How τa is taken from the codes.
    pub signals: Signals,
}

impl AnalogInput {
    /// The rough intra-line position τa = atan2(a, b)/2π in [0, 1) of the normalised signals
    /// ([`Signals::tau`], as the real-time side, `estimator`'s analog module, computes it).
    pub fn tau_a(&self) -> Vec<f64> {
        self.a.iter().zip(&self.b).map(|(a, b)| self.signals.tau(*a, *b)).collect()
    }

    /// Reads recording `dir` (its `cycles.csv` needs the command `u`) and `dir/analog.csv`,
    /// with `REC.truth.csv` if present; `current_per_volt` turns commands into amperes.
    pub fn read(dir: &Path, current_per_volt: f64) -> Result<AnalogInput, AnalogError> {
        Self::read_with(dir, current_per_volt, Signals::default())
    }

    /// [`read`](Self::read) with the codes normalised by `signals` (the estimator's settings).
    pub fn read_with(
        dir: &Path,
        current_per_volt: f64,
        signals: Signals,
    ) -> Result<AnalogInput, AnalogError> {
        signals.check().map_err(AnalogError::Calibration)?;
        let rec = recording::Recording::read(dir)?;
        let cycles_path = dir.join(recording::CYCLES_FILE);
        let cpr = rec.meta.ch1.counts_per_rev;
        if cpr % 4 != 0 {
            return Err(AnalogError::input(
                &dir.join(recording::META_FILE),
                0,
                format!("ch1.counts_per_rev = {cpr} is not 4 per line"),
            ));
        }
        let by_cycle: HashMap<u64, (i64, Option<f64>)> =
            rec.cycles.iter().map(|c| (c.cycle, (c.ch1, c.u))).collect();
        let path = dir.join(ANALOG_FILE);
        let rows = read_rows(dir, &path)?;
        let mut input = AnalogInput {
            lines: cpr / 4,
            ts: 1.0 / rec.meta.servo_hz,
            signals,
            ..AnalogInput::default()
        };
        for row in &rows {
            let Some(&(count, u)) = by_cycle.get(&row.cycle) else {
                return Err(AnalogError::input(
                    &path,
                    row.line,
                    format!("cycle {} is not in {}", row.cycle, cycles_path.display()),
                ));
            };
            let Some(u) = u else {
                return Err(AnalogError::input(
                    &cycles_path,
                    0,
                    format!(
                        "cycle {} has no command u: the calibration needs the motor current",
                        row.cycle
                    ),
                ));
            };
            input.a.push(row.a);
            input.b.push(row.b);
            input.count.push(count);
            input.current.push(u * current_per_volt);
        }
        check_signals(&path, &rows, &signals)?;
        input.truth = read_truth(dir, &rows)?;
        Ok(input)
    }
}

/// τa = atan2(a − centre, b − centre)/2π in [0, 1) for ADC codes `a` (sine-like) and `b`,
/// with the default [`Signals`].
pub fn rough_tau(a: f64, b: f64) -> f64 {
    Signals::default().tau(a, b)
}

/// One row of `analog.csv` and its line in the file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Row {
    pub line: u64,
    pub cycle: u64,
    pub a: f64,
    pub b: f64,
}

/// The rows of `analog.csv`, read by the `recording` crate (format errors name file, line and
/// problem there); the lab adds only what the calibration needs: the file exists and has
/// enough samples.
fn read_rows(dir: &Path, path: &Path) -> Result<Vec<Row>, AnalogError> {
    let Some(samples) = recording::read_analog(dir)? else {
        return Err(AnalogError::input(
            path,
            0,
            "missing file: the calibration needs the ADC samples (cycle,t,adc_a,adc_b)",
        ));
    };
    let rows: Vec<Row> = samples
        .iter()
        .zip(2u64..) // the header is line 1; the writer writes no blank lines
        .map(|(s, line)| Row { line, cycle: s.cycle, a: f64::from(s.adc_a), b: f64::from(s.adc_b) })
        .collect();
    if rows.len() < 50 {
        return Err(AnalogError::input(
            path,
            0,
            format!("{} samples: too few to calibrate", rows.len()),
        ));
    }
    Ok(rows)
}

/// Saturated codes, a dead channel and a vanishing radius are errors: each would give a wrong
/// position without notice.
pub(crate) fn check_signals(
    path: &Path,
    rows: &[Row],
    signals: &Signals,
) -> Result<(), AnalogError> {
    let saturated: Vec<&Row> = rows
        .iter()
        .filter(|r| [r.a, r.b].iter().any(|v| *v <= 0.0 || *v >= f64::from(ADC_MAX)))
        .collect();
    if let Some(first) = saturated.first() {
        return Err(AnalogError::input(
            path,
            first.line,
            format!(
                "ADC saturated (code 0 or {ADC_MAX}) in {} of {} samples, first here: reduce the signal gain",
                saturated.len(),
                rows.len()
            ),
        ));
    }
    for (name, v) in [
        ("adc_a", rows.iter().map(|r| r.a).collect::<Vec<_>>()),
        ("adc_b", rows.iter().map(|r| r.b).collect()),
    ] {
        let sd = std_dev(&v);
        if sd < DEAD_CHANNEL_SD {
            return Err(AnalogError::input(
                path,
                0,
                format!("{name} is dead: its standard deviation is {sd:.2} ADC units (below {DEAD_CHANNEL_SD})"),
            ));
        }
    }
    let radius: Vec<f64> = rows
        .iter()
        .map(|r| {
            let (x, y) = signals.normalise(r.a, r.b);
            x.hypot(y)
        })
        .collect();
    let mut sorted = radius.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    if let Some(k) = radius.iter().position(|r| *r < MIN_RADIUS_FRACTION * median) {
        return Err(AnalogError::input(
            path,
            rows[k].line,
            format!(
                "normalised radius {:.3} about {:?} is below {MIN_RADIUS_FRACTION} of the median {median:.3}: the angle is undefined",
                radius[k], signals.center
            ),
        ));
    }
    Ok(())
}

fn std_dev(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt()
}

/// The truth beside the recording, if any, as the true position in lines per analog sample:
/// `REC.truth-analog.csv` (`line_true`), else `REC.truth.csv` (`x_true` / 4).
fn read_truth(dir: &Path, rows: &[Row]) -> Result<Option<Vec<f64>>, AnalogError> {
    let analog = truth_analog_path(dir);
    let by_cycle: HashMap<u64, f64> = if analog.exists() {
        read_line_truth(dir)?
    } else if recording::truth_paths(dir).cycles.exists() {
        let truth = recording::Truth::read(dir)?;
        truth.cycles.iter().map(|c| (c.cycle, c.x_true / 4.0)).collect()
    } else {
        return Ok(None);
    };
    let path = if analog.exists() { analog } else { recording::truth_paths(dir).cycles };
    rows.iter()
        .map(|r| {
            by_cycle.get(&r.cycle).copied().ok_or_else(|| {
                AnalogError::input(&path, 0, format!("no truth for cycle {}", r.cycle))
            })
        })
        .collect::<Result<Vec<f64>, _>>()
        .map(Some)
}

fn read_line_truth(dir: &Path) -> Result<HashMap<u64, f64>, AnalogError> {
    let rows = recording::read_analog_truth(dir)?.unwrap_or_default();
    Ok(rows.iter().map(|r| (r.cycle, r.line_true)).collect())
}
