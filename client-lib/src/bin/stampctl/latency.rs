//! `stampctl latency`: a latency measurement run against a running daemon.
//!
//! Half of the cycles are received spinning, half blocked on the daemon's event. Every
//! estimate gives the daemon's wake-up latency (`wake_latency_ns`) and the publish→receive
//! latency (the daemon's `publish_ns` to this process's receive time, both
//! `CLOCK_MONOTONIC`). As the controller, the run also answers every estimate with a 0 V
//! command; the round trip is the time from the publication of estimate k to the DAC write
//! of the command answering k (`command_ns` of the sample that reports it: k + 1 when on
//! time, in the next-cycle mode written at the start of cycle k + 1, in the same-cycle mode
//! during cycle k).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use shm_schema::{EstimateSample, COMMAND_ZERO, NO_CYCLE};
use stampd_client::{Client, ClientError, ClientRole, WaitMode};

use crate::connect::{monotonic_ns, seconds, Connect};
use crate::cyclictest::{Cyclictest, Distribution, Percentiles};
use crate::latency_plot;
use crate::latency_report::{Latencies, Metric};
use crate::signals;

/// Commands remembered to match the sample that applied them.
const SENT: usize = 64;

/// `stampctl latency` arguments.
#[derive(Debug, clap::Args)]
pub struct LatencyArgs {
    #[command(flatten)]
    connect: Connect,
    /// Measure this many cycles (half spinning, half on the event).
    #[arg(long, default_value_t = 10_000, conflicts_with = "duration")]
    cycles: u64,
    /// Measure this long instead, s.
    #[arg(long)]
    duration: Option<f64>,
    /// Where to write latency.csv, latency_summary.csv and latency.png.
    #[arg(short = 'o', long, value_name = "DIR", default_value = ".")]
    out: PathBuf,
    /// Do not take the command service (no round trip; for a daemon with a controller).
    #[arg(long)]
    no_round_trip: bool,
    /// Also run rt-tests' cyclictest with its histogram at the daemon's interval,
    /// `--priority` and `--cpu`, concurrently, and compare percentile by percentile.
    #[arg(long)]
    compare_cyclictest: bool,
    /// The daemon's SCHED_FIFO priority, for cyclictest.
    #[arg(long, default_value_t = 80)]
    priority: u8,
    /// The daemon's CPU (its `realtime.cpu`), for cyclictest (default: no affinity).
    #[arg(long)]
    cpu: Option<u32>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// Counts of one run.
#[derive(Debug, Default, Clone, Copy)]
struct Counts {
    samples: u64,
    commands: u64,
    on_time: u64,
    late: u64,
}

/// Runs the measurement.
pub fn run(args: &LatencyArgs) -> anyhow::Result<()> {
    let duration = args.duration.map(|d| seconds("--duration", d)).transpose()?;
    if duration.is_none() && args.cycles < 2 {
        anyhow::bail!("--cycles: {} must be at least 2 (half spin, half event)", args.cycles);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the output directory {}", args.out.display()))?;
    signals::install()?;
    let mut client = open(args)?;
    let controller = client.is_controller();
    let rate = crate::connect::daemon_rate(&mut client, " (its rate is needed)")?;
    let planned = duration.map_or(args.cycles, |d| (d.as_secs_f64() * rate) as u64);
    let cyclic = if args.compare_cyclictest {
        let interval_us = (1e6 / rate).round() as u64;
        let started = Cyclictest::start(interval_us, args.priority, args.cpu, planned)?;
        if started.is_none() {
            eprintln!("stampctl latency: cyclictest is not installed (rt-tests); no comparison");
        }
        started
    } else {
        None
    };
    let mut lat = Latencies::new()?;
    let mut counts = Counts::default();
    let phase = |n: u64| (n / 2, duration.map(|d| d / 2));
    let (n_half, d_half) = phase(planned);
    measure(&mut client, &mut lat, &mut counts, WaitMode::Spin, n_half, d_half, controller)?;
    measure(
        &mut client,
        &mut lat,
        &mut counts,
        WaitMode::Event,
        planned - n_half,
        d_half,
        controller,
    )?;
    if controller {
        let last = client.latest().ok().flatten().map_or(0, |s| s.cycle);
        let _ = client.send_command(last, 0.0, COMMAND_ZERO);
    }
    let floor = cyclic.map(Cyclictest::finish).transpose()?;
    lat.write_csv(&args.out.join("latency.csv"))?;
    latency_plot::draw(&lat, &args.out.join("latency.png"))?;
    if let Some(f) = &floor {
        latency_plot::draw_comparison(&lat, f, &args.out.join("latency_vs_cyclictest.png"))?;
    }
    report(args, &lat, counts, client.skipped(), floor);
    Ok(())
}

fn open(args: &LatencyArgs) -> anyhow::Result<Client> {
    let role = ClientRole { raw: false, controller: !args.no_round_trip };
    match args.connect.open(role) {
        Ok(c) => Ok(c),
        Err(e) if matches!(e.downcast_ref(), Some(ClientError::ControllerBusy { .. })) => {
            eprintln!(
                "stampctl latency: a controller is attached; measuring without the round trip"
            );
            args.connect.open(ClientRole::default())
        }
        Err(e) => Err(e),
    }
}

/// One phase: `n` samples (or `limit` time) in `mode`.
fn measure(
    client: &mut Client,
    lat: &mut Latencies,
    counts: &mut Counts,
    mode: WaitMode,
    n: u64,
    limit: Option<Duration>,
    controller: bool,
) -> anyhow::Result<()> {
    let ipc = match mode {
        WaitMode::Spin => Metric::IpcSpin,
        WaitMode::Event => Metric::IpcEvent,
    };
    let start = Instant::now();
    let mut sent = [(NO_CYCLE, 0u64); SENT];
    let mut matched = NO_CYCLE;
    let mut done = 0;
    while !signals::stopping() {
        let finished = match limit {
            Some(d) => start.elapsed() >= d,
            None => done >= n,
        };
        if finished {
            break;
        }
        let s = match client.wait(Duration::from_secs(2), mode) {
            Ok(s) => s,
            Err(ClientError::Ipc(_)) => continue,
            Err(e) => return Err(e).context("waiting for the next estimate"),
        };
        let received = monotonic_ns();
        done += 1;
        counts.samples += 1;
        lat.record(ipc, received as i64 - s.publish_ns as i64);
        lat.record(Metric::Wakeup, s.wake_latency_ns);
        round_trip(&s, &sent, &mut matched, lat, counts);
        if controller {
            client.answer(&s, 0.0)?;
            sent[(s.cycle as usize) % SENT] = (s.cycle, s.publish_ns);
            counts.commands += 1;
        }
    }
    Ok(())
}

/// Books the round trip of the command this sample reports as applied, once per command.
fn round_trip(
    s: &EstimateSample,
    sent: &[(u64, u64); SENT],
    matched: &mut u64,
    lat: &mut Latencies,
    counts: &mut Counts,
) {
    let k = s.command_cycle;
    if k == NO_CYCLE || k == *matched {
        return;
    }
    let (cycle, published) = sent[(k as usize) % SENT];
    if cycle != k {
        return;
    }
    *matched = k;
    // When the DAC was written; daemons before EstimateSample v3 wrote it at the freeze.
    let applied = if s.command_ns != 0 { s.command_ns } else { s.freeze_ns };
    lat.record(Metric::RoundTrip, applied as i64 - published as i64);
    if s.cycle == k + 1 {
        counts.on_time += 1;
    } else {
        counts.late += 1;
    }
}

/// The daemon's wake-up percentiles, comparable with cyclictest's.
fn wake_percentiles(lat: &Latencies) -> Percentiles {
    let w = lat.summary(Metric::Wakeup as usize);
    Percentiles { p50_ns: w.p50, p99_ns: w.p99, p999_ns: w.p999, max_ns: w.max, count: w.count }
}

fn report(
    args: &LatencyArgs,
    lat: &Latencies,
    c: Counts,
    skipped: u64,
    floor: Option<Distribution>,
) {
    let daemon = wake_percentiles(lat);
    let cyclic = floor.as_ref().map(Distribution::percentiles);
    if args.json {
        let mut j = lat.json();
        j.insert("samples".into(), c.samples.into());
        j.insert("skipped".into(), skipped.into());
        j.insert("commands".into(), c.commands.into());
        j.insert("round_trip_on_time".into(), c.on_time.into());
        j.insert("round_trip_late".into(), c.late.into());
        let (cyclictest, ratios) = match (&floor, &cyclic) {
            (Some(f), Some(p)) => (f.json(), daemon.ratios(p)),
            _ => (serde_json::Value::Null, serde_json::Value::Null),
        };
        j.insert("cyclictest".into(), cyclictest);
        j.insert("ratios".into(), ratios);
        println!("{}", serde_json::Value::Object(j));
        return;
    }
    println!(
        "stampctl latency: {} samples received ({} not seen: overtaken by newer ones before this client looked)",
        c.samples, skipped
    );
    println!(
        "  {} commands; their round trip (estimate k published -> its command applied): {} on time, {} late",
        c.commands, c.on_time, c.late
    );
    println!(
        "  (without `loop.same_cycle` the command answering cycle k is applied at cycle k+1 by design: a round trip of one period)"
    );
    lat.print();
    if let Some(p) = cyclic {
        crate::cyclictest::print_comparison(&daemon, &p);
    }
    println!("wrote {}", args.out.join("latency.csv").display());
}
