//! `stamp-lab estimators`: every estimator and setting replayed against the reference,
//! ranked.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::input::Ch2Input;
use crate::output::Format;

/// Every estimator and setting replayed against the reference, ranked; the best one the
/// daemon runs as its `[estimator]` section.
#[derive(clap::Args)]
pub struct EstimatorsArgs {
    /// The recording, and the model for the fit's corrections.
    #[command(flatten)]
    input: Ch2Input,
    /// Write the plot here (PNG): position against velocity error.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the daemon's `[estimator]` section here.
    #[arg(long)]
    config: Option<PathBuf>,
    #[command(flatten)]
    format: Format,
}

/// Runs it.
pub fn run(a: &EstimatorsArgs) -> Result<()> {
    let (r, data, m, bar) = a.input.open("replaying")?;
    let report = lab::estimators(&r, &data, &m, &mut |_, _| {})?;
    bar.finish();
    if let Some(p) = &a.plot {
        lab::write_estimators_plot(p, &report)?;
    }
    if let Some(c) = &a.config {
        std::fs::write(c, &report.config).with_context(|| format!("writing {}", c.display()))?;
    }
    a.format.print(&report, lab::EstimatorsReport::text)
}
