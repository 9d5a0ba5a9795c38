//! `stamp-lab replay`: the real-time estimator run offline with the model's corrections.

use std::path::PathBuf;

use anyhow::{Context, Result};
use lab::{Progress, StoreMode};

use crate::input::{is_long, read_recording, usable};
use crate::output::{emit, print_json};

/// Run the real-time estimator offline with the model's corrections.
#[derive(clap::Args)]
pub struct ReplayArgs {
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
    /// Stamps in a fixed fit's window (adaptive: the largest, default 32; with only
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
}

/// Runs it.
pub fn run(a: &ReplayArgs) -> Result<()> {
    let context = || format!("recording {}", a.rec.display());
    let r = read_recording(&a.rec)?;
    usable(&r).with_context(context)?;
    let data = match lab::Data::new(&r) {
        Ok(d) => Some(d),
        Err(lab::LabError::NoReference) => None,
        Err(e) => return Err(e.into()),
    };
    let m = lab::load_model(a.model.as_deref(), r.meta.ch1.counts_per_rev, r.meta.servo_hz)?;
    let mode = match (a.skip, a.delay) {
        (Some(s), _) => StoreMode::Skip(s),
        (None, Some(d)) => StoreMode::Delay(d),
        _ => StoreMode::Recorded,
    };
    let choice = settings(a.estimator, a.order, a.stamps, a.jerk_psd);
    let bar = Progress::new("replaying", r.cycles.len() as u64, is_long(&a.rec));
    let (rows, summary) =
        lab::replay_with(&r, data.as_ref(), &m, choice, mode, &mut |k, _| bar.set(k as u64))?;
    bar.finish();
    lab::write_csv(&a.out, &rows)?;
    if a.json {
        return print_json(&summary);
    }
    let f = |v: Option<f64>| {
        v.map(|x| format!("{x:.6}")).unwrap_or_else(|| "n/a (no reference)".into())
    };
    emit(&format!(
        "estimator {choice}\n\
         error against the reference (channel 2), RMS, constant offset removed:\n  \
         position   {} counts\n  \
         velocity   {} counts/s\n  \
         the count  {} counts (no estimator: what a controller reading the counter gets)\n\
         {} cycles written to {}\n",
        f(summary.rms_position),
        f(summary.rms_velocity),
        f(summary.rms_quantized),
        rows.len(),
        a.out.display()
    ))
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
        (None, None, None) => {
            lab::Choice::Adaptive { order: 3, stamps: estimator::MAX_STAMPS as u8 }
        }
        (None, order, _) => {
            let o = order.unwrap_or(2);
            lab::Choice::Fit { order: o, stamps: o.saturating_add(1).max(3) }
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
