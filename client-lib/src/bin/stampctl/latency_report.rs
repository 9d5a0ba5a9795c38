//! The histograms of a latency run and how they are reported: text, JSON, CSV.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use hdrhistogram::Histogram;

/// Largest latency recorded, ns (10 s); larger values are recorded as this.
const MAX_NS: u64 = 10_000_000_000;

/// The four measurements, by their JSON key.
pub const KEYS: [&str; 4] = ["wakeup", "ipc_spin", "ipc_event", "round_trip"];

/// The histograms of one run, indexed like [`KEYS`].
#[derive(Debug)]
pub struct Latencies {
    /// One histogram per key, ns, 3 significant digits.
    pub hists: [Histogram<u64>; 4],
    /// Values below 0 recorded as 0 (a sample time after the receive time: clock skew).
    pub negative: [u64; 4],
}

/// Index of [`KEYS`].
#[derive(Debug, Clone, Copy)]
pub enum Metric {
    /// The daemon's wake-up latency (from the samples).
    Wakeup = 0,
    /// Publish to receive, spinning.
    IpcSpin = 1,
    /// Publish to receive, blocked on the event.
    IpcEvent = 2,
    /// Estimate of cycle k published to the freeze of the cycle that applied its command.
    RoundTrip = 3,
}

impl Latencies {
    /// Empty histograms (allocated here, never while recording).
    pub fn new() -> anyhow::Result<Self> {
        let h = || Histogram::<u64>::new_with_bounds(1, MAX_NS, 3).context("creating a histogram");
        Ok(Latencies { hists: [h()?, h()?, h()?, h()?], negative: [0; 4] })
    }

    /// Records one value (no allocation: the histogram does not resize).
    pub fn record(&mut self, metric: Metric, ns: i64) {
        let i = metric as usize;
        if ns < 0 {
            self.negative[i] += 1;
        }
        self.hists[i].saturating_record(ns.max(0) as u64);
    }

    /// The summary of one histogram.
    pub fn summary(&self, i: usize) -> Summary {
        let h = &self.hists[i];
        let empty = h.is_empty();
        let q = |p: f64| if empty { 0 } else { h.value_at_quantile(p) };
        Summary {
            count: h.len(),
            min: if empty { 0 } else { h.min() },
            p50: q(0.5),
            p90: q(0.9),
            p99: q(0.99),
            p999: q(0.999),
            max: if empty { 0 } else { h.max() },
        }
    }

    /// The JSON of `--json`: each key with min, percentiles, max and count, in ns.
    pub fn json(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut map = serde_json::Map::new();
        for (i, key) in KEYS.iter().enumerate() {
            let s = self.summary(i);
            map.insert(
                (*key).to_string(),
                serde_json::json!({
                    "min_ns": s.min, "p50_ns": s.p50, "p90_ns": s.p90, "p99_ns": s.p99,
                    "p999_ns": s.p999, "max_ns": s.max, "count": s.count,
                }),
            );
        }
        map
    }

    /// A text table.
    pub fn print(&self) {
        println!(
            "{:<12} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}   (µs)",
            "", "count", "min", "p50", "p90", "p99", "p99.9", "max"
        );
        for (i, key) in KEYS.iter().enumerate() {
            let s = self.summary(i);
            let us = |v: u64| v as f64 / 1000.0;
            println!(
                "{key:<12} {:>9} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
                s.count,
                us(s.min),
                us(s.p50),
                us(s.p90),
                us(s.p99),
                us(s.p999),
                us(s.max)
            );
        }
    }

    /// Writes the histograms, one row per non-empty bucket:
    /// `metric,lower_ns,upper_ns,count`, and the summaries to `<stem>_summary.csv`.
    pub fn write_csv(&self, path: &Path) -> anyhow::Result<()> {
        let open = |p: &Path| {
            std::fs::File::create(p)
                .map(std::io::BufWriter::new)
                .with_context(|| format!("creating {}", p.display()))
        };
        let mut f = open(path)?;
        writeln!(f, "metric,lower_ns,upper_ns,count")?;
        for (i, key) in KEYS.iter().enumerate() {
            let h = &self.hists[i];
            for v in h.iter_recorded() {
                let value = v.value_iterated_to();
                let lower = h.lowest_equivalent(value);
                writeln!(f, "{key},{lower},{value},{}", v.count_at_value())?;
            }
        }
        f.flush()?;
        let summary_path = path.with_file_name(format!(
            "{}_summary.csv",
            path.file_stem().and_then(|s| s.to_str()).unwrap_or("latency")
        ));
        let mut s = open(&summary_path)?;
        writeln!(s, "metric,count,min_ns,p50_ns,p90_ns,p99_ns,p999_ns,max_ns")?;
        for (i, key) in KEYS.iter().enumerate() {
            let m = self.summary(i);
            writeln!(
                s,
                "{key},{},{},{},{},{},{},{}",
                m.count, m.min, m.p50, m.p90, m.p99, m.p999, m.max
            )?;
        }
        s.flush()?;
        Ok(())
    }
}

/// One histogram's summary, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    /// Values recorded.
    pub count: u64,
    /// Smallest.
    pub min: u64,
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest.
    pub max: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summaries_are_ordered_and_count_what_was_recorded() {
        let mut l = Latencies::new().unwrap();
        for v in 1..=1000 {
            l.record(Metric::Wakeup, v * 1000);
        }
        l.record(Metric::IpcSpin, -5);
        let s = l.summary(0);
        assert_eq!(s.count, 1000);
        assert!(
            s.min <= s.p50
                && s.p50 <= s.p90
                && s.p90 <= s.p99
                && s.p99 <= s.p999
                && s.p999 <= s.max
        );
        assert!((s.p50 as i64 - 500_000).abs() < 1000, "{s:?}");
        assert_eq!(l.negative[1], 1);
        assert_eq!(l.summary(1).count, 1);
        assert_eq!(l.summary(3).count, 0);
    }
}
