//! The seed's verification (chapter 5): residuals before and after the correction, velocity
//! from first differences, the comparison with a physical calibration (the simulator's truth
//! in place of the micrometer) and the sensitivity to errors in J, B_F and K_T.

use serde::Serialize;

use super::calibrate::{calibrate, Calibration};
use super::input::AnalogInput;
use super::plant::Plant;
use ::model::{fract01, wrap, Table};

use super::table::{table_from_pairs, TableConfig};
use super::AnalogError;

/// RMS and largest magnitude of a signal after removing its mean.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// RMS about the mean.
    pub rms: f64,
    /// Largest |x − mean|.
    pub max: f64,
}

impl Spread {
    /// The spread of `v`.
    pub fn of(v: &[f64]) -> Spread {
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let rms = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(1) as f64).sqrt();
        let max = v.iter().map(|x| (x - m).abs()).fold(0.0, f64::max);
        Spread { rms, max }
    }
}

/// Against the simulator's truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthCheck {
    /// Rough position minus truth, lines.
    pub rough_error: Spread,
    /// Corrected position minus truth, lines.
    pub corrected_error: Spread,
    /// Smoothed position minus truth (the smoother's estimate), lines.
    pub smoothed_error: Spread,
    /// Largest |Kalman table − physical table| after removing the means, lines.
    pub table_error: f64,
    /// The physical calibration (truth minus τa, binned like the Kalman table).
    #[serde(skip)]
    pub physical: Table,
}

/// One row of the sensitivity study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sensitivity {
    /// `j`, `b_f` or `k_t`.
    pub parameter: &'static str,
    /// The factor the parameter was multiplied by.
    pub factor: f64,
    /// Largest table difference from the reference (truth's table, else the nominal one), lines.
    pub table_error: f64,
}

/// The verification of a calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// Samples in the recording.
    pub samples: usize,
    /// Samples that went into the table.
    pub kept: usize,
    /// Smoothed minus rough position over the table's samples (fast, away from the ends), lines.
    pub residual_before: Spread,
    /// Smoothed minus corrected position, lines.
    pub residual_after: Spread,
    /// First-difference velocity of the rough position minus the smoothed velocity, lines/s.
    pub velocity_before: Spread,
    /// The same for the corrected position, lines/s.
    pub velocity_after: Spread,
    /// Against the truth, when it is beside the recording.
    pub truth: Option<TruthCheck>,
    /// The sensitivity study (empty when not asked for).
    pub sensitivity: Vec<Sensitivity>,
}

/// The factors of the sensitivity study.
pub const SENSITIVITY_FACTORS: [f64; 7] = [0.5, 0.75, 0.9, 1.0, 1.1, 1.5, 2.0];

/// Verifies `cal` (made from `input` with `plant`); `sensitivity` also runs the study.
pub fn verify(
    input: &AnalogInput,
    plant: &Plant,
    cfg: &TableConfig,
    cal: &Calibration,
    sensitivity: bool,
) -> Result<Verification, AnalogError> {
    let n = cal.rough.len();
    let corrected = cal.corrected();
    let s = &cal.smoothed;
    // The samples the table is made of: away from the ends and fast enough (at low speed the
    // smoother follows the rough position, the seed's spikes in fig. 5.1).
    let range: Vec<usize> = (cfg.drop_ends.max(1)..n - cfg.drop_ends)
        .filter(|k| s.velocity[*k].abs() > cfg.min_speed)
        .collect();
    let diff = |x: &[f64]| -> Vec<f64> { range.iter().map(|&k| s.position[k] - x[k]).collect() };
    let vel = |x: &[f64]| -> Vec<f64> {
        range
            .iter()
            .map(|&k| (x[k] - x[k - 1]) / input.ts - 0.5 * (s.velocity[k] + s.velocity[k - 1]))
            .collect()
    };
    let truth = input.truth.as_ref().map(|t| truth_check(t, cal, &corrected, cfg, &range));
    let mut v = Verification {
        samples: n,
        kept: cal.kept,
        residual_before: Spread::of(&diff(&cal.rough)),
        residual_after: Spread::of(&diff(&corrected)),
        velocity_before: Spread::of(&vel(&cal.rough)),
        velocity_after: Spread::of(&vel(&corrected)),
        truth,
        sensitivity: Vec::new(),
    };
    if sensitivity {
        let reference =
            v.truth.as_ref().map(|t| t.physical.clone()).unwrap_or_else(|| cal.table.clone());
        v.sensitivity = sensitivity_study(input, plant, cfg, &reference)?;
    }
    Ok(v)
}

/// The physical calibration from the truth (truth's fraction minus τa over every sample),
/// built like the Kalman table with `cfg` (the report uses no moving average: `kernel` 1).
pub fn physical_table(
    truth: &[f64],
    tau_a: &[f64],
    lines: u32,
    cfg: &TableConfig,
) -> Option<Table> {
    // The truth's zero is arbitrary: remove the alignment so the wrap does not split ε.
    let (s, c) = truth.iter().zip(tau_a).fold((0.0, 0.0), |(s, c), (p, t)| {
        let a = std::f64::consts::TAU * (p - t);
        (s + a.sin(), c + a.cos())
    });
    let delta = s.atan2(c) / std::f64::consts::TAU;
    let mut pairs: Vec<(f64, f64)> =
        truth.iter().zip(tau_a).map(|(p, t)| (*t, wrap(fract01(*p) - t - delta))).collect();
    table_from_pairs(lines, &mut pairs, cfg)
}

fn truth_check(
    truth: &[f64],
    cal: &Calibration,
    corrected: &[f64],
    cfg: &TableConfig,
    range: &[usize],
) -> TruthCheck {
    let err = |x: &[f64]| -> Vec<f64> { range.iter().map(|&k| x[k] - truth[k]).collect() };
    let raw = TableConfig { kernel: 1, ..*cfg };
    let physical = physical_table(truth, &cal.tau_a, cal.table.lines, &raw)
        .unwrap_or_else(|| cal.table.clone());
    TruthCheck {
        rough_error: Spread::of(&err(&cal.rough)),
        corrected_error: Spread::of(&err(corrected)),
        smoothed_error: Spread::of(&err(&cal.smoothed.position)),
        table_error: cal.table.max_difference(&physical),
        physical,
    }
}

/// Figures 5.9 to 5.11: each of J, B_F, K_T multiplied by the factors, the table rebuilt and
/// compared with `reference`.
pub fn sensitivity_study(
    input: &AnalogInput,
    plant: &Plant,
    cfg: &TableConfig,
    reference: &Table,
) -> Result<Vec<Sensitivity>, AnalogError> {
    let mut rows = Vec::new();
    for parameter in ["j", "b_f", "k_t"] {
        for factor in SENSITIVITY_FACTORS {
            let mut p = *plant;
            match parameter {
                "j" => p.j *= factor,
                "b_f" => p.b_f *= factor,
                _ => p.k_t *= factor,
            }
            let table_error = match calibrate(input, &p, cfg) {
                Ok(c) => c.table.max_difference(reference),
                Err(_) => f64::NAN,
            };
            rows.push(Sensitivity { parameter, factor, table_error });
        }
    }
    Ok(rows)
}
