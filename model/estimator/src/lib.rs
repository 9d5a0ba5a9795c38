//! # model-estimator: a model in the estimator's terms
//!
//! The `model` crate reads stamp-lab's model files into plain numbers
//! ([`CorrectionTerms`], [`OperatingTracker`]) and the estimator applies its own
//! preallocated [`Corrections`] under an [`Operating`] condition; neither depends on the
//! other (they are formats the others agree on). This crate is the one copy from one to the
//! other, used by the daemon (at start, and each cycle) and by `stamp-lab replay`, so both
//! apply a model alike.
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("model.toml");
//! std::fs::write(&path, "format = \"stamp-lab-model/1\"\ncounts_per_rev = 400\n[delay]\nseconds = 2e-6\n")?;
//! let model = model::Model::load(&path)?;
//! let corrections = model_estimator::corrections(&model, 400, &path)?;
//! assert_eq!(corrections.counts_per_rev(), 400);
//!
//! let tracker = model::OperatingTracker::new(1000.0, 0.0);
//! let op = model_estimator::operating(&tracker);
//! assert_eq!(op.command, tracker.command());
//! # Ok(())
//! # }
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use estimator::{Corrections, EstimatorError, Operating};
use model::{CorrectionTerms, Model, ModelError, OperatingTracker};

/// The estimator corrections of `model` (read from `path`, named in errors) for channel 1 of
/// `counts_per_rev` counts: every prediction negated (the reference offset is not
/// corrected: it is the counters' alignment).
pub fn corrections(
    model: &Model,
    counts_per_rev: u32,
    path: &Path,
) -> Result<Corrections, ModelError> {
    from_terms(&model.correction_terms(counts_per_rev)?, path)
}

/// Copies `terms` (of the model file at `path`) into the estimator's preallocated
/// [`Corrections`]; a term the estimator refuses is an error naming the file and the model
/// key it comes from.
pub fn from_terms(terms: &CorrectionTerms, path: &Path) -> Result<Corrections, ModelError> {
    copy(terms).map_err(|(key, e)| ModelError::Invalid {
        path: path.to_path_buf(),
        line: 0,
        key: key.to_string(),
        reason: format!("cannot be applied by the estimator: {e}"),
    })
}

/// The copy itself; a refusal comes back with the model key it stems from.
fn copy(t: &CorrectionTerms) -> Result<Corrections, (&'static str, EstimatorError)> {
    let mut c = Corrections::new(t.counts_per_rev).map_err(|e| ("counts_per_rev", e))?;
    c.set_edges(&t.edges).map_err(|e| ("line_errors", e))?;
    c.set_delay(t.delay_s).map_err(|e| ("delay.seconds", e))?;
    c.set_torsion(t.per_volt, t.per_acceleration).map_err(|e| ("torsion", e))?;
    c.set_backlash(t.half_gap).map_err(|e| ("backlash.gap", e))?;
    c.set_hysteresis(t.half_gap_motion).map_err(|e| ("hysteresis.gap", e))?;
    c.set_scale(t.scale).map_err(|e| ("scale.error", e))?;
    c.set_clock_drift(t.drift_ppm).map_err(|e| ("clock_drift.ppm", e))?;
    Ok(c)
}

/// The operating condition `tracker` holds, as the estimator takes it (each cycle: a copy
/// of five numbers, no allocation).
#[inline]
pub fn operating(tracker: &OperatingTracker) -> Operating {
    Operating {
        command: tracker.command(),
        acceleration: tracker.acceleration(),
        side: tracker.side(),
        motion_side: tracker.motion_side(),
        command_rate: tracker.command_rate(),
    }
}

/// What the daemon and `stamp-lab replay` add to the corrected estimate `e` after the
/// estimator (the model's drift trend and the twist's rate,
/// [`CorrectionTerms::after_estimate`]), `seconds` after the run's first freeze, bounded as
/// the estimator bounds its own corrections: the drift's position trend grows with the run
/// time, so beyond [`Corrections::shift_limit`] it is held at the bound, its velocity trend
/// is left out (the trend no longer describes the machine), and `e` is flagged
/// [`Flags::CORRECTION_CLAMPED`](estimator::Flags::CORRECTION_CLAMPED). Read `tracker`
/// before it observes this cycle.
#[inline]
pub fn add_after_estimate(
    e: &mut estimator::Estimate,
    terms: &CorrectionTerms,
    corrections: &Corrections,
    seconds: f64,
    tracker: &OperatingTracker,
) {
    let (dx, dv) = terms.after_estimate(seconds, e.velocity, tracker);
    let limit = corrections.shift_limit();
    if dx.abs() <= limit {
        e.position += dx;
        e.velocity += dv;
        return;
    }
    let (_, trend_v) = terms.trend(seconds, e.velocity, tracker.acceleration());
    let trend_v = if trend_v.is_finite() { trend_v } else { 0.0 };
    e.position += dx.clamp(-limit, limit);
    e.velocity += dv - trend_v;
    e.quality.flags |= estimator::Flags::CORRECTION_CLAMPED;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drifting(offset_per_s: f64) -> (CorrectionTerms, Corrections) {
        let (_dir, path) = testkit::temp_file(
            "model.toml",
            &format!(
                "format = \"stamp-lab-model/1\"\ncounts_per_rev = 400\n[drift]\noffset_per_s = {offset_per_s}\ndelay_per_s = 0.0\n"
            ),
        );
        let model = Model::load(&path).unwrap();
        let terms = model.correction_terms(400).unwrap();
        let corrections = from_terms(&terms, &path).unwrap();
        (terms, corrections)
    }

    fn estimate(velocity: f64) -> estimator::Estimate {
        estimator::Estimate { position: 0.0, velocity, ..Default::default() }
    }

    /// Inside the bound the trend is added as it is; a run long enough for the offset's
    /// trend to pass the bound is held at it, without its velocity trend, and flagged.
    #[test]
    fn the_drift_trend_is_held_at_the_shift_limit_and_flagged() {
        let (terms, corrections) = drifting(2.0);
        let limit = corrections.shift_limit();
        let tracker = OperatingTracker::new(1000.0, 0.0);

        let mut e = estimate(100.0);
        add_after_estimate(&mut e, &terms, &corrections, 10.0, &tracker);
        assert_eq!((e.position, e.velocity), (-20.0, 98.0));
        assert!(!e.quality.flags.contains(estimator::Flags::CORRECTION_CLAMPED));

        let seconds = 3.0 * limit / 2.0;
        let mut e = estimate(100.0);
        add_after_estimate(&mut e, &terms, &corrections, seconds, &tracker);
        assert_eq!((e.position, e.velocity), (-limit, 100.0));
        assert!(e.quality.flags.contains(estimator::Flags::CORRECTION_CLAMPED));
    }
}
