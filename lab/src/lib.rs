//! # lab: stamp-lab's library
//!
//! Compare a model of the encoder and the shaft with measurements, see where it fails, find
//! the missing physical effect, add it, and watch the error fall — in the residuals and in
//! the real-time estimator's own estimates. The binary `stamp-lab` is a thin front end
//! (`lab/README.md`); the model file format is documented in `lab/MODEL.md`.
//!
//! - [`Model`]: the effects ([`Effect`]) and their parameters, read from and written to
//!   TOML (the `model` crate, re-exported here); [`corrections`](corrections()) turns it into
//!   the [`estimator::Corrections`] that [`replay`] applies to the stamps, as the daemon does.
//! - [`Data`]: a recording's channel-1 transitions with the reference (channel 2, or without
//!   it [`Data::with_plant`]: a smoother over channel 1's stamps driven by the plant model)
//!   and the operating condition at each.
//! - [`compare`](compare()): the residual under a model and where it fails.
//! - [`diagnose`](diagnose()): which missing effects explain the residual, cross-validated.
//! - [`add`]: fit an effect jointly with the model's.
//! - [`replay`](replay()): the estimator run offline with the model's corrections.
//! - [`steps`](steps()): the error after each added effect.
//! - [`analog`]: analog sin/cos encoders — the in-place Kalman calibration of the
//!   interpolation between lines and the plant model's own diagnosis (`lab/ANALOG.md`).
//!
//! Without the default `cli` feature the library needs no plotting or terminal crates.
//!
//! ## Example
//! ```
//! use lab::{corrections, Effect, Model};
//!
//! let text = r#"
//! format = "stamp-lab-model/1"
//! counts_per_rev = 400
//! [eccentricity]
//! amplitude = 0.1
//! phase = 0.0
//! [delay]
//! seconds = 2e-6
//! "#;
//! let model = Model::parse(text, "model.toml".as_ref())?;
//! assert_eq!(model.effects(), [Effect::Eccentricity, Effect::Delay]);
//! // The residual a quarter revolution in (edge 100 of 400 at angle 2π·99.5/400).
//! assert!((model.edge_residual(100, 400) - 0.1 * (std::f64::consts::TAU * 99.5 / 400.0).sin()).abs() < 1e-12);
//! // The estimator adds the negated prediction to each stamp.
//! let corrections = corrections(&model, 400, "model.toml".as_ref())?;
//! assert!((corrections.edge(100) + model.edge_residual(100, 400)).abs() < 1e-12);
//! assert_eq!(corrections.delay(), 2e-6);
//! # Ok::<(), lab::LabError>(())
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

pub mod analog;
mod compare;
mod coverage;
mod data;
mod diagnose;
mod diagnose_identified;
mod diagnose_load;
mod driven_load;
mod driven_load_fit;
mod error;
mod estimators;
#[cfg(feature = "cli")]
mod estimators_plot;
mod fit;
mod freeze;
/// The model's types under the path the lab's modules name them by.
mod model {
    pub(crate) use ::model::*;
}
mod load_step;
mod motor_model;
mod noise;
mod plant_reference;
#[cfg(feature = "cli")]
mod progress;
mod reference_silence;
mod replay;
#[cfg(feature = "cli")]
mod report;
#[cfg(feature = "cli")]
mod report_plot;
mod shaft_identification;
mod shaft_play;
mod shaft_smoother;
mod steps;
#[cfg(feature = "cli")]
mod steps_plot;

use std::path::Path;

pub use ::model::{
    angle, Backlash, ClockDrift, Conditions, Delay, Drift, Eccentricity, Effect, Hysteresis,
    InertialTorsion, LineErrors, Model, ModelError, QuadraturePhase, Scale, Torsion, UnknownEffect,
    ViscousTorsion, MODEL_FORMAT,
};
pub use compare::{compare, residuals, Comparison, Group, Order, Segment};
pub use coverage::{Coverage, WARN_BELOW};
pub use data::{Cycles, Data, Edges, ReferenceKind};
pub use diagnose::{
    diagnose, Candidate, Diagnosis, Unresolved, MIN_EXPLAINED, MIN_RMS, NOISE_FLOOR_METHOD,
};
pub use diagnose_identified::{diagnose_recording, IdentifiedPlay};
pub use driven_load_fit::{LoadFit, Variant, FIT_S, UNDECIDED_PLAY};
pub use error::LabError;
pub use estimators::{
    candidates, estimators, replay_with, Choice, EstimatorsReport, Ranked, UnknownEstimator,
    ESTIMATOR_NAMES,
};
#[cfg(feature = "cli")]
pub use estimators_plot::write_estimators_plot;
pub use freeze::FreezeTiming;
/// A model's corrections in the estimator's form, as the daemon copies them at start.
pub use model_estimator::corrections;
pub use motor_model::{HeldCommand, MotorModel};
pub use noise::Place;
#[cfg(feature = "cli")]
pub use progress::Progress;
pub use replay::{replay, write_csv, ReplayConfig, ReplayRow, ReplaySummary, StoreMode};
#[cfg(feature = "cli")]
pub use report::write_report;
pub use shaft_identification::{
    identify as identify_shaft, smoothed_identified, ShaftIdentification,
};
pub use shaft_smoother::{smoothed as smoothed_shaft, LoadModel, Noise as ShaftNoise, Transitions};
pub use steps::{steps, table as steps_table, Step};
#[cfg(feature = "cli")]
pub use steps_plot::write_steps_plot;

/// Reads the recording in `dir` strictly and prepares it for the analysis.
pub fn open(dir: &Path) -> Result<(recording::Recording, Data), LabError> {
    let rec = recording::Recording::read(dir)?;
    let data = Data::new(&rec)?;
    Ok((rec, data))
}

/// The model in `path`, or the ideal model; checked against the recording's resolution
/// (`counts_per_rev` of channel 1) and servo rate, as the daemon checks it.
pub fn load_model(
    path: Option<&Path>,
    counts_per_rev: u32,
    servo_hz: f64,
) -> Result<Model, LabError> {
    Ok(match path {
        Some(p) => Model::load_for(p, counts_per_rev, servo_hz, "the recording")?,
        None => Model::default(),
    })
}

/// The quasi-static play and twist effects the driven load takes the place of.
pub(crate) const LOAD_TERMS: [Effect; 5] = [
    Effect::Torsion,
    Effect::Backlash,
    Effect::Hysteresis,
    Effect::InertialTorsion,
    Effect::ViscousTorsion,
];

/// The driven load fitted to what `model` leaves (without its quasi-static play and twist,
/// which the load's equation takes the place of).
pub fn fit_driven_load(data: &Data, model: &Model) -> Option<LoadFit> {
    driven_load_fit::fit(data, &residuals(data, &without_load(model)))
}

/// `model` without the driven load and the quasi-static terms it takes the place of.
fn without_load(model: &Model) -> Model {
    let mut m = model.without(Effect::DrivenLoad);
    for e in LOAD_TERMS {
        m = m.without(e);
    }
    m
}

/// [`fit_driven_load`] with the motor's path given densely: at `t` (s, from channel 1's
/// first transition, increasing) the motor at `x` (counts) moving at `v` (counts/s), cubic
/// in between (a smoother's path, [`smoothed_shaft`], in place of the curve through channel
/// 1's transitions); `from` (a load fitted before, on the curve) is one of the fit's starts.
pub fn fit_driven_load_on(
    data: &Data,
    model: &Model,
    [t, x, v]: [&[f64]; 3],
    from: Option<&::model::DrivenLoad>,
) -> Option<LoadFit> {
    let motor = driven_load::Motor::through(t, x, v.to_vec());
    driven_load_fit::fit_on(data, &residuals(data, &without_load(model)), motor, from)
}

/// What the driven load `load` leaves of `model`'s residual (mean removed, at every
/// transition) on the motor's path given densely, as in [`fit_driven_load_on`]; `None`
/// when it runs away.
pub fn driven_load_left_on(
    data: &Data,
    model: &Model,
    [t, x, v]: [&[f64]; 3],
    load: &::model::DrivenLoad,
) -> Option<Vec<f64>> {
    let motor = driven_load::Motor::through(t, x, v.to_vec());
    driven_load_fit::left_on(data, &residuals(data, &without_load(model)), &motor, load)
}

/// The model with `effect` added, all its effects refitted jointly on `data` (the driven
/// load: fitted to what the others leave, in place of the quasi-static play and twist).
pub fn add(data: &Data, model: &Model, effect: Effect) -> Result<Model, LabError> {
    if effect == Effect::DrivenLoad {
        let f =
            fit_driven_load(data, model).ok_or_else(|| LabError::Fit(effect.name().to_string()))?;
        let mut m = model.clone();
        for e in LOAD_TERMS {
            m = m.without(e);
        }
        m.driven_load = Some(f.load);
        return Ok(m);
    }
    let mut effects: Vec<Effect> = model
        .effects()
        .into_iter()
        .filter(|e| !matches!(e, Effect::ClockDrift | Effect::DrivenLoad))
        .collect();
    let mut ppm = model.clock_drift.map(|c| c.ppm);
    if effect == Effect::ClockDrift {
        let t = freeze::timing(&data.cycles, data.meta.servo_hz, data.meta.clock_hz, 0.0);
        ppm = Some(t.measured_ppm);
    } else if !effects.contains(&effect) {
        effects.push(effect);
    }
    // With a driven load the others are fitted to what its twist leaves (the reference moved
    // onto the simulated load).
    let shifted;
    let data = match &model.driven_load {
        Some(p) => {
            let mut d = data.clone();
            let twist = driven_load::predicted(&d.edges, p, 1.0 / d.meta.servo_hz)
                .ok_or_else(|| LabError::Fit(Effect::DrivenLoad.name().to_string()))?;
            d.edges.reference.iter_mut().zip(twist).for_each(|(r, t)| *r += t);
            shifted = d;
            &shifted
        }
        None => data,
    };
    let mut m = fit::fit_model(data, &effects, ppm)
        .ok_or_else(|| LabError::Fit(effect.name().to_string()))?;
    // The driven load is kept as fitted (the others are refitted without it).
    m.driven_load = model.driven_load;
    Ok(m)
}
