//! `stampd`: the servo-loop daemon. See the `daemon` crate for the library behind it.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use daemon::{Backend, Config};

mod cli;

/// stampd: polls the MicroGiant at the servo rate, fits the encoder time stamps and
/// publishes position and velocity every cycle.
#[derive(Debug, Parser)]
#[command(name = "stampd", version)]
struct Cli {
    /// The configuration file (default: built-in defaults, the simulated device).
    #[arg(short, long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Check a configuration file with every check the start runs short of opening the
    /// device (the files it names, the vendor library's symbols, paths, CPU, sizes), and
    /// exit (0: valid; 2: invalid, the error names the key, or the file, line and key).
    #[arg(long, value_name = "FILE")]
    check_config: Option<PathBuf>,
    #[command(flatten)]
    overrides: Overrides,
    #[command(subcommand)]
    command: Option<Cmd>,
}

/// Command-line overrides of common configuration keys.
#[derive(Debug, clap::Args)]
struct Overrides {
    /// Overrides `device.backend` (sim, virtual, vendor).
    #[arg(long)]
    backend: Option<Backend>,
    /// Overrides `loop.rate_hz`.
    #[arg(long, value_name = "HZ")]
    rate: Option<f64>,
    /// Overrides `loop.max_cycles` (stop after N cycles).
    #[arg(long, value_name = "N")]
    max_cycles: Option<u64>,
    /// Overrides `device.scenario` (an hw-sim scenario for the simulated backends).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Overrides `device.vendor.library`.
    #[arg(long, value_name = "FILE")]
    vendor_library: Option<PathBuf>,
    /// Overrides `ipc.prefix`.
    #[arg(long)]
    prefix: Option<String>,
    /// Overrides `ipc.root` (the iceoryx2 root path).
    #[arg(long, value_name = "DIR")]
    ipc_root: Option<PathBuf>,
    /// Overrides `model.path`: a stamp-lab model file whose corrections are applied live.
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Overrides `record.dir`: write a recording of every cycle.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// Exit with an error when real-time scheduling is not obtained (`realtime.require`).
    #[arg(long)]
    require_rt: bool,
    /// Do not try real-time scheduling (`realtime.enabled = false`).
    #[arg(long, conflicts_with = "require_rt")]
    no_rt: bool,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Runs the daemon on the simulated device with a PID client and a logger as separate
    /// processes for a few seconds, then prints the estimation error against the reference
    /// encoder. Needs no configuration and no root.
    Demo(cli::demo::DemoArgs),
    /// The demo's PID controller (started by `stampd demo`).
    #[command(hide = true)]
    DemoController(cli::clients::ClientArgs),
    /// The demo's logger (started by `stampd demo`).
    #[command(hide = true)]
    DemoLogger(cli::clients::LoggerArgs),
}

impl Overrides {
    fn apply(&self, c: &mut Config) {
        if let Some(b) = self.backend {
            c.device.backend = b;
        }
        if let Some(r) = self.rate {
            c.servo.rate_hz = r;
        }
        if let Some(n) = self.max_cycles {
            c.servo.max_cycles = n;
        }
        if let Some(s) = &self.scenario {
            c.device.scenario = Some(s.clone());
        }
        if let Some(l) = &self.vendor_library {
            c.device.vendor.library = Some(l.clone());
        }
        if let Some(p) = &self.prefix {
            c.ipc.prefix = p.clone();
        }
        if let Some(r) = &self.ipc_root {
            c.ipc.root = r.display().to_string();
        }
        if let Some(m) = &self.model {
            c.model.path = Some(m.clone());
        }
        if let Some(d) = &self.record {
            c.record.dir = Some(d.clone());
        }
        if self.require_rt {
            c.realtime.require = true;
        }
        if self.no_rt {
            c.realtime.enabled = false;
        }
    }
}

fn init_logging() {
    let filter = tracing_subscriber::filter::LevelFilter::INFO;
    // Colours only for a person at a terminal: never into journald or a pipe, and never
    // when NO_COLOR is set (no-color.org).
    let colour = std::io::IsTerminal::is_terminal(&std::io::stderr())
        && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    tracing_subscriber::fmt()
        .with_max_level(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(colour)
        .init();
}

fn load_config(cli: &Cli) -> anyhow::Result<Config> {
    let mut config = match &cli.config {
        Some(path) => Config::load(path)?,
        None => Config::default(),
    };
    cli.overrides.apply(&mut config);
    config
        .validate("command line")
        .context("invalid configuration after command-line overrides")?;
    Ok(config)
}

/// A check's or a start's error, named by the configuration file it is about (errors of the
/// file itself name it already).
fn in_file(config: Option<&Path>, e: daemon::RunError) -> anyhow::Error {
    match (config, e) {
        (Some(path), e) if !matches!(e, daemon::RunError::Config(_)) => {
            anyhow::Error::from(e).context(path.display().to_string())
        }
        (_, e) => e.into(),
    }
}

fn run_daemon(cli: &Cli) -> anyhow::Result<()> {
    let config = load_config(cli)?;
    let stop = signals::install_stop_handlers().context("installing signal handlers")?;
    tracing::info!(
        "stampd: {} backend at {} Hz",
        match config.device.backend {
            Backend::Sim => "sim",
            Backend::Virtual => "virtual",
            Backend::Vendor => "vendor",
        },
        config.servo.rate_hz
    );
    let summary = daemon::run(&config, || daemon::open_ports(&config), stop)
        .map_err(|e| in_file(cli.config.as_deref(), e))?;
    let dac = summary
        .final_dac
        .context("could not set the DAC to 0 V at exit")?;
    println!(
        "stampd: stopped after {} cycles ({} overruns, {} device errors); DAC at {:.3} V",
        summary.counters.cycles, summary.counters.overruns, summary.counters.device_errors, dac
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(path) = &cli.check_config {
        return match daemon::check_config(path) {
            Ok(_) => {
                println!("{}: valid", path.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                // Printed as the start prints it: the check and the start give one message.
                eprintln!("stampd: {:#}", in_file(Some(path), e));
                ExitCode::from(2)
            }
        };
    }
    init_logging();
    let result = match &cli.command {
        None => run_daemon(&cli),
        Some(Cmd::Demo(args)) => cli::demo::run(args),
        Some(Cmd::DemoController(args)) => cli::clients::controller(args),
        Some(Cmd::DemoLogger(args)) => cli::clients::logger(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stampd: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Signals: SIGTERM and SIGINT set the flag the loop checks every cycle; the loop then sets
/// the DAC to 0 V before the process exits. The process's signal disposition is the
/// binary's choice, so this lives here and not in the library ([`daemon::run`] takes the
/// flag).
mod signals {
    use std::sync::atomic::{AtomicBool, Ordering};

    static STOP: AtomicBool = AtomicBool::new(false);

    extern "C" fn on_signal(_sig: libc::c_int) {
        // Only an atomic store: async-signal-safe.
        STOP.store(true, Ordering::SeqCst);
    }

    /// Installs the SIGTERM and SIGINT handlers and returns the flag they set.
    pub fn install_stop_handlers() -> Result<&'static AtomicBool, std::io::Error> {
        for sig in [libc::SIGTERM, libc::SIGINT] {
            // SAFETY: a zeroed sigaction with a handler that only stores an atomic; no
            // SA_RESTART, so blocking calls return EINTR and the loop sees the flag.
            let rc = unsafe {
                let mut action: libc::sigaction = std::mem::zeroed();
                action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
                libc::sigemptyset(&mut action.sa_mask);
                libc::sigaction(sig, &action, std::ptr::null_mut())
            };
            if rc != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
        Ok(&STOP)
    }
}
