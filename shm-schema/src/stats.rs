//! The daemon's running statistics.

use core::mem::{align_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

/// [`Stats::record_state`]: the daemon records nothing (no `[record]`).
pub const RECORD_OFF: u32 = 0;
/// [`Stats::record_state`]: the daemon's `[record]` is writing.
pub const RECORD_ACTIVE: u32 = 1;
/// [`Stats::record_state`]: the daemon's `[record]` stopped after an error (the figures are
/// those at the stop).
pub const RECORD_STOPPED: u32 = 2;

/// Buckets of [`Stats::wake_latency_histogram`].
pub const LATENCY_BUCKETS: usize = 64;

/// Lower edge of latency bucket `k`, ns.
///
/// Bucket 0 holds everything below 256 ns (early wake-ups, negative latencies, included).
/// Buckets 1..=63 are log-spaced, four per octave: bucket `k` starts at
/// `64 ns · 2^o · (4 + s)` with `o = (k − 1) / 4`, `s = (k − 1) % 4`, so 256, 320, 384, 448,
/// 512, 640, ... ns, and ends where bucket `k + 1` starts. Bucket 63 starts at 12 582 912 ns
/// (12.6 ms) and is open above. `k` outside 0..64 gives `u64::MAX`.
pub const fn latency_bucket_lower_ns(k: usize) -> u64 {
    match k {
        0 => 0,
        1..LATENCY_BUCKETS => {
            let o = (k - 1) / 4;
            let s = (k - 1) % 4;
            (64u64 << o) * (4 + s as u64)
        }
        _ => u64::MAX,
    }
}

/// The bucket of [`Stats::wake_latency_histogram`] a latency of `ns` falls in (see
/// [`latency_bucket_lower_ns`] for the edges). Constant time, no allocation.
pub const fn latency_bucket(ns: i64) -> usize {
    if ns < 256 {
        return 0;
    }
    let v = (ns as u64) / 64; // >= 4
    let o = v.ilog2() - 2;
    let s = (v >> o) - 4; // 0..4
    let k = 1 + 4 * o as usize + s as usize;
    if k < LATENCY_BUCKETS {
        k
    } else {
        LATENCY_BUCKETS - 1
    }
}

/// The daemon's statistics since it started, published on [`Service::Stats`](crate::Service::Stats)
/// every N cycles (configured in the daemon).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("stampd::Stats::v3")]
pub struct Stats {
    /// Stats samples published by this daemon run, from 0.
    pub sequence: u64,
    /// Cycles run.
    pub cycles: u64,
    /// Deadlines missed (overruns).
    pub overruns: u64,
    /// Cycles with a device error.
    pub device_errors: u64,
    /// Successful device reconnects.
    pub reconnects: u64,
    /// Times the command watchdog tripped.
    pub watchdog_trips: u64,
    /// Glitches (impossible count jumps) seen.
    pub glitches: u64,
    /// Cycles in which the device lost stamps.
    pub lost_stamp_cycles: u64,
    /// Smallest wake-up latency, ns.
    pub wake_latency_min_ns: i64,
    /// Largest wake-up latency, ns.
    pub wake_latency_max_ns: i64,
    /// Mean wake-up latency, ns.
    pub wake_latency_mean_ns: f64,
    /// Largest compute time of a cycle (wake to published), ns.
    pub compute_max_ns: u64,
    /// Mean compute time of a cycle, ns.
    pub compute_mean_ns: f64,
    /// The configured servo rate, Hz.
    pub rate_hz: f64,
    /// Time since the loop started, ns.
    pub uptime_ns: u64,
    /// Connected controllers (command publishers): 0 or 1.
    pub controllers: u32,
    /// Connected estimate subscribers.
    pub estimate_subscribers: u32,
    /// Connected raw subscribers (loggers).
    pub raw_subscribers: u32,
    /// 1 when real-time scheduling was obtained, 0 when running best effort.
    pub rt_obtained: u8,
    /// Zero.
    pub _reserved: [u8; 3],
    /// Wake-up latency histogram: cycles per bucket, edges as in [`latency_bucket_lower_ns`].
    pub wake_latency_histogram: [u64; LATENCY_BUCKETS],
    /// Cycles whose command was late: no answer to the newest estimate had arrived in time,
    /// so an older command was held or applied (counted apart from watchdog trips).
    pub commands_late: u64,
    /// Cycles whose command answered the estimate of the same cycle (same-cycle mode).
    pub commands_same_cycle: u64,
    /// Cycles with the DAC forced to 0 V by the tripped watchdog.
    pub watchdog_cycles: u64,
    /// Same-cycle command mode: the command deadline's length, ns: each cycle's deadline is
    /// this long after its estimate's publication, never later than the cycle's start plus
    /// the period less this length (0: next-cycle mode).
    pub command_deadline_ns: u64,
    /// Cycles whose freeze time did not advance (a stuck system-time register).
    pub time_stuck_cycles: u64,
    /// Episodes of a stuck system-time register (each counted once).
    pub time_stuck_episodes: u64,
    /// Cycles whose estimate was not finite and was replaced by the count.
    pub nonfinite_cycles: u64,
    /// The daemon's own recording (`[record]`): [`RECORD_OFF`], [`RECORD_ACTIVE`] or
    /// [`RECORD_STOPPED`]. The `record_*` figures below are its recorder's, as written by the
    /// housekeeping thread (they trail the loop by the event queue).
    pub record_state: u32,
    /// Estimates the daemon's relay could not hand on to the clients it serves (every client
    /// but the controller and the loggers) since start: gaps when it fell more than its queue
    /// behind, and failed republishes; those clients see each as a gap in `sequence`.
    /// Saturates at `u32::MAX`. (Was `_reserved_record`, zero: a daemon from before it
    /// reports 0; the layout and the type name are unchanged.)
    pub relay_lost: u32,
    /// Rows written to the recording's `cycles.csv`.
    pub record_cycles: u64,
    /// Cycles the recording does not have (device errors, overruns, cycles the loop could
    /// not hand to the recorder), each inside a gap the recording reports.
    pub record_lost_cycles: u64,
    /// Recorded cycles in which channel 1 lost transitions (the next edge is marked `gap`).
    pub record_lost_transition_cycles: u64,
    /// Rows (cycles, edges, analog, truth) that could not be written: counted, never silent.
    pub record_refused_rows: u64,
}

const _: () = assert!(size_of::<Stats>() == 744);
const _: () = assert!(align_of::<Stats>() == 8);

impl Stats {
    /// All zero.
    pub const ZERO: Stats = Stats {
        sequence: 0,
        cycles: 0,
        overruns: 0,
        device_errors: 0,
        reconnects: 0,
        watchdog_trips: 0,
        glitches: 0,
        lost_stamp_cycles: 0,
        wake_latency_min_ns: 0,
        wake_latency_max_ns: 0,
        wake_latency_mean_ns: 0.0,
        compute_max_ns: 0,
        compute_mean_ns: 0.0,
        rate_hz: 0.0,
        uptime_ns: 0,
        controllers: 0,
        estimate_subscribers: 0,
        raw_subscribers: 0,
        rt_obtained: 0,
        _reserved: [0; 3],
        wake_latency_histogram: [0; LATENCY_BUCKETS],
        commands_late: 0,
        commands_same_cycle: 0,
        watchdog_cycles: 0,
        command_deadline_ns: 0,
        time_stuck_cycles: 0,
        time_stuck_episodes: 0,
        nonfinite_cycles: 0,
        record_state: RECORD_OFF,
        relay_lost: 0,
        record_cycles: 0,
        record_lost_cycles: 0,
        record_lost_transition_cycles: 0,
        record_refused_rows: 0,
    };
}

impl Default for Stats {
    fn default() -> Self {
        Stats::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_increase_and_match_the_documented_values() {
        let expected = [0, 256, 320, 384, 448, 512, 640, 768, 896, 1024];
        for (k, e) in expected.iter().enumerate() {
            assert_eq!(latency_bucket_lower_ns(k), *e, "bucket {k}");
        }
        assert_eq!(latency_bucket_lower_ns(63), 12_582_912);
        assert_eq!(latency_bucket_lower_ns(64), u64::MAX);
        for k in 1..LATENCY_BUCKETS {
            assert!(latency_bucket_lower_ns(k) > latency_bucket_lower_ns(k - 1));
        }
    }

    #[test]
    fn every_latency_falls_between_its_bucket_edges() {
        assert_eq!(latency_bucket(i64::MIN), 0);
        assert_eq!(latency_bucket(-5), 0);
        assert_eq!(latency_bucket(255), 0);
        assert_eq!(latency_bucket(i64::MAX), LATENCY_BUCKETS - 1);
        for k in 0..LATENCY_BUCKETS {
            let lo = latency_bucket_lower_ns(k);
            assert_eq!(latency_bucket(lo as i64), k, "lower edge of {k}");
            if k + 1 < LATENCY_BUCKETS {
                let hi = latency_bucket_lower_ns(k + 1);
                assert_eq!(latency_bucket(hi as i64 - 1), k, "just below the edge of {}", k + 1);
                assert_eq!(latency_bucket(((lo + hi) / 2) as i64), k, "middle of {k}");
            }
        }
    }
}
