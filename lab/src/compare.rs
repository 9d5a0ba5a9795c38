//! `compare`: the measured channel-1 transitions against the model's prediction from the
//! reference, and where the model fails.

use serde::Serialize;

use crate::data::{Data, Edges};
use crate::freeze::{self, FreezeTiming};
use crate::Coverage;
use crate::Model;

/// The residual of every transition under a model: measured position minus the reference
/// minus the model's prediction, with the constant offset refitted per stretch between losses
/// (the counters' alignment is arbitrary in every recording, and a reconnect restarts it).
pub fn residuals(data: &Data, model: &Model) -> Vec<f64> {
    let d = &data.edges;
    let cpr = data.counts_per_rev;
    let mut r: Vec<f64> = (0..d.len())
        .map(|i| {
            d.residual(i)
                - model.edge_residual(d.edge[i], cpr)
                - model.conditional_residual(&d.conditions(i))
        })
        .collect();
    if let Some(p) = &model.driven_load {
        let twist = crate::driven_load::predicted(d, p, 1.0 / data.meta.servo_hz)
            .unwrap_or_else(|| vec![0.0; d.len()]);
        r.iter_mut().zip(twist).for_each(|(r, x)| *r -= x);
    }
    let stretches = d.segment.last().map_or(0, |s| s + 1);
    let mut sum = vec![(0.0, 0usize); stretches];
    for (v, s) in r.iter().zip(&d.segment) {
        sum[*s].0 += v;
        sum[*s].1 += 1;
    }
    for (v, s) in r.iter_mut().zip(&d.segment) {
        let (total, n) = sum[*s];
        *v -= total / n.max(1) as f64;
    }
    r
}

/// Mean, RMS and count of a group of residuals.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Group {
    /// What the group is (a bin's range, a class).
    pub label: String,
    /// Transitions in the group.
    pub edges: usize,
    /// Mean residual, counts.
    pub mean: f64,
    /// RMS residual, counts.
    pub rms: f64,
}

/// The amplitude of one order of rotation in the residual.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Order {
    /// Cycles per revolution.
    pub order: u32,
    /// Amplitude of the sinusoid, counts.
    pub amplitude: f64,
}

/// A stretch of time where the model fails worst, with its operating condition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Segment {
    /// Start, s.
    pub t0: f64,
    /// End, s.
    pub t1: f64,
    /// RMS residual, counts.
    pub rms: f64,
    /// Largest |residual|, counts.
    pub max: f64,
    /// Mean reference velocity, counts/s.
    pub velocity: f64,
    /// Mean |acceleration|, counts/s².
    pub acceleration: f64,
    /// Mean command, V.
    pub command: f64,
    /// Whether the reference reverses in it.
    pub reversal: bool,
    /// Whether the shaft stands still in it.
    pub standstill: bool,
}

/// The whole comparison; its JSON is `stamp-lab compare --json`.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// RMS residual, counts.
    pub rms: f64,
    /// Largest |residual|, counts.
    pub max: f64,
    /// Transitions compared.
    pub edges: usize,
    /// Estimate of the white part of the residual (edge jitter, reference quantization),
    /// counts: from the median of differences of neighbouring residuals (`noise::floor`).
    pub noise_floor: f64,
    /// Where the reference comes from.
    pub reference: &'static str,
    /// The effects in the model.
    pub model: Vec<String>,
    /// Seconds covered.
    pub duration: f64,
    /// Residual against time.
    pub by_time: Vec<Group>,
    /// Harmonic amplitudes against shaft angle, the largest first.
    pub orders: Vec<Order>,
    /// Residual by `count mod 4` of the edge.
    pub by_count_mod_4: Vec<Group>,
    /// Residual by reference velocity.
    pub by_velocity: Vec<Group>,
    /// Residual by reference acceleration.
    pub by_acceleration: Vec<Group>,
    /// Residual by command (empty without commands).
    pub by_command: Vec<Group>,
    /// Near reversals of the reference (within 5 ms).
    pub near_reversals: Group,
    /// At standstill (|velocity| below 1 % of the largest).
    pub standstill: Group,
    /// The worst stretches of time.
    pub worst_segments: Vec<Segment>,
    /// Freeze timing against the model's clock.
    pub freeze: FreezeTiming,
    /// What of the recording was analysed: gaps, cycles, seconds.
    pub coverage: Coverage,
}

const TIME_BINS: usize = 20;
const VALUE_BINS: usize = 8;
const MAX_ORDER: u32 = 64;
const WORST: usize = 5;

/// Compares `model` with the recording's data.
pub fn compare(data: &Data, model: &Model) -> Comparison {
    let r = residuals(data, model);
    let d = &data.edges;
    let all: Vec<usize> = (0..r.len()).collect();
    let peak_v = d.velocity.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let still = |i: usize| d.velocity[i].abs() < 0.01 * peak_v.max(1e-9);
    let duration = d.t.last().copied().unwrap_or(0.0) - d.t.first().copied().unwrap_or(0.0);
    Comparison {
        rms: rms(&r, &all),
        max: r.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        edges: r.len(),
        noise_floor: crate::noise::floor(d, &r),
        reference: data.reference.name(),
        model: model.effects().iter().map(|e| e.name().to_string()).collect(),
        duration,
        by_time: bins(&r, &d.t, TIME_BINS, "t"),
        orders: orders(&r, d, data.counts_per_rev),
        by_count_mod_4: (0..4)
            .map(|m| {
                let idx: Vec<usize> =
                    (0..r.len()).filter(|i| d.edge[*i].rem_euclid(4) == m).collect();
                group(format!("count mod 4 = {m}"), &r, &idx)
            })
            .collect(),
        by_velocity: bins(&r, &d.velocity, VALUE_BINS, "v"),
        by_acceleration: bins(&r, &d.acceleration, VALUE_BINS, "a"),
        by_command: if data.has_command {
            bins(&r, &d.command, VALUE_BINS, "u")
        } else {
            Vec::new()
        },
        near_reversals: group(
            "near reversals".into(),
            &r,
            &(0..r.len()).filter(|i| d.near_reversal[*i]).collect::<Vec<_>>(),
        ),
        standstill: group(
            "standstill".into(),
            &r,
            &(0..r.len()).filter(|i| still(*i)).collect::<Vec<_>>(),
        ),
        worst_segments: worst(&r, d, duration, &still),
        freeze: freeze::timing(
            &data.cycles,
            data.meta.servo_hz,
            data.meta.clock_hz,
            model.clock_drift.map(|c| c.ppm).unwrap_or(0.0),
        ),
        coverage: data.coverage.clone(),
    }
}

fn rms(r: &[f64], idx: &[usize]) -> f64 {
    if idx.is_empty() {
        return 0.0;
    }
    (idx.iter().map(|i| r[*i] * r[*i]).sum::<f64>() / idx.len() as f64).sqrt()
}

fn group(label: String, r: &[f64], idx: &[usize]) -> Group {
    let n = idx.len();
    Group {
        label,
        edges: n,
        mean: if n > 0 { idx.iter().map(|i| r[*i]).sum::<f64>() / n as f64 } else { 0.0 },
        rms: rms(r, idx),
    }
}

/// Equal-width bins of `x`.
fn bins(r: &[f64], x: &[f64], n: usize, name: &str) -> Vec<Group> {
    let (lo, hi) = x.iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    if r.is_empty() || hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![group(
            format!("{name} = {}", plain(lo, lo.abs().max(1.0))),
            r,
            &(0..r.len()).collect::<Vec<_>>(),
        )];
    }
    let w = (hi - lo) / n as f64;
    let mut idx = vec![Vec::new(); n];
    for (i, v) in x.iter().enumerate() {
        idx[(((v - lo) / w) as usize).min(n - 1)].push(i);
    }
    idx.iter()
        .enumerate()
        .filter(|(_, g)| !g.is_empty())
        .map(|(k, g)| {
            let a = lo + w * k as f64;
            group(format!("{} ≤ {name} < {}", plain(a, w), plain(a + w, w)), r, g)
        })
        .collect()
}

/// `x` with the decimals a bin `width` wide needs to tell its edges apart (two significant
/// digits of the width): "0.051", "1273", not "5.1046e-2".
fn plain(x: f64, width: f64) -> String {
    let decimals = (1 - width.abs().max(1e-12).log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        "0".into()
    } else {
        s
    }
}

/// Harmonic amplitudes of the residual against the angle of channel 1.
fn orders(r: &[f64], d: &Edges, cpr: u32) -> Vec<Order> {
    let n = r.len().max(1) as f64;
    let mut candidates: Vec<u32> = (1..=MAX_ORDER.min(cpr / 2)).collect();
    for o in [cpr / 4, cpr / 2] {
        if o > MAX_ORDER {
            candidates.push(o);
        }
    }
    // Sums per edge of a revolution first: the transform then costs one pass over a
    // revolution per order, whatever the recording's length.
    let mut sums = vec![0.0; cpr as usize];
    for (i, v) in r.iter().enumerate() {
        sums[d.edge[i].rem_euclid(i64::from(cpr)) as usize] += v;
    }
    let mut out: Vec<Order> = candidates
        .into_iter()
        .map(|order| {
            let (mut s, mut c) = (0.0, 0.0);
            for (k, v) in sums.iter().enumerate() {
                let theta = crate::model::angle(k as i64, cpr) * f64::from(order);
                s += v * theta.sin();
                c += v * theta.cos();
            }
            Order { order, amplitude: 2.0 * s.hypot(c) / n }
        })
        .collect();
    out.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    out.truncate(10);
    out
}

fn worst(r: &[f64], d: &Edges, duration: f64, still: &dyn Fn(usize) -> bool) -> Vec<Segment> {
    let segments = 50usize;
    let w = (duration / segments as f64).max(1e-9);
    let t0 = d.t.first().copied().unwrap_or(0.0);
    let mut idx = vec![Vec::new(); segments];
    for (i, t) in d.t.iter().enumerate() {
        idx[(((t - t0) / w) as usize).min(segments - 1)].push(i);
    }
    let mut out: Vec<Segment> = idx
        .iter()
        .enumerate()
        .filter(|(_, g)| !g.is_empty())
        .map(|(k, g)| {
            let n = g.len() as f64;
            let mean = |f: &dyn Fn(usize) -> f64| g.iter().map(|i| f(*i)).sum::<f64>() / n;
            Segment {
                t0: t0 + w * k as f64,
                t1: t0 + w * (k + 1) as f64,
                rms: rms(r, g),
                max: g.iter().fold(0.0f64, |m, i| m.max(r[*i].abs())),
                velocity: mean(&|i| d.velocity[i]),
                acceleration: mean(&|i| d.acceleration[i].abs()),
                command: mean(&|i| d.command[i]),
                reversal: g.iter().any(|i| d.near_reversal[*i]),
                standstill: g.iter().filter(|i| still(**i)).count() * 2 > g.len(),
            }
        })
        .collect();
    out.sort_by(|a, b| b.rms.total_cmp(&a.rms));
    out.truncate(WORST);
    out
}

impl Comparison {
    /// A human-readable summary.
    pub fn text(&self) -> String {
        let mut s = format!(
            "model: {}\nreference: {}\ntransitions: {} over {:.3} s\nresidual rms {:.5} counts, max {:.5} counts, noise floor {:.5} counts\n",
            if self.model.is_empty() { "ideal".to_string() } else { self.model.join(" + ") },
            self.reference,
            self.edges,
            self.duration,
            self.rms,
            self.max,
            self.noise_floor
        );
        s += &self.coverage.line();
        s.push('\n');
        if let Some(w) = self.coverage.warning() {
            s += &w;
            s.push('\n');
        }
        s += &format!(
            "freeze timing: clock measured {:+.3} ppm, model {:+.3} ppm, rms {:.2} ticks\n",
            self.freeze.measured_ppm, self.freeze.model_ppm, self.freeze.rms_ticks
        );
        s += "orders of rotation (largest):";
        for o in self.orders.iter().take(5) {
            s += &format!(" {}:{:.4}", o.order, o.amplitude);
        }
        s += "\ncount mod 4 (mean):";
        for g in &self.by_count_mod_4 {
            s += &format!(" {:+.4}", g.mean);
        }
        s += &format!(
            "\nnear reversals: {} edges, rms {:.5}; standstill: {} edges, rms {:.5}\n",
            self.near_reversals.edges,
            self.near_reversals.rms,
            self.standstill.edges,
            self.standstill.rms
        );
        s += "worst segments:\n";
        for w in &self.worst_segments {
            s += &format!(
                "  {:.3}-{:.3} s: rms {:.5} max {:.5}  v {:.1} counts/s  |a| {:.1} counts/s²  u {:+.3} V{}{}\n",
                w.t0, w.t1, w.rms, w.max, w.velocity, w.acceleration, w.command,
                if w.reversal { "  reversal" } else { "" },
                if w.standstill { "  standstill" } else { "" }
            );
        }
        s
    }
}
