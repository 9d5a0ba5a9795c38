//! The analog subcommands of `stamp-lab`: `calibrate-analog`, `diagnose-plant`, `add-plant`
//! (lab/ANALOG.md).

use std::path::{Path, PathBuf};

use lab::analog::{
    add_plant, calibrate, diagnose_plant, verify, AnalogError, AnalogInput, Plant, PlantEffect,
    Signals, TableConfig, Verification,
};

/// The analog encoder's subcommands (flattened into `stamp-lab`'s).
#[derive(Debug, clap::Subcommand)]
pub enum AnalogCommand {
    /// Calibrate an analog sin/cos encoder in place: Kalman smoother over the rough position, table ε(τa).
    CalibrateAnalog {
        /// Recording directory with analog.csv.
        rec: PathBuf,
        /// Plant file (default: the seed's table 2).
        #[arg(long)]
        plant: Option<PathBuf>,
        /// How the ADC codes are normalised (as the estimator's `[analog]` settings).
        #[command(flatten)]
        signals: SignalArgs,
        /// The table file to write.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
        /// Write PNG plots and index.md (with the sensitivity study) into this directory.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Print the verification as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Rank the plant effects missing from the plant model by the smoother's disturbance they explain.
    DiagnosePlant {
        /// Recording directory with analog.csv.
        rec: PathBuf,
        /// Plant file (default: the seed's table 2).
        #[arg(long)]
        plant: Option<PathBuf>,
        /// How the ADC codes are normalised (as the estimator's `[analog]` settings).
        #[command(flatten)]
        signals: SignalArgs,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Fit a plant effect (coulomb, viscous, torque_ratio, cogging) into the plant and write it.
    AddPlant {
        /// Recording directory with analog.csv.
        rec: PathBuf,
        /// Plant file (default: the seed's table 2).
        #[arg(long)]
        plant: Option<PathBuf>,
        /// How the ADC codes are normalised (as the estimator's `[analog]` settings).
        #[command(flatten)]
        signals: SignalArgs,
        /// The effect: coulomb, viscous, torque_ratio or cogging.
        #[arg(long, value_parser = parse_effect)]
        effect: PlantEffect,
        /// The new plant file.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
    },
}

/// The normalisation of the ADC codes: it must match the real-time side's for the table to hold.
#[derive(Debug, Clone, clap::Args)]
pub struct SignalArgs {
    /// ADC codes of the signals' zeros, `A,B` (default 2048,2048).
    #[arg(long, value_delimiter = ',', num_args = 1, value_name = "A,B")]
    center: Option<Vec<f64>>,
    /// Amplitudes of the signals in ADC codes, `A,B` (default 1800,1800).
    #[arg(long, value_delimiter = ',', num_args = 1, value_name = "A,B")]
    amplitude: Option<Vec<f64>>,
}

impl SignalArgs {
    fn signals(&self) -> Result<Signals, AnalogError> {
        let pair = |v: &Option<Vec<f64>>, name: &str, default: [f64; 2]| match v.as_deref() {
            None => Ok(default),
            Some([a, b]) => Ok([*a, *b]),
            Some(other) => Err(AnalogError::Calibration(format!(
                "--{name}: expected two numbers A,B, got {other:?}"
            ))),
        };
        let d = Signals::default();
        Ok(Signals {
            center: pair(&self.center, "center", d.center)?,
            amplitude: pair(&self.amplitude, "amplitude", d.amplitude)?,
        })
    }
}

fn parse_effect(s: &str) -> Result<PlantEffect, String> {
    PlantEffect::parse(s).ok_or_else(|| {
        format!("unknown plant effect `{s}` (coulomb, viscous, torque_ratio, cogging)")
    })
}

fn load(
    rec: &Path,
    plant: Option<&Path>,
    signals: &SignalArgs,
) -> Result<(AnalogInput, Plant), AnalogError> {
    let p = match plant {
        Some(path) => Plant::load(path)?,
        None => Plant::default(),
    };
    let input = AnalogInput::read_with(rec, p.current_per_volt, signals.signals()?)?;
    Ok((input, p))
}

impl AnalogCommand {
    /// Runs the command; what it prints is returned.
    pub fn run(&self) -> Result<String, AnalogError> {
        let cfg = TableConfig::default();
        match self {
            AnalogCommand::CalibrateAnalog { rec, plant, signals, out, report, json } => {
                let (input, p) = load(rec, plant.as_deref(), signals)?;
                let cal = calibrate(&input, &p, &cfg)?;
                cal.table.save(out)?;
                let v = verify(&input, &p, &cfg, &cal, report.is_some())?;
                if let Some(dir) = report {
                    let d = diagnose_plant(&input, &p, &cfg)?;
                    lab::analog::write_report(dir, &input, &cal, &v, &d)?;
                }
                Ok(if *json {
                    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
                } else {
                    summary(&v, out)
                })
            }
            AnalogCommand::DiagnosePlant { rec, plant, signals, json } => {
                let (input, p) = load(rec, plant.as_deref(), signals)?;
                let d = diagnose_plant(&input, &p, &cfg)?;
                Ok(if *json {
                    serde_json::to_string_pretty(&d).unwrap_or_default() + "\n"
                } else {
                    d.text()
                })
            }
            AnalogCommand::AddPlant { rec, plant, signals, effect, out } => {
                let (input, p) = load(rec, plant.as_deref(), signals)?;
                let before = verify(&input, &p, &cfg, &calibrate(&input, &p, &cfg)?, false)?;
                let new = add_plant(&input, &p, *effect, &cfg)?;
                let after = verify(&input, &new, &cfg, &calibrate(&input, &new, &cfg)?, false)?;
                new.save(out)?;
                Ok(format!(
                    "added {}: smoothed-minus-corrected residual rms {:.5} -> {:.5} lines; wrote {}\n{}",
                    effect.name(),
                    before.residual_after.rms,
                    after.residual_after.rms,
                    out.display(),
                    new.to_toml()
                ))
            }
        }
    }
}

/// The text summary of a calibration.
fn summary(v: &Verification, out: &Path) -> String {
    let mut s = format!(
        "table written to {}\n{} samples, {} in the table\nresidual (smoothed − position): rough ±{:.4} (rms {:.4}) -> corrected ±{:.4} (rms {:.4}) lines\nfirst-difference velocity minus smoothed: rough rms {:.2} -> corrected rms {:.2} lines/s\n",
        out.display(),
        v.samples,
        v.kept,
        v.residual_before.max,
        v.residual_before.rms,
        v.residual_after.max,
        v.residual_after.rms,
        v.velocity_before.rms,
        v.velocity_after.rms
    );
    if let Some(t) = &v.truth {
        s += &format!(
            "against the truth: rough ±{:.4} (rms {:.4}) -> corrected ±{:.4} (rms {:.4}) lines; table error {:.4} lines (means removed)\n",
            t.rough_error.max, t.rough_error.rms, t.corrected_error.max, t.corrected_error.rms, t.table_error
        );
    }
    s
}
