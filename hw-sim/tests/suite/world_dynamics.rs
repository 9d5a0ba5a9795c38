//! The driven world: exact transitions under dynamics, torsion and play of the shaft.

use std::f64::consts::TAU;

use hw_sim::{
    EncoderConfig, EncodersConfig, LoadConfig, MotorConfig, Mount, Plant, PlantConfig, PlantKind,
    ShaftConfig, World,
};

fn motor(inertia: f64) -> MotorConfig {
    MotorConfig {
        amplifier_gain: 2.0,
        current_limit: None,
        torque_constant: 0.05,
        inertia,
        viscous: 0.0,
        coulomb: 0.0,
        coulomb_velocity: 0.01,
        cogging: None,
    }
}

fn dynamics(
    motor: MotorConfig,
    load: Option<LoadConfig>,
    shaft: Option<ShaftConfig>,
    w0: f64,
) -> PlantConfig {
    PlantConfig {
        kind: PlantKind::Dynamics,
        step: 10e-6,
        profile: None,
        motor: Some(motor),
        load,
        shaft,
        initial_velocity: w0,
    }
}

fn both_ends() -> EncodersConfig {
    EncodersConfig {
        ch1: EncoderConfig::ideal(100, Mount::Motor),
        ch2: Some(EncoderConfig::ideal(5000, Mount::Load)),
    }
}

#[test]
fn constant_torque_through_a_reversal_gives_exact_parabola_crossings() {
    // a = K_T · gain · u / J = 0.05 · 2 · 0.5 / 1e-4 = 500 rad/s², starting backwards at
    // -5 rad/s: the shaft reverses at 10 ms, inside a step.
    let cfg = dynamics(motor(1e-4), None, None, -5.0);
    let mut world = World::new(&cfg, &both_ends(), 0).unwrap();
    let mut edges = Vec::new();
    for k in 1..=30 {
        world.advance(k as f64 * 1e-3, 0.5, &mut |e| edges.push(e));
    }
    let (a, w0) = (500.0, -5.0);
    for (ch, cpr) in [(0_u8, 400.0), (1, 20_000.0)] {
        let k = cpr / TAU;
        let mut count = 0_i64;
        let mut n = 0;
        for e in edges.iter().filter(|e| e.channel == ch) {
            // Going down first (count c+1 → c crosses c + 0.5), then up.
            let (level, next) = if e.count < count {
                (count as f64 - 0.5, count - 1)
            } else {
                (count as f64 + 0.5, count + 1)
            };
            assert_eq!(e.count, next, "channel {ch}: counts step by one");
            count = next;
            // x(t) = w0 t + a t²/2 = level / k: the root on the current branch.
            let c = -level / k;
            let disc = (w0 * w0 - 2.0 * a * c).sqrt();
            let going_down = e.time_s < -w0 / a;
            let t = if going_down { (-w0 - disc) / a } else { (-w0 + disc) / a };
            assert!((e.time_s - t).abs() < 1e-9, "ch {ch}, {}: {} vs {t}", e.count, e.time_s);
            n += 1;
        }
        // Down to -0.025 rad, back up to 0.075 rad at 30 ms.
        let expected_n = {
            let bottom = (w0 * w0 / (2.0 * a)) * k;
            let end = (w0 * 0.03 + 0.5 * a * 0.03 * 0.03) * k;
            (bottom + 0.5).floor() as i64 * 2 + (end + 0.5).floor() as i64
        };
        assert_eq!(n, expected_n, "channel {ch}");
    }
    assert!(edges.windows(2).all(|w| w[0].time_s <= w[1].time_s));
}

fn twisting_world(backlash: f64) -> World {
    let load = LoadConfig { inertia: 4e-5, viscous: 0.0, coulomb: 0.0, torque: 0.0 };
    let shaft = ShaftConfig { stiffness: 0.5, damping: 2e-3, backlash };
    World::new(&dynamics(motor(1e-5), Some(load), Some(shaft), 0.0), &both_ends(), 0).unwrap()
}

#[test]
fn torsion_twists_in_proportion_to_the_load_acceleration() {
    // Constant torque T: a = T / (J_m + J_l), twist = J_l a / k once the mode has died out.
    for u in [0.05, 0.1] {
        let mut world = twisting_world(0.0);
        world.advance(0.3, u, &mut |_| {});
        let s = world.shaft_state();
        let a = 0.05 * 2.0 * u / 5e-5;
        let twist = 4e-5 * a / 0.5;
        assert!(((s[0] - s[2]) - twist).abs() < 1e-3 * twist, "u {u}: {} vs {twist}", s[0] - s[2]);
        // The encoders see it: truth in counts, ch1 minus ch2 scaled.
        let x = world.truth_counts();
        let seen = (x[0] / 400.0 - x[1] / 20_000.0) * TAU;
        assert!((seen - twist).abs() < 1e-3 * twist);
    }
}

#[test]
fn cogging_torque_keeps_the_energy_balance() {
    // J ω' = T - A sin(Nθ + φ): ½Jω² - Tθ - (A/N)(cos(Nθ + φ) - cos φ) stays constant.
    let (j, t_drive, a, n, phase) = (1e-4, 0.05 * 2.0 * 0.2, 5e-3, 12.0, 0.3);
    let mut m = motor(j);
    m.cogging = Some(hw_sim::Cogging { amplitude: a, periods: 12, phase });
    let mut world = World::new(&dynamics(m, None, None, 5.0), &both_ends(), 0).unwrap();
    let invariant = |s: [f64; 4]| {
        0.5 * j * s[1] * s[1] - t_drive * s[0] - a / n * ((n * s[0] + phase).cos() - phase.cos())
    };
    let i0 = invariant(world.shaft_state());
    let mut worst_without = 0.0_f64;
    for k in 1..=200 {
        world.advance(k as f64 * 1e-3, 0.2, &mut |_| {});
        let s = world.shaft_state();
        assert!((invariant(s) - i0).abs() < 1e-9, "at {k} ms: {}", invariant(s) - i0);
        let without = 0.5 * j * s[1] * s[1] - t_drive * s[0] - 0.5 * j * 25.0;
        worst_without = worst_without.max(without.abs());
    }
    // Without the cogging term the balance is off by up to 2A/N: the torque is really there.
    assert!(worst_without > 0.5 * a / n, "{worst_without}");
}
