//! `stampctl status`: is stampd running, at what rate, with whom, in what state.

use std::time::{Duration, Instant};

use shm_schema::{
    EstimateSample, Stats, Units, FLAG_NAMES, RECORD_ACTIVE, RECORD_OFF, RECORD_STOPPED,
};
use stampd_client::{Client, ClientError, ClientRole, WaitMode};

use crate::connect::{seconds, Connect};
use crate::status_compare;
use crate::wake_histogram::run_percentiles;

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
    /// Refresh a one-screen summary every this many seconds until Ctrl-C.
    #[arg(long, value_name = "S", num_args = 0..=1, default_missing_value = "1.0")]
    watch: Option<f64>,
    /// Also run rt-tests' cyclictest for `--duration` at the daemon's interval,
    /// `--priority` and `--cpu`, and compare it with the daemon's own wake-up statistics
    /// over the same window, percentile by percentile.
    #[arg(long, conflicts_with = "watch")]
    compare_cyclictest: bool,
    /// How long cyclictest runs (with `--compare-cyclictest`), s.
    #[arg(long, default_value_t = 10.0, requires = "compare_cyclictest")]
    duration: f64,
    /// The daemon's SCHED_FIFO priority (its `realtime.priority`), for cyclictest.
    #[arg(long, default_value_t = 80, requires = "compare_cyclictest")]
    priority: u8,
    /// The daemon's CPU (its `realtime.cpu`), for cyclictest (default: no affinity).
    #[arg(long, requires = "compare_cyclictest")]
    cpu: Option<u32>,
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
    if let Some(every) = args.watch {
        crate::status_watch::run(&args.connect, seconds("--watch", every)?)?;
        return Ok(std::process::ExitCode::SUCCESS);
    }
    let wait = seconds("--wait", args.wait)?;
    let found = probe(args, wait)?;
    let comparison = match &found {
        Found::Running(_) if args.compare_cyclictest => {
            let duration = seconds("--duration", args.duration)?;
            let c =
                status_compare::measure(&args.connect, wait, duration, args.priority, args.cpu)?;
            if c.is_none() {
                eprintln!("stampctl status: cyclictest is not installed (rt-tests); no comparison");
            }
            c
        }
        _ => None,
    };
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
            if let Some(c) = &comparison {
                for (key, value) in c.json().as_object().into_iter().flatten() {
                    json[key] = value.clone();
                }
            }
            println!("{json}")
        }
        Found::Running(r) => {
            print_running(args, r.estimate.as_ref(), r.stats.as_ref());
            let shown = r.estimate.and_then(|e| {
                let position = crate::units::position_text(&r.units, e.position)?;
                let velocity = crate::units::velocity_text(&r.units, e.velocity)?;
                Some(format!("position {position}, velocity {velocity}"))
            });
            if let Some(text) = shown {
                println!("  in {}: {text}", r.units.name());
            }
            if let Some(c) = &comparison {
                c.print();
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
        match client.wait(deadline.saturating_duration_since(Instant::now()), WaitMode::Event) {
            Ok(s) => estimate = Some(s),
            Err(ClientError::DaemonGone) => {
                return Ok(Found::Gone("its services remain but it publishes nothing".into()))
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
    Ok(Found::Running(Box::new(Running { estimate, stats, units })))
}

fn flag_names(flags: u32) -> String {
    let names: Vec<&str> =
        FLAG_NAMES.iter().filter(|(bit, _)| flags & bit != 0).map(|(_, n)| *n).collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(",")
    }
}

/// The loop's rate, age and real-time state: one line of `status` and of `status --watch`.
pub(crate) fn rate_line(s: &Stats) -> String {
    format!(
        "rate {:.1} Hz, up {:.1} s, {} cycles, {} overruns, real time {}",
        s.rate_hz,
        s.uptime_ns as f64 * 1e-9,
        s.cycles,
        s.overruns,
        if s.rt_obtained == 1 { "yes" } else { "no (best effort)" }
    )
}

/// Who is attached: one line of `status` and of `status --watch`.
pub(crate) fn clients_line(s: &Stats) -> String {
    format!(
        "clients: {} controller(s), {} estimate subscriber(s), {} logger(s); {} estimate(s) the relay could not hand on",
        s.controllers, s.estimate_subscribers, s.raw_subscribers, s.relay_lost
    )
}

fn print_running(args: &StatusArgs, e: Option<&EstimateSample>, s: Option<&Stats>) {
    println!("stampd on `{}`: running", args.connect.prefix);
    if let Some(s) = s {
        println!("  {}", rate_line(s));
        println!("  {}", clients_line(s));
        println!(
            "  device: {} errors, {} reconnects, {} watchdog trips, {} glitches, {} cycles with lost stamps",
            s.device_errors, s.reconnects, s.watchdog_trips, s.glitches, s.lost_stamp_cycles
        );
        let [p50, p99, p999] = run_percentiles(s);
        let us = |ns: u64| ns as f64 / 1000.0;
        println!(
            "  wake-up latency (how late each cycle started): p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs (bucket edges, 4 per octave), max {:.1} µs; min {:.1} µs, mean {:.1} µs; longest cycle's work (wake-up to published) {:.1} µs",
            us(p50),
            us(p99),
            us(p999),
            us(s.wake_latency_max_ns.max(0) as u64),
            us(s.wake_latency_min_ns.max(0) as u64),
            s.wake_latency_mean_ns / 1000.0,
            us(s.compute_max_ns)
        );
        let mode = if s.command_deadline_ns > 0 {
            format!(
                "same-cycle, deadline {:.1} µs after each estimate's publication",
                us(s.command_deadline_ns)
            )
        } else {
            "next-cycle".to_string()
        };
        println!(
            "  commands: {mode}; {} cycles with a same-cycle answer, {} late, {} at 0 V by the watchdog",
            s.commands_same_cycle, s.commands_late, s.watchdog_cycles
        );
        if s.time_stuck_cycles > 0 || s.nonfinite_cycles > 0 {
            println!(
                "  estimates replaced by the count: {} cycles with the system time stuck ({} episodes), {} not finite",
                s.time_stuck_cycles, s.time_stuck_episodes, s.nonfinite_cycles
            );
        }
        println!("  {}", recording_line(s));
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
            "raw_subscribers": s.raw_subscribers, "relay_lost": s.relay_lost,
            "device_errors": s.device_errors,
            "reconnects": s.reconnects, "watchdog_trips": s.watchdog_trips,
            "wake_latency_max_ns": s.wake_latency_max_ns,
            "wake_latency": {
                "p50_ns": run_percentiles(s)[0], "p99_ns": run_percentiles(s)[1],
                "p999_ns": run_percentiles(s)[2], "max_ns": s.wake_latency_max_ns.max(0),
                "count": s.wake_latency_histogram.iter().sum::<u64>(),
            },
            "commands_late": s.commands_late, "commands_same_cycle": s.commands_same_cycle,
            "watchdog_cycles": s.watchdog_cycles, "command_deadline_ns": s.command_deadline_ns,
            "time_stuck_cycles": s.time_stuck_cycles,
            "time_stuck_episodes": s.time_stuck_episodes,
            "nonfinite_cycles": s.nonfinite_cycles,
            "recording": recording_json(s),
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

/// The daemon's own recording (`[record]`) in one line: what its recorder wrote, lost and
/// could not write, so a user sees a loss while the run goes on, not only at its end.
pub(crate) fn recording_line(s: &Stats) -> String {
    let state = match s.record_state {
        RECORD_OFF => return "recording: off (no [record])".into(),
        RECORD_ACTIVE => "recording",
        RECORD_STOPPED => "recording STOPPED after an error",
        _ => "recording in an unknown state",
    };
    format!(
        "{state}: {} cycles written, {} cycles lost (in reported gaps), {} cycles with lost channel-1 transitions, {} rows could not be written",
        s.record_cycles,
        s.record_lost_cycles,
        s.record_lost_transition_cycles,
        s.record_refused_rows
    )
}

fn recording_json(s: &Stats) -> serde_json::Value {
    let state = match s.record_state {
        RECORD_OFF => "off",
        RECORD_ACTIVE => "active",
        RECORD_STOPPED => "stopped",
        _ => "unknown",
    };
    serde_json::json!({
        "state": state, "cycles": s.record_cycles, "lost_cycles": s.record_lost_cycles,
        "lost_transition_cycles": s.record_lost_transition_cycles,
        "refused_rows": s.record_refused_rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_recording_line_says_what_was_lost_and_refused() {
        assert_eq!(recording_line(&Stats::ZERO), "recording: off (no [record])");
        let s = Stats {
            record_state: RECORD_ACTIVE,
            record_cycles: 950,
            record_lost_cycles: 50,
            record_lost_transition_cycles: 1,
            record_refused_rows: 7,
            ..Stats::ZERO
        };
        let line = recording_line(&s);
        assert!(line.starts_with("recording: 950 cycles written, 50 cycles lost"), "{line}");
        assert!(line.ends_with("7 rows could not be written"), "{line}");
        let j = recording_json(&s);
        assert_eq!((j["state"].as_str(), j["refused_rows"].as_u64()), (Some("active"), Some(7)));
        let stopped = recording_line(&Stats { record_state: RECORD_STOPPED, ..s });
        assert!(stopped.starts_with("recording STOPPED"), "{stopped}");
    }

    #[test]
    fn the_clients_line_says_what_the_relay_could_not_hand_on() {
        let s = Stats { controllers: 1, estimate_subscribers: 3, relay_lost: 12, ..Stats::ZERO };
        let line = clients_line(&s);
        assert!(line.ends_with("; 12 estimate(s) the relay could not hand on"), "{line}");
    }
}
