//! One monotonic time line across device clock restarts.

/// Maps device ticks onto the recording's time line. A device that reconnects may restart its
/// clock (the vendor backend does): the recording continues from where it was, advanced by
/// the host's clock across the outage, so `t` never decreases and no row has to be dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TimeLine {
    /// Added to every device time.
    offset: u64,
    /// The last freeze, (device ticks, host ns), if any.
    last: Option<(u64, u64)>,
    /// Clock restarts seen.
    restarts: u64,
}

impl TimeLine {
    /// A time line that has seen nothing: device time is recording time.
    pub const fn new() -> Self {
        Self { offset: 0, last: None, restarts: 0 }
    }

    /// Takes the freeze at device time `ticks` (host time `host_ns`, the host clock running at
    /// `clock_hz` device ticks per second) and says whether the device clock went back (a
    /// restart): then the offset moves so that this freeze lies after the previous one by the
    /// host time that passed.
    pub fn freeze(&mut self, ticks: u64, host_ns: u64, clock_hz: f64) -> bool {
        let restarted = match self.last {
            Some((last_ticks, last_ns)) if ticks < last_ticks => {
                let elapsed_ns = host_ns.saturating_sub(last_ns);
                // Whole ticks; a host clock that did not advance still gives one tick.
                let elapsed = ((elapsed_ns as f64) * clock_hz / 1e9).max(1.0) as u64;
                let target = (last_ticks + self.offset).saturating_add(elapsed);
                self.offset = target.saturating_sub(ticks);
                self.restarts += 1;
                true
            }
            _ => false,
        };
        self.last = Some((ticks, host_ns));
        restarted
    }

    /// Device ticks on the recording's time line.
    pub fn map(&self, ticks: u64) -> u64 {
        ticks.saturating_add(self.offset)
    }

    /// Device clock restarts seen so far.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clock_restart_continues_the_line_by_the_host_time_between() {
        let mut line = TimeLine::new();
        assert!(!line.freeze(1_000, 0, 20e6));
        assert!(!line.freeze(21_000, 1_000_000, 20e6));
        assert_eq!(line.map(21_000), 21_000);
        // 0.5 s later by the host, the device clock restarted at 40.
        assert!(line.freeze(40, 501_000_000, 20e6));
        assert_eq!(line.map(40), 21_000 + 10_000_000);
        assert_eq!(line.restarts(), 1);
        assert!(!line.freeze(20_040, 502_000_000, 20e6));
        assert_eq!(line.map(20_040), 21_000 + 10_020_000);
    }
}
