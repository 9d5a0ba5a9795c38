//! `stampd demo`: the daemon on the simulated device with `stampctl pid` and `stampctl log`
//! as separate processes, in two phases (smooth motion, where the time-stamp fit is at its
//! best, and slow reversals, where it is hardest), a live line per second, then each phase's
//! errors against the simulator's true angle ([`crate::demo_score`]) and a PNG of the traces
//! ([`crate::demo_plot`]).

use std::path::{Path, PathBuf};
use std::process::Child;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{bail, Context};
use daemon::{Backend, Config, RunSummary};

use crate::demo_clients::{controller_priority, spawn_stampctl, wait_child, Files, Monitor};
use crate::demo_score::{self, Window};

/// Arguments of `stampd demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// How long each of the two phases runs, seconds (`--seconds` is the old spelling).
    #[arg(long = "duration", alias = "seconds", value_name = "S", default_value_t = 3.0)]
    pub seconds: f64,
    /// Directory for the recordings, the plot and the clients' output (default: a new one
    /// under the system's temporary directory). Must not exist yet.
    #[arg(short = 'o', long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Servo rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    pub rate: f64,
}

/// One phase: what the controller tracks.
#[derive(Debug, Clone, Copy)]
pub struct Phase {
    /// Its name in the report.
    pub name: &'static str,
    /// The motion, in words.
    pub motion: &'static str,
    /// `stampctl pid`'s set point options.
    pub set_point: &'static [&'static str],
}

/// The two phases, in order.
pub const PHASES: [Phase; 2] = [
    Phase {
        name: "smooth",
        motion: "a ramp at 1517 counts/s (3.8 rev/s)",
        set_point: &["--profile", "ramp", "--slope", "1517", "--at", "0"],
    },
    Phase {
        name: "slow reversals",
        motion: "a sine of ±200 counts at 1 Hz, a turn every 0.5 s",
        set_point: &["--profile", "sine", "--amplitude", "200", "--frequency", "1"],
    },
];

/// Each phase's first cycles are not scored: the controller connects and the motor
/// settles onto the new set point.
pub const SETTLE_S: f64 = 0.5;

/// The simulated world: a motor with a 100-line encoder and a 5000-line reference encoder
/// on the same shaft (`hw-sim/scenarios/demo-motor.toml`, built in so that an installed
/// `stampd demo` needs no file).
const SCENARIO: &str = include_str!("../../../../hw-sim/scenarios/demo-motor.toml");

/// `stampctl pid`'s gains for the demo's motor (about 20 Hz bandwidth) and its limits.
const GAINS: [&str; 10] =
    ["--kp", "0.024", "--ki", "0.1", "--kd", "3.9e-4", "--limit", "5", "--max-error", "2000"];

fn demo_config(files: &Files, args: &DemoArgs) -> anyhow::Result<Config> {
    let scenario = files.dir.join("scenario.toml");
    std::fs::write(&scenario, SCENARIO).context("writing the demo scenario")?;
    let mut c = Config::default();
    c.device.backend = Backend::Sim;
    c.device.scenario = Some(scenario);
    c.servo.rate_hz = args.rate;
    c.servo.stats_every = (args.rate as u32 / 10).max(1);
    // The controller is an ordinary process on a shared machine: allow it 20 cycles.
    c.output.watchdog_cycles = 20;
    c.output.limit_volts = 5.0;
    c.ipc.prefix = format!("stampd-demo/{}", std::process::id());
    c.ipc.root = files.dir.join("iceoryx2").display().to_string();
    c.record.dir = Some(files.daemon_recording());
    c.validate("stampd demo")?;
    Ok(c)
}

/// Runs the daemon in this process and the clients as processes; returns the daemon's
/// summary and each phase's cycles.
fn run_phases(
    ctl: &Path,
    config: &Config,
    files: &Files,
    seconds: f64,
) -> anyhow::Result<(RunSummary, Vec<Window>)> {
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let daemon = scope.spawn(|| {
            let r = daemon::run(config, || daemon::open_ports(config), &stop);
            stop.store(true, Ordering::SeqCst);
            r
        });
        let phases = (|| -> anyhow::Result<(Child, Vec<Window>)> {
            let mut monitor = Monitor::connect(config)?;
            let rate = config.servo.rate_hz.to_string();
            let logged = files.logged().display().to_string();
            let logger = spawn_stampctl(
                ctl,
                config,
                files,
                "stampctl-log",
                &["log", "--out", &logged, "--rate", &rate],
            )?;
            let duration = seconds.to_string();
            let mut windows = Vec::new();
            for (k, phase) in PHASES.iter().enumerate() {
                let name = format!("stampctl-pid-{}", k + 1);
                let mut args = vec!["pid", "--duration", &duration, "--exit-when-gone"];
                args.extend(GAINS);
                args.extend(phase.set_point);
                let pid = spawn_stampctl(ctl, config, files, &name, &args)?;
                controller_priority(&pid);
                windows.push(monitor.phase(phase, pid, &name, files, seconds)?);
            }
            Ok((logger, windows))
        })();
        stop.store(true, Ordering::SeqCst);
        let summary =
            daemon.join().map_err(|_| anyhow::anyhow!("the daemon thread panicked"))??;
        let (logger, windows) = phases?;
        wait_child(logger, "stampctl-log", files, Duration::from_secs(30))?;
        Ok((summary, windows))
    })
}

/// Runs the demo.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    if !(args.seconds.is_finite() && args.seconds >= 1.0 && args.seconds <= 3600.0) {
        bail!("--duration: {} is not a phase length in [1, 3600] s", args.seconds);
    }
    let ctl = crate::stampctl::find_or_build()?;
    let files = Files::new(args.out.as_deref())?;
    let config = demo_config(&files, args)?;
    let (summary, windows) = run_phases(&ctl, &config, &files, args.seconds)?;
    let dac = summary.final_dac.context("could not set the DAC to 0 V")?;
    let scored = demo_score::score(&files.daemon_recording(), &windows, SETTLE_S)?;
    crate::demo_plot::draw(&files.plot(), &scored)?;
    println!();
    println!(
        "stampd demo: two phases of {} s at {} Hz on the simulated MicroGiant; stampctl pid and stampctl log as separate processes",
        args.seconds, args.rate
    );
    print!("{}", demo_score::table(&scored));
    print_run(&summary);
    println!(
        "recordings: {} (stampctl log), {} (the daemon's, with the simulator's truth beside it)",
        files.logged().display(),
        files.daemon_recording().display()
    );
    println!("plot: {}", files.plot().display());
    println!("DAC at {dac:.3} V");
    Ok(())
}

/// The daemon's side of the run: latencies, overruns, real time.
fn print_run(summary: &RunSummary) {
    let us = |ns: u64| ns as f64 / 1000.0;
    let l = summary.latency_ns;
    let c = &summary.counters;
    println!(
        "wake-up latency (how late each cycle started): min {:.1} µs, median {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
        us(l[0]),
        us(l[1]),
        us(l[2]),
        us(l[3]),
        us(l[4])
    );
    println!(
        "cycles {}, overruns {}, device errors {}, watchdog trips {}, late commands {}, real time {}",
        c.cycles,
        c.overruns,
        c.device_errors,
        c.watchdog_trips,
        c.commands_late,
        if summary.realtime.obtained() {
            "obtained"
        } else {
            "not obtained (best effort)"
        }
    );
}
