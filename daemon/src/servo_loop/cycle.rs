//! One cycle: wake at its deadline, command, freeze, estimate, publish, account.

use std::sync::atomic::{AtomicBool, Ordering};

use super::command::DacState;
use super::link::Link;
use super::{send, CycleOutcome, ServoLoop};
use crate::device::{Device, DeviceError};
use crate::events::{CycleRecord, Event};
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::{
    Command, EstimateSample, FLAG_DEVICE_ERROR, FLAG_PREDICTED, FLAG_STOPPING, NO_CYCLE,
};

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// Runs cycles until `stop` is set or `max_cycles` have run.
    pub fn run(&mut self, stop: &AtomicBool) {
        while !stop.load(Ordering::Relaxed) {
            if self.s.max_cycles > 0 && self.counters.cycles >= self.s.max_cycles {
                return;
            }
            self.run_cycle();
        }
    }

    /// Sets the DAC to 0 V, reads it back and publishes a last sample flagged
    /// [`FLAG_STOPPING`](crate::FLAG_STOPPING) with the voltage read back: the last thing
    /// before exit.
    pub fn safe_stop(&mut self) -> Result<f64, DeviceError> {
        let result = self.device.write_dac(0.0).and_then(|()| self.device.read_dac());
        let mut sample = self.failed_sample(self.next_cycle);
        sample.flags |= FLAG_STOPPING | self.rt_flags;
        if result.is_err() {
            sample.flags |= FLAG_DEVICE_ERROR;
        }
        sample.command_volts = *result.as_ref().unwrap_or(&0.0);
        sample.command_cycle = NO_CYCLE;
        sample.sequence = self.sequence;
        sample.freeze_ns = self.timer.now_ns();
        sample.publish_ns = sample.freeze_ns;
        if self.publisher.publish_estimate(&sample).is_err() {
            self.counters.publish_errors += 1;
        }
        self.sequence += 1;
        result
    }

    /// Runs one cycle: waits for its deadline, applies the command, freezes, estimates and
    /// publishes. In the same-cycle mode it freezes, estimates and publishes first, then
    /// waits (at most until the command deadline) for the answer to this estimate and
    /// writes it.
    pub fn run_cycle(&mut self) -> CycleOutcome {
        if !self.started {
            self.started = true;
            self.start_ns = self.timer.now_ns();
        }
        let cycle = self.next_cycle;
        let deadline = self.start_ns + cycle * self.s.period_ns;
        let wake = self.timer.wait_until(deadline);
        self.device.set_virtual_time(wake - self.start_ns);
        let latency_ns = wake.saturating_sub(deadline);
        self.timing.record_wake(latency_ns);

        let mut flags = core::mem::take(&mut self.pending_flags) | self.rt_flags;
        let device_ok = if self.s.same_cycle {
            self.link_ready(cycle, &mut flags) && self.freeze(cycle, &mut flags)
        } else {
            let expected = self.last_published_cycle;
            let (volts, answered) = self.command(cycle, expected, None, &mut flags);
            self.link_ready(cycle, &mut flags)
                && self.write_dac(cycle, volts, answered, &mut flags)
                && self.freeze(cycle, &mut flags)
        };
        let mut sample = if device_ok {
            self.process_snapshot(cycle, self.dac.volts, &mut flags)
        } else {
            self.failed_sample(cycle)
        };
        sample.flags |= flags;
        if self.s.horizon_ticks > 0 && device_ok {
            sample.flags |= FLAG_PREDICTED;
        }
        sample.wake_latency_ns = latency_ns as i64;
        let dac = if device_ok { self.dac } else { DacState::ZERO };
        sample.command_volts = dac.volts;
        sample.command_cycle = dac.cycle;
        sample.command_ns = dac.written_ns;
        self.publish(cycle, &mut sample, device_ok);
        if self.s.same_cycle {
            self.answer_same_cycle(cycle, sample.command_deadline_ns);
        }
        self.account(cycle, wake);
        CycleOutcome { sample, device_ok }
    }

    /// Same-cycle mode, after the publish: waits for the answer to `cycle` until
    /// `command_deadline` (never longer: the rest of the cycle is bounded work), and writes
    /// it, or the fallback the watchdog picks. Its flags go with the next sample, the first
    /// to see this voltage on the DAC.
    pub(super) fn answer_same_cycle(&mut self, cycle: u64, command_deadline: u64) {
        let answer = self.await_answer(cycle, command_deadline);
        let mut flags = 0;
        let (volts, answered) = self.command(cycle, Some(cycle), Some(answer), &mut flags);
        if self.link == Link::Up {
            let now = self.timer.now_ns();
            self.device.set_virtual_time(now.saturating_sub(self.start_ns));
            self.write_dac(cycle, volts, answered, &mut flags);
        }
        self.pending_flags |= flags;
    }

    /// The newest command received until `until_ns` or until one answers `cycle`. In the
    /// synchronous (lockstep) mode the wait is the lockstep's instead.
    pub(super) fn await_answer(&mut self, cycle: u64, until_ns: u64) -> Option<Command> {
        if !self.publisher.controller_attached() {
            return self.publisher.take_latest_command();
        }
        if self.s.sync {
            return self.publisher.wait_command(cycle, self.s.sync_timeout);
        }
        let mut newest = None;
        loop {
            if let Some(c) = self.publisher.take_latest_command() {
                newest = Some(c);
                if c.cycle_answered >= cycle {
                    return newest;
                }
            }
            if self.timer.now_ns() >= until_ns {
                return newest;
            }
            self.timer.pause(until_ns);
        }
    }

    pub(super) fn publish(&mut self, cycle: u64, sample: &mut EstimateSample, device_ok: bool) {
        sample.sequence = self.sequence;
        sample.freeze_ns = self.freeze_ns;
        let timer = &self.timer;
        let same_cycle = self.s.same_cycle;
        let (start, period, deadline) = (
            self.start_ns + cycle * self.s.period_ns,
            self.s.period_ns,
            self.s.command_deadline_ns,
        );
        let mut finish = |s: &mut EstimateSample| {
            s.publish_ns = timer.now_ns();
            if same_cycle {
                s.command_deadline_ns = command_deadline(start, period, deadline, s.publish_ns);
            }
        };
        if self.publisher.publish_estimate_finished(sample, &mut finish).is_err() {
            self.counters.publish_errors += 1;
        }
        self.sequence += 1;
        self.last_published_cycle = Some(cycle);
        let raw = device_ok.then(|| self.raw_snapshot(cycle, sample));
        if let Some(raw) = &raw {
            if self.publisher.publish_raw(raw).is_err() {
                self.counters.publish_errors += 1;
            }
            self.raw_sequence += 1;
        }
        if self.sequence == 1 {
            send(&self.events, &mut self.counters, Event::FirstPublished { cycle });
        }
        if self.s.record_cycles {
            let record = CycleRecord {
                sample: *sample,
                raw,
                truth: self.freeze_truth.filter(|_| device_ok),
            };
            if !send(&self.events, &mut self.counters, Event::Cycle(record)) {
                // The recorder never sees this cycle: it counts it as a row not written.
                if let Some(r) = &self.record {
                    r.note_unqueued();
                }
            }
        }
        self.progress.store(self.sequence, Ordering::Release);
    }
}

/// Same-cycle mode: the command deadline of the cycle starting at `start_ns`, published at
/// `publish_ns`. It counts from the publish, not from the cycle's start, so that the
/// controller gets the same time to answer however late the loop woke (at 10 kHz the
/// wake-up latency alone is about a fifth of the period); but it is never later than the
/// cycle's start plus the period less the deadline's own length, which keeps that much of
/// the period for the DAC write and the accounting, so the wait cannot make the loop
/// overrun.
fn command_deadline(start_ns: u64, period_ns: u64, deadline_ns: u64, publish_ns: u64) -> u64 {
    let latest = (start_ns + period_ns).saturating_sub(deadline_ns);
    (publish_ns + deadline_ns).min(latest)
}

#[cfg(test)]
mod tests {
    use crate::servo_loop::fake::test_loop;
    use crate::servo_loop::LoopSettings;
    use shm_schema::{FLAG_NO_CONTROLLER, FLAG_PREDICTED, FLAG_STOPPING, NO_CYCLE};

    #[test]
    fn without_a_controller_the_dac_stays_at_0_v_and_every_sample_says_so() {
        let mut servo = test_loop(LoopSettings::default(), None);
        for k in 0..3 {
            let out = servo.run_cycle();
            assert!(out.device_ok);
            assert_eq!((out.sample.cycle, out.sample.sequence), (k, k));
            assert_ne!(out.sample.flags & FLAG_NO_CONTROLLER, 0);
            assert_eq!(out.sample.command_cycle, NO_CYCLE);
            assert_eq!(out.sample.flags & FLAG_PREDICTED, 0);
        }
        assert_eq!(servo.device().dac, 0.0);
        assert_eq!(servo.publisher().estimates().count(), 3);
        assert_eq!(servo.progress().load(std::sync::atomic::Ordering::Acquire), 3);
    }

    #[test]
    fn the_cycles_run_on_the_period_grid() {
        let mut servo = test_loop(LoopSettings::default(), None);
        let freeze: Vec<u64> = (0..3).map(|_| servo.run_cycle().sample.freeze_ns).collect();
        assert_eq!(freeze, [0, 1_000_000, 2_000_000]);
    }

    #[test]
    fn run_stops_after_max_cycles() {
        let s = LoopSettings { max_cycles: 4, ..LoopSettings::default() };
        let mut servo = test_loop(s, None);
        servo.run(&std::sync::atomic::AtomicBool::new(false));
        assert_eq!(servo.counters().cycles, 4);
    }

    #[test]
    fn the_safe_stop_writes_0_v_and_publishes_a_last_sample_flagged_stopping() {
        let mut servo = test_loop(LoopSettings::default(), None);
        servo.run_cycle();
        servo.device_mut().dac = 1.0;
        assert_eq!(servo.safe_stop(), Ok(0.0));
        let last = servo.publisher().estimates().last().copied().expect("a sample");
        assert_ne!(last.flags & FLAG_STOPPING, 0);
        assert_eq!(last.sequence, 1);
        assert_eq!(servo.device().dac, 0.0);
    }
}
