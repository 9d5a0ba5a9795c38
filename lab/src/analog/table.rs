//! Building the calibration table ε(τa) from the smoothed position (seed §3.4 and §4.3.3);
//! the table's file format is the `model` crate's [`Table`].

use std::f64::consts::TAU;

use model::Table;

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
        TableConfig { min_speed: 30.0, drop_ends: 100, points: 600, kernel: 25, terms: 15 }
    }
}

/// Builds the table from pairs (τa, ε) in any order, as the seed does: sort, average
/// duplicates, resample periodically to `cfg.points`, smooth circularly, keep the
/// `cfg.terms` lowest Fourier terms.
pub fn table_from_pairs(lines: u32, pairs: &mut [(f64, f64)], cfg: &TableConfig) -> Option<Table> {
    let sorted = sorted_unique(pairs);
    if sorted.len() < cfg.terms * 2 || cfg.points < 2 * cfg.terms {
        return None;
    }
    let resampled = resample(&sorted, cfg.points);
    let smoothed = circular_mean(&resampled, cfg.kernel.max(1));
    Some(Table { lines, points: low_pass(&smoothed, cfg.terms) })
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
            let f = if b.0 > a.0 { (t - a.0) / (b.0 - a.0) } else { 0.0 };
            a.1 + (b.1 - a.1) * f
        })
        .collect()
}

fn circular_mean(v: &[f64], width: usize) -> Vec<f64> {
    let n = v.len();
    let h = width / 2;
    (0..n).map(|k| (0..width).map(|j| v[(k + n + j - h) % n]).sum::<f64>() / width as f64).collect()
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
