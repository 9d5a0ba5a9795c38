//! `stamp-lab steps`: the error after each step, ideal → +A → +A+B ...

use std::path::PathBuf;

use anyhow::Result;
use lab::{Effect, ReplayConfig};

use crate::input::Ch2Input;
use crate::output::Format;

/// The error after each step: ideal → +A → +A+B ...
#[derive(clap::Args)]
pub struct StepsArgs {
    /// The recording, and the starting model.
    #[command(flatten)]
    input: Ch2Input,
    /// Effects to add, in order.
    #[arg(long, required = true)]
    effect: Vec<Effect>,
    /// Write the plot here (PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    #[command(flatten)]
    format: Format,
}

/// Runs it.
pub fn run(a: &StepsArgs) -> Result<()> {
    let (r, data, m, bar) = a.input.open("stepping")?;
    let steps = lab::steps(&r, &data, &m, &a.effect, &ReplayConfig::default())?;
    bar.finish();
    if let Some(p) = &a.plot {
        lab::write_steps_plot(p, &steps)?;
    }
    a.format.print(&steps, |s| lab::steps_table(s))
}
