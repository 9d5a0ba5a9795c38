//! What every analysis reads: the recording (checked), the reference it is scored against,
//! the model; a progress bar for long inputs.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use lab::Progress;

/// Which reference the residual is taken against.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Reference {
    /// Channel 2 when the recording has it, else the plant smoother (needs `--plant`).
    Auto,
    /// Channel 2 only.
    Ch2,
    /// The plant smoother over channel 1's stamps, even when channel 2 is there.
    Plant,
}

#[derive(clap::Args)]
pub struct ReferenceArgs {
    /// The reference: channel 2, or a smoother over channel 1's stamps driven by the plant model.
    #[arg(long, value_enum, default_value_t = Reference::Auto)]
    pub reference: Reference,
    /// Plant file (`[plant]`, lab/ANALOG.md) for the plant reference.
    #[arg(long)]
    pub plant: Option<PathBuf>,
}

impl ReferenceArgs {
    /// Channel 2 only (the analyses that need its edges).
    pub fn channel_2() -> Self {
        ReferenceArgs { reference: Reference::Ch2, plant: None }
    }
}

/// A recording, its reference and the model to judge it by: the inputs of `compare`,
/// `diagnose` and `add`.
#[derive(clap::Args)]
pub struct ModelInput {
    /// Recording directory.
    pub rec: PathBuf,
    #[command(flatten)]
    pub reference: ReferenceArgs,
    /// Model file (default: the ideal model).
    #[arg(long)]
    pub model: Option<PathBuf>,
}

impl ModelInput {
    /// [`open`] of these inputs.
    pub fn open(&self, what: &str) -> Result<Opened> {
        open(&self.rec, self.model.as_deref(), &self.reference, what)
    }
}

/// A recording scored against its channel 2, and the model to judge it by: the inputs of
/// `estimators` and `steps`.
#[derive(clap::Args)]
pub struct Ch2Input {
    /// Recording directory.
    pub rec: PathBuf,
    /// Model file (default: the ideal model).
    #[arg(long)]
    pub model: Option<PathBuf>,
}

impl Ch2Input {
    /// [`open`] of these inputs.
    pub fn open(&self, what: &str) -> Result<Opened> {
        open(&self.rec, self.model.as_deref(), &ReferenceArgs::channel_2(), what)
    }
}

/// Inputs larger than this (bytes of `cycles.csv` and `edges.csv`) show a progress bar.
const LONG_INPUT: u64 = 20_000_000;

/// Whether the recording in `dir` is long enough for a progress bar.
pub fn is_long(dir: &Path) -> bool {
    let size = |f: &str| std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
    size(recording::CYCLES_FILE) + size(recording::EDGES_FILE) > LONG_INPUT
}

/// Reads a recording; a final row cut off mid-line (the writer was killed, `kill -9`) is
/// dropped with a warning, not a refusal: every complete row before it is still the
/// measurement. Anything else wrong is an error naming file and line.
pub fn read_recording(rec: &Path) -> Result<recording::Recording> {
    let (r, dropped) = recording::Recording::read_lenient(rec)
        .with_context(|| format!("recording {}", rec.display()))?;
    for d in dropped {
        eprintln!("warning: {d} (the writer stopped mid-row; the rows before it are read)");
    }
    Ok(r)
}

/// What [`open`] gives: the recording, its prepared data, the model, the progress bar.
pub type Opened = (recording::Recording, lab::Data, lab::Model, Progress);

/// Reads and prepares the recording and the model; the progress bar (phases: reading,
/// preparing, then the caller's `what`) is left for the caller to finish.
pub fn open(
    rec: &Path,
    model: Option<&Path>,
    reference: &ReferenceArgs,
    what: &str,
) -> Result<Opened> {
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
pub fn usable(r: &recording::Recording) -> Result<()> {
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
        [c.u, c.x_est, c.v_est, c.a_est].iter().flatten().any(|x| !x.is_finite())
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
