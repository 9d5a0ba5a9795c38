//! `stamp-lab steps`: the error after each step, ideal → +A → +A+B ...

use std::path::PathBuf;

use anyhow::Result;
use lab::{Effect, ReplayConfig};

use crate::input::{open, ReferenceArgs};
use crate::output::{emit, print_json};

/// The error after each step: ideal → +A → +A+B ...
#[derive(clap::Args)]
pub struct StepsArgs {
    /// Recording directory.
    rec: PathBuf,
    /// Starting model (default: the ideal model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Effects to add, in order.
    #[arg(long, required = true)]
    effect: Vec<Effect>,
    /// Write the plot here (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs it.
pub fn run(a: &StepsArgs) -> Result<()> {
    let reference = ReferenceArgs::channel_2();
    let (r, data, m, bar) = open(&a.rec, a.model.as_deref(), &reference, "stepping")?;
    let steps = lab::steps(&r, &data, &m, &a.effect, &ReplayConfig::default())?;
    bar.finish();
    if let Some(p) = &a.plot {
        lab::write_steps_plot(p, &steps)?;
    }
    if a.json {
        print_json(&steps)
    } else {
        emit(&lab::steps_table(&steps))
    }
}
