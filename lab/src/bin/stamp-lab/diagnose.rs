//! `stamp-lab diagnose`: the effects missing from the model, ranked by the residual they
//! explain.

use anyhow::Result;

use crate::input::ModelInput;
use crate::output::{emit, print_json};

/// Rank the effects missing from the model by the residual they explain (cross-validated).
#[derive(clap::Args)]
pub struct DiagnoseArgs {
    #[command(flatten)]
    input: ModelInput,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs it.
pub fn run(a: &DiagnoseArgs) -> Result<()> {
    let (rec, data, m, bar) = a.input.open("diagnosing")?;
    let d = lab::diagnose_recording(&rec, &data, &m);
    bar.finish();
    if a.json {
        print_json(&d)
    } else {
        emit(&d.text())
    }
}
