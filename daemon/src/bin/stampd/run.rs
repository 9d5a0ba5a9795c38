//! `stampd` without a subcommand: the daemon, configured by a file and the command line's
//! overrides; and `stampd --check-config FILE`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use daemon::{Backend, Config};

/// Command-line overrides of common configuration keys.
#[derive(Debug, clap::Args)]
pub struct Overrides {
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

fn load_config(config: Option<&Path>, overrides: &Overrides) -> anyhow::Result<Config> {
    let mut config = match config {
        Some(path) => Config::load(path)?,
        None => Config::default(),
    };
    overrides.apply(&mut config);
    config
        .validate("command line")
        .context("invalid configuration after command-line overrides")?;
    Ok(config)
}

/// A check's or a start's error, named by the configuration file it is about (errors of the
/// file itself name it already).
pub fn in_file(config: Option<&Path>, e: daemon::RunError) -> anyhow::Error {
    match (config, e) {
        (Some(path), e) if !matches!(e, daemon::RunError::Config(_)) => {
            anyhow::Error::from(e).context(path.display().to_string())
        }
        (_, e) => e.into(),
    }
}

/// Runs the daemon until a signal or `loop.max_cycles`.
pub fn run(config_file: Option<&Path>, overrides: &Overrides) -> anyhow::Result<()> {
    let config = load_config(config_file, overrides)?;
    let stop = crate::signals::install_stop_handlers().context("installing signal handlers")?;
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
        .map_err(|e| in_file(config_file, e))?;
    let dac = summary.final_dac.context("could not set the DAC to 0 V at exit")?;
    println!(
        "stampd: stopped after {} cycles ({} overruns, {} device errors); DAC at {:.3} V",
        summary.counters.cycles, summary.counters.overruns, summary.counters.device_errors, dac
    );
    Ok(())
}

/// `stampd --check-config FILE`: 0 when valid; 2 with the error, printed as the start prints
/// it (the check and the start give one message).
pub fn check_config(path: &Path) -> ExitCode {
    match daemon::check_config(path) {
        Ok(_) => {
            println!("{}: valid", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("stampd: {:#}", in_file(Some(path), e));
            ExitCode::from(2)
        }
    }
}
