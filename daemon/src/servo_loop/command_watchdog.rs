//! The command watchdog: which command a cycle applies, which commands were late, and when
//! a silent controller forces 0 V.
//!
//! The watchdog arms at a controller's first command, not when it attaches: a controller
//! that takes a while to start (opening its ports, its first wake-up) is not a fault, and
//! until it commands the DAC stays at 0 V anyway. It disarms when the controller detaches
//! or sends [`COMMAND_ZERO`](crate::COMMAND_ZERO) (a controller stopping cleanly). A cycle
//! without the answer to the newest estimate is *late*: the previous command is held and
//! the cycle counted. Only a silence as long as the timeout trips the watchdog.
//!
//! The timeout is a time, not a number of cycles: at 10 kHz a few cycles are a few hundred
//! microseconds, shorter than an ordinary scheduling delay of the controller, while what
//! protects the machine is how long it runs on a stale command. Time is taken on the
//! cycle grid (each cycle's scheduled start), so cycles the loop skipped after an overrun
//! count, and a lockstep test trips at an exact cycle.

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
    timeout_ns: u64,
    last: Option<Command>,
    /// When the last fresh command was taken (cycle grid, ns).
    fresh_ns: u64,
    tripped: bool,
}

impl CommandWatchdog {
    /// A disarmed watchdog that trips when no fresh command came for `timeout_ns` (at least
    /// 1 ns).
    pub fn new(timeout_ns: u64) -> Self {
        CommandWatchdog { timeout_ns: timeout_ns.max(1), last: None, fresh_ns: 0, tripped: false }
    }

    /// Whether the watchdog is armed (the controller has commanded).
    #[cfg(test)]
    pub fn armed(&self) -> bool {
        self.last.is_some()
    }

    /// Forgets the controller (it detached): disarmed, not tripped.
    pub fn disarm(&mut self) {
        self.last = None;
        self.tripped = false;
    }

    /// One cycle at `now_ns` (the cycle's scheduled start): `attached` whether a controller
    /// is attached, `fresh` the newest command received for this cycle, `expected` the
    /// cycle an on-time command answers (`None` before the first estimate). Trips when
    /// `now_ns` is `timeout_ns` or more after the last fresh command.
    pub fn step(
        &mut self,
        now_ns: u64,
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
            self.fresh_ns = now_ns;
        }
        let Some(command) = self.last else {
            return Decision::Waiting;
        };
        if now_ns.saturating_sub(self.fresh_ns) >= self.timeout_ns {
            let new = !self.tripped;
            self.tripped = true;
            return Decision::Tripped { new };
        }
        let answers_newest = expected.is_none_or(|e| command.cycle_answered >= e);
        let late = fresh.is_none() || !answers_newest;
        let cleared = core::mem::take(&mut self.tripped);
        Decision::Apply { command, late, cleared }
    }
}

/// The watchdog's timeout, ns: `cycles` periods of `period_ns`, but at least `min_ms`.
pub fn timeout_ns(cycles: u32, min_ms: f64, period_ns: u64) -> u64 {
    let by_cycles = u64::from(cycles.max(1)).saturating_mul(period_ns.max(1));
    let by_time = min_ms * 1e6;
    let by_time = if by_time.is_finite() && by_time > 0.0 {
        by_time.min(u64::MAX as f64).round() as u64
    } else {
        0
    };
    by_cycles.max(by_time)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_schema::COMMAND_ENABLE;

    /// The tests' period: 1 ms, so cycle k starts at k ms.
    const P: u64 = 1_000_000;

    fn cmd(cycle: u64) -> Option<Command> {
        Some(Command {
            cycle_answered: cycle,
            volts: 1.0,
            flags: COMMAND_ENABLE,
            ..Command::default()
        })
    }

    /// Cycle `k` of the 1 ms grid.
    fn step(w: &mut CommandWatchdog, k: u64, fresh: Option<Command>) -> Decision {
        w.step(k * P, true, fresh, Some(k))
    }

    #[test]
    fn arms_at_the_first_command_not_at_attach() {
        let mut w = CommandWatchdog::new(3 * P);
        for k in 0..100 {
            assert_eq!(step(&mut w, k, None), Decision::Waiting, "cycle {k}");
        }
        assert!(!w.armed());
        let d = step(&mut w, 100, cmd(100));
        assert!(matches!(d, Decision::Apply { late: false, .. }), "{d:?}");
        assert!(w.armed());
    }

    #[test]
    fn late_cycles_are_counted_apart_from_a_trip() {
        let mut w = CommandWatchdog::new(3 * P);
        step(&mut w, 0, cmd(0));
        // Two cycles without a fresh command: the last is held, late, no trip.
        for k in 1..3 {
            let d = step(&mut w, k, None);
            assert!(matches!(d, Decision::Apply { late: true, .. }), "{d:?}");
        }
        // An answer to an older estimate: applied, late.
        let d = step(&mut w, 3, cmd(1));
        assert!(matches!(d, Decision::Apply { late: true, .. }), "{d:?}");
        // Three silent milliseconds trip it, once.
        step(&mut w, 4, None);
        step(&mut w, 5, None);
        assert_eq!(step(&mut w, 6, None), Decision::Tripped { new: true });
        assert_eq!(step(&mut w, 7, None), Decision::Tripped { new: false });
        let d = step(&mut w, 8, cmd(8));
        assert!(matches!(d, Decision::Apply { late: false, cleared: true, .. }), "{d:?}");
    }

    #[test]
    fn it_trips_exactly_when_the_silence_reaches_the_timeout() {
        // 2.5 ms at a 0.1 ms period: the 25th silent cycle trips, the 24th does not.
        let period = 100_000;
        let mut w = CommandWatchdog::new(2_500_000);
        w.step(0, true, cmd(0), Some(0));
        for k in 1..25u64 {
            let d = w.step(k * period, true, None, Some(k));
            assert!(matches!(d, Decision::Apply { late: true, .. }), "{k}: {d:?}");
        }
        assert_eq!(w.step(25 * period, true, None, Some(25)), Decision::Tripped { new: true });
    }

    #[test]
    fn cycles_skipped_by_an_overrun_count_as_silence() {
        // Fresh at 0, the next cycle run is the fifth (four skipped): 5 ms of silence trips
        // a 3 ms watchdog in the first cycle after the gap, unless it brings a command.
        let mut w = CommandWatchdog::new(3 * P);
        step(&mut w, 0, cmd(0));
        assert_eq!(step(&mut w, 5, None), Decision::Tripped { new: true });
        let mut w = CommandWatchdog::new(3 * P);
        step(&mut w, 0, cmd(0));
        let d = step(&mut w, 5, cmd(5));
        assert!(matches!(d, Decision::Apply { late: false, .. }), "{d:?}");
    }

    #[test]
    fn detach_and_zero_disarm() {
        let mut w = CommandWatchdog::new(P);
        step(&mut w, 0, cmd(0));
        assert_eq!(w.step(P, false, None, Some(1)), Decision::NoController);
        assert_eq!(step(&mut w, 2, None), Decision::Waiting);
        step(&mut w, 3, cmd(3));
        let zero = Command { flags: COMMAND_ZERO, ..Command::default() };
        assert_eq!(step(&mut w, 4, Some(zero)), Decision::Waiting);
        assert_eq!(step(&mut w, 5, None), Decision::Waiting);
    }

    #[test]
    fn the_timeout_is_the_longer_of_cycles_and_time() {
        assert_eq!(timeout_ns(3, 2.0, 1_000_000), 3_000_000);
        assert_eq!(timeout_ns(3, 2.0, 100_000), 2_000_000);
        assert_eq!(timeout_ns(3, 0.0, 100_000), 300_000);
        assert_eq!(timeout_ns(0, 0.0, 100_000), 100_000);
        assert_eq!(timeout_ns(3, 2.5, 1_000_000), 3_000_000);
        assert_eq!(timeout_ns(3, 3.5, 1_000_000), 3_500_000);
        // A time that is no number leaves the cycle count alone.
        assert_eq!(timeout_ns(3, f64::INFINITY, 100_000), 300_000);
        assert_eq!(timeout_ns(3, f64::NAN, 100_000), 300_000);
        assert_eq!(timeout_ns(3, -5.0, 100_000), 300_000);
    }
}
