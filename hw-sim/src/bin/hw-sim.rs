//! `hw-sim`: runs simulator scenarios.
//!
//! `hw-sim record --scenario S.toml --out DIR [--set KEY=VALUE]...` writes a recording of
//! the scenario to `DIR` and the simulator's truth beside it; `hw-sim show` prints the
//! scenario with every default filled in and the overrides applied.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use hw_sim::Scenario;

#[derive(Parser)]
#[command(
    name = "hw-sim",
    version,
    about = "Deterministic MicroGiant, motor and encoder simulator"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(clap::Args)]
struct ScenarioArgs {
    /// Scenario TOML file (see hw-sim/README.md for every key).
    #[arg(long)]
    scenario: PathBuf,
    /// Override a scenario key by dotted path, e.g. `encoders.ch1.eccentricity.amplitude=0.2`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario on the virtual clock and write a recording with its truth beside it.
    Record {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Recording directory to create (must not hold a recording yet).
        #[arg(short = 'o', long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Print the scenario with defaults filled in and overrides applied.
    Show {
        #[command(flatten)]
        scenario: ScenarioArgs,
    },
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Cmd::Record { scenario, out } => record(&scenario, &out),
        Cmd::Show { scenario } => {
            let s = Scenario::load(&scenario.scenario, &scenario.sets)?;
            print!("{}", toml::to_string(&s).context("printing the scenario")?);
            Ok(())
        }
    }
}

fn record(args: &ScenarioArgs, out: &std::path::Path) -> anyhow::Result<()> {
    let scenario = Scenario::load(&args.scenario, &args.sets)?;
    let bar = progress_bar(scenario.cycles());
    let summary = hw_sim::record(&scenario, out, &mut |done, _| {
        if done % 256 == 0 {
            bar.set_position(done);
        }
    })
    .with_context(|| {
        format!("recording scenario {} to {}", args.scenario.display(), out.display())
    })?;
    bar.finish_and_clear();
    eprintln!(
        "{}: {} cycles, {} + {} stored transitions",
        summary.dir.display(),
        summary.cycles,
        summary.edges[0],
        summary.edges[1]
    );
    Ok(())
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
fn progress_bar(total: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} cycles  {elapsed} (eta {eta})")
    {
        bar.set_style(style);
    }
    bar
}
