//! `stamp-lab`: compare the model with the measurements, see where it fails, find the
//! missing physical effect, add it, watch the error fall. See `lab/README.md`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use lab::{Effect, Progress, ReplayConfig, StoreMode};

#[derive(Parser)]
#[command(
    name = "stamp-lab",
    version,
    about = "Compare an encoder model with recordings, find and add the missing effect"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Residual of the channel-1 transitions against the model's prediction from the reference.
    Compare {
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
        /// Write PNG plots and index.md into this directory.
        #[arg(long)]
        report: Option<PathBuf>,
    },
    /// Rank the effects missing from the model by the residual they explain (cross-validated).
    Diagnose {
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
    },
    /// Fit an effect jointly with the model's and write the new model.
    Add {
        /// Recording directory.
        rec: PathBuf,
        #[command(flatten)]
        reference: ReferenceArgs,
        /// Model file (default: the ideal model).
        #[arg(long)]
        model: Option<PathBuf>,
        /// The effect to add.
        #[arg(long)]
        effect: Effect,
        /// The new model file.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
    },
    /// Run the real-time estimator offline with the model's corrections.
    Replay {
        /// Recording directory.
        rec: PathBuf,
        /// Model file (default: the ideal model).
        #[arg(long)]
        model: Option<PathBuf>,
        /// The estimator: fit, adaptive, count, finite-difference, inverse-time, hostmot2,
        /// kalman (the model's corrections apply to fit and adaptive only). Default: adaptive,
        /// or a fixed fit when --order or --stamps is given.
        #[arg(long)]
        estimator: Option<lab::Choice>,
        /// Polynomial order of a fixed fit (adaptive: the highest; default 2, adaptive 3).
        #[arg(long)]
        order: Option<u8>,
        /// Stamps in a fixed fit's window (adaptive: the largest, default 16; with only
        /// --order given, 3 or order + 1 if more).
        #[arg(long)]
        stamps: Option<u8>,
        /// Kalman: power spectral density of the white jerk, counts²/s⁵ (default 1e16).
        #[arg(long)]
        jerk_psd: Option<f64>,
        /// Store only every (S+1)-th transition.
        #[arg(long, conflicts_with = "delay")]
        skip: Option<u32>,
        /// After a stored transition store none for D seconds.
        #[arg(long)]
        delay: Option<f64>,
        /// Output CSV, one row per cycle.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Every estimator and setting replayed against the reference, ranked; the best one the
    /// daemon runs as its `[estimator]` section.
    Estimators {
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
    },
    /// The error after each step: ideal → +A → +A+B ...
    Steps {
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
    },
    /// Analog encoders: calibrate-analog, diagnose-plant, add-plant (lab/ANALOG.md).
    #[command(flatten)]
    Analog(lab::analog::AnalogCommand),
}

/// Which reference the residual is taken against.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Reference {
    /// Channel 2 when the recording has it, else the plant smoother (needs `--plant`).
    Auto,
    /// Channel 2 only.
    Ch2,
    /// The plant smoother over channel 1's stamps, even when channel 2 is there.
    Plant,
}

#[derive(clap::Args)]
struct ReferenceArgs {
    /// The reference: channel 2, or a smoother over channel 1's stamps driven by the plant model.
    #[arg(long, value_enum, default_value_t = Reference::Auto)]
    reference: Reference,
    /// Plant file (`[plant]`, lab/ANALOG.md) for the plant reference.
    #[arg(long)]
    plant: Option<PathBuf>,
}

/// Inputs larger than this (bytes of `cycles.csv` and `edges.csv`) show a progress bar.
const LONG_INPUT: u64 = 20_000_000;

/// Whether the recording in `dir` is long enough for a progress bar.
fn is_long(dir: &Path) -> bool {
    let size = |f: &str| std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
    size(recording::CYCLES_FILE) + size(recording::EDGES_FILE) > LONG_INPUT
}

/// Reads a recording; a final row cut off mid-line (the writer was killed, `kill -9`) is
/// dropped with a warning, not a refusal: every complete row before it is still the
/// measurement. Anything else wrong is an error naming file and line.
fn read_recording(rec: &Path) -> Result<recording::Recording> {
    let (r, dropped) = recording::Recording::read_lenient(rec)
        .with_context(|| format!("recording {}", rec.display()))?;
    for d in dropped {
        eprintln!("warning: {d} (the writer stopped mid-row; the rows before it are read)");
    }
    Ok(r)
}

/// Reads and prepares the recording and the model; the progress bar (phases: reading,
/// preparing, then the caller's `what`) is left for the caller to finish.
fn open(
    rec: &Path,
    model: Option<&Path>,
    reference: &ReferenceArgs,
    what: &str,
) -> Result<(recording::Recording, lab::Data, lab::Model, Progress)> {
    let bar = Progress::new("reading", 3, is_long(rec));
    let context = || format!("recording {}", rec.display());
    let r = read_recording(rec)?;
    usable(&r).with_context(context)?;
    bar.phase("preparing", 1);
    let data = prepare(&r, reference).with_context(context)?;
    // Every analysis says what it could use, and warns below 90 %.
    eprintln!("{}: {}", rec.display(), data.coverage.line());
    if let Some(w) = data.coverage.warning() {
        eprintln!("{}: {w}", rec.display());
    }
    bar.phase(what, 2);
    let m = lab::load_model(model, r.meta.ch1.counts_per_rev, r.meta.servo_hz)?;
    Ok((r, data, m, bar))
}

/// A recording the analyses can use: plausible rates, a clock that advances, finite values.
/// A degenerate one is refused with the reason instead of giving NaN statistics.
fn usable(r: &recording::Recording) -> Result<()> {
    let m = &r.meta;
    if !(1.0..=1e6).contains(&m.servo_hz) {
        anyhow::bail!(
            "meta.toml: servo_hz = {:e} Hz is not a plausible servo rate (1 Hz to 1 MHz)",
            m.servo_hz
        );
    }
    if !(1e3..=1e10).contains(&m.clock_hz) {
        anyhow::bail!(
            "meta.toml: clock_hz = {:e} Hz is not a plausible stamp clock (1 kHz to 10 GHz)",
            m.clock_hz
        );
    }
    if let [first, .., last] = r.cycles.as_slice() {
        if last.t <= first.t {
            anyhow::bail!(
                "cycles.csv: t stays at {} over all {} cycles: the recording's clock does not advance",
                first.t,
                r.cycles.len()
            );
        }
    }
    let not_finite = |c: &recording::Cycle| {
        [c.u, c.x_est, c.v_est, c.a_est]
            .iter()
            .flatten()
            .any(|x| !x.is_finite())
    };
    if let Some((i, c)) = r.cycles.iter().enumerate().find(|(_, c)| not_finite(c)) {
        anyhow::bail!(
            "cycles.csv:{}: cycle {}: u, x_est, v_est or a_est is not a finite number",
            i + 2,
            c.cycle
        );
    }
    Ok(())
}

/// The data against the chosen reference: channel 2, or the plant smoother.
fn prepare(r: &recording::Recording, reference: &ReferenceArgs) -> Result<lab::Data> {
    let plant = || -> Result<lab::Data> {
        let Some(p) = &reference.plant else {
            anyhow::bail!(
                "the plant reference needs --plant P.toml (the recording has no channel 2, or --reference plant was given)"
            );
        };
        let plant = lab::analog::Plant::load(p)?;
        Ok(lab::Data::with_plant(r, &plant)?)
    };
    match reference.reference {
        Reference::Plant => plant(),
        Reference::Ch2 => Ok(lab::Data::new(r)?),
        Reference::Auto => match lab::Data::new(r) {
            Err(lab::LabError::NoReference) if reference.plant.is_some() => plant(),
            Err(lab::LabError::NoReference) => Err(anyhow::anyhow!(
                "{}; give --plant P.toml to use a smoother over channel 1's stamps driven by the plant model as the reference",
                lab::LabError::NoReference
            )),
            d => Ok(d?),
        },
    }
}

/// The estimator with the settings given on the command line (no estimator: adaptive, or
/// a fixed fit when an order or a window is given).
fn settings(
    c: Option<lab::Choice>,
    order: Option<u8>,
    stamps: Option<u8>,
    psd: Option<f64>,
) -> lab::Choice {
    let c = match (c, order, stamps) {
        (Some(c), _, _) => c,
        (None, None, None) => lab::Choice::Adaptive {
            order: 3,
            stamps: estimator::MAX_STAMPS as u8,
        },
        (None, order, _) => {
            let o = order.unwrap_or(2);
            lab::Choice::Fit {
                order: o,
                stamps: o.saturating_add(1).max(3),
            }
        }
    };
    let (o, s, p) = match c {
        lab::Choice::Fit { order, stamps } | lab::Choice::Adaptive { order, stamps } => {
            (order, stamps, 0.0)
        }
        lab::Choice::Kalman { jerk_psd } => (0, 0, jerk_psd),
        c => return c,
    };
    c.with_settings(order.unwrap_or(o), stamps.unwrap_or(s), psd.unwrap_or(p))
}

/// Writes `text` to stdout; a closed pipe (`stamp-lab ... | head`) is not an error.
fn emit(text: &str) -> Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

fn print_json(v: &impl serde::Serialize) -> Result<()> {
    emit(&(serde_json::to_string_pretty(v)? + "\n"))
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Analog(c) => emit(&c.run()?)?,
        Command::Compare {
            rec,
            reference,
            model,
            json,
            report,
        } => {
            let (_, data, m, bar) = open(&rec, model.as_deref(), &reference, "comparing")?;
            let c = lab::compare(&data, &m);
            if let Some(dir) = report {
                bar.phase("plotting", 2);
                lab::write_report(&dir, &data, &m, &c)?;
                bar.finish();
                eprintln!("report written to {}", dir.join("index.md").display());
            }
            bar.finish();
            if json {
                print_json(&c)?;
            } else {
                emit(&c.text())?;
            }
        }
        Command::Diagnose {
            rec,
            reference,
            model,
            json,
        } => {
            let (_, data, m, bar) = open(&rec, model.as_deref(), &reference, "diagnosing")?;
            let d = lab::diagnose(&data, &m);
            bar.finish();
            if json {
                print_json(&d)?;
            } else {
                emit(&d.text())?;
            }
        }
        Command::Add {
            rec,
            reference,
            model,
            effect,
            out,
        } => {
            let (_, data, m, bar) = open(&rec, model.as_deref(), &reference, "fitting")?;
            let before = lab::compare(&data, &m);
            let new = lab::add(&data, &m, effect)?;
            bar.finish();
            new.save(&out)?;
            let after = lab::compare(&data, &new);
            emit(&format!(
                "added {effect}: residual rms {:.5} -> {:.5} counts; freeze rms {:.2} -> {:.2} ticks; wrote {}\n",
                before.rms,
                after.rms,
                before.freeze.rms_ticks,
                after.freeze.rms_ticks,
                out.display()
            ))?;
            emit(&format!("{}\n", new.params_json(effect)))?;
        }
        Command::Replay {
            rec,
            model,
            estimator,
            order,
            stamps,
            jerk_psd,
            skip,
            delay,
            out,
            json,
        } => {
            let r = read_recording(&rec)?;
            usable(&r).with_context(|| format!("recording {}", rec.display()))?;
            let data = match lab::Data::new(&r) {
                Ok(d) => Some(d),
                Err(lab::LabError::NoReference) => None,
                Err(e) => return Err(e.into()),
            };
            let m = lab::load_model(model.as_deref(), r.meta.ch1.counts_per_rev, r.meta.servo_hz)?;
            let mode = match (skip, delay) {
                (Some(s), _) => StoreMode::Skip(s),
                (None, Some(d)) => StoreMode::Delay(d),
                _ => StoreMode::Recorded,
            };
            let choice = settings(estimator, order, stamps, jerk_psd);
            let bar = Progress::new("replaying", r.cycles.len() as u64, is_long(&rec));
            let (rows, summary) =
                lab::replay_with(&r, data.as_ref(), &m, choice, mode, &mut |k, _| {
                    bar.set(k as u64)
                })?;
            bar.finish();
            lab::write_csv(&out, &rows)?;
            if json {
                print_json(&summary)?;
            } else {
                let f = |v: Option<f64>| {
                    v.map(|x| format!("{x:.6}"))
                        .unwrap_or_else(|| "n/a (no reference)".into())
                };
                emit(&format!("estimator {choice}\n"))?;
                emit(&format!(
                    "rms_position {} counts\nrms_velocity {} counts/s\nrms_quantized {} counts\n{} cycles written to {}\n",
                    f(summary.rms_position),
                    f(summary.rms_velocity),
                    f(summary.rms_quantized),
                    rows.len(),
                    out.display()
                ))?;
            }
        }
        Command::Estimators {
            rec,
            model,
            plot,
            config,
            json,
        } => {
            let reference = ReferenceArgs {
                reference: Reference::Ch2,
                plant: None,
            };
            let (r, data, m, bar) = open(&rec, model.as_deref(), &reference, "replaying")?;
            let report = lab::estimators(&r, &data, &m, &mut |_, _| {})?;
            bar.finish();
            if let Some(p) = plot {
                lab::write_estimators_plot(&p, &report)?;
            }
            if let Some(c) = config {
                std::fs::write(&c, &report.config)
                    .with_context(|| format!("writing {}", c.display()))?;
            }
            if json {
                print_json(&report)?;
            } else {
                emit(&report.text())?;
            }
        }
        Command::Steps {
            rec,
            model,
            effect,
            plot,
            json,
        } => {
            let (r, data, m, bar) = open(
                &rec,
                model.as_deref(),
                &ReferenceArgs {
                    reference: Reference::Ch2,
                    plant: None,
                },
                "stepping",
            )?;
            let steps = lab::steps(&r, &data, &m, &effect, &ReplayConfig::default())?;
            bar.finish();
            if let Some(p) = plot {
                lab::write_steps_plot(&p, &steps)?;
            }
            if json {
                print_json(&steps)?;
            } else {
                emit(&lab::steps_table(&steps))?;
            }
        }
    }
    Ok(())
}
