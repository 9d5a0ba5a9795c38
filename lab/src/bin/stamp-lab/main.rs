//! `stamp-lab`: compare the model with the measurements, see where it fails, find the
//! missing physical effect, add it, watch the error fall. See `lab/README.md`.
//!
//! One module per command; [`input`] reads what they all read, [`output`] prints. Errors
//! are printed as `stamp-lab: what: why`, as stampd and stampctl print theirs.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod add;
mod analog;
mod compare;
mod diagnose;
mod estimators;
mod input;
mod output;
mod replay;
mod steps;

#[derive(Parser)]
#[command(
    name = "stamp-lab",
    version,
    about = "Compare an encoder model with recordings, find and add the missing effect"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Residual of the channel-1 transitions against the model's prediction from the reference.
    Compare(compare::CompareArgs),
    /// Rank the effects missing from the model by the residual they explain (cross-validated).
    Diagnose(diagnose::DiagnoseArgs),
    /// Fit an effect jointly with the model's and write the new model.
    Add(add::AddArgs),
    /// Run the real-time estimator offline with the model's corrections.
    Replay(replay::ReplayArgs),
    /// Every estimator and setting replayed against the reference, ranked; the best one the
    /// daemon runs as its `[estimator]` section.
    Estimators(estimators::EstimatorsArgs),
    /// The error after each step: ideal → +A → +A+B ...
    Steps(steps::StepsArgs),
    /// Analog encoders: calibrate-analog, diagnose-plant, add-plant (lab/ANALOG.md).
    #[command(flatten)]
    Analog(analog::AnalogCommand),
}

fn main() -> ExitCode {
    let result = match &Cli::parse().command {
        Command::Compare(a) => compare::run(a),
        Command::Diagnose(a) => diagnose::run(a),
        Command::Add(a) => add::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Estimators(a) => estimators::run(a),
        Command::Steps(a) => steps::run(a),
        Command::Analog(c) => c.run().map_err(anyhow::Error::from).and_then(|t| output::emit(&t)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // What failed and why, on one line: no "Caused by:" list, no backtrace (a user's
            // bad input is not a crash).
            eprintln!("stamp-lab: {e:#}");
            ExitCode::FAILURE
        }
    }
}
