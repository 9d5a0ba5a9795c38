//! `stamp-lab add`: fits an effect jointly with the model's and writes the new model.

use std::path::PathBuf;

use anyhow::Result;
use lab::Effect;

use crate::input::ModelInput;
use crate::output::emit;

/// Fit an effect jointly with the model's and write the new model.
#[derive(clap::Args)]
pub struct AddArgs {
    #[command(flatten)]
    input: ModelInput,
    /// The effect to add.
    #[arg(long)]
    effect: Effect,
    /// The new model file.
    #[arg(short = 'o', long = "out")]
    out: PathBuf,
    /// Write the new model's compare report (PNG plots and index.md) into this directory,
    /// with the model it started from drawn underneath.
    #[arg(long)]
    report: Option<PathBuf>,
}

/// Runs it.
pub fn run(a: &AddArgs) -> Result<()> {
    let (_, data, m, bar) = a.input.open("fitting")?;
    let before = lab::compare(&data, &m);
    let new = lab::add(&data, &m, a.effect)?;
    bar.finish();
    new.save(&a.out)?;
    let after = lab::compare(&data, &new);
    if let Some(dir) = &a.report {
        lab::write_report(dir, &data, &new, &after, Some(&m))?;
        eprintln!("report written to {}", dir.join("index.md").display());
    }
    emit(&format!(
        "added {}: residual rms {:.5} -> {:.5} counts; freeze rms {:.2} -> {:.2} ticks; wrote {}\n",
        a.effect,
        before.rms,
        after.rms,
        before.freeze.rms_ticks,
        after.freeze.rms_ticks,
        a.out.display()
    ))?;
    emit(&format!("{}\n", new.params_json(a.effect)))
}
