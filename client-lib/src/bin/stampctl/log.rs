//! `stampctl log`: records the daemon's raw and estimate services into a
//! `stampd-recording/1` directory, losslessly, for hours.
//!
//! The receiving thread only copies samples into a bounded channel; a writer thread
//! ([`crate::log_writer`]) decodes and writes. If the writer falls behind, the receiver
//! blocks on the channel and the daemon's raw buffer (4096 snapshots) absorbs the rest; a
//! logger that falls further behind sees a gap in the raw sequence and reports it.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use crossbeam_channel::Sender;
use shm_schema::{EstimateSample, RawSnapshot};
use stampd_client::{Client, ClientRole};

use crate::connect::{seconds, Connect};
use crate::log_writer::{self, LogSetup, Message};
use crate::signals;

/// Samples between the receiver and the writer (about 1.6 s at 10 kHz).
const QUEUE: usize = 16_384;
/// Estimates kept to pair with their raw snapshot (by cycle): as deep as the raw buffer, so an
/// estimate that arrived is never overwritten before its snapshot is taken.
const PAIRING: usize = 4096;

/// `stampctl log` arguments.
#[derive(Debug, clap::Args)]
pub struct LogArgs {
    #[command(flatten)]
    connect: Connect,
    /// The recording directory to create.
    #[arg(long, short, value_name = "DIR")]
    out: PathBuf,
    /// Record this long, s (until SIGINT/SIGTERM without it).
    #[arg(long)]
    duration: Option<f64>,
    /// The servo rate for meta.toml, Hz (default: the daemon's, from its statistics).
    #[arg(long)]
    rate: Option<f64>,
    /// The device stamp clock, Hz.
    #[arg(long, default_value_t = 20e6)]
    clock_hz: f64,
    /// Channel 1 counts per revolution (the daemon's channels.ch1_counts_per_rev).
    #[arg(long, default_value_t = 400)]
    ch1_counts_per_rev: u32,
    /// Channel 2 counts per revolution (the daemon's channels.ch2_counts_per_rev).
    #[arg(long, default_value_t = 20_000)]
    ch2_counts_per_rev: u32,
    /// Stop when no snapshot came for this long and the daemon is gone, s.
    #[arg(long, default_value_t = 2.0)]
    gone_after: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// What the receiver saw.
#[derive(Debug, Default, Clone, Copy)]
pub struct Received {
    /// Raw snapshots received.
    pub snapshots: u64,
    /// Gaps in the raw sequence.
    pub gaps: u64,
    /// Snapshots missing in those gaps.
    pub missing: u64,
    /// Raw snapshots without their estimate (written with empty estimate columns).
    pub unpaired: u64,
    /// Cycles the daemon published no snapshot for (its overruns skip cycles; a failed
    /// device read has no snapshot): gaps in the cycle numbers the logger did not cause.
    pub skipped_by_daemon: u64,
    /// Snapshots from before the first cycle with an estimate, not recorded (the recording
    /// starts where both are there).
    pub before_start: u64,
    /// Why the recording ended.
    pub end: End,
}

/// Why a recording ended.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// The duration passed.
    #[default]
    Duration,
    /// SIGINT or SIGTERM.
    Signal,
    /// The daemon went away.
    DaemonGone,
    /// The daemon restarted (a new run starts over at cycle 0: another recording, so this one
    /// ends).
    DaemonRestarted,
}

/// Records until the duration, a signal, or the daemon's end.
pub fn run(args: &LogArgs) -> anyhow::Result<()> {
    let duration = args
        .duration
        .map(|d| seconds("--duration", d))
        .transpose()?;
    let gone_after = seconds("--gone-after", args.gone_after)?;
    signals::install()?;
    let role = ClientRole {
        raw: true,
        controller: false,
    };
    let mut client = args.connect.open(role)?;
    let servo_hz = match args.rate {
        Some(r) => r,
        None => daemon_rate(&mut client)?,
    };
    let setup = LogSetup {
        dir: args.out.clone(),
        clock_hz: args.clock_hz,
        servo_hz,
        ch1_counts_per_rev: args.ch1_counts_per_rev,
        ch2_counts_per_rev: args.ch2_counts_per_rev,
        prefix: args.connect.prefix.clone(),
        units: client.units()?,
    };
    let (tx, rx) = crossbeam_channel::bounded(QUEUE);
    let writer = std::thread::Builder::new()
        .name("stampctl-log-writer".into())
        .spawn(move || log_writer::run(setup, rx))
        .context("starting the writer thread")?;
    let received = receive(&mut client, &tx, duration, gone_after);
    drop(tx);
    let written = writer
        .join()
        .map_err(|_| anyhow::anyhow!("the writer thread panicked"))?
        .with_context(|| format!("writing the recording {}", args.out.display()))?;
    let received = received?;
    log_writer::print_summary(&args.out, &received, &written, args.json);
    Ok(())
}

/// The daemon's servo rate, from its statistics (history 1: the last ones come at once).
fn daemon_rate(client: &mut Client) -> anyhow::Result<f64> {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        if let Some(stats) = client.stats()? {
            if stats.rate_hz > 0.0 {
                return Ok(stats.rate_hz);
            }
        }
        if Instant::now() > deadline {
            anyhow::bail!(
                "the daemon published no statistics within 5 s: give its rate with --rate"
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The receive loop: everything pending, then a wait on the daemon's event.
fn receive(
    client: &mut Client,
    tx: &Sender<Message>,
    duration: Option<Duration>,
    gone_after: Duration,
) -> anyhow::Result<Received> {
    let start = Instant::now();
    let mut got = Received::default();
    let mut pairing: Vec<Option<EstimateSample>> = vec![None; PAIRING];
    let mut last_seq: Option<u64> = None;
    let mut last_cycle: Option<u64> = None;
    let mut last_data = Instant::now();
    loop {
        if signals::stopping() {
            got.end = End::Signal;
            break;
        }
        if duration.is_some_and(|d| start.elapsed() >= d) {
            got.end = End::Duration;
            break;
        }
        drain_estimates(client, &mut pairing)?;
        let mut any = false;
        while let Some(raw) = client.receive_raw()? {
            any = true;
            // A logger that never catches up must still stop when told to.
            if got.snapshots % 1024 == 1023
                && (signals::stopping() || duration.is_some_and(|d| start.elapsed() >= d))
            {
                break;
            }
            if let Some(prev_cycle) = last_cycle {
                let skipped = raw.cycle.saturating_sub(prev_cycle + 1);
                let lost_here = last_seq.map_or(0, |p| raw.sequence.saturating_sub(p + 1));
                got.skipped_by_daemon += skipped.saturating_sub(lost_here);
            }
            last_cycle = Some(raw.cycle);
            if let Some(prev) = last_seq {
                if raw.sequence <= prev {
                    got.end = End::DaemonRestarted;
                    eprintln!("stampctl log: the daemon restarted (sequence {prev} -> {}); the recording ends here", raw.sequence);
                    return Ok(got);
                }
                if raw.sequence != prev + 1 {
                    note_gap(&mut got, prev, &raw);
                }
            }
            last_seq = Some(raw.sequence);
            got.snapshots += 1;
            let slot = (raw.cycle as usize) % PAIRING;
            if pairing[slot].is_none_or(|e| e.cycle != raw.cycle) {
                // Its estimate may have come after the last drain.
                drain_estimates(client, &mut pairing)?;
            }
            let estimate = pairing[slot].filter(|e| e.cycle == raw.cycle);
            if got.snapshots == 1 && estimate.is_none() && newest_estimate(&pairing) > raw.cycle {
                // Buffered while the logger started (the raw service keeps more than the
                // estimate service): the recording starts at the first cycle that has both.
                got.snapshots -= 1;
                got.before_start += 1;
                last_cycle = None;
                continue;
            }
            if estimate.is_none() {
                got.unpaired += 1;
            }
            if tx.send(Message { raw, estimate }).is_err() {
                anyhow::bail!("the writer thread stopped early");
            }
        }
        if any {
            last_data = Instant::now();
        } else if last_data.elapsed() >= gone_after && !client.check_daemon() {
            got.end = End::DaemonGone;
            eprintln!("stampctl log: the daemon is gone; the recording ends here");
            break;
        }
        // An interrupted wait (a signal) is checked at the top of the loop.
        let _ = client.wait_event(Duration::from_millis(20));
    }
    Ok(got)
}

fn drain_estimates(
    client: &mut Client,
    pairing: &mut [Option<EstimateSample>],
) -> anyhow::Result<()> {
    while let Some(e) = client.receive_estimate()? {
        pairing[(e.cycle as usize) % PAIRING] = Some(e);
    }
    Ok(())
}

/// The newest cycle with an estimate waiting to be paired (0 without one).
fn newest_estimate(pairing: &[Option<EstimateSample>]) -> u64 {
    pairing.iter().flatten().map(|e| e.cycle).max().unwrap_or(0)
}

fn note_gap(got: &mut Received, prev: u64, raw: &RawSnapshot) {
    let missing = raw.sequence - prev - 1;
    got.gaps += 1;
    got.missing += missing;
    eprintln!(
        "stampctl log: gap: {missing} raw snapshots lost after sequence {prev} (cycle {})",
        raw.cycle
    );
}
