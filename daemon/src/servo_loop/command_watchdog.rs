//! The command watchdog: which command a cycle applies, which commands were late, and when
//! a silent controller forces 0 V.
//!
//! The watchdog arms at a controller's first command, not when it attaches: a controller
//! that takes a while to start (opening its ports, its first wake-up) is not a fault, and
//! until it commands the DAC stays at 0 V anyway. It disarms when the controller detaches
//! or sends [`COMMAND_ZERO`](crate::COMMAND_ZERO) (a controller stopping cleanly). A cycle
//! without the answer to the newest estimate is *late*: the previous command is held and
//! the cycle counted, but only a silence of the whole window trips the watchdog.

use shm_schema::{Command, COMMAND_ZERO};

/// What the watchdog decided for one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decision {
    /// No controller attached: 0 V.
    NoController,
    /// A controller is attached but has not commanded yet (or stopped with
    /// [`COMMAND_ZERO`](crate::COMMAND_ZERO)): 0 V, the watchdog is not armed.
    Waiting,
    /// Apply `command`. `late`: it does not answer the newest estimate (held from an
    /// earlier cycle, or an answer to an older one). `cleared`: the first command after a
    /// trip.
    Apply {
        /// The command to apply.
        command: Command,
        /// Whether it was late.
        late: bool,
        /// Whether this ends a trip.
        cleared: bool,
    },
    /// The watchdog is tripped: 0 V. `new`: it tripped in this cycle.
    Tripped {
        /// Whether it tripped in this cycle.
        new: bool,
    },
}

/// The watchdog's state, all fixed size.
#[derive(Clone, Copy, Debug)]
pub struct CommandWatchdog {
    window: u32,
    last: Option<Command>,
    cycles_without: u32,
    tripped: bool,
}

impl CommandWatchdog {
    /// A disarmed watchdog that trips after `window` cycles (at least 1) without a fresh
    /// command.
    pub fn new(window: u32) -> Self {
        CommandWatchdog {
            window: window.max(1),
            last: None,
            cycles_without: 0,
            tripped: false,
        }
    }

    /// Whether the watchdog is armed (the controller has commanded).
    #[cfg(test)]
    pub fn armed(&self) -> bool {
        self.last.is_some()
    }

    /// Forgets the controller (it detached): disarmed, not tripped.
    pub fn disarm(&mut self) {
        self.last = None;
        self.cycles_without = 0;
        self.tripped = false;
    }

    /// One cycle: `attached` whether a controller is attached, `fresh` the newest command
    /// received for this cycle, `expected` the cycle an on-time command answers (`None`
    /// before the first estimate).
    pub fn step(
        &mut self,
        attached: bool,
        fresh: Option<Command>,
        expected: Option<u64>,
    ) -> Decision {
        if !attached {
            self.disarm();
            return Decision::NoController;
        }
        if let Some(c) = fresh {
            if c.flags & COMMAND_ZERO != 0 {
                // A clean stop: 0 V now, and no trip while the controller goes away.
                self.disarm();
                return Decision::Waiting;
            }
            self.last = Some(c);
            self.cycles_without = 0;
        } else if self.last.is_some() {
            self.cycles_without = self.cycles_without.saturating_add(1);
        }
        let Some(command) = self.last else {
            return Decision::Waiting;
        };
        if self.cycles_without >= self.window {
            let new = !self.tripped;
            self.tripped = true;
            return Decision::Tripped { new };
        }
        let answers_newest = expected.is_none_or(|e| command.cycle_answered >= e);
        let late = fresh.is_none() || !answers_newest;
        let cleared = core::mem::take(&mut self.tripped);
        Decision::Apply {
            command,
            late,
            cleared,
        }
    }
}

/// The watchdog's window in cycles: `cycles`, but at least `min_ms` at `period_ns`.
pub fn window_cycles(cycles: u32, min_ms: f64, period_ns: u64) -> u32 {
    let by_time = (min_ms * 1e6 / period_ns.max(1) as f64).ceil();
    let by_time = if by_time.is_finite() && by_time > 0.0 {
        by_time.min(f64::from(u32::MAX)) as u32
    } else {
        0
    };
    cycles.max(by_time).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_schema::COMMAND_ENABLE;

    fn cmd(cycle: u64) -> Option<Command> {
        Some(Command {
            cycle_answered: cycle,
            volts: 1.0,
            flags: COMMAND_ENABLE,
            ..Command::default()
        })
    }

    #[test]
    fn arms_at_the_first_command_not_at_attach() {
        let mut w = CommandWatchdog::new(3);
        for k in 0..100 {
            assert_eq!(w.step(true, None, Some(k)), Decision::Waiting, "cycle {k}");
        }
        assert!(!w.armed());
        let d = w.step(true, cmd(100), Some(100));
        assert!(matches!(d, Decision::Apply { late: false, .. }), "{d:?}");
        assert!(w.armed());
    }

    #[test]
    fn late_cycles_are_counted_apart_from_a_trip() {
        let mut w = CommandWatchdog::new(3);
        w.step(true, cmd(0), Some(0));
        // Two cycles without a fresh command: the last is held, late, no trip.
        for k in 1..3 {
            let d = w.step(true, None, Some(k));
            assert!(matches!(d, Decision::Apply { late: true, .. }), "{d:?}");
        }
        // An answer to an older estimate: applied, late.
        let d = w.step(true, cmd(1), Some(3));
        assert!(matches!(d, Decision::Apply { late: true, .. }), "{d:?}");
        // Three silent cycles trip it, once.
        w.step(true, None, Some(4));
        w.step(true, None, Some(5));
        assert_eq!(w.step(true, None, Some(6)), Decision::Tripped { new: true });
        assert_eq!(
            w.step(true, None, Some(7)),
            Decision::Tripped { new: false }
        );
        let d = w.step(true, cmd(8), Some(8));
        assert!(
            matches!(
                d,
                Decision::Apply {
                    late: false,
                    cleared: true,
                    ..
                }
            ),
            "{d:?}"
        );
    }

    #[test]
    fn detach_and_zero_disarm() {
        let mut w = CommandWatchdog::new(1);
        w.step(true, cmd(0), Some(0));
        assert_eq!(w.step(false, None, Some(1)), Decision::NoController);
        assert_eq!(w.step(true, None, Some(2)), Decision::Waiting);
        w.step(true, cmd(3), Some(3));
        let zero = Command {
            flags: COMMAND_ZERO,
            ..Command::default()
        };
        assert_eq!(w.step(true, Some(zero), Some(4)), Decision::Waiting);
        assert_eq!(w.step(true, None, Some(5)), Decision::Waiting);
    }

    #[test]
    fn the_window_is_the_longer_of_cycles_and_time() {
        assert_eq!(window_cycles(3, 2.0, 1_000_000), 3);
        assert_eq!(window_cycles(3, 2.0, 100_000), 20);
        assert_eq!(window_cycles(3, 0.0, 100_000), 3);
        assert_eq!(window_cycles(0, 0.0, 100_000), 1);
        // A time that is no number of cycles leaves the cycle count alone.
        assert_eq!(window_cycles(3, f64::INFINITY, 100_000), 3);
        assert_eq!(window_cycles(3, f64::NAN, 100_000), 3);
        assert_eq!(window_cycles(3, -5.0, 100_000), 3);
    }
}
