//! Helpers shared by the `record_*` tests: record a test world of `scenarios/tests/`, and
//! compare channel 1 with the channel-2 reference at channel 1's transitions.

#![allow(dead_code)]

use std::path::PathBuf;

use hw_sim::Scenario;
use recording::{Recording, Truth};

/// Stamp clock of the simulated MicroGiant, Hz.
pub const CLOCK_HZ: f64 = 20e6;

/// A finished recording in a temporary directory.
pub struct Recorded {
    /// Keeps the directory alive.
    pub tmp: tempfile::TempDir,
    /// The recording directory.
    pub dir: PathBuf,
    /// The recording, read back.
    pub rec: Recording,
    /// Its truth, read back.
    pub truth: Truth,
}

/// Records the test world `scenarios/tests/NAME.toml` with overrides `sets`.
pub fn record(name: &str, sets: &[&str]) -> Recorded {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load(&testkit::scenario(&format!("tests/{name}")), &sets).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    hw_sim::record(&scenario, &dir, &mut |_, _| {}).unwrap();
    let rec = Recording::read(&dir).unwrap();
    let truth = Truth::read(&dir).unwrap();
    Recorded { tmp, dir, rec, truth }
}

/// One channel-1 transition compared with the reference.
#[derive(Clone, Copy, Debug)]
pub struct Compared {
    /// Time, s (from the stamp).
    pub t: f64,
    /// Count after the transition.
    pub count: i64,
    /// Position of the transition, channel-1 counts.
    pub x1: f64,
    /// Channel 1 minus channel 2 scaled to channel 1, at the transition, counts.
    pub diff: f64,
}

/// At every channel-1 transition (after the first), channel 1's position minus channel 2's
/// position interpolated linearly between its own transitions, scaled to channel-1 counts.
pub fn ch1_minus_ch2(rec: &Recording) -> Vec<Compared> {
    let scale =
        f64::from(rec.meta.ch1.counts_per_rev) / f64::from(rec.meta.ch2.unwrap().counts_per_rev);
    let ch2: Vec<(f64, f64)> =
        rec.edge_positions(2).iter().filter_map(|p| p.position.map(|x| (p.t as f64, x))).collect();
    let mut j = 0;
    let mut out = Vec::new();
    for p in rec.edge_positions(1) {
        let Some(x1) = p.position else { continue };
        let t = p.t as f64;
        while j + 1 < ch2.len() && ch2[j + 1].0 < t {
            j += 1;
        }
        if j + 1 >= ch2.len() || ch2[j].0 > t {
            continue;
        }
        let (ta, xa) = ch2[j];
        let (tb, xb) = ch2[j + 1];
        let x2 = if tb > ta { xa + (xb - xa) * (t - ta) / (tb - ta) } else { xa };
        out.push(Compared { t: t / CLOCK_HZ, count: p.count, x1, diff: x1 - x2 * scale });
    }
    out
}

/// Least-squares amplitude and phase of `y ≈ a sin(θ) + b cos(θ) + c`.
pub fn sine_fit(samples: &[(f64, f64)]) -> (f64, f64, f64) {
    // Normal equations of the 3-parameter fit.
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for &(th, y) in samples {
        let row = [th.sin(), th.cos(), 1.0];
        for i in 0..3 {
            for k in 0..3 {
                m[i][k] += row[i] * row[k];
            }
            r[i] += row[i] * y;
        }
    }
    let x = solve3(m, r);
    ((x[0] * x[0] + x[1] * x[1]).sqrt(), x[1].atan2(x[0]), x[2])
}

/// Solves the 3×3 system `m x = r` by Cramer's rule (the normal equations are well
/// conditioned here).
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> [f64; 3] {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let mut x = [0.0; 3];
    for (col, xi) in x.iter_mut().enumerate() {
        let mut a = m;
        for (row, ri) in r.iter().enumerate() {
            a[row][col] = *ri;
        }
        *xi = det(a) / d;
    }
    x
}

/// Mean of an iterator of numbers.
pub fn mean(v: impl IntoIterator<Item = f64>) -> f64 {
    let (s, n) = v.into_iter().fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n as f64
}
