//! The seam for models from the analysis tools: corrections applied to each stamp before
//! the fit.
//!
//! The model file format belongs to stamp-lab (later). This daemon reads the part it can
//! apply today, a signal-path delay (`delay_s`), and refuses the parts it cannot apply yet
//! (`corrections`, `torsion`, `backlash`) with an error naming the key, rather than
//! silently ignoring them.

use std::path::Path;

use estimator::Transition;
use serde::Deserialize;

/// A model that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("model.path {path:?}: cannot read: {source}")]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a model.
    #[error("model.path {path:?}: {message}")]
    Invalid {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong, naming the key.
        message: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    #[serde(default)]
    delay_s: f64,
    #[serde(default)]
    corrections: Vec<f64>,
    #[serde(default)]
    torsion: Option<toml::Value>,
    #[serde(default)]
    backlash: Option<toml::Value>,
}

/// The model format this daemon reads.
pub const MODEL_FORMAT: &str = "stampd-model/0";

/// Corrections applied to every stamp, allocation-free.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StampModel {
    /// Signal-path delay, ticks: the transition happened this long before its stamp.
    delay_ticks: u64,
}

impl StampModel {
    /// No correction.
    pub fn identity() -> Self {
        StampModel::default()
    }

    /// A model with a signal-path delay of `delay_s` at `clock_hz`.
    pub fn with_delay(delay_s: f64, clock_hz: f64) -> Self {
        StampModel {
            delay_ticks: (delay_s * clock_hz).round().max(0.0) as u64,
        }
    }

    /// Reads a model file.
    pub fn load(path: &Path, clock_hz: f64) -> Result<Self, ModelError> {
        let invalid = |message: String| ModelError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let file: ModelFile =
            toml::from_str(&text).map_err(|e| invalid(e.to_string().trim_end().to_string()))?;
        if file.format != MODEL_FORMAT {
            return Err(invalid(format!(
                "format: {:?} is not {MODEL_FORMAT:?}",
                file.format
            )));
        }
        if !(file.delay_s.is_finite() && file.delay_s >= 0.0) {
            return Err(invalid("delay_s: must be finite and not negative".into()));
        }
        let unsupported = [
            ("corrections", !file.corrections.is_empty()),
            ("torsion", file.torsion.is_some()),
            ("backlash", file.backlash.is_some()),
        ];
        if let Some((key, _)) = unsupported.iter().find(|(_, given)| *given) {
            return Err(invalid(format!(
                "{key}: not applied by this version of stampd yet"
            )));
        }
        Ok(StampModel::with_delay(file.delay_s, clock_hz))
    }

    /// The corrected transition.
    #[inline]
    pub fn apply(&self, tr: Transition) -> Transition {
        Transition {
            t: tr.t.saturating_sub(self.delay_ticks),
            count: tr.count,
        }
    }

    /// The delay, ticks.
    pub fn delay_ticks(&self) -> u64 {
        self.delay_ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<StampModel, ModelError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("model.toml");
        std::fs::write(&path, text).unwrap();
        StampModel::load(&path, 20e6)
    }

    #[test]
    fn a_delay_shifts_every_stamp() {
        let m = load("format = \"stampd-model/0\"\ndelay_s = 2.5e-6\n").unwrap();
        assert_eq!(m.delay_ticks(), 50);
        let t = m.apply(Transition { t: 1000, count: 3 });
        assert_eq!(t, Transition { t: 950, count: 3 });
        assert_eq!(StampModel::identity().apply(t), t);
    }

    #[test]
    fn bad_and_unsupported_models_name_the_key() {
        let e = load("format = \"other\"\n").unwrap_err().to_string();
        assert!(e.contains("format"), "{e}");
        let e = load("format = \"stampd-model/0\"\ndelay_s = -1.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("delay_s"), "{e}");
        let e = load("format = \"stampd-model/0\"\ncorrections = [0.1, -0.1]\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("corrections") && e.contains("not applied"),
            "{e}"
        );
        let e = load("format = \"stampd-model/0\"\nfoo = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("foo"), "{e}");
    }
}
