//! A fixed-size latency histogram: 1 µs buckets up to 10 ms, then one overflow bucket.

/// Buckets of 1 µs below [`LatencyHistogram::RANGE_US`] µs.
#[derive(Clone, Debug)]
pub struct LatencyHistogram {
    buckets: Box<[u64; LatencyHistogram::RANGE_US + 1]>,
    count: u64,
    min_ns: u64,
    max_ns: u64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram::new()
    }
}

impl LatencyHistogram {
    /// Range of the 1 µs buckets, µs.
    pub const RANGE_US: usize = 10_000;

    /// An empty histogram (allocated once, here).
    pub fn new() -> Self {
        LatencyHistogram {
            buckets: Box::new([0; Self::RANGE_US + 1]),
            count: 0,
            min_ns: u64::MAX,
            max_ns: 0,
        }
    }

    /// Records one value, ns.
    pub fn record(&mut self, ns: u64) {
        let bucket = ((ns / 1000) as usize).min(Self::RANGE_US);
        self.buckets[bucket] += 1;
        self.count += 1;
        self.min_ns = self.min_ns.min(ns);
        self.max_ns = self.max_ns.max(ns);
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Smallest value, ns (0 when empty).
    pub fn min_ns(&self) -> u64 {
        if self.count == 0 {
            0
        } else {
            self.min_ns
        }
    }

    /// Largest value, ns.
    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }

    /// The `q`-quantile (0 ≤ q ≤ 1), ns: the upper edge of its bucket, at most the maximum.
    pub fn quantile_ns(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (us, &n) in self.buckets.iter().enumerate() {
            seen += n;
            if seen >= rank && us == Self::RANGE_US {
                return self.max_ns;
            }
            if seen >= rank {
                return ((us as u64 + 1) * 1000).min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// Minimum, median, 99th and 99.9th percentile and maximum, ns.
    pub fn summary(&self) -> [u64; 5] {
        [
            self.min_ns(),
            self.quantile_ns(0.5),
            self.quantile_ns(0.99),
            self.quantile_ns(0.999),
            self.max_ns,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_come_from_the_buckets() {
        let mut h = LatencyHistogram::new();
        for us in 0..100u64 {
            h.record(us * 1000 + 500);
        }
        assert_eq!(h.count(), 100);
        assert_eq!(h.min_ns(), 500);
        assert_eq!(h.quantile_ns(0.5), 50_000);
        assert_eq!(h.quantile_ns(1.0), 99_500);
        h.record(50_000_000);
        assert_eq!(h.max_ns(), 50_000_000);
        assert_eq!(h.quantile_ns(1.0), 50_000_000);
    }
}
