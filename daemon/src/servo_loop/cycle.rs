//! One cycle: wake at its deadline, command, freeze, estimate, publish, account.

use std::sync::atomic::Ordering;

use super::command::DacState;
use super::link::Link;
use super::{send, CycleOutcome, ServoLoop};
use crate::device::Device;
use crate::events::{CycleRecord, Event};
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::{latency_bucket, Command, EstimateSample, FLAG_PREDICTED};

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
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
        self.latency.record(latency_ns);
        self.latency_sum_ns += latency_ns;
        self.wake_histogram[latency_bucket(latency_ns as i64)] += 1;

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
        let command_deadline = deadline + self.s.command_deadline_ns;
        if self.s.same_cycle {
            sample.command_deadline_ns = command_deadline;
        }
        self.publish(cycle, &mut sample, device_ok);
        if self.s.same_cycle {
            self.answer_same_cycle(cycle, command_deadline);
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
            self.device
                .set_virtual_time(now.saturating_sub(self.start_ns));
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
        sample.publish_ns = self.timer.now_ns();
        if self.publisher.publish_estimate(sample).is_err() {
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
            send(
                &self.events,
                &mut self.counters,
                Event::FirstPublished { cycle },
            );
        }
        if self.s.record_cycles {
            let record = CycleRecord {
                sample: *sample,
                raw,
                truth: self.freeze_truth.filter(|_| device_ok),
            };
            send(&self.events, &mut self.counters, Event::Cycle(record));
        }
        self.progress.store(self.sequence, Ordering::Release);
    }
}
