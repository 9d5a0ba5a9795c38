//! Helpers shared by the device tests: edges at exact ticks, register reads of the stamps.
// Test helpers: a failed unwrap is a failed test.
#![allow(dead_code, clippy::unwrap_used)]

use hw_sim::{register_map as reg, DeviceConfig, Edge, MicroGiant, ScriptedPlant, Simulator};

/// Nominal stamp clock of the default config.
pub const HZ: f64 = 20e6;

/// The true time half a tick after tick `n` of an undrifted clock started at 0, so that
/// `floor` gives `n` without any rounding doubt.
pub fn at_tick(n: u64) -> f64 {
    (n as f64 + 0.5) / HZ
}

/// An edge on channel `ch` (0 or 1) at tick `n`, into `count`.
pub fn edge(ch: u8, n: u64, count: i64) -> Edge {
    Edge { channel: ch, time_s: at_tick(n), count }
}

/// Channel-0 edges at the given ticks, counting 1, 2, 3, ...
pub fn rising(ticks: &[u64]) -> Vec<Edge> {
    ticks.iter().enumerate().map(|(i, &n)| edge(0, n, i as i64 + 1)).collect()
}

/// A simulator over a scripted list of edges.
pub fn sim(config: DeviceConfig, edges: Vec<Edge>) -> Simulator<ScriptedPlant> {
    let device = MicroGiant::new(config).unwrap();
    let plant = ScriptedPlant::from_edges(edges).unwrap();
    Simulator::new(device, plant, hw_sim::VirtualClock::new())
}

/// Writes the freeze register.
pub fn freeze(dev: &mut MicroGiant) {
    dev.put_word(reg::FREEZE, 1).unwrap();
}

/// The five (count, 50-bit stamp) pairs of channel `ch`, register 1 first, read like the
/// thesis program does (count long, stamp hi long, stamp lo long).
pub fn stamps(dev: &mut MicroGiant, ch: usize) -> [(u32, u64); 5] {
    let mut out = [(0, 0); 5];
    for (slot, pair) in out.iter_mut().enumerate() {
        let count = dev.get_long(reg::stamp_count(ch, slot)).unwrap();
        let hi = u64::from(dev.get_long(reg::stamp_hi(ch, slot)).unwrap());
        let lo = u64::from(dev.get_long(reg::stamp_lo(ch, slot)).unwrap());
        *pair = (count, hi << 32 | lo);
    }
    out
}

/// The frozen system time, 50 bits.
pub fn system_time(dev: &mut MicroGiant) -> u64 {
    let hi = u64::from(dev.get_long(reg::SYSTEM_TIME_HI).unwrap());
    let lo = u64::from(dev.get_long(reg::SYSTEM_TIME_LO).unwrap());
    hi << 32 | lo
}

/// The frozen counter of channel `ch`.
pub fn counter(dev: &mut MicroGiant, ch: usize) -> u32 {
    dev.get_long(reg::QD_COUNTER[ch]).unwrap()
}
