//! `stamp-lab estimators`: every estimator and setting replayed against the reference,
//! ranked.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::input::{open, ReferenceArgs};
use crate::output::{emit, print_json};

/// Every estimator and setting replayed against the reference, ranked; the best one the
/// daemon runs as its `[estimator]` section.
#[derive(clap::Args)]
pub struct EstimatorsArgs {
    /// Recording directory.
    rec: PathBuf,
    /// Model file for the fit's corrections (default: the ideal model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Write the plot here (PNG): position against velocity error.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the daemon's `[estimator]` section here.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs it.
pub fn run(a: &EstimatorsArgs) -> Result<()> {
    let reference = ReferenceArgs::channel_2();
    let (r, data, m, bar) = open(&a.rec, a.model.as_deref(), &reference, "replaying")?;
    let report = lab::estimators(&r, &data, &m, &mut |_, _| {})?;
    bar.finish();
    if let Some(p) = &a.plot {
        lab::write_estimators_plot(p, &report)?;
    }
    if let Some(c) = &a.config {
        std::fs::write(c, &report.config).with_context(|| format!("writing {}", c.display()))?;
    }
    if a.json {
        print_json(&report)
    } else {
        emit(&report.text())
    }
}
