//! Command watchdog, output limit, and device errors: safe output, then recovery.

use crate::common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use daemon::{
    MemoryPublisher, FLAG_DEVICE_ERROR, FLAG_DEVICE_RECONNECTED, FLAG_GLITCH, FLAG_NO_CONTROLLER,
    FLAG_OUTPUT_CLAMPED, FLAG_WATCHDOG_TRIPPED,
};
use hw_sim::{Fault, FaultSchedule, FaultTrigger};

#[test]
fn the_watchdog_zeroes_the_dac_after_the_configured_cycles() {
    let silent = Arc::new(AtomicBool::new(false));
    let s2 = Arc::clone(&silent);
    let r = common::responder(move |_| (!s2.load(Ordering::Relaxed)).then_some(2.5));
    let mut servo = common::controlled_loop(
        500.0,
        "[output]\nwatchdog_cycles = 3\nwatchdog_ms = 0.0\n",
        100,
        r,
    );
    servo.run_cycle();
    for _ in 0..10 {
        let s = servo.run_cycle().sample;
        assert_eq!(s.command_volts, 2.5);
        assert_eq!(s.flags & FLAG_WATCHDOG_TRIPPED, 0);
    }
    assert!((common::dac(&servo) - 2.5).abs() < 1e-3);
    // The controller stays attached but goes quiet.
    silent.store(true, Ordering::Relaxed);
    let quiet: Vec<_> = (0..6).map(|_| servo.run_cycle().sample).collect();
    // The command answering the last loud estimate is applied fresh; then 2 cycles without
    // a fresh command keep it, the 3rd trips the watchdog.
    for s in &quiet[..3] {
        assert_eq!(s.command_volts, 2.5);
        assert_eq!(s.flags & FLAG_WATCHDOG_TRIPPED, 0);
    }
    for s in &quiet[3..] {
        assert_eq!(s.command_volts, 0.0);
        assert_ne!(s.flags & FLAG_WATCHDOG_TRIPPED, 0);
    }
    assert_eq!(common::dac(&servo), 0.0);
    assert_eq!(servo.counters().watchdog_cycles, 3);
    assert_eq!(servo.counters().watchdog_trips, 1);
    // Fresh commands clear it.
    silent.store(false, Ordering::Relaxed);
    servo.run_cycle();
    let s = servo.run_cycle().sample;
    assert_eq!(s.flags & FLAG_WATCHDOG_TRIPPED, 0);
    assert_eq!(s.command_volts, 2.5);
}

#[test]
fn without_a_controller_the_dac_stays_at_zero() {
    let mut servo =
        common::constant_loop(500.0, FaultSchedule::none(), "", MemoryPublisher::new(4));
    let s = servo.run_cycle().sample;
    assert_ne!(s.flags & FLAG_NO_CONTROLLER, 0);
    assert_eq!(s.command_volts, 0.0);
    assert_eq!(s.command_cycle, u64::MAX);
}

#[test]
fn commands_are_clamped_to_the_output_limit_and_disabled_commands_give_zero() {
    let r = common::responder(|e| Some(if e.cycle < 5 { 9.0 } else { f64::NAN }));
    let mut servo = common::controlled_loop(500.0, "[output]\nlimit_volts = 4.0\n", 100, r);
    servo.run_cycle();
    let s = servo.run_cycle().sample;
    assert_eq!(s.command_volts, 4.0);
    assert_ne!(s.flags & FLAG_OUTPUT_CLAMPED, 0);
    assert!((common::dac(&servo) - 4.0).abs() < 1e-3);
    for _ in 0..6 {
        servo.run_cycle();
    }
    let s = servo.run_cycle().sample;
    assert_eq!(s.command_volts, 0.0, "NaN is refused");
    assert_ne!(s.flags & FLAG_OUTPUT_CLAMPED, 0);
}

fn faulty_loop(
    fault: Fault,
    start_s: f64,
    duration_s: f64,
) -> daemon::ServoLoop<daemon::VirtualDevice, MemoryPublisher, daemon::VirtualTimer> {
    let faults = FaultSchedule::none().with(FaultTrigger::Time { start_s, duration_s }, fault);
    let r = common::responder(|_| Some(1.0));
    common::constant_loop(
        2000.0,
        faults,
        "[device]\nreconnect_initial_cycles = 2\nreconnect_max_cycles = 8\n",
        MemoryPublisher::new(1000).with_responder(r),
    )
}

#[test]
fn read_failures_give_safe_output_then_recovery() {
    let mut servo = faulty_loop(Fault::ReadFailure, 0.1005, 0.05);
    let samples: Vec<_> = (0..400).map(|_| servo.run_cycle()).collect();
    let bad: Vec<_> = samples.iter().filter(|o| !o.device_ok).collect();
    assert!(!bad.is_empty());
    for o in &bad {
        assert_ne!(o.sample.flags & FLAG_DEVICE_ERROR, 0);
        assert_eq!(o.sample.command_volts, 0.0);
        assert_eq!(o.sample.velocity, 0.0);
    }
    // The first error at cycle 101, the last cycles of the window ≈ 150; back-off ≤ 8.
    assert_eq!(bad[0].sample.cycle, 101);
    let last_bad = bad.last().unwrap().sample.cycle;
    assert!((150..=159).contains(&last_bad), "{last_bad}");
    let recovered = &samples[last_bad as usize + 1].sample;
    assert_ne!(recovered.flags & FLAG_DEVICE_RECONNECTED, 0);
    assert_eq!(servo.counters().reconnects, 1);
    // After recovery: commands applied and the estimate good again.
    let end = samples.last().unwrap().sample;
    assert_eq!(end.flags & FLAG_DEVICE_ERROR, 0);
    assert_eq!(end.command_volts, 1.0);
    assert!((end.velocity - 2000.0).abs() < 1.0, "{}", end.velocity);
    assert!((end.position - 2000.0 * 0.399).abs() < 0.05, "{}", end.position);
    assert!((common::dac(&servo) - 1.0).abs() < 1e-3);
}

#[test]
fn during_a_disconnect_zero_volts_are_published_and_the_dac_is_not_written() {
    // A disconnected device takes no write, not even the 0 V the daemon sends first: its DAC
    // holds what it had when the link went (what the hardware then does is the hardware's;
    // the simulator holds it). Checked through the simulator at each failed cycle: clients
    // are told 0 V with the error flag, and nothing else reaches the DAC until the link is
    // back.
    let mut servo = faulty_loop(Fault::Disconnect, 0.2005, 0.03);
    for _ in 0..200 {
        servo.run_cycle();
    }
    let held = common::dac(&servo);
    assert!((held - 1.0).abs() < 1e-3);
    let mut saw_error = false;
    for _ in 0..100 {
        let o = servo.run_cycle();
        if !o.device_ok {
            saw_error = true;
            assert_ne!(o.sample.flags & FLAG_DEVICE_ERROR, 0);
            assert_eq!(o.sample.command_volts, 0.0);
            assert_eq!(common::dac(&servo), held, "the DAC changed during the disconnect");
        }
    }
    assert!(saw_error);
    let end = servo.run_cycle();
    assert!(end.device_ok);
    assert_eq!(end.sample.command_volts, 1.0);
}

#[test]
fn a_read_failure_sets_the_dac_to_zero_before_retrying() {
    // Read failures let writes through: the daemon's 0 V write reaches the DAC.
    let mut servo = faulty_loop(Fault::ReadFailure, 0.0505, 0.02);
    for _ in 0..51 {
        servo.run_cycle();
    }
    assert!((common::dac(&servo) - 1.0).abs() < 1e-3);
    let o = servo.run_cycle();
    assert!(!o.device_ok);
    assert_eq!(common::dac(&servo), 0.0);
}

#[test]
fn an_unstamped_glitch_is_flagged() {
    let faults = common::glitch(0.0504, 0.0, 3, false);
    let mut servo = common::constant_loop(100.0, faults, "", MemoryPublisher::new(100));
    let samples: Vec<_> = (0..80).map(|_| servo.run_cycle().sample).collect();
    let glitched: Vec<_> =
        samples.iter().filter(|s| s.flags & FLAG_GLITCH != 0).map(|s| s.cycle).collect();
    assert!(glitched.contains(&51), "{glitched:?}");
    assert!(samples[..51].iter().all(|s| s.flags & FLAG_GLITCH == 0));
}
