//! `stamp-lab compare`: the residual of channel 1's transitions against the model's
//! prediction from the reference.

use std::path::PathBuf;

use anyhow::Result;

use crate::input::ModelInput;
use crate::output::Format;

/// Residual of the channel-1 transitions against the model's prediction from the reference.
#[derive(clap::Args)]
pub struct CompareArgs {
    #[command(flatten)]
    input: ModelInput,
    #[command(flatten)]
    format: Format,
    /// Write PNG plots and index.md into this directory.
    #[arg(long)]
    report: Option<PathBuf>,
}

/// Runs it.
pub fn run(a: &CompareArgs) -> Result<()> {
    let (_, data, m, bar) = a.input.open("comparing")?;
    let c = lab::compare(&data, &m);
    if let Some(dir) = &a.report {
        bar.phase("plotting", 2);
        // Before: the ideal model, under the model compared (unless that is the ideal).
        let ideal = lab::Model::default();
        let before = (!m.effects().is_empty()).then_some(&ideal);
        lab::write_report(dir, &data, &m, &c, before)?;
        bar.finish();
        eprintln!("report written to {}", dir.join("index.md").display());
    }
    bar.finish();
    a.format.print(&c, lab::Comparison::text)
}
