//! The noise floor of a residual, and where the rest of it lives.
//!
//! The floor is the white part: edge jitter and the reference's quantization. It is
//! estimated from differences of neighbouring residuals, which a slowly varying error
//! cancels — once between neighbouring transitions, once between neighbouring transitions
//! of the same `count mod 4` (which a quadrature pattern also cancels: it alternates from
//! one transition to the next and would otherwise count as noise) — and the smaller is
//! taken. Each is the median of the differences' magnitudes, scaled to a standard
//! deviation as for Gaussian noise (`median|Δr| / (0.6745 · √2)`): the few large
//! differences where an unmodelled error changes fast (the motor crossing a play, a
//! shaft's ring) do not raise it, where their mean square made the floor of a play
//! recording 600× the jitter's. A floor is never above the residual it is a floor of: it is
//! capped at its RMS.

use serde::Serialize;

use crate::data::{Data, Edges, ReferenceKind};

/// The noise floor of residual `r` at the transitions `d`, counts (see the module).
pub fn floor(d: &Edges, r: &[f64]) -> f64 {
    let n = r.len();
    if n < 2 {
        return 0.0;
    }
    let neighbours: Vec<f64> = (1..n).map(|i| (r[i] - r[i - 1]).abs()).collect();
    let mut last: [Option<usize>; 4] = [None; 4];
    let mut same = Vec::with_capacity(n);
    for i in 0..n.min(d.len()) {
        let class = d.edge[i].rem_euclid(4) as usize;
        if let Some(j) = last[class] {
            same.push((r[i] - r[j]).abs());
        }
        last[class] = Some(i);
    }
    let white =
        differences_sigma(neighbours).min(differences_sigma(same)) / std::f64::consts::SQRT_2;
    white.min(rms(r))
}

/// The least residual the recording resolves, counts: the rms of its quantization. Its
/// stamps are whole ticks of the device clock, a uniform error of one tick (`tick / √12`,
/// in counts at the transition's velocity), on channel 1's transitions and, where the
/// reference is channel 2's stamps, on the reference's; channel 2's counts are whole
/// reference counts (`reference_step / √12`); the plant smoother has no quantization of
/// its own. A floor estimated below it says nothing the recording can resolve.
pub fn resolution(data: &Data) -> f64 {
    let moved = data.edges.velocity.iter().map(|v| v * data.seconds_per_tick());
    let tick = rms(&moved.collect::<Vec<f64>>());
    let (stamped, step) = match data.reference {
        ReferenceKind::Stamps => (2.0, 0.0),
        ReferenceKind::Counts => (1.0, data.reference_step),
        ReferenceKind::Plant => (1.0, 0.0),
    };
    ((stamped * tick * tick + step * step) / 12.0).sqrt()
}

/// Median absolute deviation of a normal distribution over its standard deviation.
const MAD_OF_SIGMA: f64 = 0.674_489_750_196_081_7;

/// The standard deviation of differences whose magnitudes are `abs`, from their median as
/// for Gaussian noise; `f64::MAX` without any.
fn differences_sigma(mut abs: Vec<f64>) -> f64 {
    if abs.is_empty() {
        return f64::MAX;
    }
    let mid = abs.len() / 2;
    let (_, median, _) = abs.select_nth_unstable_by(mid, f64::total_cmp);
    *median / MAD_OF_SIGMA
}

/// Root mean square.
pub fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64).sqrt()
}

/// Where part of a residual lives: the fraction of its variance that the means over one
/// operating variable's bins hold, beyond what the same bins hold of white noise.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Place {
    /// `angle`, `count mod 4`, `velocity`, `acceleration`, `direction`, `time` or
    /// `time (periodic)`.
    pub axis: &'static str,
    /// Fraction of the residual variance, 0 to 1.
    pub fraction: f64,
    /// What the pattern looks like (the largest bin means, or the frequency).
    pub detail: String,
}

/// Least fraction of the residual's variance a place must hold to be named.
const MIN_PLACE: f64 = 0.05;
/// Largest number of transitions the periodogram uses (a contiguous stretch).
const SPECTRUM_EDGES: usize = 4096;

/// The places that hold at least [`MIN_PLACE`] of the residual `r`, the largest first.
pub fn structure(d: &Edges, r: &[f64], counts_per_rev: u32) -> Vec<Place> {
    let n = r.len().min(d.len());
    if n < 20 {
        return Vec::new();
    }
    let r = &r[..n];
    let cpr = i64::from(counts_per_rev.max(1));
    let angle_bins = (cpr as usize).min(n / 20).max(4);
    let by = |key: &dyn Fn(usize) -> usize, bins: usize| binned(r, key, bins);
    let mut out = Vec::new();
    let mut push = |axis: &'static str, (fraction, detail): (f64, String)| {
        if fraction >= MIN_PLACE {
            out.push(Place { axis, fraction, detail });
        }
    };
    push(
        "angle",
        by(&|i| (d.edge[i].rem_euclid(cpr) as usize * angle_bins) / cpr as usize, angle_bins),
    );
    push("count mod 4", by(&|i| d.edge[i].rem_euclid(4) as usize, 4));
    let v = quantiles(&d.velocity[..n], 8);
    push("velocity", by(&|i| v[i], 8));
    let a = quantiles(&d.acceleration[..n], 8);
    push("acceleration", by(&|i| a[i], 8));
    push("direction", by(&|i| usize::from(d.velocity[i] >= 0.0), 2));
    let (t0, t1) = (d.t[0], d.t[n - 1]);
    let w = ((t1 - t0) / 20.0).max(1e-12);
    push("time", by(&|i| (((d.t[i] - t0) / w) as usize).min(19), 20));
    push("time (periodic)", periodic(&d.t[..n], r));
    out.sort_by(|a, b| b.fraction.total_cmp(&a.fraction));
    out
}

/// The fraction of `r`'s variance held by its bin means (less the `(bins - 1) / n` white
/// noise would give), and the bins with the largest means.
fn binned(r: &[f64], key: &dyn Fn(usize) -> usize, bins: usize) -> (f64, String) {
    let n = r.len();
    let mut sum = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for (i, v) in r.iter().enumerate() {
        let k = key(i).min(bins - 1);
        sum[k] += v;
        count[k] += 1;
    }
    let mean_all = r.iter().sum::<f64>() / n as f64;
    let total: f64 = r.iter().map(|v| (v - mean_all).powi(2)).sum();
    if total <= 0.0 {
        return (0.0, String::new());
    }
    let held: f64 = (0..bins)
        .filter(|k| count[*k] > 0)
        .map(|k| count[k] as f64 * (sum[k] / count[k] as f64 - mean_all).powi(2))
        .sum();
    let used = count.iter().filter(|c| **c > 0).count();
    let chance = used.saturating_sub(1) as f64 / n as f64;
    let fraction = (held / total - chance).max(0.0);
    let mut means: Vec<(usize, f64)> = (0..bins)
        .filter(|k| count[*k] > 0)
        .map(|k| (k, sum[k] / count[k] as f64 - mean_all))
        .collect();
    means.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let detail = means
        .iter()
        .take(3)
        .map(|(k, m)| format!("bin {k}: {m:+.4}"))
        .collect::<Vec<_>>()
        .join(", ");
    (fraction, format!("largest bin means (of {bins}) {detail}"))
}

/// Equal-count bins of `x`: the bin of each value.
fn quantiles(x: &[f64], bins: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|a, b| x[*a].total_cmp(&x[*b]));
    let mut out = vec![0; x.len()];
    for (rank, i) in order.into_iter().enumerate() {
        out[i] = rank * bins / x.len().max(1);
    }
    out
}

/// The strongest sinusoid in time over a contiguous stretch of at most [`SPECTRUM_EDGES`]
/// transitions: the fraction of the stretch's variance it holds (less the chance peak of
/// white noise over as many frequencies), its frequency and amplitude.
fn periodic(t: &[f64], r: &[f64]) -> (f64, String) {
    let n = r.len();
    let m = n.min(SPECTRUM_EDGES);
    let start = (n - m) / 2;
    let (t, r) = (&t[start..start + m], &r[start..start + m]);
    let span = t[m - 1] - t[0];
    if span <= 0.0 || m < 20 {
        return (0.0, String::new());
    }
    let mean = r.iter().sum::<f64>() / m as f64;
    let var = r.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / m as f64;
    if var <= 0.0 {
        return (0.0, String::new());
    }
    // Frequencies from two periods over the stretch to the mean transition rate's Nyquist,
    // spaced by half the resolution 1/span.
    let df = 0.5 / span;
    let f_lo = 2.0 / span;
    let f_hi = 0.5 * m as f64 / span;
    let k = (((f_hi - f_lo) / df) as usize).clamp(1, 4 * m);
    let mut re = vec![0.0; k];
    let mut im = vec![0.0; k];
    for (ti, ri) in t.iter().zip(r) {
        let x = ri - mean;
        let tt = ti - t[0];
        let (s0, c0) = (std::f64::consts::TAU * f_lo * tt).sin_cos();
        let (sd, cd) = (std::f64::consts::TAU * df * tt).sin_cos();
        let (mut c, mut s) = (c0, s0);
        for j in 0..k {
            re[j] += x * c;
            im[j] += x * s;
            (c, s) = (c * cd - s * sd, s * cd + c * sd);
        }
    }
    let (best, power) = (0..k)
        .map(|j| (j, re[j] * re[j] + im[j] * im[j]))
        .fold((0, 0.0), |b, c| if c.1 > b.1 { c } else { b });
    // A sinusoid of amplitude A holds A²/2 of the variance; A ≈ 2|X|/m.
    let amplitude = 2.0 * power.sqrt() / m as f64;
    let held = amplitude * amplitude / 2.0 / var;
    let chance = 2.0 * (k as f64).ln() / m as f64;
    let f = f_lo + best as f64 * df;
    ((held - chance).max(0.0), format!("{f:.1} Hz, amplitude {amplitude:.4} counts"))
}
