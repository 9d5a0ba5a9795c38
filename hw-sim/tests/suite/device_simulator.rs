//! The simulator: plant edges into the device, DAC into the plant, clocks, the tap, the
//! scripted plant.

use crate::device_support;

use device_support::*;
use hw_sim::{
    register_map as reg, Clock, DeviceConfig, Edge, MicroGiant, MonotonicClock, Plant, ScriptError,
    ScriptedPlant, Simulator, StoredTransition, TapOverflow, VirtualClock,
};

/// A plant that records the DAC voltage of each advance and emits one edge per advance.
struct DacProbe {
    time_s: f64,
    seen: Vec<(f64, f64)>,
    count: i64,
}

impl Plant for DacProbe {
    fn advance(&mut self, t_end_s: f64, dac_volts: f64, sink: &mut dyn FnMut(Edge)) {
        self.seen.push((t_end_s, dac_volts));
        self.count += 1;
        sink(Edge { channel: 0, time_s: t_end_s, count: self.count });
        self.time_s = t_end_s;
    }
    fn time_s(&self) -> f64 {
        self.time_s
    }
    fn truth_counts(&self) -> [f64; 2] {
        [self.count as f64, 0.0]
    }
    fn counts(&self) -> [i64; 2] {
        [self.count, 0]
    }
}

#[test]
fn constant_velocity_edges_sit_at_half_count_positions() {
    let mut plant = ScriptedPlant::constant_velocity([1000.0, -250.0]).unwrap();
    let mut edges = Vec::new();
    plant.advance(0.004, 0.0, &mut |e| edges.push(e));
    let want = [(0, 0.0005, 1), (0, 0.0015, 2), (1, 0.002, -1), (0, 0.0025, 3), (0, 0.0035, 4)];
    assert_eq!(edges.len(), want.len());
    for (e, (ch, t, c)) in edges.iter().zip(want) {
        assert_eq!((e.channel, e.count), (ch, c));
        assert!((e.time_s - t).abs() < 1e-15, "{e:?}");
    }
    assert_eq!(plant.counts(), [4, -1]);
    assert_eq!(plant.truth_counts(), [4.0, -1.0]);
    assert_eq!(plant.time_s(), 0.004);
}

#[test]
fn scripted_edges_must_be_ordered_and_on_real_channels() {
    let bad_order = vec![edge(0, 2_000, 1), edge(0, 1_000, 2)];
    assert!(matches!(
        ScriptedPlant::from_edges(bad_order),
        Err(ScriptError::EdgeTime { index: 1, .. })
    ));
    let bad_channel = vec![edge(2, 1_000, 1)];
    assert!(matches!(
        ScriptedPlant::from_edges(bad_channel),
        Err(ScriptError::EdgeChannel { index: 0, channel: 2 })
    ));
    assert!(ScriptedPlant::constant_velocity([f64::NAN, 0.0]).is_err());
}

#[test]
fn the_plant_sees_the_dac_output_held_over_each_interval() {
    let device = MicroGiant::new(DeviceConfig::default()).unwrap();
    let probe = DacProbe { time_s: 0.0, seen: Vec::new(), count: 0 };
    let mut s = Simulator::new(device, probe, VirtualClock::new());
    s.step(0.001);
    s.device_mut().put_word(reg::DAC_OUT[0], 0x4000).unwrap();
    s.step(0.001);
    s.advance_to(0.0015); // in the past: nothing happens
    s.device_mut().put_word(reg::DAC_OUT[0], 0xC000).unwrap();
    s.advance_to(0.003);
    assert_eq!(s.plant().seen, [(0.001, 0.0), (0.002, 5.0), (0.003, -5.0)]);
    assert_eq!(s.device().counter(0), Some(3));
    assert_eq!(s.time_s(), 0.003);
}

#[test]
fn register_accesses_first_bring_the_world_to_the_clock() {
    let device = MicroGiant::new(DeviceConfig::default()).unwrap();
    let plant = ScriptedPlant::constant_velocity([1000.0, 0.0]).unwrap();
    let mut s = Simulator::new(device, plant, VirtualClock::new());
    s.clock_mut().advance(0.002);
    s.put_word(reg::FREEZE, 1).unwrap();
    assert_eq!(s.time_s(), 0.002);
    assert_eq!(s.get_long(reg::QD_COUNTER[0]), Ok(2));
    assert_eq!(s.get_long(reg::SYSTEM_TIME_LO), Ok(40_000));
    s.clock_mut().set(0.0031);
    s.set_bits_word(reg::FREEZE, 1).unwrap();
    assert_eq!(s.get_long(reg::QD_COUNTER[0]), Ok(3));
    assert_eq!(s.get_word(reg::QD_COUNTER[0]), Ok(3));
}

#[test]
fn the_simulator_starts_the_counters_at_the_plants_counts() {
    let mut plant = ScriptedPlant::constant_velocity([1000.0, 0.0]).unwrap();
    plant.advance(0.0101, 0.0, &mut |_| {});
    let device = MicroGiant::new(DeviceConfig::default()).unwrap();
    let s = Simulator::new(device, plant, VirtualClock::new());
    assert_eq!(s.device().counter(0), Some(10));
    assert_eq!(s.device().time_s(), 0.0101);
}

#[test]
fn the_tap_yields_exactly_the_stored_transitions_in_time_order() {
    let mut config = DeviceConfig { tap_capacity: 16, ..DeviceConfig::default() };
    config.channels[1].mode = hw_sim::StorageMode::Skip;
    config.channels[1].skip_delay = 1;
    // Channel 2 skips every other transition: its count 2 is not stored.
    let edges =
        vec![edge(0, 100, 1), edge(1, 150, 1), edge(1, 160, 2), edge(0, 200, 2), edge(1, 300, 3)];
    let mut s = sim(config, edges);
    s.advance_to(0.001);
    let mut out = Vec::new();
    s.device_mut().take_stored(&mut out).unwrap();
    let st = |channel, tick, count| StoredTransition { channel, tick, count };
    assert_eq!(out, [st(0, 100, 1), st(1, 150, 1), st(0, 200, 2), st(1, 300, 3)]);
    out.clear();
    s.device_mut().take_stored(&mut out).unwrap();
    assert!(out.is_empty(), "taken transitions are gone");
}

#[test]
fn a_full_tap_drops_and_reports_what_did_not_fit() {
    let config = DeviceConfig { tap_capacity: 2, ..DeviceConfig::default() };
    let mut s = sim(config, rising(&[1, 2, 3, 4, 5]));
    s.advance_to(0.001);
    let mut out = Vec::new();
    assert_eq!(s.device_mut().take_stored(&mut out), Err(TapOverflow { lost: 3 }));
    assert_eq!(out.len(), 2);
    assert_eq!(s.device_mut().take_stored(&mut out), Ok(()));
}

#[test]
fn two_runs_are_identical() {
    let run = || {
        let config = DeviceConfig { tap_capacity: 100_000, drift_ppm: 13.0, ..Default::default() };
        let device = MicroGiant::new(config).unwrap();
        let plant = ScriptedPlant::constant_velocity([700.0, 35_000.0]).unwrap();
        let mut s = Simulator::new(device, plant, VirtualClock::new());
        let mut out = Vec::new();
        let mut regs = Vec::new();
        for _ in 0..100 {
            s.step(1e-3);
            s.device_mut().put_word(reg::FREEZE, 1).unwrap();
            regs.push(stamps(s.device_mut(), 1));
            s.device_mut().take_stored(&mut out).unwrap();
        }
        (out, regs)
    };
    let (a, ra) = run();
    let (b, rb) = run();
    assert_eq!(a.len(), 70 + 3500);
    assert_eq!(a, b);
    assert_eq!(ra, rb);
}

#[test]
fn the_monotonic_clock_never_goes_back() {
    let clock = MonotonicClock::new();
    let a = clock.now_s();
    let b = clock.now_s();
    assert!(a >= 0.0 && b >= a);
}
