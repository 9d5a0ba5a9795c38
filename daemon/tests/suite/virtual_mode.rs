//! The virtual backend: back to back on the simulator's clock, deterministic, and in the
//! synchronous variant deterministic in closed loop.

use crate::common;

use daemon::{EstimateSample, MemoryPublisher, FLAG_DEADLINE_MISSED};
use hw_sim::{FaultSchedule, Scenario};

fn open_loop_run(cycles: usize) -> Vec<EstimateSample> {
    let mut servo =
        common::constant_loop(1234.5, FaultSchedule::none(), "", MemoryPublisher::new(cycles));
    (0..cycles).map(|_| servo.run_cycle().sample).collect()
}

/// A PID position loop on the estimate, in synchronous lockstep.
fn closed_loop_run(cycles: usize) -> Vec<EstimateSample> {
    let scenario = Scenario::load(&testkit::scenario("tests/bare-motor"), &[]).unwrap();
    let world = scenario.world().unwrap();
    let dev = common::device(Box::new(world), FaultSchedule::none());
    let mut integral = 0.0;
    let pid = common::responder(move |e| {
        let error = 200.0 - e.position;
        integral += error * 1e-3;
        Some(0.02 * error + 0.05 * integral - 0.0005 * e.velocity)
    });
    let s = common::settings("[loop]\nsync = true\n");
    assert!(s.sync);
    let publisher = MemoryPublisher::new(cycles).with_responder(pid);
    let mut servo = common::virtual_loop(s, dev, publisher);
    (0..cycles).map(|_| servo.run_cycle().sample).collect()
}

#[test]
fn two_open_loop_runs_publish_identical_streams() {
    let a = open_loop_run(3000);
    let b = open_loop_run(3000);
    assert_eq!(a, b);
    // Back to back on the virtual clock: no latency, every cycle, in order.
    for (k, s) in a.iter().enumerate() {
        assert_eq!(s.sequence, k as u64);
        assert_eq!(s.cycle, k as u64);
        assert_eq!(s.wake_latency_ns, 0);
        assert_eq!(s.freeze_ns, k as u64 * 1_000_000);
        assert_eq!(s.flags & FLAG_DEADLINE_MISSED, 0);
    }
    // 1234.5 counts/s at 20 MHz: the freeze tick and the estimate follow.
    let last = a.last().unwrap();
    assert_eq!(last.freeze_ticks, 2999 * 20_000);
    assert!((last.position - 1234.5 * 2.999).abs() < 0.05, "{}", last.position);
    assert!((last.velocity - 1234.5).abs() < 0.5, "{}", last.velocity);
    assert_eq!(last.reference_count, (50.0f64 * 1234.5 * 2.999 + 0.5).floor() as i64);
}

#[test]
fn two_synchronous_closed_loop_runs_are_identical_and_the_loop_closes() {
    let a = closed_loop_run(1500);
    let b = closed_loop_run(1500);
    assert_eq!(a, b);
    // Each command answered the previous cycle's estimate.
    for w in a.windows(2).skip(1) {
        assert_eq!(w[1].command_cycle, w[0].cycle);
    }
    // The PID moved the motor towards 200 counts.
    let last = a.last().unwrap();
    assert!((last.position - 200.0).abs() < 20.0, "{}", last.position);
    assert!(a.iter().any(|s| s.command_volts.abs() > 0.1));
}
