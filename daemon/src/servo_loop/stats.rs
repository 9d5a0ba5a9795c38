//! The loop's counters and the statistics published every `loop.stats_every` cycles.

use super::{send, ServoLoop};
use crate::device::Device;
use crate::events::{Event, StatsSummary};
use crate::publisher::Publisher;
use crate::timer::Timer;
use shm_schema::Stats;

/// Counters of the loop's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Cycles run.
    pub cycles: u64,
    /// Deadlines missed.
    pub overruns: u64,
    /// Cycles with a device error.
    pub device_errors: u64,
    /// Successful reconnects.
    pub reconnects: u64,
    /// Cycles with the watchdog tripped.
    pub watchdog_cycles: u64,
    /// Times the watchdog tripped.
    pub watchdog_trips: u64,
    /// Cycles whose command was late (held, or answering an older estimate), not tripped.
    pub commands_late: u64,
    /// Cycles whose command answered the same cycle's estimate (same-cycle mode).
    pub commands_same_cycle: u64,
    /// Cycles with lost stamps.
    pub lost_stamp_cycles: u64,
    /// Glitches.
    pub glitches: u64,
    /// Failed publishes.
    pub publish_errors: u64,
    /// Events dropped because the housekeeping queue was full.
    pub events_dropped: u64,
}

impl<D: Device, P: Publisher, T: Timer> ServoLoop<D, P, T> {
    /// The statistics so far.
    pub fn stats(&self) -> Stats {
        let c = &self.counters;
        let t = &self.timing;
        let n = c.cycles.max(1) as f64;
        let mut stats = Stats {
            sequence: self.stats_sequence,
            cycles: c.cycles,
            overruns: c.overruns,
            device_errors: c.device_errors,
            reconnects: c.reconnects,
            watchdog_trips: c.watchdog_trips,
            commands_late: c.commands_late,
            commands_same_cycle: c.commands_same_cycle,
            watchdog_cycles: c.watchdog_cycles,
            command_deadline_ns: if self.s.same_cycle { self.s.command_deadline_ns } else { 0 },
            time_stuck_cycles: self.time_stuck.cycles,
            time_stuck_episodes: self.time_stuck.episodes,
            nonfinite_cycles: self.not_finite.cycles,
            glitches: c.glitches,
            lost_stamp_cycles: c.lost_stamp_cycles,
            wake_latency_min_ns: t.latency.min_ns() as i64,
            wake_latency_max_ns: t.latency.max_ns() as i64,
            wake_latency_mean_ns: t.latency_sum_ns as f64 / n,
            compute_max_ns: t.compute.max_ns(),
            compute_mean_ns: t.compute_sum_ns as f64 / n,
            rate_hz: 1e9 / self.s.period_ns as f64,
            uptime_ns: self.timer.now_ns().saturating_sub(self.start_ns),
            controllers: u32::from(self.publisher.controller_attached()),
            estimate_subscribers: self.publisher.estimate_subscribers(),
            raw_subscribers: self.publisher.raw_subscribers(),
            relay_lost: u32::try_from(self.publisher.relay_lost()).unwrap_or(u32::MAX),
            rt_obtained: u8::from(self.rt_flags == 0),
            _reserved: [0; 3],
            wake_latency_histogram: t.wake_histogram,
            ..Stats::ZERO
        };
        if let Some(r) = &self.record {
            r.fill(&mut stats);
        }
        stats
    }

    pub(super) fn publish_stats(&mut self) {
        let stats = self.stats();
        if self.publisher.publish_stats(&stats).is_err() {
            self.counters.publish_errors += 1;
        }
        self.stats_sequence += 1;
        send(&self.events, &mut self.counters, Event::Stats(StatsSummary::from(&stats)));
    }
}

#[cfg(test)]
mod tests {
    use crate::servo_loop::fake::test_loop;
    use crate::servo_loop::LoopSettings;

    #[test]
    fn statistics_are_published_every_stats_every_cycles() {
        let s = LoopSettings { stats_every: 2, ..LoopSettings::default() };
        let mut servo = test_loop(s, None);
        for _ in 0..5 {
            servo.run_cycle();
        }
        let published: Vec<_> = servo.publisher().stats().copied().collect();
        assert_eq!(published.len(), 2);
        assert_eq!((published[0].sequence, published[0].cycles), (0, 2));
        assert_eq!((published[1].sequence, published[1].cycles), (1, 4));
        let now = servo.stats();
        assert_eq!(now.cycles, 5);
        assert_eq!(now.rate_hz, 1000.0);
        assert_eq!(now.controllers, 0);
        // Virtual time: every wake-up is on time.
        assert_eq!(now.wake_latency_max_ns, 0);
        assert_eq!(now.overruns, 0);
    }

    #[test]
    fn the_statistics_carry_the_relays_losses_saturated() {
        let mut servo = test_loop(LoopSettings::default(), None);
        servo.run_cycle();
        assert_eq!(servo.stats().relay_lost, 0);
        servo.publisher_mut().set_relay_lost(7);
        assert_eq!(servo.stats().relay_lost, 7);
        servo.publisher_mut().set_relay_lost(u64::MAX);
        assert_eq!(servo.stats().relay_lost, u32::MAX);
    }
}
