//! How much faster than real time the simulator runs: a 10 kHz servo with 20 000
//! transitions/s on channel 1 (50 rev/s on a 100-line encoder) and the 5000-line reference
//! on channel 2 (10^6 transitions/s), on the virtual clock.
//!
//! `cargo bench -p hw-sim --bench world_speed`. Each iteration simulates 0.1 s of virtual
//! time (1000 servo cycles with a freeze and 8 register reads each); real-time factor =
//! 0.1 s / time per iteration.

use std::f64::consts::TAU;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hw_sim::{
    register_map as reg, DeviceConfig, EncoderConfig, EncodersConfig, MicroGiant, MotorConfig,
    Mount, PlantConfig, PlantKind, ProfileConfig, Simulator, SineTerm, VirtualClock, World,
};

const SERVO_HZ: f64 = 10_000.0;
const CYCLES: u64 = 1000;
/// 20 000 counts/s on 400 counts/rev.
const SPEED: f64 = 50.0 * TAU;

fn encoders() -> EncodersConfig {
    EncodersConfig {
        ch1: EncoderConfig::ideal(100, Mount::Motor),
        ch2: Some(EncoderConfig::ideal(5000, Mount::Load)),
    }
}

fn profile() -> PlantConfig {
    PlantConfig::profile(ProfileConfig {
        velocity: SPEED,
        sine: vec![SineTerm {
            amplitude: None,
            velocity_amplitude: Some(0.1 * SPEED),
            frequency: 200.0,
            phase: 0.0,
        }],
        ..ProfileConfig::default()
    })
}

/// A motor already at speed, held there by a DAC voltage against viscous friction.
fn dynamics() -> (PlantConfig, f64) {
    let viscous = 1e-4;
    let gain_kt = 2.0 * 0.05;
    let cfg = PlantConfig {
        kind: PlantKind::Dynamics,
        step: 10e-6,
        profile: None,
        motor: Some(MotorConfig {
            amplifier_gain: 2.0,
            current_limit: None,
            torque_constant: 0.05,
            inertia: 2e-5,
            viscous,
            coulomb: 0.0,
            coulomb_velocity: 0.01,
            cogging: None,
        }),
        load: None,
        shaft: None,
        initial_velocity: SPEED,
    };
    (cfg, viscous * SPEED / gain_kt)
}

fn servo_run(plant: &PlantConfig, volts: f64) -> u64 {
    let Ok(world) = World::new(plant, &encoders(), 1) else {
        return 0;
    };
    let Ok(device) = MicroGiant::new(DeviceConfig::default()) else {
        return 0;
    };
    let mut sim = Simulator::new(device, world, VirtualClock::new());
    let raw = (volts / reg::DAC_FULL_SCALE_V * 32768.0).round() as i16 as u16;
    let _ = sim.device_mut().put_word(reg::DAC_OUT[0], raw);
    let mut acc = 0_u64;
    for k in 1..=CYCLES {
        sim.advance_to(k as f64 / SERVO_HZ);
        let d = sim.device_mut();
        let _ = d.put_word(reg::FREEZE, 1);
        for addr in [
            reg::SYSTEM_TIME_LO,
            reg::QD_COUNTER[0],
            reg::QD_COUNTER[1],
            reg::stamp_count(0, 0),
            reg::stamp_lo(0, 0),
            reg::stamp_lo(0, 1),
            reg::stamp_lo(0, 2),
            reg::stamp_lo(0, 3),
        ] {
            acc = acc.wrapping_add(u64::from(d.get_long(addr).unwrap_or(0)));
        }
    }
    acc
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("servo_10khz_0.1s_virtual");
    g.sample_size(20);
    let prof = profile();
    g.bench_function("profile_cruise_ripple", |b| {
        b.iter(|| black_box(servo_run(&prof, 0.0)))
    });
    let (dyn_cfg, volts) = dynamics();
    g.bench_function("motor_dynamics", |b| {
        b.iter(|| black_box(servo_run(&dyn_cfg, volts)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
