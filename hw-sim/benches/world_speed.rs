//! How much faster than real time the simulator runs: a 10 kHz servo with 20 000
//! transitions/s on channel 1 (50 rev/s on a 100-line encoder) and the 5000-line reference
//! on channel 2 (10^6 transitions/s), on the virtual clock.
//!
//! `cargo bench -p hw-sim --bench world_speed`. Each iteration simulates 0.1 s of virtual
//! time (1000 servo cycles with a freeze and 8 register reads each); real-time factor =
//! 0.1 s / time per iteration. Group `wall` measures wall-clock time (criterion's default);
//! group `cpu` measures the benchmark thread's CPU time, which is the same on an idle machine
//! and does not count the time other processes take on a shared one.

use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Duration;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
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

/// A motor already at speed, held there by a DAC voltage against viscous friction,
/// integrated with RK4 steps of `step` seconds.
fn dynamics(step: f64) -> (PlantConfig, f64) {
    let viscous = 1e-4;
    let gain_kt = 2.0 * 0.05;
    let cfg = PlantConfig {
        kind: PlantKind::Dynamics,
        step,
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

fn bench<M: Measurement>(c: &mut Criterion<M>, name: &str) {
    let mut g = c.benchmark_group(name);
    g.sample_size(20);
    let prof = profile();
    g.bench_function("profile_cruise_ripple", |b| b.iter(|| black_box(servo_run(&prof, 0.0))));
    let (dyn_cfg, volts) = dynamics(10e-6);
    g.bench_function("motor_dynamics", |b| b.iter(|| black_box(servo_run(&dyn_cfg, volts))));
    let (dyn_cfg, volts) = dynamics(20e-6);
    g.bench_function("motor_dynamics_step_20us", |b| {
        b.iter(|| black_box(servo_run(&dyn_cfg, volts)))
    });
    g.finish();
}

fn wall(c: &mut Criterion<WallTime>) {
    bench(c, "wall/servo_10khz_0.1s_virtual");
}

fn cpu(c: &mut Criterion<ThreadCpuTime>) {
    bench(c, "cpu/servo_10khz_0.1s_virtual");
}

/// CPU time of the calling thread (`CLOCK_THREAD_CPUTIME_ID`).
struct ThreadCpuTime;

fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

impl Measurement for ThreadCpuTime {
    type Intermediate = Duration;
    type Value = Duration;

    fn start(&self) -> Duration {
        thread_cpu_time()
    }

    fn end(&self, started: Duration) -> Duration {
        thread_cpu_time().saturating_sub(started)
    }

    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }

    fn zero(&self) -> Duration {
        Duration::ZERO
    }

    fn to_f64(&self, value: &Duration) -> f64 {
        value.as_nanos() as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

/// Formats nanoseconds of CPU time.
struct CpuFormatter;

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, typical_ns: f64, values: &mut [f64]) -> &'static str {
        let (div, unit) = if typical_ns >= 1e6 { (1e6, "ms (cpu)") } else { (1e3, "µs (cpu)") };
        for v in values {
            *v /= div;
        }
        unit
    }

    fn scale_throughputs(&self, _typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match t {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => {
                *n as f64
            }
            _ => 1.0,
        };
        for v in values {
            *v = n * 1e9 / *v;
        }
        "per cpu-s"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

criterion_group!(wall_benches, wall);
criterion_group! {
    name = cpu_benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = cpu
}
criterion_main!(wall_benches, cpu_benches);
