//! The model file from stamp-lab (`stamp-lab-model/1`, `lab/MODEL.md`), loaded at start
//! and turned into the estimator's [`Corrections`], which the loop applies live.
//!
//! The daemon depends on the `lab` library (without its `cli` feature: no plotting or
//! terminal crates) because the model format lives there: recordings go into stamp-lab,
//! stamp-lab fits a model, and the model comes back into the estimator here. One parser,
//! one conversion ([`lab::Model::corrections`]), so `stamp-lab replay` and the daemon apply
//! exactly the same corrections.

use std::path::{Path, PathBuf};

use estimator::Corrections;
use lab::{Effect, Model, ModelError};

/// A model file ready for the loop: its corrections for the estimated channel, and what
/// the loop needs to build the operating condition each cycle. Everything is allocated
/// here, at start.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveModel {
    path: PathBuf,
    effects: Vec<Effect>,
    corrections: Corrections,
    backlash_lag_s: f64,
}

impl LiveModel {
    /// Reads the model file at `path` for an estimated channel of `counts_per_rev` counts
    /// per revolution (`key` names the configuration key holding that resolution, for the
    /// error). Errors name the file, the line and the model key.
    pub fn load(path: &Path, counts_per_rev: u32, key: &str) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            action: "read",
            source,
        })?;
        let model = Model::parse(&text, path)?;
        check_resolution(&model, &text, path, counts_per_rev, key)?;
        let corrections = model
            .corrections(counts_per_rev)
            .map_err(|e| locate(e, &text, path))?;
        Ok(LiveModel {
            path: path.to_path_buf(),
            effects: model.effects(),
            corrections,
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

    /// `backlash.lag_s`: the side of the play is the drive's sign this long ago, s.
    pub fn backlash_lag_s(&self) -> f64 {
        self.backlash_lag_s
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

/// The model must be for the estimated encoder's resolution.
fn check_resolution(
    model: &Model,
    text: &str,
    path: &Path,
    counts_per_rev: u32,
    key: &str,
) -> Result<(), ModelError> {
    let invalid = |model_key: &str, reason: String| ModelError::Invalid {
        path: path.to_path_buf(),
        line: line_of(text, model_key),
        key: model_key.to_string(),
        reason,
    };
    if let Some(c) = model.counts_per_rev.filter(|c| *c != counts_per_rev) {
        return Err(invalid(
            "counts_per_rev",
            format!(
                "the model is for {c} counts per revolution, the estimated encoder has \
                 {counts_per_rev} ({key})"
            ),
        ));
    }
    if let Some(t) = model
        .line_errors
        .as_ref()
        .filter(|t| t.offsets.len() != counts_per_rev as usize)
    {
        return Err(invalid(
            "line_errors.offsets",
            format!(
                "has {} entries, the estimated encoder has {counts_per_rev} counts per \
                 revolution ({key})",
                t.offsets.len()
            ),
        ));
    }
    Ok(())
}

/// A conversion error (which knows the key but not the file) with the file and line.
fn locate(e: ModelError, text: &str, path: &Path) -> ModelError {
    match e {
        ModelError::Invalid { key, reason, .. } => ModelError::Invalid {
            path: path.to_path_buf(),
            line: line_of(text, &key),
            key,
            reason,
        },
        other => other,
    }
}

/// The 1-based line where dotted `key` is set (under its table header), or where its table
/// starts; 0 when it is not in the file.
fn line_of(text: &str, key: &str) -> usize {
    let (table, leaf) = match key.rsplit_once('.') {
        Some((t, l)) => (Some(t), l),
        None => (None, key),
    };
    let mut in_table = table.is_none();
    let mut header = 0;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') {
            let name = l.trim_matches(|c| c == '[' || c == ']').trim();
            in_table = table == Some(name);
            if in_table {
                header = i + 1;
            }
            continue;
        }
        let name = l.split('=').next().unwrap_or("").trim();
        if in_table && name == leaf {
            return i + 1;
        }
    }
    header
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_of_finds_keys_under_their_table() {
        let text = "format = \"x\"\ncounts_per_rev = 4\n[delay]\nseconds = 1.0\n[backlash]\n";
        assert_eq!(line_of(text, "counts_per_rev"), 2);
        assert_eq!(line_of(text, "delay.seconds"), 4);
        assert_eq!(line_of(text, "backlash.gap"), 5);
        assert_eq!(line_of(text, "torsion.counts_per_volt"), 0);
    }
}
