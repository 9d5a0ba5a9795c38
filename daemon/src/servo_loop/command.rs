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
    pub(super) const ZERO: DacState = DacState { volts: 0.0, cycle: NO_CYCLE, written_ns: 0 };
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
        let now_ns = self.start_ns + cycle * self.s.period_ns;
        let (volts, answered) = match self.watchdog.step(now_ns, attached, fresh, expected) {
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
                    send(&self.events, &mut self.counters, Event::WatchdogTripped { cycle });
                }
                (0.0, NO_CYCLE)
            }
            Decision::Apply { command, late, cleared } => {
                if cleared {
                    send(&self.events, &mut self.counters, Event::WatchdogCleared { cycle });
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
        limited(c, self.s.limit_volts, flags)
    }
}

/// `c`'s voltage within ±`limit` (0 V unless enabled, NaN as 0 V); a changed value is
/// flagged [`FLAG_OUTPUT_CLAMPED`].
fn limited(c: &Command, limit: f64, flags: &mut u32) -> f64 {
    let enabled = c.flags & COMMAND_ENABLE != 0 && c.flags & COMMAND_ZERO == 0;
    let asked = if enabled { c.volts } else { 0.0 };
    let volts = if asked.is_nan() { 0.0 } else { asked };
    let clamped = volts.clamp(-limit, limit);
    if clamped.to_bits() != asked.to_bits() {
        *flags |= FLAG_OUTPUT_CLAMPED;
    }
    clamped
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo_loop::fake::test_loop;
    use crate::servo_loop::LoopSettings;

    fn command(volts: f64, flags: u32) -> Command {
        Command { volts, flags, ..Command::default() }
    }

    #[test]
    fn a_command_within_the_limit_is_written_as_sent() {
        let mut flags = 0;
        assert_eq!(limited(&command(1.5, COMMAND_ENABLE), 2.0, &mut flags), 1.5);
        assert_eq!(flags, 0);
    }

    #[test]
    fn a_command_beyond_the_limit_is_clamped_and_flagged() {
        for (asked, written) in [(3.0, 2.0), (-3.0, -2.0), (f64::INFINITY, 2.0)] {
            let mut flags = 0;
            assert_eq!(limited(&command(asked, COMMAND_ENABLE), 2.0, &mut flags), written);
            assert_eq!(flags, FLAG_OUTPUT_CLAMPED, "{asked}");
        }
    }

    #[test]
    fn a_command_not_enabled_or_zeroed_writes_0_v() {
        for flags_in in [0, COMMAND_ZERO, COMMAND_ENABLE | COMMAND_ZERO] {
            let mut flags = 0;
            assert_eq!(limited(&command(1.0, flags_in), 2.0, &mut flags), 0.0);
        }
    }

    #[test]
    fn a_nan_command_writes_0_v_flagged() {
        let mut flags = 0;
        assert_eq!(limited(&command(f64::NAN, COMMAND_ENABLE), 2.0, &mut flags), 0.0);
        assert_eq!(flags, FLAG_OUTPUT_CLAMPED);
    }

    #[test]
    fn the_answer_to_cycle_k_is_written_in_cycle_k_plus_1() {
        let answer = |s: &shm_schema::EstimateSample| {
            Some(Command {
                cycle_answered: s.cycle,
                volts: 0.5 + s.cycle as f64,
                flags: COMMAND_ENABLE,
                ..Command::default()
            })
        };
        let mut servo = test_loop(LoopSettings::default(), Some(Box::new(answer)));
        let first = servo.run_cycle().sample;
        assert_eq!((first.command_volts, first.command_cycle), (0.0, NO_CYCLE));
        for k in 1..4 {
            let s = servo.run_cycle().sample;
            assert_eq!(s.command_cycle, k - 1);
            assert_eq!(s.command_volts, 0.5 + (k - 1) as f64);
            assert_eq!(servo.device().dac, s.command_volts);
        }
        assert_eq!(servo.counters().commands_late, 0);
    }
}
