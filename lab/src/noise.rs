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

/// The least residual the recording resolves, counts: the rms of its quantization in the
/// residual. Its stamps are whole ticks of the device clock, a uniform error of one tick
/// (`tick / √12`, in counts at the transition's velocity) on channel 1's transitions and,
/// where the reference is channel 2's stamps, on the two reference transitions around each,
/// interpolated linearly between them (weights `1 - λ` and `λ`: on average `2/3` of one
/// stamp's variance); channel 2's counts are whole reference counts, interpolated between
/// freezes likewise (`reference_step / √12`, `2/3` of its variance where the reference moves
/// many counts per cycle, so that the count errors of neighbouring freezes are independent;
/// moving under a count per cycle, the error is a sawtooth nearer the whole of it); the
/// plant smoother has no quantization of its own. The count reference's part is correlated
/// between the transitions of one cycle, so a floor from neighbouring differences can fall
/// below it; a floor estimated below this says nothing the recording can resolve.
pub fn resolution(data: &Data) -> f64 {
    let spt = data.seconds_per_tick();
    let v = &data.edges.velocity;
    let moved = (v.iter().map(|v| (v * spt).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt();
    quantization(data.reference, moved, data.reference_step)
}

/// The rms of the quantization in the residual against reference `kind`, counts: `tick` is
/// the rms of one tick in counts at the transitions' velocities, `step` one reference count
/// in channel-1 counts ([`resolution`]).
fn quantization(kind: ReferenceKind, tick: f64, step: f64) -> f64 {
    /// The mean variance of a linear interpolation between two independent errors, in
    /// units of one's: the mean of `(1 - λ)² + λ²` over the interval.
    const INTERPOLATED: f64 = 2.0 / 3.0;
    let variance = match kind {
        ReferenceKind::Stamps => (1.0 + INTERPOLATED) * tick * tick,
        ReferenceKind::Counts => tick * tick + INTERPOLATED * step * step,
        ReferenceKind::Plant => tick * tick,
    };
    (variance / 12.0).sqrt()
}

/// Whether a residual of rms `rms` over `n` transitions is clearly above `ratio` times the
/// noise `floor` estimated from the same transitions: a one-sided test at [`FALSE_ALARM_Z`]
/// standard deviations of the ratio's sampling spread ([`FLOOR_SPREAD`]`/√n` in its
/// logarithm), so a residual exactly `ratio` times its floor is called above with a
/// probability of about 5 % (15 of 300 draws of white noise on 1300 transitions), one twice
/// its floor always (300 of 300).
pub fn above(rms: f64, floor: f64, ratio: f64, n: usize) -> bool {
    let spread = FLOOR_SPREAD / (n.max(1) as f64).sqrt();
    rms > ratio * floor * (FALSE_ALARM_Z * spread).exp()
}

/// The standard deviation of `ln(rms / floor)` of a residual that is noise alone, times
/// `√n`. Of white Gaussian noise it is 0.64-0.66 (the rms and the floor follow the same draw);
/// of noise whose size swings with the velocity, as a stamp's jitter does in counts, 1.25-1.26
/// on the lab's motions (20 rad/s swinging by 10: `the_floor_spreads_as_stated`), where the
/// median of the differences also reads the floor 18 % low. The larger is taken: measured
/// on the eccentricity's rows, the ratio spread 1.40-1.51 over seeds 7-9 on 1270
/// transitions, 1.36/√n.
pub const FLOOR_SPREAD: f64 = 1.3;
/// One-sided standard normal quantile of [`above`]'s false-alarm rate (5 %).
pub const FALSE_ALARM_Z: f64 = 1.645;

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

#[cfg(test)]
mod tests {
    use super::*;

    /// Standard normal draws (splitmix64 and Box-Muller): no dependency for a test.
    struct Normal(u64);

    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }

        fn next(&mut self) -> f64 {
            let (u, v) = (self.uniform().max(f64::MIN_POSITIVE), self.uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    fn edges(n: usize) -> Edges {
        Edges { edge: (0..n as i64).collect(), ..Edges::default() }
    }

    /// `n` residuals: white noise of unit variance plus a slow sine holding `slow` of the
    /// variance (neighbouring differences cancel it: the floor stays at the noise's).
    fn residual(g: &mut Normal, n: usize, slow: f64) -> Vec<f64> {
        swinging(g, n, slow, 0.0)
    }

    /// [`residual`] whose noise swings by `swing` of its size twice over the transitions, as
    /// a stamp's jitter does in counts with the velocity of the lab's motions (20 rad/s
    /// swinging by 10 at 2 Hz for 1 s: `swing` 0.5), its rms still 1.
    fn swinging(g: &mut Normal, n: usize, slow: f64, swing: f64) -> Vec<f64> {
        let a = (2.0 * slow).sqrt();
        let phase = g.uniform() * std::f64::consts::TAU;
        let norm = (1.0 + swing * swing / 2.0).sqrt();
        (0..n)
            .map(|i| {
                let x = std::f64::consts::TAU * i as f64 / n as f64;
                let s = (1.0 + swing * (2.0 * x).sin()) / norm;
                s * g.next() + a * (3.0 * x + phase).sin()
            })
            .collect()
    }

    #[test]
    fn the_floor_spreads_as_stated() {
        let mut g = Normal(7);
        for (n, swing, spread) in [(1000, 0.0, 0.7), (1300, 0.5, FLOOR_SPREAD)] {
            let draws: Vec<f64> = (0..300)
                .map(|_| {
                    let r = swinging(&mut g, n, 0.0, swing);
                    (rms(&r) / floor(&edges(n), &r)).ln()
                })
                .collect();
            let mean = draws.iter().sum::<f64>() / draws.len() as f64;
            let sd = (draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
                / (draws.len() - 1) as f64)
                .sqrt();
            eprintln!(
                "n {n}, swing {swing}: mean ln(rms/floor) {mean:.4}, sd x sqrt(n) {:.3}",
                sd * (n as f64).sqrt()
            );
            let measured = sd * (n as f64).sqrt();
            assert!(measured < spread && measured > 0.8 * spread, "n {n}: {measured}");
        }
    }

    /// A residual exactly 1.5x its floor is called above about 5 % of the time (50 % with
    /// the bare ratio), one 2x its floor every time.
    #[test]
    fn a_residual_at_the_ratio_is_called_above_one_time_in_twenty() {
        let mut g = Normal(8);
        let n = 1300;
        let (mut at, mut bare, mut twice) = (0, 0, 0);
        let trials = 300;
        for _ in 0..trials {
            let r = residual(&mut g, n, 1.5f64.powi(2) - 1.0);
            let f = floor(&edges(n), &r);
            at += usize::from(above(rms(&r), f, 1.5, n));
            bare += usize::from(rms(&r) > 1.5 * f);
            let r = residual(&mut g, n, 2.0f64.powi(2) - 1.0);
            twice += usize::from(above(rms(&r), floor(&edges(n), &r), 1.5, n));
        }
        eprintln!("at 1.5x: {at} above, bare ratio {bare}; at 2x: {twice} (of {trials})");
        assert!(at <= trials / 10, "{at} of {trials}");
        assert!(bare >= trials / 4, "{bare} of {trials}");
        assert_eq!(twice, trials);
    }

    /// The quantization per reference: a tick of the clock on channel 1 (and, interpolated,
    /// on channel 2's stamps), a reference count interpolated between freezes, none of the
    /// plant smoother's own.
    #[test]
    fn the_resolution_is_the_rms_of_each_references_quantization() {
        let (tick, step) = (3.2e-4, 0.02);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        assert!(close(quantization(ReferenceKind::Plant, tick, step), tick / 12f64.sqrt()));
        assert!(close(
            quantization(ReferenceKind::Stamps, tick, step),
            tick * (5.0 / 3.0 / 12.0f64).sqrt()
        ));
        assert!(close(
            quantization(ReferenceKind::Counts, tick, step),
            ((tick * tick + step * step * 2.0 / 3.0) / 12.0).sqrt()
        ));
        // A 5000-line reference on a 100-line channel 1: 4.7e-3 counts, 37x the tick's.
        assert!((quantization(ReferenceKind::Counts, tick, step) - 4.715e-3).abs() < 1e-6);
    }
}
