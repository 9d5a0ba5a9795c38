//! The control path: the watchdog arms at the first command and counts late commands apart
//! from trips; the same-cycle mode applies an answer in its own cycle when it arrives before
//! the command deadline, in the next one otherwise, and a controller that never answers
//! cannot make the loop overrun. Virtual clock throughout: the tests assert the mechanism,
//! not timing.

use crate::common;

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::rc::Rc;

use daemon::{
    Command, EstimateSample, LoopSettings, PublishError, Publisher, RawSnapshot, ServoLoop, Stats,
    Timer, VirtualDevice, FLAG_WATCHDOG_TRIPPED, NO_CYCLE,
};
use hw_sim::FaultSchedule;

#[test]
fn the_watchdog_arms_at_the_first_command_not_at_attach() {
    // Attached but silent for 200 cycles (a controller starting up): no trip.
    let r = common::responder(|e| (e.cycle >= 200).then_some(1.5));
    let mut servo = common::controlled_loop(500.0, "[output]\nwatchdog_cycles = 3\n", 16, r);
    for _ in 0..201 {
        let s = servo.run_cycle().sample;
        assert_eq!(s.flags & FLAG_WATCHDOG_TRIPPED, 0, "cycle {}", s.cycle);
        assert_eq!(s.command_volts, 0.0);
        assert_eq!(s.command_cycle, NO_CYCLE);
    }
    let s = servo.run_cycle().sample;
    assert_eq!(s.command_volts, 1.5);
    assert_eq!(s.command_cycle, 200);
    assert_eq!(servo.counters().watchdog_trips, 0);
    assert_eq!(servo.counters().commands_late, 0);
}

#[test]
fn late_commands_are_counted_apart_from_trips() {
    // Answers one estimate in two: every other cycle holds the previous command (late), and
    // the window of 3 cycles is never used up.
    let r = common::responder(|e| (e.cycle % 2 == 0).then_some(1.0));
    let mut servo = common::controlled_loop(500.0, "[output]\nwatchdog_cycles = 3\n", 16, r);
    for _ in 0..1001 {
        servo.run_cycle();
    }
    let c = *servo.counters();
    assert_eq!(c.watchdog_trips, 0);
    assert_eq!(c.commands_late, 500, "{c:?}");
    assert_eq!(servo.stats().commands_late, 500);
}

#[test]
fn the_watchdog_timeout_is_a_time_the_longer_of_cycles_and_watchdog_ms() {
    let s = common::settings(
        "[loop]\nrate_hz = 10000.0\n[output]\nwatchdog_cycles = 3\nwatchdog_ms = 2.0\n",
    );
    assert_eq!(s.watchdog_timeout_ns, 2_000_000, "2 ms, 20 cycles at 10 kHz");
    let s = common::settings(
        "[loop]\nrate_hz = 10000.0\n[output]\nwatchdog_cycles = 3\nwatchdog_ms = 0.0\n",
    );
    assert_eq!(s.watchdog_timeout_ns, 300_000);
    let s = common::settings("[output]\nwatchdog_cycles = 50\nwatchdog_ms = 2.0\n");
    assert_eq!(s.watchdog_timeout_ns, 50_000_000);
}

#[test]
fn at_10_khz_the_watchdog_trips_exactly_when_the_silence_reaches_its_timeout() {
    // The controller answers cycles 0 to 99 and then stalls (a SIGSTOP, say). Its last
    // answer, to cycle 99, is taken in cycle 100 (next-cycle mode), so with a 2.5 ms timeout
    // at 10 kHz cycles 101 to 124 hold it (late) and cycle 125 is the first at 0 V.
    let r = common::responder(|e| (e.cycle < 100).then_some(1.0));
    let mut servo = common::controlled_loop(
        500.0,
        "[loop]\nrate_hz = 10000.0\n[output]\nwatchdog_cycles = 3\nwatchdog_ms = 2.5\n",
        16,
        r,
    );
    for k in 0..=125u64 {
        let s = servo.run_cycle().sample;
        assert_eq!(s.cycle, k);
        let tripped = s.flags & FLAG_WATCHDOG_TRIPPED != 0;
        assert_eq!(tripped, k == 125, "cycle {k}: {s:?}");
        if (1..125).contains(&k) {
            assert_eq!(s.command_volts, 1.0, "cycle {k}");
        }
    }
    let c = *servo.counters();
    assert_eq!((c.watchdog_trips, c.watchdog_cycles), (1, 1));
    assert_eq!(c.commands_late, 24, "cycles 101 to 124 held the last command");
    assert_eq!(common::dac(&servo), 0.0);
}

/// A virtual clock both the loop's timer and the test's controller see; each wake-up is
/// `wake_late` ns after its deadline.
#[derive(Clone, Default)]
struct Clock {
    now: Rc<Cell<u64>>,
    wake_late: Rc<Cell<u64>>,
}

impl Timer for Clock {
    fn now_ns(&self) -> u64 {
        self.now.get()
    }
    fn wait_until(&mut self, deadline_ns: u64) -> u64 {
        let wake = deadline_ns + self.wake_late.get();
        self.now.set(self.now.get().max(wake));
        self.now.get()
    }
    /// Steps of 1 µs, so that an answer is seen when it arrives.
    fn pause(&mut self, until_ns: u64) {
        let now = self.now.get();
        self.now.set((now + 1000).min(until_ns).max(now));
    }
}

/// A controller that answers estimate k with `k` volts / 100, `delay(k)` ns after its
/// publication (`None`: never), delivered when the clock reaches it.
struct DelayedController {
    clock: Clock,
    delay: Box<dyn FnMut(u64) -> Option<u64>>,
    in_flight: VecDeque<(u64, Command)>,
    published: Rc<RefCell<Vec<EstimateSample>>>,
}

impl Publisher for DelayedController {
    fn publish_estimate(&mut self, sample: &EstimateSample) -> Result<(), PublishError> {
        self.published.borrow_mut().push(*sample);
        if let Some(d) = (self.delay)(sample.cycle) {
            let mut c = common::command(sample.cycle, sample.cycle, volts_for(sample.cycle));
            c.sequence = sample.cycle;
            self.in_flight.push_back((sample.publish_ns + d, c));
        }
        Ok(())
    }
    fn publish_raw(&mut self, _raw: &RawSnapshot) -> Result<(), PublishError> {
        Ok(())
    }
    fn publish_stats(&mut self, _stats: &Stats) -> Result<(), PublishError> {
        Ok(())
    }
    fn take_latest_command(&mut self) -> Option<Command> {
        let now = self.clock.now_ns();
        let mut newest = None;
        while self.in_flight.front().is_some_and(|(at, _)| *at <= now) {
            newest = self.in_flight.pop_front().map(|(_, c)| c);
        }
        newest
    }
    fn controller_attached(&self) -> bool {
        true
    }
}

fn volts_for(cycle: u64) -> f64 {
    (cycle % 100) as f64 / 100.0
}

type Loop = ServoLoop<VirtualDevice, DelayedController, Clock>;

fn same_cycle_loop(
    extra: &str,
    delay: impl FnMut(u64) -> Option<u64> + 'static,
) -> (Loop, Rc<RefCell<Vec<EstimateSample>>>, Clock) {
    let s: LoopSettings =
        common::settings(&format!("[loop]\nsame_cycle = true\ncommand_deadline = 0.2\n{extra}"));
    let clock = Clock::default();
    let published = Rc::new(RefCell::new(Vec::new()));
    let publisher = DelayedController {
        clock: clock.clone(),
        delay: Box::new(delay),
        in_flight: VecDeque::new(),
        published: Rc::clone(&published),
    };
    let dev = common::device(common::constant(500.0), FaultSchedule::none());
    let servo = ServoLoop::new(s, dev, publisher, clock.clone()).unwrap();
    (servo, published, clock)
}

fn dac(servo: &Loop) -> f64 {
    servo.device().bus().simulator().device().dac_volts(0)
}

#[test]
fn an_answer_before_the_command_deadline_is_applied_in_its_own_cycle() {
    // 1 kHz, deadline 200 µs after each cycle's start; the answer comes 50 µs after the
    // publication.
    let (mut servo, published, _clock) = same_cycle_loop("", |_| Some(50_000));
    for k in 0..50u64 {
        servo.run_cycle();
        // Written in cycle k, before the cycle ended.
        assert!((dac(&servo) - volts_for(k)).abs() < 1e-3, "cycle {k}");
    }
    let samples = published.borrow();
    for w in samples.windows(2) {
        // The next sample reports what was on the DAC at its freeze: the answer to the
        // previous cycle, written in that cycle.
        assert_eq!(w[1].command_cycle, w[0].cycle);
        assert_eq!(w[1].command_ns, w[0].publish_ns + 50_000);
        assert!(w[0].command_deadline_ns > w[0].publish_ns);
        assert_eq!(w[0].command_deadline_ns, w[0].publish_ns + 200_000);
    }
    let c = servo.counters();
    assert_eq!(c.commands_same_cycle, 50);
    assert_eq!(c.commands_late, 0);
    assert_eq!(c.overruns, 0);
    assert_eq!(servo.stats().command_deadline_ns, 200_000);
}

#[test]
fn an_answer_after_the_command_deadline_is_applied_in_the_next_cycle() {
    // Even cycles answered within 100 µs, odd ones 300 µs after the publication (past the
    // 200 µs deadline, before the next cycle).
    let (mut servo, published, _clock) =
        same_cycle_loop("", |k| Some(if k % 2 == 0 { 100_000 } else { 300_000 }));
    for k in 0..41u64 {
        servo.run_cycle();
        let expected = if k % 2 == 0 { k } else { k - 1 };
        assert!((dac(&servo) - volts_for(expected)).abs() < 1e-3, "cycle {k}");
    }
    let samples = published.borrow();
    // Sample k + 1 reports the command written in cycle k.
    for s in &samples[1..] {
        let written_in = s.cycle - 1;
        let answered = if written_in % 2 == 0 { written_in } else { written_in - 1 };
        assert_eq!(s.command_cycle, answered, "sample {}", s.cycle);
    }
    let c = servo.counters();
    assert_eq!(c.commands_same_cycle, 21);
    // Each odd cycle: its own answer is late, the even one before it is held.
    assert_eq!(c.commands_late, 20);
    assert_eq!(c.overruns, 0);
}

#[test]
fn the_command_deadline_counts_from_the_publish_so_a_late_wake_up_keeps_it() {
    // Every wake-up 100 µs late at 1 kHz (half the 200 µs deadline): the deadline is 200 µs
    // after the publish, and an answer 150 µs after the publish still makes its own cycle
    // (counted from the cycle's start it would be 50 µs late).
    let (mut servo, published, clock) = same_cycle_loop("", |_| Some(150_000));
    clock.wake_late.set(100_000);
    for k in 0..20u64 {
        servo.run_cycle();
        assert!((dac(&servo) - volts_for(k)).abs() < 1e-3, "cycle {k}");
    }
    for s in published.borrow().iter() {
        assert!(s.publish_ns >= s.cycle * 1_000_000 + 100_000);
        assert_eq!(s.command_deadline_ns, s.publish_ns + 200_000, "{s:?}");
    }
    let c = servo.counters();
    assert_eq!((c.commands_same_cycle, c.commands_late, c.overruns), (20, 0, 0));
}

#[test]
fn a_wake_up_late_in_the_period_bounds_the_deadline_so_the_loop_cannot_overrun() {
    // Every wake-up 750 µs late at 1 kHz: 200 µs after the publish would be past 800 µs,
    // so the deadline is the cycle's start + 800 µs (the period less the deadline's 20 %),
    // and a controller that never answers holds each cycle's wait to it.
    let (mut servo, published, clock) = same_cycle_loop("", |k| (k < 5).then_some(10_000));
    clock.wake_late.set(750_000);
    for k in 0..200u64 {
        servo.run_cycle();
        assert!(clock.now_ns() <= k * 1_000_000 + 800_000, "cycle {k}");
    }
    for s in published.borrow().iter() {
        assert_eq!(s.command_deadline_ns, s.cycle * 1_000_000 + 800_000, "{s:?}");
    }
    assert_eq!(servo.counters().overruns, 0);
}

#[test]
fn a_controller_that_never_answers_cannot_make_the_loop_overrun() {
    let (mut servo, _published, clock) =
        same_cycle_loop("[output]\nwatchdog_cycles = 3\n", |k| (k < 10).then_some(10_000));
    for k in 0..2000u64 {
        servo.run_cycle();
        // The wait ended at the command deadline, never later.
        assert!(clock.now_ns() <= k * 1_000_000 + 200_000, "cycle {k}");
    }
    let c = servo.counters();
    assert_eq!(c.overruns, 0);
    assert_eq!(c.watchdog_trips, 1);
    assert_eq!(dac(&servo), 0.0);
}

#[test]
fn the_horizon_follows_the_dac_write() {
    let next = common::settings("[loop]\nhorizon_to_dac = true\n");
    assert_eq!(next.horizon_ticks, 20_000, "one period at 20 MHz");
    let same = common::settings(
        "[loop]\nhorizon_to_dac = true\nsame_cycle = true\ncommand_deadline = 0.25\n",
    );
    assert_eq!(same.horizon_ticks, 5_000, "the command deadline");
    let plain = common::settings("[loop]\nsame_cycle = true\nhorizon_us = 10.0\n");
    assert_eq!(plain.horizon_ticks, 200);
}
