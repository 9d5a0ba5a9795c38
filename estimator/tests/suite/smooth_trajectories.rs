//! Property: on any smooth trajectory that does not turn, the fit's error never exceeds
//! half a count (the count's own worst case), at any sampling phase and absolute time;
//! where the guard leaves the fit alone, its error stays within what a least-squares fit
//! through those stamps must make of the trajectory's curvature (`fit_error_bound`); and
//! its rms error is a small fraction of the count's.

#![allow(clippy::unwrap_used)]

use crate::support;

use estimator::{FitConfig, Flags, TimeStampEstimator, TriggerMode};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use support::*;

#[derive(Clone, Debug)]
struct Trajectory {
    x0: f64,
    v: f64,
    ripple: Vec<(f64, f64, f64)>,
}

impl Trajectory {
    fn x(&self, t: f64) -> f64 {
        let w = |f: f64| 2.0 * std::f64::consts::PI * f;
        self.x0
            + self.v * t
            + self.ripple.iter().map(|&(a, f, p)| a * (w(f) * t + p).sin()).sum::<f64>()
    }

    /// The `k`-th time derivative of the position at `t` (k ≥ 1: the ripple's, plus the
    /// base speed for k = 1).
    fn derivative(&self, k: u32, t: f64) -> f64 {
        let w = |f: f64| 2.0 * std::f64::consts::PI * f;
        let base = if k == 1 { self.v } else { 0.0 };
        base + self
            .ripple
            .iter()
            .map(|&(a, f, p)| {
                let quarter = f64::from(k) * std::f64::consts::FRAC_PI_2;
                a * w(f).powi(k as i32) * (w(f) * t + p + quarter).sin()
            })
            .sum::<f64>()
    }

    fn v(&self, t: f64) -> f64 {
        let w = |f: f64| 2.0 * std::f64::consts::PI * f;
        self.v + self.ripple.iter().map(|&(a, f, p)| a * w(f) * (w(f) * t + p).cos()).sum::<f64>()
    }
}

/// A base speed of 300 to 20,000 counts/s either way, with up to three sinusoids whose
/// velocity ripple adds up to less than 60 % of it (never reversing), each slow enough to
/// span at least 20 transitions a period ("smooth" as the stamps see it: a ripple that
/// turns between a handful of transitions is beyond any fit through them).
fn trajectory() -> impl Strategy<Value = Trajectory> {
    let ripple = (0.0f64..1.0, 0.0f64..1.0, 0.0f64..std::f64::consts::TAU);
    (-0.5f64..0.5, 300.0f64..20_000.0, any::<bool>(), prop::collection::vec(ripple, 0..=3))
        .prop_map(|(x0, speed, down, parts)| {
            let v = if down { -speed } else { speed };
            let share = 0.6 / parts.len().max(1) as f64;
            let ripple = parts
                .into_iter()
                .map(|(frac, f_frac, p)| {
                    let f = 5.0 + f_frac * (speed / 20.0 - 5.0).clamp(0.0, 295.0);
                    // Velocity amplitude frac * share * speed at frequency f.
                    let a = frac * share * speed / (2.0 * std::f64::consts::PI * f);
                    (a, f, p)
                })
                .collect();
            Trajectory { x0, v, ripple }
        })
}

proptest! {
    // A fixed seed and case count: the same cases in every run (256, CI: PROPTEST_CASES).
    #![proptest_config(ProptestConfig {
        cases: proptest_cases(256),
        rng_seed: RngSeed::Fixed(0x5eed_0017),
        ..ProptestConfig::default()
    })]
    #[test]
    fn error_never_exceeds_half_a_count(
        traj in trajectory(),
        (order, stamps) in prop_oneof![Just((2u8, 3u8)), Just((2, 4)), Just((3, 4)), Just((3, 5))],
        fs in prop_oneof![Just(1_000.0), Just(4_000.0), Just(10_000.0)],
        phase in 0.0f64..1e-3,
        epoch in prop_oneof![Just(0u64), Just(20_000_000_000_000u64)],
    ) {
        let x = |t: f64| traj.x(t);
        let v = |t: f64| traj.v(t);
        let duration = 0.04;
        let dt = 0.2 / (1.6 * traj.v.abs());
        let all = exact_transitions(&x, 0.0, duration, dt);
        let st = stored(&all, TriggerMode::Normal, epoch);
        let cycles = ((duration - 0.006 - phase) * fs) as usize;
        let times = sample_times(0.005 + phase, fs, cycles);
        let cfg = FitConfig { order, stamps, ..FitConfig::fixed(2, 3) };
        let mut est: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
        let rows = run(&mut est, &x, &v, &all, &st, &times, 5, epoch);
        for r in &rows {
            let err = (r.x_true - r.estimate.position).abs();
            prop_assert!(err <= 0.5, "error {} at t = {} ({:?})", err, r.t, r.estimate.quality);
            // Where the guard left the fit alone, the error is what a least-squares fit of
            // this order through these stamps makes of this trajectory's curvature: bounded
            // by `fit_error_bound`, independent of the estimator.
            let q = r.estimate.quality;
            if q.flags == Flags::NONE && q.stamps_used == stamps && q.order == order {
                let bound = fit_error_bound(&traj, &all, &st, epoch, r.t, order, stamps);
                prop_assert!(
                    err <= bound * (1.0 + 1e-6) + 1e-9,
                    "error {} above the fit's bound {} at t = {} ({:?})", err, bound, r.t, q
                );
            }
        }
        // What the fit really achieves on such motion: typically 1e-3 to 1e-2 counts rms
        // against the count's 0.29; the hardest cases of this class (a 60 % ripple of 20
        // transitions a period sampled at 1 kHz, ages up to a sixth of a period) reach 0.38
        // of the count's. Halving the offset within the cell alone gives 0.5: it fails.
        // (Once the window is full: before, the count is all there is.)
        let full: Vec<Row> = rows
            .iter()
            .filter(|r| {
                let f = r.estimate.quality.flags;
                !f.contains(Flags::REDUCED_ORDER) && !f.contains(Flags::NO_STAMPS)
            })
            .copied()
            .collect();
        prop_assume!(full.len() >= 10);
        let (fit, count) = (rms_position(&full), rms_quantized(&full));
        prop_assert!(fit < 0.45 * count, "rms {} against the count's {}", fit, count);
    }
}

/// The most a least-squares polynomial of `order` through the newest `stamps` stored
/// transitions before `t` (seconds) can miss `traj` at `t`, from the trajectory alone.
///
/// Let `p` be the trajectory's Taylor polynomial of `order` at `t` (so `p(t) = x(t)`). An
/// unweighted least-squares fit is linear and reproduces `p` exactly, so its value at `t`
/// is `x(t) + Σ wᵢ eᵢ`, where `wᵢ` are the fit's weights at `t` (from the latched stamp
/// times only) and `eᵢ = edgeᵢ − p(t̃ᵢ)` is how far each stamp (edge level at latched time
/// t̃ᵢ) lies from `p`: the curvature beyond `order` over the window, plus the latch's
/// truncation. Hence `|fit(t) − x(t)| ≤ Σ |wᵢ| |eᵢ|`.
fn fit_error_bound(
    traj: &Trajectory,
    all: &[Exact],
    st: &[estimator::Transition],
    epoch: u64,
    t: f64,
    order: u8,
    stamps: u8,
) -> f64 {
    let tick = latch(t, epoch);
    let end = st.partition_point(|s| s.t <= tick);
    let window = end - usize::from(stamps)..end;
    let m = usize::from(order) + 1;
    // Local time, scaled by the window's span for conditioning.
    let scale = (t - (st[window.start].t - epoch) as f64 / CLOCK_HZ).max(1e-9);
    let u = |i: usize| ((st[i].t - epoch) as f64 / CLOCK_HZ - t) / scale;
    // Normal equations G c = φ(t) = e₀; the weights are wᵢ = φ(uᵢ)·c.
    let mut g = [[0.0f64; 5]; 4];
    for i in window.clone() {
        for (r, row) in g.iter_mut().enumerate().take(m) {
            for (c, cell) in row.iter_mut().enumerate().take(m) {
                *cell += u(i).powi((r + c) as i32);
            }
        }
    }
    g[0][m] = 1.0;
    let c = solve(&mut g, m);
    let taylor = |dt: f64| {
        let mut sum = traj.x(t);
        let mut factorial = 1.0;
        for k in 1..=u32::from(order) {
            factorial *= f64::from(k);
            sum += traj.derivative(k, t) * dt.powi(k as i32) / factorial;
        }
        sum
    };
    window
        .map(|i| {
            let w: f64 = (0..m).map(|k| u(i).powi(k as i32) * c[k]).sum();
            let edge = traj.x(all[i].t);
            let latched = (st[i].t - epoch) as f64 / CLOCK_HZ;
            w.abs() * (edge - taylor(latched - t)).abs()
        })
        .sum()
}

/// Solves the `m`×`m` system in `a`'s first `m` columns against column `m` (Gauss-Jordan
/// with partial pivoting; the normal equations here are small and well scaled).
fn solve(a: &mut [[f64; 5]; 4], m: usize) -> [f64; 4] {
    for col in 0..m {
        let pivot = (col..m).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs())).unwrap();
        a.swap(col, pivot);
        let pivot_row = a[col];
        for (r, row) in a.iter_mut().enumerate().take(m) {
            if r != col {
                let f = row[col] / pivot_row[col];
                for (cell, p) in row.iter_mut().zip(pivot_row).take(m + 1).skip(col) {
                    *cell -= f * p;
                }
            }
        }
    }
    let mut x = [0.0; 4];
    for (k, xk) in x.iter_mut().enumerate().take(m) {
        *xk = a[k][m] / a[k][k];
    }
    x
}
