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
use recorder::{LogReceiver, Pass};
use stampd_client::{Client, ClientRole};

use crate::connect::{seconds, Connect};
use crate::log_writer::{self, LogSetup, Message};
use crate::signals;

/// Samples between the receiver and the writer (about 1.6 s at 10 kHz).
const QUEUE: usize = 16_384;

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

/// What the receiver saw, and why the recording ended.
#[derive(Debug, Default, Clone, Copy)]
pub struct Received {
    /// The receiver's counts (the one logger receiver's, [`LogReceiver`]).
    pub counts: recorder::Received,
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
    let duration = args.duration.map(|d| seconds("--duration", d)).transpose()?;
    let gone_after = seconds("--gone-after", args.gone_after)?;
    signals::install()?;
    let role = ClientRole { raw: true, controller: false };
    let mut client = args.connect.open(role)?;
    let servo_hz = match args.rate {
        Some(r) => r,
        None => crate::connect::daemon_rate(&mut client, ": give its rate with --rate")?,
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

/// Snapshots handed on between checks for a stop (a logger that never catches up must still
/// stop when told to).
const PASS: u64 = 1024;

/// The receive loop: everything pending, then a wait on the daemon's event.
fn receive(
    client: &mut Client,
    tx: &Sender<Message>,
    duration: Option<Duration>,
    gone_after: Duration,
) -> anyhow::Result<Received> {
    let start = Instant::now();
    let mut got = Received::default();
    let mut receiver = LogReceiver::new();
    let mut last_data = Instant::now();
    let mut writer_gone = false;
    loop {
        got.counts = receiver.received();
        if signals::stopping() {
            got.end = End::Signal;
            break;
        }
        if duration.is_some_and(|d| start.elapsed() >= d) {
            got.end = End::Duration;
            break;
        }
        let pass = receiver.receive_pending(client, PASS, |p| {
            if p.lost_before > 0 {
                eprintln!(
                    "stampctl log: gap: {} raw snapshots lost after sequence {} (cycle {})",
                    p.lost_before,
                    p.raw.sequence - p.lost_before - 1,
                    p.raw.cycle
                );
            }
            let m = Message { raw: p.raw, estimate: p.estimate };
            writer_gone |= tx.send(m).is_err();
        })?;
        if writer_gone {
            anyhow::bail!("the writer thread stopped early");
        }
        match pass {
            Pass::Full => {
                last_data = Instant::now();
                continue;
            }
            Pass::DaemonRestarted { previous, sequence } => {
                got.counts = receiver.received();
                got.end = End::DaemonRestarted;
                eprintln!("stampctl log: the daemon restarted (sequence {previous} -> {sequence}); the recording ends here");
                return Ok(got);
            }
            Pass::Drained { received } if received > 0 => last_data = Instant::now(),
            Pass::Drained { .. } => {
                if last_data.elapsed() >= gone_after && !client.check_daemon() {
                    got.end = End::DaemonGone;
                    eprintln!("stampctl log: the daemon is gone; the recording ends here");
                    break;
                }
            }
        }
        // An interrupted wait (a signal) is checked at the top of the loop.
        let _ = client.wait_event(Duration::from_millis(20));
    }
    got.counts = receiver.received();
    Ok(got)
}
