//! The calibration itself: rough position, smoother, table (seed chapters 3 and 4).

use super::input::AnalogInput;
use super::plant::Plant;
use super::smoother::{smooth, Smoothed};
use ::model::{fract01, wrap, Table};

use super::table::{table_from_pairs, TableConfig};
use super::AnalogError;

/// Largest |τa − digital position| (lines, after the alignment) that the merge accepts: the
/// digital count is good to a quarter line, so more means the count and the signals disagree.
pub const MAX_MERGE_DISAGREEMENT: f64 = 0.45;

/// A calibration and what it was made from.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The table.
    pub table: Table,
    /// Rough intra-line position τa per sample, [0, 1).
    pub tau_a: Vec<f64>,
    /// Rough position (τa merged with the digital count), lines.
    pub rough: Vec<f64>,
    /// The smoother's output.
    pub smoothed: Smoothed,
    /// The current the smoother used (command plus the plant's known nonlinear torques), A.
    pub current: Vec<f64>,
    /// Samples that went into the table.
    pub kept: usize,
}

impl Calibration {
    /// The corrected position τa + ε(τa), merged like the rough one, lines.
    pub fn corrected(&self) -> Vec<f64> {
        correct(&self.table, &self.rough)
    }
}

/// `rough` positions (lines) corrected by `table`.
pub fn correct(table: &Table, rough: &[f64]) -> Vec<f64> {
    rough.iter().map(|p| p + table.epsilon(*p)).collect()
}

/// Eq. 4-1 for a counter at any alignment: the integer line from the digital count (4 per
/// line), the intra-line part from τa. The alignment δ between the count's lines and the
/// signals' phase is their circular mean difference.
pub fn rough_position(tau_a: &[f64], count: &[i64]) -> Result<Vec<f64>, AnalogError> {
    let pd: Vec<f64> = count.iter().map(|c| *c as f64 / 4.0).collect();
    let (s, c) = tau_a.iter().zip(&pd).fold((0.0, 0.0), |(s, c), (t, p)| {
        let a = std::f64::consts::TAU * (t - p);
        (s + a.sin(), c + a.cos())
    });
    let delta = s.atan2(c) / std::f64::consts::TAU;
    let mut out = Vec::with_capacity(tau_a.len());
    for (k, (t, p)) in tau_a.iter().zip(&pd).enumerate() {
        let w = wrap(t - p - delta);
        if w.abs() > MAX_MERGE_DISAGREEMENT {
            return Err(AnalogError::Calibration(format!(
                "sample {k}: the analog phase τa = {t:.3} and the digital count {} disagree by {w:.2} of a line: miscounted transitions or a wrong line count",
                count[k]
            )));
        }
        out.push(p + delta + w);
    }
    Ok(out)
}

/// The seed's calibration of `input` with `plant`: smoother on the rough position, table from
/// the smoothed position's fraction minus τa. Known nonlinear torques of the plant (Coulomb
/// friction, cogging) enter as extra current taken from a first smoother pass.
pub fn calibrate(
    input: &AnalogInput,
    plant: &Plant,
    cfg: &TableConfig,
) -> Result<Calibration, AnalogError> {
    let tau_a = input.tau_a();
    let rough = rough_position(&tau_a, &input.count)?;
    let d = plant.discretise(input.ts, input.lines);
    let mut current = input.current.clone();
    let mut smoothed = smooth(&d, &rough, &current, plant.r);
    if plant.coulomb != 0.0 || plant.cogging.amplitude != 0.0 {
        for _ in 0..2 {
            current = input
                .current
                .iter()
                .zip(smoothed.velocity.iter().zip(&smoothed.position))
                .map(|(i, (v, p))| i + plant.extra_current(*v, *p, input.lines))
                .collect();
            smoothed = smooth(&d, &rough, &current, plant.r);
        }
    }
    let n = rough.len();
    if n <= 2 * cfg.drop_ends + 10 {
        return Err(AnalogError::Calibration(format!(
            "{n} samples: fewer than the {} dropped at the ends plus a few",
            2 * cfg.drop_ends
        )));
    }
    let mut pairs: Vec<(f64, f64)> = (cfg.drop_ends..n - cfg.drop_ends)
        .filter(|k| smoothed.velocity[*k].abs() > cfg.min_speed)
        .map(|k| (tau_a[k], wrap(fract01(smoothed.position[k]) - tau_a[k])))
        .collect();
    let kept = pairs.len();
    let table = table_from_pairs(input.lines, &mut pairs, cfg).ok_or_else(|| {
        AnalogError::Calibration(format!(
            "only {kept} samples faster than {} lines/s away from the ends: move faster or longer",
            cfg.min_speed
        ))
    })?;
    Ok(Calibration { table, tau_a, rough, smoothed, current, kept })
}
