//! `stampctl pid`: a position or velocity PID controller on the daemon's estimate, closing
//! the loop through the daemon's DAC.

use std::time::{Duration, Instant};

use anyhow::Context;
use shm_schema::{EstimateSample, COMMAND_ENABLE, COMMAND_ZERO, FLAG_WATCHDOG_TRIPPED};
use stampd_client::{Client, ClientError, ClientRole, WaitMode};

use crate::connect::{seconds, Connect};
use crate::pid_law::{Gains, Pid};
use crate::setpoint::{Profile, Shape};
use crate::signals;
use crate::tracking::Tracking;

/// What the controller controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Position, counts.
    Position,
    /// Velocity, counts/s.
    Velocity,
}

/// `stampctl pid` arguments.
#[derive(Debug, clap::Args)]
pub struct PidArgs {
    #[command(flatten)]
    connect: Connect,
    /// Position or velocity control.
    #[arg(long, value_enum, default_value = "position")]
    mode: Mode,
    /// Proportional gain, V per count (velocity mode: per count/s).
    #[arg(long, default_value_t = 0.02)]
    kp: f64,
    /// Integral gain, V per count·s.
    #[arg(long, default_value_t = 0.0)]
    ki: f64,
    /// Derivative gain, V per count/s (velocity mode: per count/s²).
    #[arg(long, default_value_t = 0.0)]
    kd: f64,
    /// Feed-forward gain on the estimated velocity, V per count/s.
    #[arg(long, default_value_t = 0.0)]
    kff: f64,
    /// Output limit, V.
    #[arg(long, default_value_t = 5.0)]
    limit: f64,
    /// Setpoint shape.
    #[arg(long, value_enum, default_value = "step")]
    profile: Shape,
    /// Setpoint offset (counts or counts/s); position setpoints are relative to the
    /// starting position unless --absolute.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    offset: f64,
    /// Step height, sine amplitude, reversal span.
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    amplitude: f64,
    /// Ramp slope, per second.
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    slope: f64,
    /// Sine and reversal frequency, Hz.
    #[arg(long, default_value_t = 1.0)]
    frequency: f64,
    /// When the step or ramp starts, s after the first estimate.
    #[arg(long, default_value_t = 0.2)]
    at: f64,
    /// Position setpoints are absolute counts, not relative to the starting position.
    #[arg(long)]
    absolute: bool,
    /// --offset, --amplitude and --slope are in the daemon's units (its [units]: mm,
    /// deg, ...), not counts; gains and the summary stay in counts.
    #[arg(long)]
    in_units: bool,
    /// Run this long, s (until SIGINT/SIGTERM without it).
    #[arg(long)]
    duration: Option<f64>,
    /// The summary's "settled" error starts this long before the end, s.
    #[arg(long, default_value_t = 0.5)]
    settle_window: f64,
    /// Busy-poll for estimates instead of blocking on the daemon's event.
    #[arg(long)]
    spin: bool,
    /// End normally (with the summary) when the daemon goes away, instead of waiting for it
    /// to come back.
    #[arg(long)]
    exit_when_gone: bool,
    /// How long to wait for a daemon that went away to come back, s.
    #[arg(long, default_value_t = 5.0)]
    reconnect_timeout: f64,
    /// The device stamp clock, Hz: time is taken from the device's freeze times (so a
    /// virtual-clock daemon runs the profile in device time).
    #[arg(long, default_value_t = 20e6)]
    clock_hz: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// What a run did.
#[derive(Debug, Default)]
struct Summary {
    all: Tracking,
    settled: Tracking,
    commands: u64,
    watchdog_samples: u64,
    saturated: u64,
    skipped: u64,
    restarts: u64,
    seconds: f64,
}

/// Runs the controller.
pub fn run(args: &PidArgs) -> anyhow::Result<()> {
    let gains = Gains {
        kp: args.kp,
        ki: args.ki,
        kd: args.kd,
        kff: args.kff,
        limit: args.limit,
    };
    gains.validate()?;
    let profile = Profile {
        shape: args.profile,
        offset: args.offset,
        amplitude: args.amplitude,
        slope: args.slope,
        frequency: args.frequency,
        at: args.at,
        velocity_mode: args.mode == Mode::Velocity,
    };
    profile.validate()?;
    let duration = args
        .duration
        .map(|d| seconds("--duration", d))
        .transpose()?;
    let settle = seconds("--settle-window", args.settle_window)?;
    signals::install()?;
    let role = ClientRole {
        raw: false,
        controller: true,
    };
    let mut client = args.connect.open(role)?;
    let summary = control(args, &mut client, gains, profile, duration, settle)?;
    print_summary(args, &summary);
    Ok(())
}

fn control(
    args: &PidArgs,
    client: &mut Client,
    gains: Gains,
    mut profile: Profile,
    duration: Option<Duration>,
    settle: Duration,
) -> anyhow::Result<Summary> {
    let mode = if args.spin {
        WaitMode::Spin
    } else {
        WaitMode::Event
    };
    let mut pid = Pid::new(gains);
    let mut summary = Summary::default();
    let mut start: Option<EstimateSample> = None;
    let mut prev_ticks = 0u64;
    if !(args.clock_hz.is_finite() && args.clock_hz > 0.0) {
        anyhow::bail!("--clock-hz: {} must be a frequency > 0", args.clock_hz);
    }
    let tick = 1.0 / args.clock_hz;
    let mut restarts = 0;
    let settle_from = duration.map(|d| d.saturating_sub(settle).as_secs_f64());
    let begun = Instant::now();
    let silence = seconds("--reconnect-timeout", args.reconnect_timeout)?;
    let mut last_seen = Instant::now();
    while !signals::stopping() {
        if last_seen.elapsed() > silence {
            anyhow::bail!(
                "no estimate for {:.1} s: the daemon is stuck",
                silence.as_secs_f64()
            );
        }
        let sample = match client.wait(Duration::from_millis(200), mode) {
            Ok(s) => s,
            Err(ClientError::Timeout) | Err(ClientError::Ipc(_)) => continue,
            Err(ClientError::DaemonGone) if args.exit_when_gone => break,
            Err(ClientError::DaemonGone) => {
                reconnect(client, args.reconnect_timeout)?;
                last_seen = Instant::now();
                continue;
            }
            Err(e) => return Err(e).context("waiting for the next estimate"),
        };
        last_seen = Instant::now();
        if client.restarts() != restarts {
            // A new daemon run: a new time base and a fresh integrator.
            restarts = client.restarts();
            start = None;
            pid.reset();
        }
        if start.is_none() && args.in_units {
            // The units came with this first estimate.
            let absolute = args.absolute && args.mode == Mode::Position;
            profile = crate::units::profile_in_counts(profile, &client.units()?, absolute);
        }
        let first = *start.get_or_insert(sample);
        let t = sample.freeze_ticks.saturating_sub(first.freeze_ticks) as f64 * tick;
        if duration.is_some_and(|d| t >= d.as_secs_f64()) {
            break;
        }
        let dt = if prev_ticks == 0 || sample.freeze_ticks <= prev_ticks {
            0.0
        } else {
            (sample.freeze_ticks - prev_ticks) as f64 * tick
        };
        prev_ticks = sample.freeze_ticks;
        let (mut r, r_rate) = profile.at(t);
        let (y, y_rate) = match args.mode {
            Mode::Position => {
                if !args.absolute {
                    r += first.position;
                }
                (sample.position, sample.velocity)
            }
            Mode::Velocity => (sample.velocity, sample.acceleration),
        };
        let error = r - y;
        let volts = pid.update(error, r_rate - y_rate, sample.velocity, dt);
        client
            .send_command(sample.cycle, volts, COMMAND_ENABLE)
            .context("sending the command")?;
        summary.commands += 1;
        summary.all.add(error);
        if settle_from.is_some_and(|s| t >= s) {
            summary.settled.add(error);
        }
        if sample.has(FLAG_WATCHDOG_TRIPPED) {
            summary.watchdog_samples += 1;
        }
    }
    // Leave the output at 0 V; a daemon already gone does not matter here.
    let last_cycle = client.latest().ok().flatten().map_or(0, |s| s.cycle);
    let _ = client.send_command(last_cycle, 0.0, COMMAND_ZERO);
    summary.saturated = pid.saturated;
    summary.skipped = client.skipped();
    summary.restarts = client.restarts();
    summary.seconds = begun.elapsed().as_secs_f64();
    Ok(summary)
}

/// Waits for a daemon to come back, up to `timeout_s`.
fn reconnect(client: &mut Client, timeout_s: f64) -> anyhow::Result<()> {
    let deadline = Instant::now() + seconds("--reconnect-timeout", timeout_s)?;
    eprintln!("stampctl pid: the daemon is gone; waiting for it to come back");
    loop {
        match client.reconnect() {
            Ok(()) => return Ok(()),
            Err(ClientError::NoDaemon { .. })
                if Instant::now() < deadline && !signals::stopping() =>
            {
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => return Err(e).context("the daemon did not come back"),
        }
    }
}

fn print_summary(args: &PidArgs, s: &Summary) {
    let unit = match args.mode {
        Mode::Position => "counts",
        Mode::Velocity => "counts/s",
    };
    if args.json {
        let json = serde_json::json!({
            "mode": format!("{:?}", args.mode).to_lowercase(),
            "unit": unit,
            "tracking": s.all.json(),
            "settled": s.settled.json(),
            "commands": s.commands,
            "saturated_cycles": s.saturated,
            "watchdog_samples": s.watchdog_samples,
            "skipped": s.skipped,
            "restarts": s.restarts,
            "seconds": s.seconds,
        });
        println!("{json}");
        return;
    }
    println!(
        "stampctl pid: {} commands in {:.2} s ({} estimates skipped, {} daemon restarts, {} cycles saturated, {} with the watchdog tripped)",
        s.commands, s.seconds, s.skipped, s.restarts, s.saturated, s.watchdog_samples
    );
    println!(
        "tracking error ({unit}):  {:>10} {:>10} {:>10} {:>10}",
        "rms", "mean", "max|e|", "last"
    );
    let settled = format!("last {} s", args.settle_window);
    let mut rows = vec![("whole run", &s.all)];
    if args.duration.is_some() {
        rows.push((settled.as_str(), &s.settled));
    }
    for (name, t) in rows {
        println!(
            "  {name:<20} {:>10.3} {:>10.3} {:>10.3} {:>10.3}",
            t.rms(),
            t.mean(),
            t.max_abs,
            t.last
        );
    }
}
