//! The noise axis of the study: edge timing noise 0 to 0.05 counts rms on three
//! trajectories at 4 kHz, the adaptive default against every fixed order (1–3) and window
//! (2–16 stamps), the tuned Kalman filter, finite differences and the count.
//!
//! ```text
//! cargo run --release -p estimator --example noise_study
//! ```
//!
//! Prints the markdown tables of docs/thesis-study.md's noise section and writes
//! `target/thesis_study/noise.csv`.

#![allow(clippy::unwrap_used)]

#[path = "../tests/suite/support.rs"]
mod support;

use std::fmt::Write as _;

use estimator::{
    FiniteDifference, FitConfig, KalmanConfig, KalmanEstimator, PositionEstimator,
    TimeStampEstimator, TriggerMode,
};
use support::*;

const FS: f64 = 4_000.0;
const NOISE: [f64; 5] = [0.0, 0.005, 0.01, 0.02, 0.05];
const WINDOWS: [u8; 9] = [2, 3, 4, 5, 6, 8, 10, 12, 16];

type Traj = (&'static str, Box<dyn Fn(f64) -> f64>, Box<dyn Fn(f64) -> f64>);

fn trajectories() -> Vec<Traj> {
    let tau = 2.0 * std::f64::consts::PI;
    vec![
        (
            "sweep (reversals, cruise)",
            Box::new(move |t: f64| 1500.0 * t - 6000.0 / (tau * 2.0) * (tau * 2.0 * t).cos()),
            Box::new(move |t: f64| 1500.0 + 6000.0 * (tau * 2.0 * t).sin()),
        ),
        (
            "reversals only",
            Box::new(move |t: f64| 200.0 * (tau * 5.0 * t).cos()),
            Box::new(move |t: f64| -200.0 * tau * 5.0 * (tau * 5.0 * t).sin()),
        ),
        (
            "cruise with ripple",
            Box::new(move |t: f64| 6366.0 * t + 636.6 / (tau * 50.0) * (tau * 50.0 * t).sin()),
            Box::new(move |t: f64| 6366.0 + 636.6 * (tau * 50.0 * t).cos()),
        ),
    ]
}

/// What one estimator did on one row.
#[derive(Clone, Debug)]
struct Score {
    name: String,
    rms_x: f64,
    max_x: f64,
    rms_v: f64,
    max_v: f64,
    /// Share of cycles more than 0.05 counts worse than the count.
    worse: f64,
    /// Acceleration rms error, counts/s².
    rms_a: f64,
}

fn score(name: String, rows: &[Row], v: &dyn Fn(f64) -> f64) -> Score {
    // The true acceleration by a central difference of the analytic velocity (1 µs steps:
    // exact to far below any estimator's error here).
    let h = 1e-6;
    let a_true = |t: f64| (v(t + h) - v(t - h)) / (2.0 * h);
    let ex = rows.iter().map(|r| (r.x_true - r.estimate.position).abs());
    let ev = rows.iter().map(|r| (r.v_true - r.estimate.velocity).abs());
    let worse = rows
        .iter()
        .filter(|r| {
            (r.x_true - r.estimate.position).abs() > (r.x_true - r.count as f64).abs() + 0.05
        })
        .count();
    Score {
        name,
        rms_x: rms(rows.iter().map(|r| r.x_true - r.estimate.position)),
        max_x: ex.fold(0.0, f64::max),
        rms_v: rms_velocity(rows),
        max_v: ev.fold(0.0, f64::max),
        worse: worse as f64 / rows.len().max(1) as f64,
        rms_a: rms(rows.iter().map(|r| a_true(r.t) - r.estimate.acceleration)),
    }
}

/// How [`Pulled`] moves the adaptive default's position toward the cell centre `c`.
#[derive(Clone, Copy)]
enum Pull {
    /// Shrunk when the estimated edge noise is high: `x' = c + (1 - λ)(x - c)`,
    /// `λ = max(0, 1 - s0 / σ̂)` (no shrinking while the estimated noise `σ̂` is below `s0`).
    Shrink { s0: f64 },
    /// Pulled only where the criterion can fail: with the estimate `a` counts from the
    /// centre `c`, the truth `x` and `y` the output, `|y − x| > |x − c| + 0.05` is impossible
    /// while `|y − c| ≤ 0.05` and, for `y − c > 0.05`, happens exactly when
    /// `x − c < (y − c − 0.05) / 2`. With the truth normal about the estimate with
    /// `s = kappa · σ̂`, that has probability at most `Q(z)` if `y − c ≤ 2(a − z s) + 0.05`:
    /// the output is `a` clamped to `max(0.05, 2(a − z s) + 0.05)` (mirrored below the centre).
    Clamp { z: f64, kappa: f64 },
}

impl Pull {
    /// The position `x`, `x - c` pulled toward the count `c`, the edge noise estimated `noise`.
    fn apply(self, x: f64, c: f64, noise: f64) -> f64 {
        match self {
            Pull::Shrink { s0 } => {
                let lambda = if noise > s0 { 1.0 - s0 / noise } else { 0.0 };
                c + (1.0 - lambda) * (x - c)
            }
            Pull::Clamp { z, kappa } => {
                let a = (x - c).abs();
                if a <= 0.05 {
                    return x;
                }
                let y = a.min((2.0 * (a - z * kappa * noise) + 0.05).max(0.05));
                c + y.copysign(x - c)
            }
        }
    }
}

/// The adaptive default with its position pulled toward the cell centre by `pull`.
struct Pulled {
    inner: TimeStampEstimator,
    pull: Pull,
}

impl Pulled {
    fn boxed(pull: Pull) -> Box<dyn PositionEstimator> {
        let inner = TimeStampEstimator::new(FitConfig::default()).unwrap();
        Box::new(Pulled { inner, pull })
    }
}

impl PositionEstimator for Pulled {
    fn name(&self) -> &'static str {
        match self.pull {
            Pull::Shrink { .. } => "shrunk",
            Pull::Clamp { .. } => "clamped",
        }
    }
    fn push(&mut self, t: estimator::Transition) -> Result<(), estimator::EstimatorError> {
        self.inner.push(t)
    }
    fn estimate(&mut self, s: estimator::Sample) -> estimator::Estimate {
        let mut e = self.inner.estimate(s);
        e.position = self.pull.apply(e.position, s.count as f64, self.inner.edge_noise());
        e
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// The lowest position rms of the fixed settings (orders 1-3, every window) on one row,
/// `go` running an estimator over it.
fn best_fixed_x(
    go: &dyn Fn(&mut dyn PositionEstimator) -> Vec<Row>,
    v: &dyn Fn(f64) -> f64,
) -> f64 {
    let mut best = f64::INFINITY;
    for order in 1..=3u8 {
        for &n in WINDOWS.iter().filter(|&&n| n > order) {
            let mut e: TimeStampEstimator<16> =
                TimeStampEstimator::new(FitConfig::fixed(order, n)).unwrap();
            best = best.min(score(String::new(), &go(&mut e), v).rms_x);
        }
    }
    best
}

/// The clamp toward the centre where the criterion can fail, per row, `z` and `kappa`.
fn clamp_study() -> anyhow::Result<()> {
    let settings = [(2.0, 1.0), (2.5, 1.0), (3.0, 1.0), (2.5, 0.7), (3.0, 0.7)];
    let mut header = String::from("| trajectory | noise | best fixed x | off |");
    for (z, k) in settings {
        write!(header, " z = {z}, s = {k} σ̂ |")?;
    }
    header += "\n|---|---|---|---|---|---|---|---|---|\n";
    let variants: Vec<_> = [(f64::INFINITY, 0.0)].into_iter().chain(settings).collect();
    trade_off_study(header, variants.len(), &|k| {
        let (z, kappa) = variants[k];
        Pulled::boxed(Pull::Clamp { z: if z.is_finite() { z } else { 0.0 }, kappa })
    })
}

/// The trade-off of shrinking toward the count: rms against the share of cycles more than
/// 0.05 counts worse than the count, per row and threshold `s0`.
fn shrink_study() -> anyhow::Result<()> {
    let header = String::from("| trajectory | noise | best fixed x | s0 = off | 0.05 | 0.03 | 0.02 | 0.01 | 0 |\n|---|---|---|---|---|---|---|---|---|\n");
    let thresholds = [f64::INFINITY, 0.05, 0.03, 0.02, 0.01, 0.0];
    trade_off_study(header, thresholds.len(), &|k| {
        Pulled::boxed(Pull::Shrink { s0: thresholds[k] })
    })
}

/// One row of the study: a trajectory at one edge-noise level, with the runner of an
/// estimator over its samples.
struct StudyRow<'a> {
    name: &'static str,
    sigma: f64,
    /// The trajectory's true velocity.
    v: &'a dyn Fn(f64) -> f64,
    go: &'a dyn Fn(&mut dyn PositionEstimator) -> Vec<Row>,
}

/// Calls `f` on every trajectory at every noise level, in the tables' order (each noise
/// level's stamps jittered with its own seed).
fn for_each_row(f: &mut dyn FnMut(&StudyRow<'_>) -> anyhow::Result<()>) -> anyhow::Result<()> {
    for (name, x, v) in trajectories() {
        for (i, &sigma) in NOISE.iter().enumerate() {
            let exact = exact_transitions(&*x, 0.0, 1.05, 2e-6);
            let all = jittered(&exact, &*v, sigma, 17 + i as u64);
            let st = stored(&all, TriggerMode::Normal, 1 << 40);
            let times = sample_times(0.02, FS, (1.0 * FS) as usize);
            let go =
                |e: &mut dyn PositionEstimator| run(e, &*x, &*v, &all, &st, &times, 5, 1 << 40);
            f(&StudyRow { name, sigma, v: &*v, go: &go })?;
        }
    }
    Ok(())
}

/// One row per trajectory and noise level: the best fixed setting's position rms, then each
/// of the `variants` estimators `make(k)` gives: rms, its ratio to the best, and the share of
/// cycles more than 0.05 counts worse than the count. Printed under `header`.
fn trade_off_study(
    mut out: String,
    variants: usize,
    make: &dyn Fn(usize) -> Box<dyn PositionEstimator>,
) -> anyhow::Result<()> {
    for_each_row(&mut |row| {
        let (name, sigma, v, go) = (row.name, row.sigma, row.v, row.go);
        let best = best_fixed_x(go, v);
        write!(out, "| {name} | {sigma} | {best:.5} |")?;
        for k in 0..variants {
            let sc = score(String::new(), &go(&mut *make(k)), v);
            let (rms, ratio, worse) = (sc.rms_x, sc.rms_x / best, 100.0 * sc.worse);
            write!(out, " {rms:.5} ({ratio:.2}) {worse:.2} % |")?;
        }
        out.push('\n');
        Ok(())
    })?;
    println!("{out}");
    Ok(())
}

fn main() -> anyhow::Result<()> {
    if std::env::args().any(|a| a == "--shrink") {
        return shrink_study();
    }
    if std::env::args().any(|a| a == "--clamp") {
        return clamp_study();
    }
    let mut md = String::new();
    let mut csv = String::from("trajectory,noise,estimator,rms_x,max_x,rms_v,max_v,worse,rms_a\n");
    let mut summary = String::from(
        "| trajectory | noise | adaptive x / best fixed x | adaptive v / best fixed v | adaptive worse than count by > 0.05 | v / a improvement over FD |\n|---|---|---|---|---|---|\n",
    );
    for_each_row(&mut |row| {
        let (name, sigma, v, go) = (row.name, row.sigma, row.v, row.go);
        let mut scores = Vec::new();
        let mut adaptive: TimeStampEstimator =
            TimeStampEstimator::new(FitConfig::default()).unwrap();
        scores.push(score("adaptive".into(), &go(&mut adaptive), v));
        for order in 1..=3u8 {
            for &n in WINDOWS.iter().filter(|&&n| n > order) {
                let mut e: TimeStampEstimator<16> =
                    TimeStampEstimator::new(FitConfig::fixed(order, n)).unwrap();
                scores.push(score(format!("fixed {order}/{n}"), &go(&mut e), v));
            }
        }
        let kalman = (8..=18)
            .step_by(2)
            .map(|exp| {
                let cfg = KalmanConfig {
                    jerk_psd: 10f64.powi(exp),
                    measurement_var: (sigma * sigma).max(1e-6),
                    ..KalmanConfig::default()
                };
                let mut k = KalmanEstimator::new(cfg).unwrap();
                score("Kalman (tuned)".into(), &go(&mut k), v)
            })
            .min_by(|a, b| a.rms_x.total_cmp(&b.rms_x))
            .unwrap();
        scores.push(kalman);
        let mut fd = FiniteDifference::new(CLOCK_HZ).unwrap();
        scores.push(score("finite difference".into(), &go(&mut fd), v));
        let fixed = || scores.iter().filter(|s| s.name.starts_with("fixed"));
        let best_x = fixed().min_by(|a, b| a.rms_x.total_cmp(&b.rms_x)).unwrap();
        let best_v = fixed().min_by(|a, b| a.rms_v.total_cmp(&b.rms_v)).unwrap();
        let a = &scores[0];
        let fd = scores.last().unwrap();
        writeln!(
        summary,
        "| {name} | {sigma} | {:.5} / {:.5} ({}) = {:.2} | {:.1} / {:.1} ({}) = {:.2} | {:.2} % | {:.1} % / {:.1} % |",
        a.rms_x, best_x.rms_x, best_x.name, a.rms_x / best_x.rms_x,
        a.rms_v, best_v.rms_v, best_v.name, a.rms_v / best_v.rms_v,
        100.0 * a.worse, 100.0 * (1.0 - a.rms_v / fd.rms_v),
        100.0 * (1.0 - a.rms_a / fd.rms_a)
    )?;
        writeln!(md, "\n### {name}, edge noise {sigma} counts rms\n")?;
        md += "| estimator | x rms | x max | v rms | v max | a rms | cycles > count + 0.05 |\n|---|---|---|---|---|---|---|\n";
        for s in &scores {
            writeln!(
                md,
                "| {} | {:.5} | {:.4} | {:.1} | {:.0} | {:.3e} | {:.2} % |",
                s.name,
                s.rms_x,
                s.max_x,
                s.rms_v,
                s.max_v,
                s.rms_a,
                100.0 * s.worse
            )?;
            writeln!(
                csv,
                "{name},{sigma},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
                s.name, s.rms_x, s.max_x, s.rms_v, s.max_v, s.worse, s.rms_a
            )?;
        }
        Ok(())
    })?;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/thesis_study");
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join("noise.csv"), csv)?;
    println!("{summary}\n{md}");
    Ok(())
}
