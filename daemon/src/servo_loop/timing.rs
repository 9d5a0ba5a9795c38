//! Timing: wake-up latency, compute time, overruns, the next deadline on the original grid.

use super::{send, ServoLoop};
use crate::device::Device;
use crate::events::Event;
use crate::histogram::LatencyHistogram;
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::{latency_bucket, FLAG_DEADLINE_MISSED, LATENCY_BUCKETS};

/// Wake-up latency and compute time of every cycle (fixed size, allocated at start).
#[derive(Clone, Debug)]
pub(super) struct CycleTiming {
    /// Wake-up latency, 1 µs buckets.
    pub(super) latency: LatencyHistogram,
    /// Compute time, 1 µs buckets.
    pub(super) compute: LatencyHistogram,
    pub(super) latency_sum_ns: u64,
    pub(super) compute_sum_ns: u64,
    /// Wake-up latency in shm-schema's buckets, published with the statistics.
    pub(super) wake_histogram: [u64; LATENCY_BUCKETS],
}

impl CycleTiming {
    pub(super) fn new() -> Self {
        CycleTiming {
            latency: LatencyHistogram::new(),
            compute: LatencyHistogram::new(),
            latency_sum_ns: 0,
            compute_sum_ns: 0,
            wake_histogram: [0; LATENCY_BUCKETS],
        }
    }

    /// One cycle's wake-up latency, ns.
    pub(super) fn record_wake(&mut self, latency_ns: u64) {
        self.latency.record(latency_ns);
        self.latency_sum_ns += latency_ns;
        self.wake_histogram[latency_bucket(latency_ns as i64)] += 1;
    }

    /// One cycle's compute time, ns.
    pub(super) fn record_compute(&mut self, compute_ns: u64) {
        self.compute.record(compute_ns);
        self.compute_sum_ns += compute_ns;
    }
}

/// Deadlines passed when a cycle finishes at `done` and the next one is due at
/// `next_deadline`: the loop skips them (it stays on the original grid, never catches up).
fn missed_deadlines(done: u64, next_deadline: u64, period_ns: u64) -> u64 {
    if done > next_deadline {
        (done - next_deadline) / period_ns + 1
    } else {
        0
    }
}

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// Compute time, overruns, statistics; picks the next deadline on the original grid.
    pub(super) fn account(&mut self, cycle: u64, wake: u64) {
        self.counters.cycles += 1;
        let done = self.timer.now_ns();
        let compute = done.saturating_sub(wake);
        self.timing.record_compute(compute);
        let next_deadline = self.start_ns + (cycle + 1) * self.s.period_ns;
        let missed = missed_deadlines(done, next_deadline, self.s.period_ns);
        if missed > 0 {
            self.counters.overruns += missed;
            self.pending_flags |= FLAG_DEADLINE_MISSED;
            send(&self.events, &mut self.counters, Event::Overrun { cycle, missed });
        }
        self.next_cycle = cycle + 1 + missed;
        if self.counters.cycles.is_multiple_of(u64::from(self.s.stats_every)) {
            self.publish_stats();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cycle_done_by_the_next_deadline_misses_none() {
        assert_eq!(missed_deadlines(900, 1000, 1000), 0);
        assert_eq!(missed_deadlines(1000, 1000, 1000), 0);
    }

    #[test]
    fn a_late_cycle_skips_every_deadline_it_passed() {
        assert_eq!(missed_deadlines(1001, 1000, 1000), 1);
        assert_eq!(missed_deadlines(2000, 1000, 1000), 2);
        assert_eq!(missed_deadlines(3500, 1000, 1000), 3);
    }

    #[test]
    fn the_timing_sums_and_buckets_every_wake_up() {
        let mut t = CycleTiming::new();
        for ns in [1_000, 3_000] {
            t.record_wake(ns);
        }
        t.record_compute(5_000);
        assert_eq!(t.latency.count(), 2);
        assert_eq!(t.latency_sum_ns, 4_000);
        assert_eq!(t.wake_histogram.iter().sum::<u64>(), 2);
        assert_eq!((t.compute.max_ns(), t.compute_sum_ns), (5_000, 5_000));
    }
}
