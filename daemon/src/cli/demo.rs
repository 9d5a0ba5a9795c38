//! `stampd demo`: the daemon on the simulated device, a PID controller and a logger as
//! separate processes, a live line per second, and a final table of the estimation error
//! against the reference encoder.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use daemon::{Backend, Config, RunSummary, FLAG_DEVICE_ERROR, FLAG_STOPPING};
use recording::Recording;
use stampd_ipc::ClientRole;

use super::clients::{self, ClientArgs};

/// Arguments of `stampd demo`.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// How long to run, seconds.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Directory for the recording and the demo's files (default: a new one under the
    /// system's temporary directory). Must not exist yet.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Servo rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
}

/// The simulated world: a motor with a 100-line encoder and a 5000-line reference encoder
/// on the same shaft.
const SCENARIO: &str = r#"
description = "stampd demo: motor with a 100-line encoder and a 5000-line reference"
servo_hz = 1000.0
duration = 1.0
[plant]
kind = "dynamics"
[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5
viscous = 2e-6
[encoders.ch1]
lines = 100
mount = "motor"
[encoders.ch2]
lines = 5000
mount = "motor"
"#;

/// Counts of channel 2 per count of channel 1.
const REFERENCE_RATIO: f64 = 50.0;

fn demo_dir(args: &DemoArgs) -> anyhow::Result<PathBuf> {
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => {
            let stamp = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            std::env::temp_dir().join(format!("stampd-demo-{}-{stamp}", std::process::id()))
        }
    };
    clients::check_out(&dir)?;
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    std::path::absolute(&dir).context("demo directory")
}

fn demo_config(dir: &Path, args: &DemoArgs) -> anyhow::Result<Config> {
    let scenario = dir.join("scenario.toml");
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
    c.ipc.root = dir.join("iceoryx2").display().to_string();
    c.validate("stampd demo")?;
    Ok(c)
}

fn spawn_client(sub: &str, client: &ClientArgs, extra: &[String]) -> anyhow::Result<Child> {
    let exe = std::env::current_exe().context("finding the stampd binary")?;
    let mut cmd = Command::new(exe);
    cmd.arg(sub).args(["--prefix", &client.prefix]);
    if let Some(root) = &client.root {
        cmd.arg("--root").arg(root);
    }
    cmd.args(extra).stdin(Stdio::null());
    cmd.spawn()
        .with_context(|| format!("starting stampd {sub}"))
}

/// `stampctl` (client-lib's clients) next to this executable, when it was built.
fn stampctl() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let ctl = exe.with_file_name("stampctl");
    ctl.is_file().then_some(ctl)
}

/// The demo controller as `stampctl pid`: the in-tree controller's gains and set point
/// (one revolution each way at 0.5 Hz; `stampctl pid` has no second sine for the ripple).
fn stampctl_pid_args() -> Vec<String> {
    let args = [
        "--kp",
        "0.024",
        "--ki",
        "0.1",
        "--kd",
        "3.9e-4",
        "--limit",
        "5",
        "--profile",
        "sine",
        "--amplitude",
        "400",
        "--frequency",
        "0.5",
        "--absolute",
        "--exit-when-gone",
    ];
    args.iter().map(|a| a.to_string()).collect()
}

fn spawn_stampctl(
    ctl: &Path,
    sub: &str,
    client: &ClientArgs,
    extra: &[String],
) -> anyhow::Result<Child> {
    let mut cmd = Command::new(ctl);
    cmd.arg(sub).args(["--prefix", &client.prefix]);
    if let Some(root) = &client.root {
        cmd.arg("--root").arg(root);
    }
    cmd.args(["--connect-timeout", "10"])
        .args(extra)
        .stdin(Stdio::null());
    cmd.spawn()
        .with_context(|| format!("starting {} {sub}", ctl.display()))
}

fn wait_child(mut child: Child, name: &str, timeout: Duration) -> anyhow::Result<()> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            if !status.success() {
                bail!("the demo {name} failed: {status}");
            }
            return Ok(());
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            bail!("the demo {name} did not exit within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Errors of one estimator against the reference: RMS and maximum, counts.
#[derive(Debug, Default, Clone, Copy)]
struct ErrorStats {
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl ErrorStats {
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.max = self.max.max(e.abs());
        self.n += 1;
    }
    fn rms(&self) -> f64 {
        (self.sum_sq / self.n.max(1) as f64).sqrt()
    }
}

/// Prints a live line each second until `stop`; returns when the daemon has gone.
fn monitor(client: &ClientArgs, seconds: f64, stop: &AtomicBool) -> anyhow::Result<()> {
    let mut ports = clients::connect(client, ClientRole::default())?;
    let start = Instant::now();
    let mut next = 1.0;
    let mut fit = ErrorStats::default();
    let mut count = ErrorStats::default();
    let mut cycle = 0;
    while start.elapsed().as_secs_f64() < seconds {
        std::thread::sleep(Duration::from_millis(5));
        while let Some(e) = ports.receive_estimate()? {
            if e.flags & (FLAG_STOPPING | FLAG_DEVICE_ERROR) != 0 {
                continue;
            }
            cycle = e.cycle;
            let reference = e.reference_count as f64 / REFERENCE_RATIO;
            fit.add(e.position - reference);
            count.add(e.count as f64 - reference);
        }
        if start.elapsed().as_secs_f64() >= next {
            next += 1.0;
            let overruns = ports.latest_stats()?.map_or(0, |s| s.overruns);
            println!(
                "{:>3.0} s  cycle {cycle:>6}  overruns {overruns:>3}  error vs reference: fit {:.4} counts RMS, count {:.4} counts RMS",
                start.elapsed().as_secs_f64(),
                fit.rms(),
                count.rms()
            );
            fit = ErrorStats::default();
            count = ErrorStats::default();
        }
    }
    stop.store(true, Ordering::SeqCst);
    Ok(())
}

fn report(rec_dir: &Path, summary: &RunSummary, seconds: f64, rate: f64) -> anyhow::Result<()> {
    let rec = Recording::read(rec_dir)
        .with_context(|| format!("reading the demo recording {}", rec_dir.display()))?;
    let mut fit = ErrorStats::default();
    let mut count = ErrorStats::default();
    let mut unscored = 0usize;
    for c in &rec.cycles {
        let (Some(ch2), Some(x)) = (c.ch2, c.x_est) else {
            unscored += 1;
            continue;
        };
        let reference = ch2 as f64 / REFERENCE_RATIO;
        fit.add(x - reference);
        count.add(c.ch1 as f64 - reference);
    }
    let us = |ns: u64| ns as f64 / 1000.0;
    let l = summary.latency_ns;
    let c = &summary.counters;
    println!();
    println!(
        "stampd demo: {seconds} s at {rate} Hz on the simulated MicroGiant, PID controller and logger as separate processes"
    );
    println!(
        "position error against the 5000-line reference encoder (channel 2), all {} cycles of the recording{}, in counts of the 100-line encoder:",
        fit.n,
        if unscored > 0 {
            format!(" with an estimate and a reference ({unscored} without)")
        } else {
            String::new()
        }
    );
    println!("  {:<22} {:>10} {:>10}", "", "RMS", "max");
    println!(
        "  {:<22} {:>10.4} {:>10.4}",
        "time-stamp fit",
        fit.rms(),
        fit.max
    );
    println!(
        "  {:<22} {:>10.4} {:>10.4}",
        "plain count",
        count.rms(),
        count.max
    );
    println!(
        "wake-up latency: min {:.1} µs, p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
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
    print_recording(&rec, rec_dir);
    Ok(())
}

/// What the recording holds and lost, in words that agree with the table above.
fn print_recording(rec: &Recording, rec_dir: &Path) {
    let spanned = rec.cycles.last().map_or(0, |c| c.cycle + 1);
    let lost_ch1 = rec
        .cycles
        .iter()
        .filter(|c| c.lost.is_some_and(|l| l > 0))
        .count();
    println!(
        "recording: {} ({} of {} cycles; {} cycles without a row in {} gaps: deadlines the daemon missed or device errors)",
        rec_dir.display(),
        rec.cycles.len(),
        spanned,
        rec.cycles_missing(),
        rec.gaps.len()
    );
    println!(
        "  channel 1: {} transitions, {} gaps where it lost transitions ({} cycles)",
        rec.edges_of(1).count(),
        rec.edge_gaps_of(1).count(),
        lost_ch1
    );
    if rec.meta.ch2.is_some() {
        println!(
            "  channel 2: {} transitions, {} gaps: expected, the 5000-line reference outruns its five registers between freezes",
            rec.edges_of(2).count(),
            rec.edge_gaps_of(2).count()
        );
    }
}

/// Runs the demo.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 3600.0) {
        bail!("--seconds must be in (0, 3600], got {}", args.seconds);
    }
    let dir = demo_dir(args)?;
    let config = demo_config(&dir, args)?;
    let rec_dir = dir.join("recording");
    let client = ClientArgs {
        prefix: config.ipc.prefix.clone(),
        root: Some(PathBuf::from(&config.ipc.root)),
        connect_timeout: 10.0,
    };
    let stop = AtomicBool::new(false);
    let summary = std::thread::scope(|scope| -> anyhow::Result<RunSummary> {
        let daemon = scope.spawn(|| {
            let r = daemon::run(&config, || daemon::open_ports(&config), &stop);
            // Whatever happened, the monitor must not wait for a daemon that is gone.
            stop.store(true, Ordering::SeqCst);
            r
        });
        let extra = [
            "--out".to_string(),
            rec_dir.display().to_string(),
            "--rate-hz".to_string(),
            args.rate.to_string(),
        ];
        let (logger, controller) = match stampctl() {
            Some(ctl) => {
                let log = ["--out".to_string(), rec_dir.display().to_string()];
                let log = [&log[..], &["--rate".to_string(), args.rate.to_string()]].concat();
                (
                    spawn_stampctl(&ctl, "log", &client, &log)?,
                    spawn_stampctl(&ctl, "pid", &client, &stampctl_pid_args())?,
                )
            }
            None => (
                {
                    eprintln!(
                        "stampd demo: stampctl is not next to stampd (`cargo build -p client-lib`); \
                         using the built-in minimal controller and logger"
                    );
                    spawn_client("demo-logger", &client, &extra)?
                },
                spawn_client("demo-controller", &client, &[])?,
            ),
        };
        let monitored = monitor(&client, args.seconds, &stop);
        stop.store(true, Ordering::SeqCst);
        let summary = daemon
            .join()
            .map_err(|_| anyhow::anyhow!("the daemon thread panicked"))??;
        let timeout = Duration::from_secs(30);
        wait_child(controller, "controller", timeout)?;
        wait_child(logger, "logger", timeout)?;
        monitored?;
        Ok(summary)
    })?;
    let dac = summary
        .final_dac
        .map_err(|e| anyhow::anyhow!("could not set the DAC to 0 V: {e}"))?;
    report(&rec_dir, &summary, args.seconds, args.rate)?;
    println!("DAC at {dac:.3} V");
    Ok(())
}
