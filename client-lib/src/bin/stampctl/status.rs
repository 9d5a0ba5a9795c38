//! `stampctl status`: is stampd running, at what rate, with whom, in what state.

use std::time::{Duration, Instant};

use shm_schema::{EstimateSample, Stats, Units, FLAG_NAMES};
use stampd_client::{Client, ClientError, ClientRole, WaitMode};

use crate::connect::{seconds, Connect};

/// `stampctl status` arguments.
#[derive(Debug, clap::Args)]
pub struct StatusArgs {
    #[command(flatten)]
    connect: Connect,
    /// How long to wait for statistics and an estimate, s.
    #[arg(long, default_value_t = 3.0)]
    wait: f64,
    /// Print as JSON.
    #[arg(long)]
    json: bool,
}

/// What status found.
#[derive(Debug)]
enum Found {
    Gone(String),
    Running(Box<Running>),
}

#[derive(Debug)]
struct Running {
    estimate: Option<EstimateSample>,
    stats: Option<Stats>,
    units: Units,
}

/// Prints the status; the exit code is 0 when a daemon runs, 3 when none does.
pub fn run(args: &StatusArgs) -> anyhow::Result<std::process::ExitCode> {
    let wait = seconds("--wait", args.wait)?;
    let found = probe(args, wait)?;
    match &found {
        Found::Gone(why) if args.json => println!(
            "{}",
            serde_json::json!({"running": false, "prefix": args.connect.prefix, "reason": why})
        ),
        Found::Gone(why) => println!("stampd on `{}`: not running ({why})", args.connect.prefix),
        Found::Running(r) if args.json => {
            let mut json = running_json(args, r.estimate.as_ref(), r.stats.as_ref());
            json["units"] = crate::units::json(&r.units);
            if let Some(e) = &r.estimate {
                json["estimate"]["position_units"] = r.units.position(e.position).into();
                json["estimate"]["velocity_units"] = r.units.rate(e.velocity).into();
            }
            println!("{json}")
        }
        Found::Running(r) => {
            print_running(args, r.estimate.as_ref(), r.stats.as_ref());
            if let Some(text) = r
                .estimate
                .and_then(|e| crate::units::position_text(&r.units, e.position))
            {
                println!("  in {}: position {text}", r.units.name());
            }
        }
    }
    Ok(match found {
        Found::Gone(_) => std::process::ExitCode::from(3),
        Found::Running(_) => std::process::ExitCode::SUCCESS,
    })
}

fn probe(args: &StatusArgs, wait: Duration) -> anyhow::Result<Found> {
    let role = ClientRole::default();
    let mut client = match Client::open(args.connect.ipc(), role) {
        Ok(c) => c,
        Err(e @ ClientError::NoDaemon { .. }) => return Ok(Found::Gone(e.to_string())),
        Err(e) => return Err(e.into()),
    };
    let deadline = Instant::now() + wait;
    let mut estimate = None;
    while estimate.is_none() && Instant::now() < deadline {
        match client.wait(
            deadline.saturating_duration_since(Instant::now()),
            WaitMode::Event,
        ) {
            Ok(s) => estimate = Some(s),
            Err(ClientError::DaemonGone) => {
                return Ok(Found::Gone(
                    "its services remain but it publishes nothing".into(),
                ))
            }
            Err(ClientError::Timeout) | Err(ClientError::Ipc(_)) => (),
            Err(e) => return Err(e.into()),
        }
    }
    if estimate.is_none() && !client.check_daemon() {
        return Ok(Found::Gone("it stopped publishing and is gone".into()));
    }
    let mut stats = client.stats()?;
    while stats.is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
        stats = client.stats()?;
    }
    let units = client.units()?;
    Ok(Found::Running(Box::new(Running {
        estimate,
        stats,
        units,
    })))
}

fn flag_names(flags: u32) -> String {
    let names: Vec<&str> = FLAG_NAMES
        .iter()
        .filter(|(bit, _)| flags & bit != 0)
        .map(|(_, n)| *n)
        .collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(",")
    }
}

fn print_running(args: &StatusArgs, e: Option<&EstimateSample>, s: Option<&Stats>) {
    println!("stampd on `{}`: running", args.connect.prefix);
    if let Some(s) = s {
        println!(
            "  rate {:.1} Hz, up {:.1} s, {} cycles, {} overruns, real time {}",
            s.rate_hz,
            s.uptime_ns as f64 * 1e-9,
            s.cycles,
            s.overruns,
            if s.rt_obtained == 1 {
                "yes"
            } else {
                "no (best effort)"
            }
        );
        println!(
            "  clients: {} controller(s), {} estimate subscriber(s), {} logger(s)",
            s.controllers, s.estimate_subscribers, s.raw_subscribers
        );
        println!(
            "  device: {} errors, {} reconnects, {} watchdog trips, {} glitches, {} cycles with lost stamps",
            s.device_errors, s.reconnects, s.watchdog_trips, s.glitches, s.lost_stamp_cycles
        );
        println!(
            "  wake-up latency: min {} ns, mean {:.0} ns, max {} ns; compute max {} ns",
            s.wake_latency_min_ns, s.wake_latency_mean_ns, s.wake_latency_max_ns, s.compute_max_ns
        );
    } else {
        println!("  no statistics received yet");
    }
    if let Some(e) = e {
        println!(
            "  latest: cycle {}, position {:.3} counts, velocity {:.1} counts/s, {:.3} V, flags {}",
            e.cycle,
            e.position,
            e.velocity,
            e.command_volts,
            flag_names(e.flags)
        );
    }
}

fn running_json(
    args: &StatusArgs,
    e: Option<&EstimateSample>,
    s: Option<&Stats>,
) -> serde_json::Value {
    let stats = s.map(|s| {
        serde_json::json!({
            "rate_hz": s.rate_hz, "uptime_s": s.uptime_ns as f64 * 1e-9, "cycles": s.cycles,
            "overruns": s.overruns, "rt_obtained": s.rt_obtained == 1,
            "controllers": s.controllers, "estimate_subscribers": s.estimate_subscribers,
            "raw_subscribers": s.raw_subscribers, "device_errors": s.device_errors,
            "reconnects": s.reconnects, "watchdog_trips": s.watchdog_trips,
            "wake_latency_max_ns": s.wake_latency_max_ns,
        })
    });
    let estimate = e.map(|e| {
        serde_json::json!({
            "cycle": e.cycle, "position": e.position, "velocity": e.velocity,
            "command_volts": e.command_volts, "flags": flag_names(e.flags),
        })
    });
    serde_json::json!({
        "running": true, "prefix": args.connect.prefix, "stats": stats, "estimate": estimate,
    })
}
