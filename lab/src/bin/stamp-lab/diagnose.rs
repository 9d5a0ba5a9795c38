//! `stamp-lab diagnose`: the effects missing from the model, ranked by the residual they
//! explain.

use std::path::PathBuf;

use anyhow::Result;

use crate::input::{open, ReferenceArgs};
use crate::output::{emit, print_json};

/// Rank the effects missing from the model by the residual they explain (cross-validated).
#[derive(clap::Args)]
pub struct DiagnoseArgs {
    /// Recording directory.
    rec: PathBuf,
    #[command(flatten)]
    reference: ReferenceArgs,
    /// Model file (default: the ideal model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs it.
pub fn run(a: &DiagnoseArgs) -> Result<()> {
    let (_, data, m, bar) = open(&a.rec, a.model.as_deref(), &a.reference, "diagnosing")?;
    let d = lab::diagnose(&data, &m);
    bar.finish();
    if a.json {
        print_json(&d)
    } else {
        emit(&d.text())
    }
}
