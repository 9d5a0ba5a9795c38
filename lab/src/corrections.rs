//! A model's corrections in the estimator's form (the daemon does the same at start).

use ::model::{CorrectionTerms, Model, ModelError};
use estimator::{Corrections, EstimatorError};

/// The estimator corrections of `model` for channel 1 of `counts_per_rev` counts: every
/// prediction negated (the reference offset is not corrected: it is the counters' alignment).
pub fn corrections(model: &Model, counts_per_rev: u32) -> Result<Corrections, ModelError> {
    estimator_corrections(&model.correction_terms(counts_per_rev)?)
}

/// Copies `terms` into the estimator's preallocated [`Corrections`]; a term the estimator
/// refuses is an error naming the model key it comes from.
pub fn estimator_corrections(terms: &CorrectionTerms) -> Result<Corrections, ModelError> {
    let bad = |key: &str, e: EstimatorError| ModelError::Invalid {
        path: Default::default(),
        line: 0,
        key: key.to_string(),
        reason: format!("cannot be applied by the estimator: {e}"),
    };
    let mut c = Corrections::new(terms.counts_per_rev).map_err(|e| bad("counts_per_rev", e))?;
    c.set_edges(&terms.edges)
        .map_err(|e| bad("line_errors", e))?;
    c.set_delay(terms.delay_s)
        .map_err(|e| bad("delay.seconds", e))?;
    c.set_torsion(terms.per_volt, terms.per_acceleration)
        .map_err(|e| bad("torsion", e))?;
    c.set_backlash(terms.half_gap)
        .map_err(|e| bad("backlash.gap", e))?;
    c.set_hysteresis(terms.half_gap_motion)
        .map_err(|e| bad("hysteresis.gap", e))?;
    c.set_scale(terms.scale)
        .map_err(|e| bad("scale.error", e))?;
    c.set_clock_drift(terms.drift_ppm)
        .map_err(|e| bad("clock_drift.ppm", e))?;
    Ok(c)
}
