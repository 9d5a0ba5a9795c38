//! `stampctl status --compare-cyclictest`: the daemon's own wake-up statistics (its
//! histogram in [`Stats`]) over a window, beside rt-tests' cyclictest run for that window at
//! the daemon's interval, priority and CPU, percentile by percentile with the ratios.
//!
//! Unlike `stampctl latency`, nothing is received per cycle: the daemon's distribution is
//! the difference of two of its statistics samples, one taken before cyclictest starts and
//! one after it ends (statistics are published every `loop.stats_every` cycles, so the
//! window's edges are that exact), at the histogram's resolution (a quarter octave).

use std::time::{Duration, Instant};

use anyhow::Context;
use shm_schema::Stats;
use stampd_client::{Client, ClientRole};

use crate::connect::Connect;
use crate::cyclictest::{Cyclictest, Distribution, Percentiles};
use crate::wake_histogram;

/// The daemon's wake-ups and cyclictest's over the same window.
#[derive(Debug)]
pub struct Comparison {
    /// The daemon's wake-up latency over the window.
    pub daemon: Percentiles,
    /// cyclictest's distribution.
    pub cyclictest: Distribution,
    /// How long cyclictest ran, s.
    pub seconds: f64,
}

impl Comparison {
    /// The keys `stampctl status --json` adds: `wake_latency_window`, `cyclictest` and
    /// `ratios` (daemon / cyclictest, key by key, as `stampctl latency --json`).
    pub fn json(&self) -> serde_json::Value {
        let mut window = self.daemon.json();
        window["seconds"] = self.seconds.into();
        serde_json::json!({
            "wake_latency_window": window,
            "cyclictest": self.cyclictest.json(),
            "ratios": self.daemon.ratios(&self.cyclictest.percentiles()),
        })
    }

    /// The comparison table.
    pub fn print(&self) {
        println!(
            "  over {:.1} s beside cyclictest (daemon: its wake-up histogram, bucket edges):",
            self.seconds
        );
        crate::cyclictest::print_comparison(&self.daemon, &self.cyclictest.percentiles());
    }
}

/// Runs cyclictest for `duration` at the interval of the daemon's rate, `priority` and
/// `cpu`, and takes the daemon's wake-ups over the same window; `None` when cyclictest is
/// not installed.
pub fn measure(
    connect: &Connect,
    wait: Duration,
    duration: Duration,
    priority: u8,
    cpu: Option<u32>,
) -> anyhow::Result<Option<Comparison>> {
    let mut client = connect.open(ClientRole::default())?;
    let before = stats_within(&mut client, wait)?;
    let rate = before.rate_hz;
    if !(rate.is_finite() && rate > 0.0) {
        anyhow::bail!("the daemon reports a rate of {rate} Hz: nothing to compare");
    }
    let interval_us = ((1e6 / rate).round() as u64).max(1);
    let loops = ((duration.as_secs_f64() * rate).round() as u64).max(1);
    let started = Instant::now();
    let Some(cyclic) = Cyclictest::start(interval_us, priority, cpu, loops)? else {
        return Ok(None);
    };
    let cyclictest = cyclic.finish()?;
    let seconds = started.elapsed().as_secs_f64();
    let after = client.stats()?.context("the daemon's statistics are gone")?;
    if after.uptime_ns < before.uptime_ns {
        anyhow::bail!("the daemon restarted during the comparison");
    }
    Ok(Some(Comparison { daemon: wake_histogram::window(&before, &after), cyclictest, seconds }))
}

/// The daemon's newest statistics, waiting up to `wait` for the first.
fn stats_within(client: &mut Client, wait: Duration) -> anyhow::Result<Stats> {
    let deadline = Instant::now() + wait;
    loop {
        if let Some(s) = client.stats()? {
            return Ok(s);
        }
        if Instant::now() >= deadline {
            anyhow::bail!("no statistics from the daemon within {:.1} s", wait.as_secs_f64());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
