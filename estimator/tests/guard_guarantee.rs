//! The guarantee the default (adaptive) estimator states, as a property: on smooth
//! trajectories that do not turn, with every edge jittered by σ counts rms, the position
//! error stays within half a count plus 3σ (plus what the shaft moves in one 50 ns tick,
//! the latch's own uncertainty), at any sampling rate, phase and absolute time.

#![allow(clippy::unwrap_used)]

mod support;

use estimator::{FitConfig, TimeStampEstimator, TriggerMode};
use proptest::prelude::*;
use support::*;

/// Base speed 300 to 20,000 counts/s either way, one or two sinusoids whose velocity ripple
/// adds up to less than 60 % of it, each spanning at least 20 transitions a period.
fn trajectory() -> impl Strategy<Value = (f64, f64, Vec<(f64, f64, f64)>)> {
    let ripple = (0.0f64..1.0, 0.0f64..1.0, 0.0f64..std::f64::consts::TAU);
    (
        -0.5f64..0.5,
        300.0f64..20_000.0,
        any::<bool>(),
        prop::collection::vec(ripple, 0..=2),
    )
        .prop_map(|(x0, speed, down, parts)| {
            let share = 0.6 / parts.len().max(1) as f64;
            let ripple = parts
                .into_iter()
                .map(|(frac, f_frac, p)| {
                    let f = 5.0 + f_frac * (speed / 20.0 - 5.0).clamp(0.0, 295.0);
                    (frac * share * speed / (std::f64::consts::TAU * f), f, p)
                })
                .collect();
            (x0, if down { -speed } else { speed }, ripple)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn error_within_half_a_count_plus_three_sigma(
        (x0, v0, ripple) in trajectory(),
        sigma in prop_oneof![Just(0.0), Just(0.005), Just(0.01), Just(0.02), Just(0.05)],
        fs in prop_oneof![Just(1_000.0), Just(4_000.0), Just(10_000.0)],
        phase in 0.0f64..1e-3,
        epoch in prop_oneof![Just(0u64), Just(20_000_000_000_000u64)],
        seed in any::<u64>(),
    ) {
        let w = std::f64::consts::TAU;
        let rx = ripple.clone();
        let x = move |t: f64| x0 + v0 * t + rx.iter().map(|&(a, f, p)| a * (w * f * t + p).sin()).sum::<f64>();
        let v = move |t: f64| v0 + ripple.iter().map(|&(a, f, p)| a * w * f * (w * f * t + p).cos()).sum::<f64>();
        let duration = 0.04;
        let exact = exact_transitions(&x, 0.0, duration, 0.2 / (1.6 * v0.abs()));
        let all = jittered(&exact, &v, sigma, seed);
        let st = stored(&all, TriggerMode::Normal, epoch);
        let cycles = ((duration - 0.006 - phase) * fs) as usize;
        let times = sample_times(0.005 + phase, fs, cycles);
        let mut est: TimeStampEstimator<16> = TimeStampEstimator::new(FitConfig::default()).unwrap();
        let rows = run(&mut est, &x, &v, &all, &st, &times, 5, epoch);
        for r in &rows {
            let err = (r.x_true - r.estimate.position).abs();
            let bound = 0.5 + 3.0 * sigma + r.v_true.abs() / CLOCK_HZ;
            prop_assert!(err <= bound, "error {} > {} at t = {} ({:?})", err, bound, r.t, r.estimate.quality);
        }
    }
}
