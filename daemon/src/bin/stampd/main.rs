//! `stampd`: the servo-loop daemon. See the `daemon` crate for the library behind it.
//!
//! One module per command: [`run`] (no subcommand: the daemon, and `--check-config`) and
//! [`demo`]; `main` parses and dispatches.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod demo;
mod demo_clients;
mod demo_plot;
mod demo_score;
mod iceoryx2_log;
mod run;
mod signals;
mod stampctl;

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
    overrides: run::Overrides,
    #[command(subcommand)]
    command: Option<Cmd>,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Runs the daemon on the simulated device with `stampctl pid` and `stampctl log` as
    /// separate processes, a smooth phase and a phase of slow reversals, then prints each
    /// phase's position and velocity error against the simulator's true angle next to the
    /// count's and a finite difference's, and plots the traces. Needs no configuration and
    /// no root.
    Demo(demo::DemoArgs),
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
    iceoryx2_log::route_to_tracing();
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(path) = &cli.check_config {
        return run::check_config(path);
    }
    init_logging();
    let result = match &cli.command {
        None => run::run(cli.config.as_deref(), &cli.overrides),
        Some(Cmd::Demo(args)) => demo::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stampd: {e:#}");
            ExitCode::FAILURE
        }
    }
}
