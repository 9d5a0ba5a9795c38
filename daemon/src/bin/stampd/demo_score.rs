//! The demo's score: each phase's position and velocity errors against the simulator's true
//! angle, of the time-stamp fit (the daemon's estimate) and of what a controller has without
//! it (the count, and the count's finite difference over one cycle).
//!
//! The truth, not the 5000-line reference encoder: the reference's count resolves 1/50 of a
//! count (0.006 counts RMS), coarser than the fit on smooth motion. The true velocity is the
//! true angle's central difference over two cycles (its error, h²/6 times the third
//! derivative, is below 0.01 counts/s for the demo's motions).

use std::collections::HashMap;
use std::fmt::{Display, Write};
use std::path::Path;

use anyhow::Context;
use recording::{Recording, Truth};

/// The cycles of one phase (the daemon's cycle numbers).
#[derive(Debug, Clone, Copy)]
pub struct Window {
    /// The phase's name.
    pub name: &'static str,
    /// Its motion, in words.
    pub motion: &'static str,
    /// The newest cycle when its controller started.
    pub first: u64,
    /// The newest cycle when its controller ended.
    pub last: u64,
}

/// RMS and largest absolute value of a series of errors.
#[derive(Debug, Default, Clone, Copy)]
pub struct ErrorStats {
    sum_sq: f64,
    /// Largest |error|.
    pub max: f64,
    /// How many.
    pub n: usize,
}

impl ErrorStats {
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.max = self.max.max(e.abs());
        self.n += 1;
    }

    /// Root mean square.
    pub fn rms(&self) -> f64 {
        (self.sum_sq / self.n.max(1) as f64).sqrt()
    }
}

/// One scored cycle, for the plot.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    /// Seconds since the phase started.
    pub t: f64,
    /// True angle, counts.
    pub x_true: f64,
    /// Fit minus truth, counts.
    pub fit_x: f64,
    /// Count minus truth, counts.
    pub count_x: f64,
    /// Fit minus true velocity, counts/s.
    pub fit_v: f64,
    /// Finite difference minus true velocity, counts/s.
    pub diff_v: f64,
}

/// One phase's errors.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The phase.
    pub window: Window,
    /// Position error of the fit, counts.
    pub fit_x: ErrorStats,
    /// Position error of the count, counts.
    pub count_x: ErrorStats,
    /// Velocity error of the fit, counts/s.
    pub fit_v: ErrorStats,
    /// Velocity error of the finite difference, counts/s.
    pub diff_v: ErrorStats,
    /// Every scored cycle.
    pub points: Vec<Point>,
}

/// Scores each window of the daemon's recording `rec_dir` against the truth beside it,
/// leaving out each window's first `settle_s` seconds.
pub fn score(rec_dir: &Path, windows: &[Window], settle_s: f64) -> anyhow::Result<Vec<Scored>> {
    let rec = Recording::read(rec_dir)
        .with_context(|| format!("reading the demo recording {}", rec_dir.display()))?;
    let truth = Truth::read(rec_dir)
        .with_context(|| format!("reading the truth beside {}", rec_dir.display()))?;
    let x_true: HashMap<u64, f64> = truth.cycles.iter().map(|c| (c.cycle, c.x_true)).collect();
    let clock = rec.meta.clock_hz;
    let settle = (settle_s * rec.meta.servo_hz).round() as u64;
    let mut out = Vec::new();
    for w in windows {
        let mut s = Scored {
            window: *w,
            fit_x: ErrorStats::default(),
            count_x: ErrorStats::default(),
            fit_v: ErrorStats::default(),
            diff_v: ErrorStats::default(),
            points: Vec::new(),
        };
        let t0 = rec.cycles.iter().find(|c| c.cycle >= w.first).map(|c| c.t);
        for rows in rec.cycles.windows(3) {
            let [before, now, after] = rows else { continue };
            if now.cycle < w.first + settle || now.cycle > w.last {
                continue;
            }
            // Three consecutive cycles with an estimate and a truth each.
            if before.cycle + 1 != now.cycle || now.cycle + 1 != after.cycle {
                continue;
            }
            let (Some(x0), Some(x1), Some(x2)) =
                (x_true.get(&before.cycle), x_true.get(&now.cycle), x_true.get(&after.cycle))
            else {
                continue;
            };
            let (Some(x_est), Some(v_est)) = (now.x_est, now.v_est) else {
                continue;
            };
            let seconds = |a: u64, b: u64| b.saturating_sub(a) as f64 / clock;
            let v_true = (x2 - x0) / seconds(before.t, after.t);
            let diff = (now.ch1 - before.ch1) as f64 / seconds(before.t, now.t);
            let p = Point {
                t: seconds(t0.unwrap_or(now.t), now.t),
                x_true: *x1,
                fit_x: x_est - x1,
                count_x: now.ch1 as f64 - x1,
                fit_v: v_est - v_true,
                diff_v: diff - v_true,
            };
            s.fit_x.add(p.fit_x);
            s.count_x.add(p.count_x);
            s.fit_v.add(p.fit_v);
            s.diff_v.add(p.diff_v);
            s.points.push(p);
        }
        if s.points.is_empty() {
            anyhow::bail!(
                "the {} phase has no scored cycle in {} (cycles {} to {})",
                w.name,
                rec_dir.display(),
                w.first,
                w.last
            );
        }
        out.push(s);
    }
    Ok(out)
}

/// `x` with three significant digits (0.0000512, 0.289, 44.4, 499).
pub fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

/// How many times smaller the fit's error is.
fn better(fit: &ErrorStats, other: &ErrorStats) -> String {
    let r = other.rms() / fit.rms();
    if r >= 10.0 {
        format!("{r:.0}×")
    } else {
        format!("{r:.1}×")
    }
}

/// The report: per phase, position and velocity errors of the fit next to the count's and
/// the finite difference's.
pub fn table(scored: &[Scored]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "error against the simulator's true angle, in counts of the 100-line encoder (400 counts/rev); \
         each phase's first {} s left out:",
        crate::demo::SETTLE_S
    );
    for s in scored {
        let w = &s.window;
        let _ = writeln!(t, "{}: {}, {} cycles", w.name, w.motion, s.points.len());
        row(&mut t, ["position", "RMS", "max"], ["velocity, counts/s", "RMS", "max"]);
        row(&mut t, columns("time-stamp fit", &s.fit_x), columns("time-stamp fit", &s.fit_v));
        row(
            &mut t,
            columns("count", &s.count_x),
            columns("count's difference over a cycle", &s.diff_v),
        );
        let _ = writeln!(
            t,
            "  {:<28} {:>12}                {:<34} {:>12}",
            "fit better by",
            better(&s.fit_x, &s.count_x),
            "fit better by",
            better(&s.fit_v, &s.diff_v)
        );
    }
    t
}

/// One line of the table: a position column and a velocity column, each a label, an RMS and
/// a maximum.
fn row<P: Display, V: Display>(t: &mut String, position: [P; 3], velocity: [V; 3]) {
    let ([a, b, c], [d, e, f]) = (position, velocity);
    let _ = writeln!(t, "  {a:<28} {b:>12} {c:>10}    {d:<34} {e:>12} {f:>10}");
}

/// `label` with the RMS and the maximum of `e`, three significant digits.
fn columns(label: &str, e: &ErrorStats) -> [String; 3] {
    [label.to_string(), sig3(e.rms()), sig3(e.max)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_significant_digits_at_every_scale() {
        assert_eq!(sig3(0.0000512), "0.0000512");
        assert_eq!(sig3(0.2893), "0.289");
        assert_eq!(sig3(44.38), "44.4");
        assert_eq!(sig3(499.4), "499");
        assert_eq!(sig3(1517.03), "1517");
    }

    #[test]
    fn a_row_is_two_columns_of_label_rms_and_max() {
        let mut e = ErrorStats::default();
        e.add(0.25);
        let mut t = String::new();
        row(&mut t, ["position", "RMS", "max"], columns("count", &e));
        assert_eq!(
            t,
            format!(
                "  {:<28} {:>12} {:>10}    {:<34} {:>12} {:>10}\n",
                "position", "RMS", "max", "count", "0.250", "0.250"
            )
        );
    }

    #[test]
    fn the_ratio_keeps_a_decimal_below_ten() {
        let mut fit = ErrorStats::default();
        let mut count = ErrorStats::default();
        fit.add(0.1);
        count.add(0.33);
        assert_eq!(better(&fit, &count), "3.3×");
        count.add(100.0);
        assert_eq!(better(&fit, &count), "707×");
    }
}
