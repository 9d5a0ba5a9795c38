//! Test and study support: exact transitions of an analytic trajectory, a five-deep
//! device in normal, skip and delay mode, and a runner that samples an estimator.
//!
//! Shared by the integration tests and the `thesis_study` example (via `#[path]`), so
//! both judge the estimator on the same simulated device.
#![allow(dead_code, clippy::unwrap_used)]

use estimator::{Estimate, PositionEstimator, Sample, Transition, TriggerMode};

/// The MicroGiant's stamp clock.
pub const CLOCK_HZ: f64 = 20e6;
/// Counts per radian of a 100-line (400 counts/rev) encoder.
pub const COUNTS_PER_RAD: f64 = 400.0 / (2.0 * std::f64::consts::PI);

/// An exact transition: true time (s) and the count after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exact {
    pub t: f64,
    pub count: i64,
}

/// The count shown at position `x`: the cell centred on `c` holds `c`.
pub fn cell(x: f64) -> i64 {
    x.round() as i64
}

/// Every crossing of a half-integer level by `x(t)` (counts) in `[t0, t1]`, found by
/// bisection inside steps of `dt` (which must be short against reversals).
pub fn exact_transitions(x: &dyn Fn(f64) -> f64, t0: f64, t1: f64, dt: f64) -> Vec<Exact> {
    let mut out = Vec::new();
    let steps = ((t1 - t0) / dt).ceil() as u64;
    let mut ta = t0;
    for k in 1..=steps {
        let tb = (t0 + k as f64 * dt).min(t1);
        let (ca, cb) = (cell(x(ta)), cell(x(tb)));
        if cb > ca {
            for c in ca..cb {
                let t = bisect(x, ta, tb, c as f64 + 0.5);
                out.push(Exact { t, count: c + 1 });
            }
        } else if cb < ca {
            for c in (cb..ca).rev() {
                let t = bisect(x, ta, tb, c as f64 + 0.5);
                out.push(Exact { t, count: c });
            }
        }
        ta = tb;
    }
    out
}

fn bisect(x: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, level: f64) -> f64 {
    let rising = x(b) > x(a);
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if (x(m) > level) == rising {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b)
}

/// Latches a true time on the stamp clock, with the clock started `epoch` ticks before
/// the trajectory's time zero.
pub fn latch(t: f64, epoch: u64) -> u64 {
    epoch + (t * CLOCK_HZ).floor() as u64
}

/// The transitions the device stores in `mode`, latched.
pub fn stored(all: &[Exact], mode: TriggerMode, epoch: u64) -> Vec<Transition> {
    let mut out: Vec<Transition> = Vec::new();
    let mut since_stored = u64::MAX;
    for e in all {
        let t = latch(e.t, epoch);
        let store = match mode {
            TriggerMode::Normal => true,
            TriggerMode::Skip(s) => since_stored == u64::MAX || since_stored >= u64::from(s),
            TriggerMode::Delay(ticks) => out.last().is_none_or(|l| t > l.t + ticks),
        };
        if store {
            out.push(Transition { t, count: e.count });
            since_stored = 0;
        } else {
            since_stored += 1;
        }
    }
    out
}

/// One sampled cycle: true position, the count at the freeze, and the estimate.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    pub t: f64,
    pub x_true: f64,
    pub v_true: f64,
    pub count: i64,
    pub estimate: Estimate,
}

/// Samples `estimator` at `times` (seconds, on the stamp-clock grid), giving it each cycle
/// the newest `depth` of the stored transitions since the previous cycle, as the device's
/// registers would.
#[allow(clippy::too_many_arguments)]
pub fn run(
    estimator: &mut dyn PositionEstimator,
    x: &dyn Fn(f64) -> f64,
    v: &dyn Fn(f64) -> f64,
    all: &[Exact],
    stored: &[Transition],
    times: &[f64],
    depth: usize,
    epoch: u64,
) -> Vec<Row> {
    let mut rows = Vec::with_capacity(times.len());
    let mut next = 0;
    let count0 = cell(x(0.0));
    for &ts in times {
        let tick = latch(ts, epoch);
        let end = next + stored[next..].partition_point(|s| s.t <= tick);
        let first = end.saturating_sub(depth).max(next);
        for s in &stored[first..end] {
            estimator.push(*s).unwrap();
        }
        next = end;
        let t_freeze = (tick - epoch) as f64 / CLOCK_HZ;
        let k = all.partition_point(|e| latch(e.t, epoch) <= tick);
        let count = if k == 0 { count0 } else { all[k - 1].count };
        let estimate = estimator.estimate(Sample { t: tick, count, horizon: 0 });
        rows.push(Row { t: t_freeze, x_true: x(t_freeze), v_true: v(t_freeze), count, estimate });
    }
    rows
}

/// Sample times at `fs` from `t0` for `n` cycles, on the stamp-clock grid.
pub fn sample_times(t0: f64, fs: f64, n: usize) -> Vec<f64> {
    let period_ticks = (CLOCK_HZ / fs).round();
    (0..n).map(|k| t0 + k as f64 * period_ticks / CLOCK_HZ).collect()
}

/// Root-mean-square of the position error over `rows`.
pub fn rms_position(rows: &[Row]) -> f64 {
    rms(rows.iter().map(|r| r.x_true - r.estimate.position))
}

/// Root-mean-square of the quantization error (true minus count) over `rows`.
pub fn rms_quantized(rows: &[Row]) -> f64 {
    rms(rows.iter().map(|r| r.x_true - r.count as f64))
}

/// Root-mean-square of the velocity error over `rows`, counts/s.
pub fn rms_velocity(rows: &[Row]) -> f64 {
    rms(rows.iter().map(|r| r.v_true - r.estimate.velocity))
}

pub fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for v in values {
        sum += v * v;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

/// The thesis' input: `x = (v t + A sin 2πft)` radians, in counts, with the ripple
/// amplitude given as a velocity `dv` (so `A = dv / 2πf`). Returns (x, v) closures.
pub fn ripple(
    v_rad_s: f64,
    dv_rad_s: f64,
    f_hz: f64,
) -> (impl Fn(f64) -> f64 + Copy, impl Fn(f64) -> f64 + Copy) {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let a = dv_rad_s / w;
    let x = move |t: f64| (v_rad_s * t + a * (w * t).sin()) * COUNTS_PER_RAD;
    let v = move |t: f64| (v_rad_s + a * w * (w * t).cos()) * COUNTS_PER_RAD;
    (x, v)
}

/// A deterministic normal deviate stream (xorshift64* and Box–Muller), so noisy studies
/// and property tests are repeatable without a random-number crate.
pub struct Normal(u64);

impl Normal {
    pub fn new(seed: u64) -> Normal {
        Normal(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }

    pub fn sample(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The transitions of `all` with each edge displaced by normal noise of `sigma` counts rms
/// (the edge's timing noise in counts: each crossing moves by `noise / |v|` in time, kept
/// between its neighbours so the order of the transitions is that of the counts).
pub fn jittered(all: &[Exact], v: &dyn Fn(f64) -> f64, sigma: f64, seed: u64) -> Vec<Exact> {
    if sigma == 0.0 {
        return all.to_vec();
    }
    let mut rng = Normal::new(seed);
    let mut out: Vec<Exact> = Vec::with_capacity(all.len());
    for (k, e) in all.iter().enumerate() {
        let shift = sigma * rng.sample() / v(e.t).abs().max(1e-9);
        let lo = if k > 0 { 0.5 * (all[k - 1].t + e.t) } else { f64::MIN };
        let hi = all.get(k + 1).map_or(f64::MAX, |n| 0.5 * (e.t + n.t));
        let t = (e.t + shift).clamp(lo, hi);
        let t = out.last().map_or(t, |p| t.max(p.t));
        out.push(Exact { t, count: e.count });
    }
    out
}

/// A property test's case count: `local` in a normal run, `PROPTEST_CASES` when set (CI
/// sets it, for more cases than a development run; the seeds stay fixed either way).
pub fn proptest_cases(local: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(local)
}
