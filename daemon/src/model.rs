//! The model file from stamp-lab (`stamp-lab-model/1`, `lab/MODEL.md`), loaded at start by
//! the `model` crate's one loader (the one stamp-lab uses, with the same messages) and
//! copied into the estimator's [`Corrections`] (by `model_estimator`, as stamp-lab replay
//! does), which the loop applies live.

use std::path::{Path, PathBuf};

use estimator::Corrections;
use model::{CorrectionTerms, Effect, Model, ModelError};

/// A model file ready for the loop: its corrections for the estimated channel, and what
/// the loop needs to build the operating condition each cycle. Everything is allocated
/// here, at start.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveModel {
    path: PathBuf,
    effects: Vec<Effect>,
    corrections: Corrections,
    terms: CorrectionTerms,
    backlash_lag_s: f64,
}

impl LiveModel {
    /// Reads the model file at `path` for an estimated channel of `counts_per_rev` counts
    /// per revolution and a loop at `servo_hz` (`key` names the configuration key holding
    /// that resolution, for the error). Errors name the file, the line and the model key,
    /// with stamp-lab's messages (one loader).
    pub fn load(
        path: &Path,
        counts_per_rev: u32,
        servo_hz: f64,
        key: &str,
    ) -> Result<Self, ModelError> {
        let encoder = format!("the estimated encoder ({key})");
        let model = Model::load_for(path, counts_per_rev, servo_hz, &encoder)?;
        let terms = model.correction_terms(counts_per_rev)?;
        let corrections = model_estimator::from_terms(&terms, path)?;
        Ok(LiveModel {
            path: path.to_path_buf(),
            effects: model.effects(),
            corrections,
            terms,
            backlash_lag_s: model.backlash.map_or(0.0, |b| b.lag_s),
        })
    }

    /// The file the model came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The effects the model holds, in [`Effect::ALL`] order.
    pub fn effects(&self) -> &[Effect] {
        &self.effects
    }

    /// The corrections the estimator applies.
    pub fn corrections(&self) -> &Corrections {
        &self.corrections
    }

    /// The model's terms: the loop adds what the estimator has no input for (the drift's
    /// trend, the twist's rate) with [`CorrectionTerms::after_estimate`], as
    /// `stamp-lab replay` does.
    pub fn terms(&self) -> &CorrectionTerms {
        &self.terms
    }

    /// `backlash.lag_s`: the side of the play is the drive's sign this long ago, s.
    pub fn backlash_lag_s(&self) -> f64 {
        self.backlash_lag_s
    }

    /// The model's effects the loop does not apply: their corrections need a state the
    /// estimator does not keep yet (the driven load's simulated twist). `stamp-lab compare`
    /// and `replay` apply them; the daemon says so at start instead of ignoring them.
    pub fn not_applied(&self) -> Vec<Effect> {
        self.effects.iter().copied().filter(|e| *e == Effect::DrivenLoad).collect()
    }

    /// The effects as text, for the start-up log: `"eccentricity, delay"` or `"ideal"`.
    pub fn describe(&self) -> String {
        if self.effects.is_empty() {
            return "ideal (no effect)".into();
        }
        let names: Vec<&str> = self.effects.iter().map(|e| e.name()).collect();
        names.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The daemon refuses what stamp-lab refuses, with the same message (one loader).
    #[test]
    fn implausible_models_are_refused_as_stamp_lab_refuses_them() {
        let head = "format = \"stamp-lab-model/1\"\ncounts_per_rev = 400\n";
        for body in ["[torsion]\ncounts_per_volt = 1e300\n", "[delay]\nseconds = 1e10\n"] {
            let (_dir, path) = testkit::temp_file("m.toml", &format!("{head}{body}"));
            let ours = LiveModel::load(&path, 400, 1000.0, "channels.ch1_counts_per_rev")
                .unwrap_err()
                .to_string();
            let lab = Model::load_for(&path, 400, 1000.0, "the recording").unwrap_err().to_string();
            assert_eq!(ours, lab);
            assert!(ours.contains("m.toml:4: `"), "{ours}");
        }
    }

    /// The driven load loads (the file is valid) but is reported as not applied, while the
    /// effects the loop corrects are not.
    #[test]
    fn a_driven_load_is_reported_as_not_applied() {
        let head = "format = \"stamp-lab-model/1\"\ncounts_per_rev = 400\n";
        let body =
            "[delay]\nseconds = 1e-6\n[driven_load]\nstiffness = 2500.0\ncoulomb_velocity = 1.0\n";
        let (_dir, path) = testkit::temp_file("m.toml", &format!("{head}{body}"));
        let m = LiveModel::load(&path, 400, 1000.0, "channels.ch1_counts_per_rev").unwrap();
        assert!(m.effects().contains(&Effect::Delay), "{:?}", m.effects());
        assert_eq!(m.not_applied(), vec![Effect::DrivenLoad]);
        let (_dir, path) =
            testkit::temp_file("m.toml", &format!("{head}[delay]\nseconds = 1e-6\n"));
        let m = LiveModel::load(&path, 400, 1000.0, "channels.ch1_counts_per_rev").unwrap();
        assert!(m.not_applied().is_empty());
    }
}
