//! Property: on any smooth trajectory that does not turn, the fit's error never exceeds
//! half a count (the count's own worst case), at any sampling phase and absolute time,
//! and its rms error is a small fraction of the count's.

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
            + self
                .ripple
                .iter()
                .map(|&(a, f, p)| a * (w(f) * t + p).sin())
                .sum::<f64>()
    }

    fn v(&self, t: f64) -> f64 {
        let w = |f: f64| 2.0 * std::f64::consts::PI * f;
        self.v
            + self
                .ripple
                .iter()
                .map(|&(a, f, p)| a * w(f) * (w(f) * t + p).cos())
                .sum::<f64>()
    }
}

/// A base speed of 300 to 20,000 counts/s either way, with up to three sinusoids whose
/// velocity ripple adds up to less than 60 % of it (never reversing), each slow enough to
/// span at least 20 transitions a period ("smooth" as the stamps see it: a ripple that
/// turns between a handful of transitions is beyond any fit through them).
fn trajectory() -> impl Strategy<Value = Trajectory> {
    let ripple = (0.0f64..1.0, 0.0f64..1.0, 0.0f64..std::f64::consts::TAU);
    (
        -0.5f64..0.5,
        300.0f64..20_000.0,
        any::<bool>(),
        prop::collection::vec(ripple, 0..=3),
    )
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
    // A fixed seed and case count: the same 256 cases in every CI run.
    #![proptest_config(ProptestConfig {
        cases: 256,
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
