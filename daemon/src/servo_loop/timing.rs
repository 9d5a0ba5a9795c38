//! Timing: wake-up latency, compute time, overruns, the next deadline on the original grid.

use super::{send, ServoLoop};
use crate::device::Device;
use crate::events::Event;
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::FLAG_DEADLINE_MISSED;

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// Compute time, overruns, statistics; picks the next deadline on the original grid.
    pub(super) fn account(&mut self, cycle: u64, wake: u64) {
        self.counters.cycles += 1;
        let done = self.timer.now_ns();
        let compute = done.saturating_sub(wake);
        self.compute.record(compute);
        self.compute_sum_ns += compute;
        let next_deadline = self.start_ns + (cycle + 1) * self.s.period_ns;
        let missed = if done > next_deadline {
            (done - next_deadline) / self.s.period_ns + 1
        } else {
            0
        };
        if missed > 0 {
            self.counters.overruns += missed;
            self.pending_flags |= FLAG_DEADLINE_MISSED;
            send(
                &self.events,
                &mut self.counters,
                Event::Overrun { cycle, missed },
            );
        }
        self.next_cycle = cycle + 1 + missed;
        if self
            .counters
            .cycles
            .is_multiple_of(u64::from(self.s.stats_every))
        {
            self.publish_stats();
        }
    }
}
