//! `stampctl pid`: a position or velocity PID controller on the daemon's estimate, closing
//! the loop through the daemon's DAC.
//!
//! Safe out of the box: without gains it identifies the plant from a short, bounded pulse
//! pair (the [`pid_identify`] module) and derives gains stable on it (position
//! mode; velocity mode requires gains), refusing a plant the command does not move. A
//! supervisor ([`Supervisor`]) stops with 0 V and says why when
//! the error grows past a bound, the output stays saturated, or the plant does not respond.

use std::time::{Duration, Instant};

use anyhow::Context;
use shm_schema::{EstimateSample, COMMAND_ZERO, FLAG_WATCHDOG_TRIPPED};
use stampd_client::{Client, ClientError, ClientRole, WaitMode};

use crate::connect::{seconds, Connect};
use crate::pid_identify::{self, Excitation};
use crate::pid_law::{Gains, Pid};
use crate::pid_supervisor::{Bounds, Stop, Supervisor};
use crate::setpoint::{Profile, Shape};
use crate::signals;
use crate::tracking::{Overshoot, Tracking};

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
    /// Proportional gain, V per count (velocity mode: per count/s). Without any of --kp,
    /// --ki, --kd the plant is identified and the gains derived (position mode).
    #[arg(long)]
    kp: Option<f64>,
    /// Integral gain, V per count·s.
    #[arg(long)]
    ki: Option<f64>,
    /// Derivative gain, V per count/s (velocity mode: per count/s²).
    #[arg(long)]
    kd: Option<f64>,
    /// Identification: pulse amplitude, V (at most --limit).
    #[arg(long, default_value_t = 0.1)]
    ident_volts: f64,
    /// Identification: length of each of its three phases (+V, −V, 0 V), ms.
    #[arg(long, default_value_t = 20.0)]
    ident_ms: f64,
    /// Identification: stop the pulses (0 V) once the position moved this far, counts.
    #[arg(long, default_value_t = 200.0)]
    ident_max_counts: f64,
    /// Supervisor: stop when |tracking error| exceeds this (default: twice the set
    /// point's span plus 100 counts, or counts/s).
    #[arg(long)]
    max_error: Option<f64>,
    /// Supervisor: stop when the output stays at its limit this long, s.
    #[arg(long, default_value_t = 0.25)]
    max_saturated: f64,
    /// Feed-forward gain on the estimated velocity, V per count/s.
    #[arg(long, default_value_t = 0.0)]
    kff: f64,
    /// Output limit, V.
    #[arg(long, default_value_t = 5.0)]
    limit: f64,
    /// The integrator integrates only while |error| is below this (0: always; identified
    /// gains: 10 counts).
    #[arg(long)]
    integral_band: Option<f64>,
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
    /// --offset, --amplitude and --slope are in the daemon's units (its \[units\]: mm,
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
    overshoot: Overshoot,
    overshoot_reference: Overshoot,
    stopped: Option<String>,
    late_answers: u64,
    commands: u64,
    watchdog_samples: u64,
    saturated: u64,
    skipped: u64,
    restarts: u64,
    seconds: f64,
    /// The longest time between the estimates of two consecutive answers (device clock):
    /// how long the daemon saw this controller silent at worst, to set `output.watchdog_ms`.
    longest_gap_s: f64,
}

/// Where the gains came from.
#[derive(Debug, Clone, Copy)]
enum GainSource {
    Given,
    Identified(pid_identify::Plant, pid_identify::Design),
}

/// Runs the controller.
pub fn run(args: &PidArgs) -> anyhow::Result<()> {
    let given = args.kp.is_some() || args.ki.is_some() || args.kd.is_some();
    if !given && args.mode == Mode::Velocity {
        anyhow::bail!(
            "velocity mode needs explicit gains (--kp, --ki, --kd): identification derives position-loop gains only"
        );
    }
    let mut gains = Gains {
        kp: args.kp.unwrap_or(0.0),
        ki: args.ki.unwrap_or(0.0),
        kd: args.kd.unwrap_or(0.0),
        kff: args.kff,
        limit: args.limit,
        integral_band: args.integral_band.unwrap_or(if given { 0.0 } else { 10.0 }),
    };
    gains.validate()?;
    let excitation = Excitation {
        volts: args.ident_volts,
        phase_s: args.ident_ms * 1e-3,
        max_counts: args.ident_max_counts,
    };
    excitation.validate(args.limit)?;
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
    let duration = args.duration.map(|d| seconds("--duration", d)).transpose()?;
    let settle = seconds("--settle-window", args.settle_window)?;
    signals::install()?;
    let role = ClientRole { raw: false, controller: true };
    let bounds = Bounds {
        max_error: args
            .max_error
            .unwrap_or(2.0 * (args.offset.abs() + args.amplitude.abs()) + 100.0),
        max_saturated_s: args.max_saturated,
    };
    Supervisor::validate(&bounds)?;
    let mut client = args.connect.open(role)?;
    let source = if given {
        GainSource::Given
    } else {
        let (plant, design) = identify(&mut client, &excitation)?;
        gains.kp = design.kp;
        gains.ki = design.ki;
        gains.kd = design.kd;
        eprintln!(
            "stampctl pid: identified {:.4e} counts/s² per V, pole {:.2} 1/s, loop delay {:.3} ms; gains kp {:.4e}, ki {:.4e}, kd {:.4e} (bandwidth {:.1} Hz)",
            plant.gain,
            plant.pole,
            plant.delay_s * 1e3,
            design.kp,
            design.ki,
            design.kd,
            design.omega / std::f64::consts::TAU
        );
        GainSource::Identified(plant, design)
    };
    let summary = control(args, &mut client, gains, profile, duration, settle, bounds)?;
    print_summary(args, &summary, &gains, source);
    if let Some(why) = &summary.stopped {
        anyhow::bail!("stopped: {why}");
    }
    Ok(())
}

/// Runs the excitation and identifies the plant; on failure the DAC goes to 0 V first.
fn identify(
    client: &mut Client,
    ex: &Excitation,
) -> anyhow::Result<(pid_identify::Plant, pid_identify::Design)> {
    eprintln!(
        "stampctl pid: no gains given: identifying the plant (±{} V for {} ms each, stopped at {} counts)",
        ex.volts,
        ex.phase_s * 1e3,
        ex.max_counts
    );
    let mut samples = Vec::with_capacity(4096);
    let mut stopped = false;
    let result = loop {
        if signals::stopping() {
            break Err(anyhow::anyhow!("interrupted during the identification"));
        }
        let sample = match client.wait(Duration::from_secs(1), WaitMode::Event) {
            Ok(s) => s,
            Err(ClientError::Ipc(_)) => continue,
            Err(e) => break Err(anyhow::Error::new(e).context("waiting for the next estimate")),
        };
        let first: &EstimateSample = samples.first().unwrap_or(&sample);
        let t = sample.freeze_ns.saturating_sub(first.freeze_ns) as f64 * 1e-9;
        stopped |= (sample.position - first.position).abs() > ex.max_counts;
        samples.push(sample);
        let Some(volts) = ex.volts_at(t, stopped) else {
            break pid_identify::identify(&samples, ex).map_err(anyhow::Error::new);
        };
        if samples.len() >= samples.capacity() {
            break Err(anyhow::anyhow!("too many estimates during the identification"));
        }
        if let Err(e) = client.answer(&sample, volts) {
            break Err(anyhow::Error::new(e).context("sending the command"));
        }
    };
    match result {
        Ok(plant) => Ok((plant, pid_identify::design(&plant))),
        Err(e) => {
            let zero = stop_at_zero(client);
            Err(e.context(format!("identifying the plant; {zero}")))
        }
    }
}

/// Sends 0 V and waits (at most 0.5 s) for an estimate that shows it on the DAC.
fn stop_at_zero(client: &mut Client) -> &'static str {
    let last_cycle = client.latest().ok().flatten().map_or(0, |s| s.cycle);
    if client.send_command(last_cycle, 0.0, COMMAND_ZERO).is_err() {
        return "could not send 0 V (the daemon's watchdog zeroes the DAC)";
    }
    let deadline = Instant::now() + Duration::from_millis(500);
    while Instant::now() < deadline {
        if let Ok(s) = client.wait(Duration::from_millis(100), WaitMode::Event) {
            if s.command_volts == 0.0 && s.cycle > last_cycle {
                return "DAC at 0 V";
            }
        }
    }
    "0 V sent, not yet seen on the DAC"
}

fn control(
    args: &PidArgs,
    client: &mut Client,
    gains: Gains,
    mut profile: Profile,
    duration: Option<Duration>,
    settle: Duration,
    bounds: Bounds,
) -> anyhow::Result<Summary> {
    let mode = if args.spin { WaitMode::Spin } else { WaitMode::Event };
    let mut pid = Pid::new(gains);
    let unit = match args.mode {
        Mode::Position => "counts",
        Mode::Velocity => "counts/s",
    };
    let mut supervisor = Supervisor::new(bounds, unit);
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
            anyhow::bail!("no estimate for {:.1} s: the daemon is stuck", silence.as_secs_f64());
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
            supervisor.reset();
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
        summary.longest_gap_s = summary.longest_gap_s.max(dt);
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
        if let Err(stop) = supervisor.check(t, error, volts, pid.saturated_now, sample.velocity) {
            summary.stopped = Some(stop_reason(stop, client));
            break;
        }
        let in_time = client.answer(&sample, volts).context("sending the command")?;
        summary.late_answers += u64::from(!in_time);
        summary.commands += 1;
        summary.all.add(error);
        let settling = settle_from.is_some_and(|s| t >= s);
        if settling {
            summary.settled.add(error);
        }
        if profile.shape == Shape::Step && args.mode == Mode::Position {
            let after = t >= args.at;
            let sign = args.amplitude.signum();
            summary.overshoot.add(sign, after, settling, sample.position);
            if sample.reference_valid == 1 {
                let reference = sample.reference_count as f64;
                summary.overshoot_reference.add(sign, after, settling, reference);
            }
        }
        if sample.has(FLAG_WATCHDOG_TRIPPED) {
            summary.watchdog_samples += 1;
        }
    }
    // Leave the output at 0 V, attached until the daemon shows it: the daemon's own 0 V when
    // a controller detaches is the fallback, not the stop. A daemon already gone does not
    // matter here.
    if summary.stopped.is_none() {
        let _ = stop_at_zero(client);
    }
    summary.saturated = pid.saturated;
    summary.skipped = client.skipped();
    summary.restarts = client.restarts();
    summary.seconds = begun.elapsed().as_secs_f64();
    Ok(summary)
}

/// The supervisor's reason, after 0 V is on the DAC.
fn stop_reason(stop: Stop, client: &mut Client) -> String {
    let zero = stop_at_zero(client);
    let why = format!("{stop}; {zero}");
    eprintln!("stampctl pid: stopped: {why}");
    why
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

fn print_summary(args: &PidArgs, s: &Summary, gains: &Gains, source: GainSource) {
    let unit = match args.mode {
        Mode::Position => "counts",
        Mode::Velocity => "counts/s",
    };
    let gains_json = serde_json::json!({
        "kp": gains.kp, "ki": gains.ki, "kd": gains.kd, "kff": gains.kff, "limit": gains.limit,
        "source": match source { GainSource::Given => "given", GainSource::Identified(..) => "identified" },
    });
    let identified = match source {
        GainSource::Given => serde_json::Value::Null,
        GainSource::Identified(p, d) => serde_json::json!({
            "gain_counts_per_s2_per_volt": p.gain,
            "pole_per_s": p.pole,
            "response_counts": p.response_counts,
            "residual_counts": p.residual,
            "residual_without_command_counts": p.residual_without_command,
            "delay_s": p.delay_s,
            "period_s": p.period_s,
            "design_omega_rad_s": d.omega,
            "design_delay_s": d.delay_s,
        }),
    };
    if args.json {
        let json = serde_json::json!({
            "gains": gains_json,
            "identified": identified,
            "stopped": s.stopped,
            "late_answers": s.late_answers,
            "step": {
                "overshoot_percent": s.overshoot.percent(),
                "overshoot_percent_reference": s.overshoot_reference.percent(),
            },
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
            "longest_gap_s": s.longest_gap_s,
        });
        println!("{json}");
        return;
    }
    println!(
        "stampctl pid: {} commands in {:.2} s ({} estimates skipped, {} daemon restarts, {} cycles saturated, {} with the watchdog tripped)",
        s.commands, s.seconds, s.skipped, s.restarts, s.saturated, s.watchdog_samples
    );
    println!(
        "longest gap between two answers: {:.2} ms (the watchdog trips at output.watchdog_ms)",
        s.longest_gap_s * 1e3
    );
    println!(
        "gains ({}): kp {:.4e}, ki {:.4e}, kd {:.4e}; {} answers after the command deadline",
        match source {
            GainSource::Given => "given",
            GainSource::Identified(..) => "identified",
        },
        gains.kp,
        gains.ki,
        gains.kd,
        s.late_answers
    );
    if let Some(o) = s.overshoot.percent() {
        let reference =
            s.overshoot_reference.percent().map_or("no reference encoder".to_string(), |r| {
                format!("{r:.1} % on the reference encoder")
            });
        println!("step overshoot: {o:.1} % on the estimate, {reference}");
    }
    if let Some(why) = &s.stopped {
        println!("stopped: {why}");
    }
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
