//! Cost of the device side of the simulator: edges into the stamp registers, and a 10 kHz
//! servo cycle (freeze and the thesis program's reads) over 20 000 transitions/s.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hw_sim::{
    register_map as reg, DeviceConfig, Edge, MicroGiant, ScriptedPlant, Simulator, StorageMode,
    VirtualClock,
};
use std::hint::black_box;

fn config(tap_capacity: usize) -> DeviceConfig {
    let mut config = DeviceConfig { tap_capacity, ..DeviceConfig::default() };
    config.channels[1].mode = StorageMode::Delay;
    config.channels[1].skip_delay = 4;
    config
}

fn edges(c: &mut Criterion) {
    let mut group = c.benchmark_group("device");
    const N: u64 = 10_000;
    group.throughput(Throughput::Elements(N));
    group.bench_function("on_edge, 2 channels, tap on", |b| {
        let Ok(mut dev) = MicroGiant::new(config(2 * N as usize)) else {
            return;
        };
        let mut out = Vec::with_capacity(2 * N as usize);
        let mut t = 0.0;
        b.iter(|| {
            for k in 0..N {
                t += 5e-5;
                let count = k as i64;
                dev.on_edge(Edge { channel: (k & 1) as u8, time_s: t, count });
            }
            out.clear();
            black_box(dev.take_stored(&mut out).is_ok());
        });
    });
    group.finish();
}

/// One simulated second: 10 000 servo cycles, 20 000 transitions on channel 1.
fn servo_second(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulator");
    group.throughput(Throughput::Elements(10_000));
    group.bench_function("10 kHz servo, 20k transitions/s, 1 s", |b| {
        b.iter(|| {
            let (Ok(dev), Ok(plant)) = (
                MicroGiant::new(config(4096)),
                ScriptedPlant::constant_velocity([20_000.0, 1_000.0]),
            ) else {
                return;
            };
            let mut sim = Simulator::new(dev, plant, VirtualClock::new());
            let mut out = Vec::with_capacity(4096);
            for _ in 0..10_000 {
                sim.step(1e-4);
                black_box(cycle(sim.device_mut()));
                out.clear();
                black_box(sim.device_mut().take_stored(&mut out).is_ok());
            }
        });
    });
    group.finish();
}

/// The reads of appendix C.1 after a freeze.
fn cycle(dev: &mut MicroGiant) -> u64 {
    let mut acc = 0u64;
    if dev.put_word(reg::FREEZE, 1).is_err() {
        return 0;
    }
    let mut read = |addr| acc = acc.wrapping_add(u64::from(dev.get_long(addr).unwrap_or(0)));
    read(reg::SYSTEM_TIME_HI);
    read(reg::SYSTEM_TIME_LO);
    for slot in 0..reg::STAMP_SLOTS {
        read(reg::stamp_count(0, slot));
        read(reg::stamp_hi(0, slot));
        read(reg::stamp_lo(0, slot));
    }
    read(reg::stamp_count(1, 0));
    acc
}

criterion_group!(benches, edges, servo_second);
criterion_main!(benches);
