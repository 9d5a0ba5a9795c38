//! A synthetic analog recording for the analog tests: the seed's set-up (1000-line encoder at
//! 1 kHz, the plant of table 2, a triangle current, ADC noise variances 1.68 and 3.04, 12-bit
//! ADCs) with a "kit" encoder's imperfections, written as a recording with `analog.csv` and
//! the truth (`REC.truth-analog.csv`) beside it.
#![allow(dead_code)]

use std::f64::consts::TAU;
use std::io::Write;
use std::path::{Path, PathBuf};

use recording::{Channel1Meta, Cycle, CycleColumns, EdgeRow, Meta, RecordingWriter, SourceKind};

/// What to simulate.
#[derive(Debug, Clone, Copy)]
pub struct Setup {
    pub samples: usize,
    pub coulomb: f64,
    pub seed: u64,
    /// Replace adc_b with a constant (a dead channel).
    pub dead_b: bool,
    /// Clip the signals at the ADC's range with this much gain.
    pub gain: f64,
    /// Make the radius collapse to zero at this sample.
    pub zero_radius_at: Option<usize>,
    /// Initial velocity, rad/s.
    pub initial_velocity: f64,
    /// Once-per-revolution torque amplitude, N·m.
    pub ripple: f64,
    /// Scale of the triangle command (1: the seed's ±0.33 V).
    pub command_scale: f64,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            samples: 2849,
            coulomb: 0.0,
            seed: 1,
            dead_b: false,
            gain: 1.0,
            zero_radius_at: None,
            initial_velocity: -0.5,
            ripple: 0.0,
            command_scale: 1.0,
        }
    }
}

pub const LINES: u32 = 1000;
const AMPLITUDE: f64 = 1700.0;
const MID: f64 = 2048.0;
/// Quarter lines between the count's zero and the signals' zero (not aligned as eq. 4-1 assumes).
const COUNT_SHIFT: f64 = 0.3;

/// The encoder's signals at true intra-line phase `tau` (noise-free): offsets, amplitude
/// mismatch, quadrature phase error, a 3rd harmonic.
pub fn signals(tau: f64) -> (f64, f64) {
    let x = TAU * tau;
    let phase = 12f64.to_radians();
    let a = MID + 40.0 + AMPLITUDE * 1.08 * (x.sin() + 0.05 * (3.0 * x).sin());
    let b = MID - 25.0 + AMPLITUDE * 0.92 * ((x + phase).cos() + 0.05 * (3.0 * (x + phase)).cos());
    (a, b)
}

/// The exact table ε(τa) of [`signals`]: τ − τa sampled densely and interpolated at N points.
pub fn exact_table(points: usize) -> lab::analog::Table {
    exact_table_of(points, signals)
}

/// The exact table ε(τa) of any noise-free `signals(τ) → (a, b)`, at `points` points.
pub fn exact_table_of(points: usize, signals: impl Fn(f64) -> (f64, f64)) -> lab::analog::Table {
    let m = 200_000;
    let mut pairs: Vec<(f64, f64)> = (0..m)
        .map(|k| {
            let tau = k as f64 / m as f64;
            let (a, b) = signals(tau);
            let ta = lab::analog::rough_tau(a, b);
            (ta, lab::analog::wrap(tau - ta))
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let points = (0..points)
        .map(|k| {
            let t = k as f64 / points as f64;
            let j = pairs.partition_point(|p| p.0 < t).min(m - 1);
            pairs[j].1
        })
        .collect();
    lab::analog::Table { lines: LINES, points }
}

/// A small deterministic Gaussian source (xorshift and Box-Muller).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        (-2.0 * self.uniform().ln()).sqrt() * (TAU * self.uniform()).cos()
    }
}

/// The triangle command (V): 0.33 V at 0.5 Hz, as `hw-sim/scenarios/analog-seed.toml`.
fn command(t: f64) -> f64 {
    let phase = (t * 0.5).fract();
    -0.33 * (1.0 - 4.0 * (phase - 0.5).abs())
}

/// The seed's plant (thesis table 2), written out here rather than taken from
/// `lab::analog::Plant::default()`: the world is independent of the model under test, so a
/// wrong default shows as a missing effect.
const J: f64 = 0.00092;
const B_F: f64 = 0.0001;
const K_T: f64 = 0.053;
const AMPS_PER_VOLT: f64 = 0.1;

/// True positions (lines) and commands (V) per sample.
fn simulate(s: &Setup) -> (Vec<f64>, Vec<f64>) {
    let (mut theta, mut omega) = (0.0f64, s.initial_velocity);
    let sub = 20;
    let h = 1e-3 / sub as f64;
    let mut pos = Vec::with_capacity(s.samples);
    let mut cmd = Vec::with_capacity(s.samples);
    for k in 0..s.samples {
        pos.push(theta * f64::from(LINES) / TAU + 3.25);
        let u = s.command_scale * command(k as f64 * 1e-3);
        cmd.push(u);
        let i = u * AMPS_PER_VOLT;
        for _ in 0..sub {
            let friction = s.coulomb * (omega / 1e-3).clamp(-1.0, 1.0);
            let acc = (K_T * i - B_F * omega - friction + s.ripple * (theta + 0.7).sin()) / J;
            omega += acc * h;
            theta += omega * h;
        }
    }
    (pos, cmd)
}

/// Writes the recording into `dir/name` and returns its path.
pub fn record(s: &Setup, dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    let (pos, cmd) = simulate(s);
    let meta = Meta::new(
        20e6,
        1000.0,
        Channel1Meta { counts_per_rev: 4 * LINES, skip: 0 },
        SourceKind::External,
    );
    let columns = CycleColumns { u: true, ..CycleColumns::NONE };
    let mut w = RecordingWriter::create(&out, &meta, columns).unwrap();
    let mut analog = std::fs::File::create(out.join("analog.csv")).unwrap();
    writeln!(analog, "cycle,t,adc_a,adc_b").unwrap();
    let truth_path = PathBuf::from(format!("{}.truth-analog.csv", out.display()));
    let mut truth = std::fs::File::create(truth_path).unwrap();
    writeln!(truth, "cycle,t,line_true,tau_true").unwrap();
    let mut noise = Noise(0x9E37_79B9_7F4A_7C15 ^ s.seed.wrapping_mul(0x2545_F491_4F6C_DD1D));
    let count = |p: f64| (4.0 * p - COUNT_SHIFT).floor() as i64;
    let mut last = count(pos[0]);
    w.write_edge(EdgeRow { t: 0, ch: 1, count: last, gap: false }).unwrap();
    for k in 0..s.samples {
        let t = 20_000 * (k as u64 + 1);
        let c = count(pos[k]);
        while last != c {
            last += (c - last).signum();
            w.write_edge(EdgeRow { t: t - 10_000, ch: 1, count: last, gap: false }).unwrap();
        }
        w.write_cycle(Cycle { cycle: k as u64, t, ch1: c, u: Some(cmd[k]), ..Cycle::default() })
            .unwrap();
        let tau = pos[k] - pos[k].floor();
        let (mut a, mut b) = signals(tau);
        if s.zero_radius_at == Some(k) {
            (a, b) = (MID, MID);
        }
        a = MID + (a - MID) * s.gain + 1.68f64.sqrt() * noise.gauss();
        b = MID + (b - MID) * s.gain + 3.04f64.sqrt() * noise.gauss();
        if s.dead_b {
            b = MID + 3.0;
        }
        let q = |x: f64| x.round().clamp(0.0, 4095.0) as u16;
        writeln!(analog, "{k},{t},{},{}", q(a), q(b)).unwrap();
        writeln!(truth, "{k},{t},{},{tau}", pos[k]).unwrap();
    }
    w.finish().unwrap();
    out
}

/// The most a calibrated table may miss `exact`, lines, derived from the set-up alone: the
/// bias of the seed's smoothing (a circular mean over `kernel` points, which
/// [`TableConfig::default`](lab::analog::TableConfig) uses, applied here to the exact
/// table) plus 4.5 σ of one sample's rough phase, `σ_τ = √(variance + 1/12) / (2π A)`, from
/// the noisier ADC's `variance` (codes²) and its 12-bit quantisation over the smallest
/// signal amplitude `amplitude` (codes). No averaging is credited: a table no better than
/// one noisy sample per point stays within the noise term at all 600 points with
/// probability 99.6 %.
pub fn table_error_bound(
    exact: &lab::analog::Table,
    kernel: usize,
    variance: f64,
    amplitude: f64,
) -> f64 {
    let p = &exact.points;
    let n = p.len();
    let bias = (0..n)
        .map(|i| {
            let mean =
                (0..kernel).map(|k| p[(i + n + k - kernel / 2) % n]).sum::<f64>() / kernel as f64;
            (mean - p[i]).abs()
        })
        .fold(0.0, f64::max);
    bias + 4.5 * (variance + 1.0 / 12.0).sqrt() / (TAU * amplitude)
}

/// [`table_error_bound`] for [`signals`] with the default table: the b channel (variance
/// 3.04, amplitude 0.92 × 1700 less its 5 % 3rd harmonic).
pub fn synthetic_table_error_bound(exact: &lab::analog::Table) -> f64 {
    let kernel = lab::analog::TableConfig::default().kernel;
    table_error_bound(exact, kernel, 3.04, AMPLITUDE * 0.92 * 0.95)
}
