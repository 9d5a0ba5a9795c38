//! The daemon's wake-up histogram ([`Stats::wake_latency_histogram`], four buckets per
//! octave) read as percentiles: over the whole run, or over a window between two
//! statistics samples (what `stampctl status --compare-cyclictest` puts beside cyclictest).

use shm_schema::{latency_bucket_lower_ns, Stats, LATENCY_BUCKETS};

use crate::cyclictest::Percentiles;

/// p50, p99 and p99.9 of the daemon's wake-up histogram since it started, ns: the upper
/// edge of the bucket each falls in (a bucket is a quarter octave, so within 19 %), never
/// above the maximum.
pub fn run_percentiles(s: &Stats) -> [u64; 3] {
    let max = s.wake_latency_max_ns.max(0) as u64;
    let p = percentiles(&s.wake_latency_histogram, max);
    [p.p50_ns, p.p99_ns, p.p999_ns]
}

/// The wake-ups between two statistics samples of one daemon run (`after` published later
/// than `before`): p50, p99, p99.9 as in [`run_percentiles`]; the maximum is the run's
/// maximum when it rose in the window, otherwise the upper edge of the highest bucket that
/// gained a wake-up (capped at the run's maximum).
pub fn window(before: &Stats, after: &Stats) -> Percentiles {
    let mut h = [0u64; LATENCY_BUCKETS];
    for (k, slot) in h.iter_mut().enumerate() {
        *slot = after.wake_latency_histogram[k].saturating_sub(before.wake_latency_histogram[k]);
    }
    let run_max = after.wake_latency_max_ns.max(0) as u64;
    let max = if after.wake_latency_max_ns > before.wake_latency_max_ns {
        run_max
    } else {
        h.iter().rposition(|&c| c > 0).map_or(0, |k| upper_edge(k, run_max))
    };
    percentiles(&h, max)
}

/// p50, p99, p99.9 of histogram `h` (upper bucket edges, capped at `max`), `max` and the
/// count.
fn percentiles(h: &[u64; LATENCY_BUCKETS], max: u64) -> Percentiles {
    let n: u64 = h.iter().sum();
    let [p50_ns, p99_ns, p999_ns] = [0.5, 0.99, 0.999].map(|q| {
        if n == 0 {
            return 0;
        }
        let rank = ((q * n as f64).ceil() as u64).clamp(1, n);
        let mut seen = 0;
        for (k, c) in h.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return upper_edge(k, max);
            }
        }
        max
    });
    Percentiles { p50_ns, p99_ns, p999_ns, max_ns: if n == 0 { 0 } else { max }, count: n }
}

/// The upper edge of bucket `k`, ns, never above `max` (the last bucket is open above).
fn upper_edge(k: usize, max: u64) -> u64 {
    let upper = if k + 1 < LATENCY_BUCKETS { latency_bucket_lower_ns(k + 1) } else { max };
    upper.min(max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_schema::latency_bucket;

    #[test]
    fn percentiles_come_from_the_histogram_and_stay_below_the_maximum() {
        let mut s = Stats::ZERO;
        // 90 wake-ups in [20480, 24576) ns, 9 in [81920, 98304), 1 at 5 ms.
        s.wake_latency_histogram[latency_bucket(21_000)] = 90;
        s.wake_latency_histogram[latency_bucket(90_000)] = 9;
        s.wake_latency_histogram[latency_bucket(5_000_000)] = 1;
        s.wake_latency_max_ns = 5_000_000;
        let [p50, p99, p999] = run_percentiles(&s);
        assert_eq!(p50, latency_bucket_lower_ns(latency_bucket(21_000) + 1));
        assert_eq!(p99, latency_bucket_lower_ns(latency_bucket(90_000) + 1));
        assert_eq!(p999, 5_000_000);
        assert_eq!(run_percentiles(&Stats::ZERO), [0, 0, 0]);
    }

    #[test]
    fn a_window_counts_only_the_wake_ups_between_the_two_samples() {
        let mut before = Stats::ZERO;
        // Before the window: 1000 slow wake-ups and the run's maximum, 5 ms.
        before.wake_latency_histogram[latency_bucket(90_000)] = 1000;
        before.wake_latency_histogram[latency_bucket(5_000_000)] = 1;
        before.wake_latency_max_ns = 5_000_000;
        let mut after = before;
        // In the window: 99 fast ones and 1 at 40 µs.
        after.wake_latency_histogram[latency_bucket(2_000)] += 99;
        after.wake_latency_histogram[latency_bucket(40_000)] += 1;
        let w = window(&before, &after);
        assert_eq!(w.count, 100);
        assert_eq!(w.p50_ns, latency_bucket_lower_ns(latency_bucket(2_000) + 1));
        assert_eq!(w.p99_ns, w.p50_ns);
        // The 5 ms maximum was before the window: the window's is its highest bucket's edge.
        assert_eq!(w.max_ns, latency_bucket_lower_ns(latency_bucket(40_000) + 1));
        assert_eq!(w.p999_ns, w.max_ns);
        // A maximum that rose in the window is the window's.
        after.wake_latency_max_ns = 7_000_000;
        after.wake_latency_histogram[latency_bucket(7_000_000)] += 1;
        assert_eq!(window(&before, &after).max_ns, 7_000_000);
        // Nothing in the window: all zero.
        assert_eq!(window(&before, &before).count, 0);
        assert_eq!(window(&before, &before).max_ns, 0);
    }
}
