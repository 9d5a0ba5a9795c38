//! `stampctl`: the clients that come with stampd, one process per use.
//!
//! - `stampctl pid`: a position or velocity PID controller on the estimate.
//! - `stampctl log`: records the raw and estimate services into a recording directory.
//! - `stampctl latency`: a latency measurement run (wake-up, IPC, command round trip).
//! - `stampctl status`: whether stampd runs, its rate, clients and device state.
//! - `stampctl scope`: a live terminal scope of the estimates.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod connect;
mod cyclictest;
mod latency;
mod latency_plot;
mod latency_report;
mod log;
mod log_writer;
mod pid;
mod pid_identify;
mod pid_law;
mod pid_supervisor;
mod scope;
mod scope_snapshot;
mod scope_traces;
mod scope_view;
mod setpoint;
mod signals;
mod status;
mod status_compare;
mod status_watch;
mod tracking;
mod units;
mod wake_histogram;

/// stampctl: clients of a running stampd.
#[derive(Debug, Parser)]
#[command(name = "stampctl", version)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Position or velocity PID control through the daemon's DAC.
    Pid(pid::PidArgs),
    /// Record the daemon's raw and estimate services into a recording directory.
    Log(log::LogArgs),
    /// Measure wake-up, publish→receive and command round-trip latencies.
    Latency(latency::LatencyArgs),
    /// Tell whether stampd runs, and how.
    Status(status::StatusArgs),
    /// A live terminal scope: position, velocity, command, wake-up latency.
    Scope(scope::ScopeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Cmd::Pid(a) => pid::run(a).map(|()| ExitCode::SUCCESS),
        Cmd::Log(a) => log::run(a).map(|()| ExitCode::SUCCESS),
        Cmd::Latency(a) => latency::run(a).map(|()| ExitCode::SUCCESS),
        Cmd::Status(a) => status::run(a),
        Cmd::Scope(a) => scope::run(a).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("stampctl: {e:#}");
            ExitCode::FAILURE
        }
    }
}
