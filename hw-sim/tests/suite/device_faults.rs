//! Each scheduled fault: failed reads, disconnects, glitches, stuck registers; and schedule
//! validation.

use crate::device_support;

use device_support::*;
use hw_sim::{
    register_map as reg, ConfigError, DeviceConfig, DeviceError, Fault, FaultSchedule,
    FaultTrigger, MicroGiant, StoredTransition,
};

fn with_faults(faults: FaultSchedule) -> DeviceConfig {
    DeviceConfig { faults, tap_capacity: 64, ..DeviceConfig::default() }
}

fn time_window(start_s: f64, duration_s: f64) -> FaultTrigger {
    FaultTrigger::Time { start_s, duration_s }
}

#[test]
fn reads_fail_during_an_access_window_and_writes_do_not() {
    let faults =
        FaultSchedule::none().with(FaultTrigger::Access { first: 2, count: 2 }, Fault::ReadFailure);
    let mut dev = MicroGiant::new(with_faults(faults)).unwrap();
    let addr = reg::SKIP_DELAY[0];
    assert_eq!(dev.get_word(addr), Ok(0)); // access 0
    assert_eq!(dev.get_long(addr), Ok(0)); // 1
    assert_eq!(dev.get_word(addr), Err(DeviceError::TransferFailed)); // 2
    assert_eq!(dev.put_word(addr, 9), Ok(())); // 3: a write goes through
    assert_eq!(dev.get_word(addr), Ok(9)); // 4
    assert_eq!(dev.accesses(), 5);
}

#[test]
fn reads_fail_during_a_time_window() {
    let faults = FaultSchedule::none().with(time_window(0.010, 0.005), Fault::ReadFailure);
    let mut s = sim(with_faults(faults), Vec::new());
    s.advance_to(0.009);
    assert_eq!(s.device_mut().get_long(reg::SYSTEM_TIME_LO), Ok(0));
    s.advance_to(0.012);
    assert_eq!(s.device_mut().get_long(reg::SYSTEM_TIME_LO), Err(DeviceError::TransferFailed));
    s.advance_to(0.015);
    assert_eq!(s.device_mut().get_long(reg::SYSTEM_TIME_LO), Ok(0));
}

#[test]
fn a_disconnected_device_refuses_everything_and_keeps_stamping() {
    let faults = FaultSchedule::none().with(time_window(0.002, 0.003), Fault::Disconnect);
    let mut s = sim(with_faults(faults), rising(&[20_000, 60_000, 90_000]));
    s.advance_to(0.0015);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[0], (1, 20_000));

    s.advance_to(0.0035);
    let dev = s.device_mut();
    assert_eq!(dev.put_word(reg::FREEZE, 1), Err(DeviceError::Disconnected));
    assert_eq!(dev.set_bits_word(reg::TS_STATUS[0], 1), Err(DeviceError::Disconnected));
    assert_eq!(dev.get_word(reg::TS_STATUS[0]), Err(DeviceError::Disconnected));
    assert_eq!(dev.get_long(reg::stamp_count(0, 0)), Err(DeviceError::Disconnected));

    s.advance_to(0.005);
    // Reconnected: the failed freeze had no effect, the device kept stamping meanwhile.
    assert_eq!(stamps(s.device_mut(), 0)[0], (1, 20_000));
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..3], [(3, 90_000), (2, 60_000), (1, 20_000)]);
}

#[test]
fn an_unstamped_glitch_moves_the_counter_and_offsets_later_counts() {
    let glitch = Fault::Glitch { channel: 0, jump: 3, stamped: false };
    let faults = FaultSchedule::none().with(time_window(at_tick(2_500), 0.0), glitch);
    let mut s = sim(with_faults(faults), rising(&[1_000, 2_000, 3_000]));
    s.advance_to(at_tick(2_700));
    freeze(s.device_mut());
    assert_eq!(counter(s.device_mut(), 0), 5, "2 counted + 3 spurious");
    assert_eq!(stamps(s.device_mut(), 0)[..2], [(2, 2_000), (1, 1_000)], "no stamp for it");
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(stamps(s.device_mut(), 0)[..3], [(6, 3_000), (2, 2_000), (1, 1_000)]);
    let mut out = Vec::new();
    s.device_mut().take_stored(&mut out).unwrap();
    let counts: Vec<i64> = out.iter().map(|t| t.count).collect();
    assert_eq!(counts, [1, 2, 6]);
}

#[test]
fn a_stamped_glitch_is_stored_as_a_bogus_transition() {
    let glitch = Fault::Glitch { channel: 0, jump: -7, stamped: true };
    let faults = FaultSchedule::none().with(time_window(at_tick(2_500), 0.0), glitch);
    let mut s = sim(with_faults(faults), rising(&[1_000, 2_000, 3_000]));
    s.advance_to(0.001);
    freeze(s.device_mut());
    assert_eq!(
        stamps(s.device_mut(), 0)[..4],
        [(-4i32 as u32, 3_000), (-5i32 as u32, 2_500), (2, 2_000), (1, 1_000)]
    );
    let mut out = Vec::new();
    s.device_mut().take_stored(&mut out).unwrap();
    assert_eq!(out[2], StoredTransition { channel: 0, tick: 2_500, count: -5 });
}

#[test]
fn a_nan_time_fires_no_glitch() {
    let glitch = Fault::Glitch { channel: 0, jump: 3, stamped: false };
    let faults = FaultSchedule::none().with(time_window(1.0, 0.0), glitch);
    let mut dev = MicroGiant::new(with_faults(faults)).unwrap();
    dev.set_time(f64::NAN);
    assert_eq!(dev.counter(0), Some(0));
    dev.set_time(1.0);
    assert_eq!(dev.counter(0), Some(3));
}

#[test]
fn an_access_triggered_glitch_fires_at_that_access() {
    let glitch = Fault::Glitch { channel: 1, jump: 100, stamped: true };
    let faults = FaultSchedule::none().with(FaultTrigger::Access { first: 1, count: 1 }, glitch);
    let mut s = sim(with_faults(faults), Vec::new());
    s.advance_to(at_tick(4_000));
    freeze(s.device_mut()); // access 0: nothing yet
    assert_eq!(counter(s.device_mut(), 1), 0); // access 1: the glitch fires first
    freeze(s.device_mut());
    assert_eq!(counter(s.device_mut(), 1), 100);
    assert_eq!(s.device_mut().get_long(reg::stamp_lo(1, 0)), Ok(4_000));
}

#[test]
fn a_stuck_register_keeps_its_value_across_freezes_during_the_window() {
    let stuck = Fault::StuckRegister { addr: reg::stamp_lo(0, 0) };
    let faults = FaultSchedule::none().with(time_window(0.0002, 0.0002), stuck);
    let ticks: Vec<u64> = (1..=6).map(|k| 1_000 * k).collect();
    let mut s = sim(with_faults(faults), rising(&ticks));
    let read = |s: &mut hw_sim::Simulator<hw_sim::ScriptedPlant>| {
        let dev = s.device_mut();
        freeze(dev);
        let count = dev.get_long(reg::stamp_count(0, 0)).unwrap();
        (count, dev.get_long(reg::stamp_lo(0, 0)).unwrap())
    };
    s.advance_to(at_tick(2_500)); // 125 µs
    assert_eq!(read(&mut s), (2, 2_000));
    s.advance_to(at_tick(4_500)); // 225 µs: stuck
    assert_eq!(read(&mut s), (4, 2_000));
    s.advance_to(at_tick(5_500)); // 275 µs: stuck
    assert_eq!(read(&mut s), (5, 2_000));
    s.advance_to(at_tick(8_500)); // 425 µs: free again
    assert_eq!(read(&mut s), (6, 6_000));
}

#[test]
fn a_stuck_adc_input_ignores_new_values() {
    let stuck = Fault::StuckRegister { addr: reg::ADC_IN[1] };
    let faults = FaultSchedule::none().with(FaultTrigger::Access { first: 1, count: 2 }, stuck);
    let mut dev = MicroGiant::new(with_faults(faults)).unwrap();
    dev.set_adc(1, 100).unwrap();
    assert_eq!(dev.get_word(reg::ADC_IN[1]), Ok(100)); // access 0
    dev.set_adc(1, 200).unwrap(); // stuck from here (the next access is number 1)
    assert_eq!(dev.get_word(reg::ADC_IN[1]), Ok(100)); // 1
    assert_eq!(dev.get_word(reg::ADC_IN[1]), Ok(100)); // 2
    dev.set_adc(1, 300).unwrap();
    assert_eq!(dev.get_word(reg::ADC_IN[1]), Ok(300)); // 3
}

#[test]
fn malformed_faults_are_refused_naming_the_fault() {
    let bad_channel = Fault::Glitch { channel: 2, jump: 1, stamped: false };
    let bad_addr = Fault::StuckRegister { addr: reg::SKIP_DELAY[0] };
    let high_half = Fault::StuckRegister { addr: reg::stamp_count(0, 0) + 1 };
    let ok = time_window(0.0, 1.0);
    for (index, schedule) in [
        (1, FaultSchedule::none().with(ok, Fault::ReadFailure).with(ok, bad_channel)),
        (0, FaultSchedule::none().with(ok, bad_addr)),
        (0, FaultSchedule::none().with(ok, high_half)),
        (0, FaultSchedule::none().with(time_window(-1.0, 1.0), Fault::Disconnect)),
        (0, FaultSchedule::none().with(time_window(0.0, f64::NAN), Fault::Disconnect)),
    ] {
        let err = MicroGiant::new(with_faults(schedule)).unwrap_err();
        assert!(matches!(err, ConfigError::Fault { index: i, .. } if i == index), "{err}");
    }
}
