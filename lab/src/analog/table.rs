//! The calibration table ε(τa) (seed §3.4 and §4.3.3): built from the smoothed position,
//! written and read as `[analog_calibration]` TOML, applied by linear interpolation.

use std::f64::consts::TAU;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::AnalogError;

/// ε(τa) at `points.len()` equally spaced τa = k/N over [0, 1), in lines, for an encoder of
/// `lines` lines: the true intra-line position is τa + ε(τa).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Lines of the encoder.
    pub lines: u32,
    /// ε at τa = k/N, lines.
    pub points: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct TableFile {
    analog_calibration: Table,
}

/// How the table is built from the smoother's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableConfig {
    /// Samples slower than this (smoothed, lines/s) are dropped (noise correlated in time).
    pub min_speed: f64,
    /// Samples dropped at each end (filters not yet converged).
    pub drop_ends: usize,
    /// Points of the resampled table.
    pub points: usize,
    /// Width of the circular moving average, points (odd).
    pub kernel: usize,
    /// Lowest Fourier terms kept (the mean and `terms − 1` harmonics).
    pub terms: usize,
}

impl Default for TableConfig {
    /// The seed's listing: 30 lines/s, 100 samples at each end, 600 points, a 25-point
    /// kernel, 15 terms.
    fn default() -> Self {
        TableConfig {
            min_speed: 30.0,
            drop_ends: 100,
            points: 600,
            kernel: 25,
            terms: 15,
        }
    }
}

/// `x` wrapped into [−0.5, 0.5).
pub fn wrap(x: f64) -> f64 {
    x - (x + 0.5).floor()
}

/// `x` wrapped into [0, 1).
pub fn fract01(x: f64) -> f64 {
    x - x.floor()
}

impl Table {
    /// ε at `tau_a` (any real; taken mod 1) by linear interpolation between the points.
    pub fn epsilon(&self, tau_a: f64) -> f64 {
        let n = self.points.len();
        if n == 0 {
            return 0.0;
        }
        let x = fract01(tau_a) * n as f64;
        let i = (x.floor() as usize).min(n - 1);
        let f = x - i as f64;
        self.points[i] * (1.0 - f) + self.points[(i + 1) % n] * f
    }

    /// The table's mean (the constant no in-place calibration can observe).
    pub fn mean(&self) -> f64 {
        self.points.iter().sum::<f64>() / self.points.len().max(1) as f64
    }

    /// Largest |self − other| over τa after removing each table's mean, lines.
    pub fn max_difference(&self, other: &Table) -> f64 {
        let (ma, mb) = (self.mean(), other.mean());
        let n = self.points.len().max(other.points.len()).max(1);
        (0..n)
            .map(|k| {
                let t = k as f64 / n as f64;
                ((self.epsilon(t) - ma) - (other.epsilon(t) - mb)).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The table file's text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&TableFile {
            analog_calibration: self.clone(),
        })
        .unwrap_or_default()
    }

    /// Writes the table file.
    pub fn save(&self, path: &Path) -> Result<(), AnalogError> {
        std::fs::write(path, self.to_toml()).map_err(|e| AnalogError::io(path, e))
    }

    /// Reads a table file; a missing key or an empty or non-finite table is an error naming it.
    pub fn load(path: &Path) -> Result<Table, AnalogError> {
        let text = std::fs::read_to_string(path).map_err(|e| AnalogError::io(path, e))?;
        let file: TableFile = toml::from_str(&text)
            .map_err(|e| AnalogError::input(path, 0, e.message().to_string()))?;
        let t = file.analog_calibration;
        if t.lines == 0 || t.points.is_empty() || t.points.iter().any(|v| !v.is_finite()) {
            return Err(AnalogError::input(
                path,
                0,
                "analog_calibration: lines must be positive and points a non-empty list of finite numbers",
            ));
        }
        Ok(t)
    }

    /// Builds the table from pairs (τa, ε) in any order, as the seed does: sort, average
    /// duplicates, resample periodically to `cfg.points`, smooth circularly, keep the
    /// `cfg.terms` lowest Fourier terms.
    pub fn from_pairs(lines: u32, pairs: &mut [(f64, f64)], cfg: &TableConfig) -> Option<Table> {
        let sorted = sorted_unique(pairs);
        if sorted.len() < cfg.terms * 2 || cfg.points < 2 * cfg.terms {
            return None;
        }
        let resampled = resample(&sorted, cfg.points);
        let smoothed = circular_mean(&resampled, cfg.kernel.max(1));
        Some(Table {
            lines,
            points: low_pass(&smoothed, cfg.terms),
        })
    }
}

fn sorted_unique(pairs: &mut [(f64, f64)]) -> Vec<(f64, f64)> {
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pairs.len());
    let mut k = 0;
    while k < pairs.len() {
        let mut j = k + 1;
        while j < pairs.len() && pairs[j].0 == pairs[k].0 {
            j += 1;
        }
        let mean = pairs[k..j].iter().map(|p| p.1).sum::<f64>() / (j - k) as f64;
        out.push((pairs[k].0, mean));
        k = j;
    }
    out
}

/// Linear interpolation of sorted (τa ∈ [0,1), ε) at `n` equally spaced points, across the
/// 0/1 seam.
fn resample(sorted: &[(f64, f64)], n: usize) -> Vec<f64> {
    let (first, last) = (sorted[0], sorted[sorted.len() - 1]);
    let mut ext = Vec::with_capacity(sorted.len() + 2);
    ext.push((last.0 - 1.0, last.1));
    ext.extend_from_slice(sorted);
    ext.push((first.0 + 1.0, first.1));
    let mut j = 0;
    (0..n)
        .map(|k| {
            let t = k as f64 / n as f64;
            while j + 2 < ext.len() && ext[j + 1].0 <= t {
                j += 1;
            }
            let (a, b) = (ext[j], ext[j + 1]);
            let f = if b.0 > a.0 {
                (t - a.0) / (b.0 - a.0)
            } else {
                0.0
            };
            a.1 + (b.1 - a.1) * f
        })
        .collect()
}

fn circular_mean(v: &[f64], width: usize) -> Vec<f64> {
    let n = v.len();
    let h = width / 2;
    (0..n)
        .map(|k| (0..width).map(|j| v[(k + n + j - h) % n]).sum::<f64>() / width as f64)
        .collect()
}

/// The mean and the `terms − 1` lowest harmonics of the periodic `v`.
fn low_pass(v: &[f64], terms: usize) -> Vec<f64> {
    let n = v.len();
    let coeffs: Vec<(f64, f64)> = (0..terms)
        .map(|h| {
            let (mut c, mut s) = (0.0, 0.0);
            for (k, x) in v.iter().enumerate() {
                let a = TAU * (h * k) as f64 / n as f64;
                c += x * a.cos();
                s += x * a.sin();
            }
            let scale = if h == 0 { 1.0 } else { 2.0 } / n as f64;
            (c * scale, s * scale)
        })
        .collect();
    (0..n)
        .map(|k| {
            coeffs
                .iter()
                .enumerate()
                .map(|(h, (c, s))| {
                    let a = TAU * (h * k) as f64 / n as f64;
                    c * a.cos() + s * a.sin()
                })
                .sum()
        })
        .collect()
}
