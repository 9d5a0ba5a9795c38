//! rt-tests' `cyclictest`, run beside a latency run at the same interval, priority and CPU,
//! with its histogram (`-h`): the machine's own wake-up distribution, to judge the
//! daemon's percentile by percentile.

use std::process::{Child, Command, Stdio};

use anyhow::Context;

/// cyclictest's histogram range, µs (latencies above land in its overflow count; their
/// maximum is still reported).
pub const HISTOGRAM_US: u64 = 20_000;

/// A running cyclictest.
#[derive(Debug)]
pub struct Cyclictest {
    child: Child,
}

/// cyclictest's distribution: counts per 1 µs bucket, overflows, extremes.
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution {
    /// `buckets[k]`: wake-ups with a latency of `k` µs (rounded down).
    pub buckets: Vec<u64>,
    /// Wake-ups beyond the histogram.
    pub overflows: u64,
    /// Smallest latency, µs.
    pub min_us: u64,
    /// Mean latency, µs.
    pub avg_us: u64,
    /// Largest latency, µs.
    pub max_us: u64,
}

/// The percentiles compared, ns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percentiles {
    /// Median.
    pub p50_ns: u64,
    /// 99th percentile.
    pub p99_ns: u64,
    /// 99.9th percentile.
    pub p999_ns: u64,
    /// Largest.
    pub max_ns: u64,
    /// Wake-ups.
    pub count: u64,
}

impl Percentiles {
    /// The four values with their JSON keys.
    pub fn values(&self) -> [(&'static str, u64); 4] {
        [
            ("p50_ns", self.p50_ns),
            ("p99_ns", self.p99_ns),
            ("p999_ns", self.p999_ns),
            ("max_ns", self.max_ns),
        ]
    }

    /// As JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "p50_ns": self.p50_ns, "p99_ns": self.p99_ns, "p999_ns": self.p999_ns,
            "max_ns": self.max_ns, "count": self.count,
        })
    }

    /// `self / other` for each value (`null` where `other` is 0), and the counts' ratio.
    pub fn ratios(&self, other: &Percentiles) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        for ((key, a), (_, b)) in self.values().into_iter().zip(other.values()) {
            let r = (b > 0).then(|| a as f64 / b as f64);
            map.insert(key.into(), r.into());
        }
        let r = (other.count > 0).then(|| self.count as f64 / other.count as f64);
        map.insert("count".into(), r.into());
        serde_json::Value::Object(map)
    }
}

impl Distribution {
    /// Wake-ups counted.
    pub fn count(&self) -> u64 {
        self.buckets.iter().sum::<u64>() + self.overflows
    }

    /// The `q` quantile, ns (µs resolution; in the overflow: the maximum).
    pub fn quantile_ns(&self, q: f64) -> u64 {
        let n = self.count();
        if n == 0 {
            return 0;
        }
        // The same rank rule as hdrhistogram's: the smallest value with at least q·n below.
        let rank = ((q * n as f64).ceil() as u64).clamp(1, n);
        let mut seen = 0;
        for (us, c) in self.buckets.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return us as u64 * 1000;
            }
        }
        self.max_us * 1000
    }

    /// The percentiles with cyclictest's own minimum and mean, and its overflows, as JSON.
    pub fn json(&self) -> serde_json::Value {
        let mut j = self.percentiles().json();
        j["min_ns"] = (self.min_us * 1000).into();
        j["avg_ns"] = (self.avg_us * 1000).into();
        j["overflows"] = self.overflows.into();
        j
    }

    /// p50, p99, p99.9, max and count.
    pub fn percentiles(&self) -> Percentiles {
        Percentiles {
            p50_ns: self.quantile_ns(0.5),
            p99_ns: self.quantile_ns(0.99),
            p999_ns: self.quantile_ns(0.999),
            max_ns: self.max_us * 1000,
            count: self.count(),
        }
    }
}

impl Cyclictest {
    /// Starts `cyclictest` for `loops` wake-ups every `interval_us` at `priority`, on `cpu`
    /// when given, with its histogram; `None` when it is not installed.
    pub fn start(
        interval_us: u64,
        priority: u8,
        cpu: Option<u32>,
        loops: u64,
    ) -> anyhow::Result<Option<Self>> {
        let mut cmd = Command::new("cyclictest");
        cmd.args(["-q", "-m"])
            .arg(format!("-i{interval_us}"))
            .arg(format!("-p{priority}"))
            .arg(format!("-l{loops}"))
            .arg(format!("-h{HISTOGRAM_US}"));
        if let Some(cpu) = cpu {
            cmd.arg(format!("-a{cpu}"));
        }
        cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
        match cmd.spawn() {
            Ok(child) => Ok(Some(Cyclictest { child })),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e).context("starting cyclictest"),
        }
    }

    /// Waits for it and parses its histogram.
    pub fn finish(self) -> anyhow::Result<Distribution> {
        let out = self.child.wait_with_output().context("waiting for cyclictest")?;
        let text = String::from_utf8_lossy(&out.stdout);
        if !out.status.success() {
            anyhow::bail!(
                "cyclictest failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        parse(&text).with_context(|| {
            let head: String = text.chars().take(300).collect();
            format!("cyclictest printed no histogram (its output began {head:?})")
        })
    }
}

/// cyclictest's `-h` output: `NNNNNN CCCCCC` per µs bucket (the first thread's column),
/// then `# Min Latencies:`, `# Avg Latencies:`, `# Max Latencies:`, `# Histogram
/// Overflows:` lines.
pub fn parse(text: &str) -> Option<Distribution> {
    let mut buckets = Vec::new();
    let header = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        line[name.len()..].split_whitespace().next()?.parse().ok()
    };
    let min_us = header("# Min Latencies:")?;
    let avg_us = header("# Avg Latencies:")?;
    let max_us = header("# Max Latencies:")?;
    let overflows = header("# Histogram Overflows:")?;
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut fields = line.split_whitespace();
        let (Some(us), Some(count)) = (fields.next(), fields.next()) else {
            continue;
        };
        let (Ok(us), Ok(count)) = (us.parse::<usize>(), count.parse::<u64>()) else {
            continue;
        };
        if us >= HISTOGRAM_US as usize * 2 {
            return None;
        }
        if buckets.len() <= us {
            buckets.resize(us + 1, 0);
        }
        buckets[us] += count;
    }
    if buckets.is_empty() && overflows == 0 {
        return None;
    }
    Some(Distribution { buckets, overflows, min_us, avg_us, max_us })
}

/// The daemon's wake-up against cyclictest's, percentile by percentile.
pub fn print_comparison(daemon: &Percentiles, cyclic: &Percentiles) {
    println!(
        "wake-up vs cyclictest (µs)   {:>9} {:>9} {:>9} {:>9} {:>9}",
        "count", "p50", "p99", "p99.9", "max"
    );
    let us = |v: u64| v as f64 / 1000.0;
    for (name, p) in [("daemon", daemon), ("cyclictest", cyclic)] {
        println!(
            "  {name:<26} {:>9} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            p.count,
            us(p.p50_ns),
            us(p.p99_ns),
            us(p.p999_ns),
            us(p.max_ns)
        );
    }
    let ratio = |a: u64, b: u64| {
        if b == 0 {
            "-".to_string()
        } else {
            format!("{:.2}", a as f64 / b as f64)
        }
    };
    let cells: Vec<String> = daemon
        .values()
        .iter()
        .zip(cyclic.values())
        .map(|((_, a), (_, b))| format!("{:>9}", ratio(*a, b)))
        .collect();
    println!("  {:<26} {:>9} {}", "daemon / cyclictest", "", cells.join(" "));
}

#[cfg(test)]
mod tests {
    use super::*;

    const OUT: &str = "# /dev/cpu_dma_latency set to 0us\n000000 000000\n000001 000000\n000002 000090\n000003 000009\n000004 000000\n# Total: 000000100\n# Min Latencies: 00002\n# Avg Latencies: 00002\n# Max Latencies: 25000\n# Histogram Overflows: 00001\n# Histogram Overflow at cycle number:\n# Thread 0: 00042\n";

    #[test]
    fn parses_the_histogram_and_its_percentiles() {
        let d = parse(OUT).unwrap();
        assert_eq!(d.count(), 100);
        assert_eq!((d.min_us, d.avg_us, d.max_us, d.overflows), (2, 2, 25000, 1));
        let p = d.percentiles();
        assert_eq!(p.p50_ns, 2000);
        assert_eq!(p.p99_ns, 3000);
        // The 99.9th is in the overflow: the maximum.
        assert_eq!(p.p999_ns, 25_000_000);
        assert_eq!(p.max_ns, 25_000_000);
        assert!(parse("nothing here").is_none());
    }

    #[test]
    fn ratios_divide_key_by_key() {
        let a = Percentiles { p50_ns: 4000, p99_ns: 10_000, p999_ns: 0, max_ns: 50_000, count: 10 };
        let b = Percentiles { p50_ns: 2000, p99_ns: 0, p999_ns: 1000, max_ns: 25_000, count: 10 };
        let r = a.ratios(&b);
        assert_eq!(r["p50_ns"], 2.0);
        assert!(r["p99_ns"].is_null());
        assert_eq!(r["p999_ns"], 0.0);
        assert_eq!(r["max_ns"], 2.0);
        assert_eq!(r["count"], 1.0);
    }
}
