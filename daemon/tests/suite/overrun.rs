//! Missed deadlines: counted, flagged in the next sample, and the loop keeps its phase.
//! A scripted timer makes lateness exact, so nothing depends on the machine's speed.

use crate::common;

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use daemon::{MemoryPublisher, ServoLoop, Timer, FLAG_DEADLINE_MISSED, FLAG_STOPPING};
use hw_sim::FaultSchedule;

/// Time jumps to each deadline plus a fixed wake-up latency; `work` ns pass at the first
/// clock read after the wake-up, when set (then cleared): a cycle that computes too long.
struct ScriptedTimer {
    now: Cell<u64>,
    latency: u64,
    work: Arc<AtomicU64>,
}

impl Timer for ScriptedTimer {
    fn now_ns(&self) -> u64 {
        self.now.set(self.now.get() + self.work.swap(0, Ordering::SeqCst));
        self.now.get()
    }
    fn wait_until(&mut self, deadline_ns: u64) -> u64 {
        self.now.set(self.now.get().max(deadline_ns + self.latency));
        self.now.get()
    }
}

#[test]
fn an_overrun_is_counted_flagged_once_and_the_phase_is_kept() {
    let work = Arc::new(AtomicU64::new(0));
    let timer = ScriptedTimer { now: Cell::new(0), latency: 20_000, work: Arc::clone(&work) };
    let dev = common::device(common::constant(800.0), FaultSchedule::none());
    let mut servo =
        ServoLoop::new(common::settings(""), dev, MemoryPublisher::new(100), timer).unwrap();
    for _ in 0..10 {
        let s = servo.run_cycle().sample;
        assert_eq!(s.wake_latency_ns, 20_000);
        assert_eq!(s.flags & FLAG_DEADLINE_MISSED, 0);
    }
    // Cycle 10 takes 3.5 periods: deadlines 11, 12 and 13 pass.
    work.store(3_500_000, Ordering::SeqCst);
    let late = servo.run_cycle().sample;
    assert_eq!(late.cycle, 10);
    assert_eq!(late.wake_latency_ns, 20_000, "it woke in time and computed too long");
    assert_eq!(late.flags & FLAG_DEADLINE_MISSED, 0, "flagged in the next sample");
    let next = servo.run_cycle().sample;
    assert_eq!(next.cycle, 14, "deadlines 11 to 13 were skipped");
    assert_eq!(next.sequence, late.sequence + 1, "no sample is lost");
    assert_ne!(next.flags & FLAG_DEADLINE_MISSED, 0);
    assert_eq!(servo.counters().overruns, 3);
    // On the original grid: cycle 14's deadline is 14 ms, woken 20 µs late.
    assert_eq!(next.wake_latency_ns, 20_000);
    let after = servo.run_cycle().sample;
    assert_eq!(after.cycle, 15);
    assert_eq!(after.flags & FLAG_DEADLINE_MISSED, 0, "flagged once");
    let stats = servo.stats();
    assert_eq!(stats.overruns, 3);
    assert_eq!(stats.cycles, 13);
    // The last sample says the daemon stops, at 0 V.
    assert_eq!(servo.safe_stop().unwrap(), 0.0);
    let last = *servo.publisher().estimates().last().unwrap();
    assert_ne!(last.flags & FLAG_STOPPING, 0);
    assert_eq!(last.command_volts, 0.0);
}
