//! The command a cycle writes: the newest one the controller sent, through the watchdog
//! and the output limit.

use super::command_watchdog::Decision;
use super::{send, ServoLoop};
use crate::device::Device;
use crate::events::Event;
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::{
    Command, COMMAND_ENABLE, COMMAND_ZERO, FLAG_NO_CONTROLLER, FLAG_OUTPUT_CLAMPED,
    FLAG_WATCHDOG_TRIPPED, NO_CYCLE,
};

/// What is on the DAC: the voltage, the cycle its command answered, when it was written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct DacState {
    pub(super) volts: f64,
    pub(super) cycle: u64,
    pub(super) written_ns: u64,
}

impl DacState {
    pub(super) const ZERO: DacState = DacState {
        volts: 0.0,
        cycle: NO_CYCLE,
        written_ns: 0,
    };
}

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// The voltage to write for `cycle` (next-cycle mode: taken from the publisher here;
    /// same-cycle mode: `answer`, awaited), after the watchdog and the output limit.
    /// `expected` is the cycle an on-time command answers. Returns the voltage and the
    /// cycle its command answered.
    pub(super) fn command(
        &mut self,
        cycle: u64,
        expected: Option<u64>,
        answer: Option<Option<Command>>,
        flags: &mut u32,
    ) -> (f64, u64) {
        let attached = self.publisher.controller_attached();
        let fresh = match answer {
            Some(a) => a,
            None => match (self.s.sync, expected) {
                (true, Some(answering)) if attached => {
                    self.publisher.wait_command(answering, self.s.sync_timeout)
                }
                _ => self.publisher.take_latest_command(),
            },
        };
        let (volts, answered) = match self.watchdog.step(attached, fresh, expected) {
            Decision::NoController => {
                *flags |= FLAG_NO_CONTROLLER;
                (0.0, NO_CYCLE)
            }
            Decision::Waiting => (0.0, NO_CYCLE),
            Decision::Tripped { new } => {
                *flags |= FLAG_WATCHDOG_TRIPPED;
                self.counters.watchdog_cycles += 1;
                if new {
                    self.counters.watchdog_trips += 1;
                    send(
                        &self.events,
                        &mut self.counters,
                        Event::WatchdogTripped { cycle },
                    );
                }
                (0.0, NO_CYCLE)
            }
            Decision::Apply {
                command,
                late,
                cleared,
            } => {
                if cleared {
                    send(
                        &self.events,
                        &mut self.counters,
                        Event::WatchdogCleared { cycle },
                    );
                }
                if late {
                    self.counters.commands_late += 1;
                } else if command.cycle_answered == cycle {
                    self.counters.commands_same_cycle += 1;
                }
                (self.limit(&command, flags), command.cycle_answered)
            }
        };
        (volts, answered)
    }

    /// The command's voltage within the output limit (0 V unless enabled, NaN as 0 V).
    pub(super) fn limit(&self, c: &Command, flags: &mut u32) -> f64 {
        let limit = self.s.limit_volts;
        let enabled = c.flags & COMMAND_ENABLE != 0 && c.flags & COMMAND_ZERO == 0;
        let asked = if enabled { c.volts } else { 0.0 };
        let volts = if asked.is_nan() { 0.0 } else { asked };
        let clamped = volts.clamp(-limit, limit);
        if clamped.to_bits() != asked.to_bits() {
            *flags |= FLAG_OUTPUT_CLAMPED;
        }
        clamped
    }
}
