//! The analog interpolator the loop runs when `[analog]` is enabled: its configuration and
//! the calibration table, read at start.
//!
//! The table file is stamp-lab's (`stamp-lab calibrate-analog -o TABLE.toml`):
//! `[analog_calibration]` with `lines` (the encoder's) and `points`, the N equally spaced
//! values of `ε(τa)` over `τa ∈ [0, 1)`, lines. It is read by the `model` crate's parser
//! ([`model::Table::load`]), the one the calibration writes with, and copied into the
//! estimator's fixed-size [`CalibrationTable`] (at most
//! [`MAX_CALIBRATION_POINTS`](estimator::MAX_CALIBRATION_POINTS) points, each within ±½ line).

use std::path::{Path, PathBuf};

use estimator::{AnalogInterpolator, CalibrationTable, EstimatorError, MAX_CALIBRATION_POINTS};
use model::ModelError;

use crate::config::Config;

/// Why the analog interpolator could not be set up (the message names the file or key; the
/// variants say what is wrong, with the values).
#[derive(Debug, thiserror::Error)]
pub enum AnalogSetupError {
    /// The table file cannot be read or parsed, or a value in it is wrong.
    #[error("analog.calibration")]
    Table(#[source] ModelError),
    /// The table is for another encoder.
    #[error(
        "analog.calibration: {}: the table is for an encoder of {table} lines, but {key} gives {lines}",
        path.display()
    )]
    Lines {
        /// The table file.
        path: PathBuf,
        /// The table's `lines`.
        table: u32,
        /// The configuration key holding the encoder's resolution.
        key: String,
        /// The encoder's lines from that key.
        lines: u32,
    },
    /// More points than the loop's fixed-size table holds.
    #[error(
        "analog.calibration: {}: {points} points, more than the {MAX_CALIBRATION_POINTS} the loop holds",
        path.display()
    )]
    TooManyPoints {
        /// The table file.
        path: PathBuf,
        /// The table's points.
        points: usize,
    },
    /// A correction of more than half a line.
    #[error(
        "analog.calibration: {}: point {index} is {value} lines; a correction of more than half a \
         line cannot be told from the next line",
        path.display()
    )]
    PointTooLarge {
        /// The table file.
        path: PathBuf,
        /// The point's index.
        index: usize,
        /// Its value, lines.
        value: f64,
    },
    /// The estimator refuses the table.
    #[error("analog.calibration: {}", path.display())]
    Refused {
        /// The table file.
        path: PathBuf,
        /// The estimator's reason.
        #[source]
        reason: EstimatorError,
    },
    /// The estimator refuses the `[analog]` settings.
    #[error("analog.calibration: [analog]")]
    Settings(#[source] EstimatorError),
}

/// The interpolator `[analog]` describes, with its calibration table loaded; `None` when
/// the section is not enabled.
pub fn load_analog(config: &Config) -> Result<Option<AnalogInterpolator>, AnalogSetupError> {
    let a = &config.analog;
    if !a.enabled {
        return Ok(None);
    }
    let table = match &a.calibration {
        Some(path) => {
            let (cpr, key) = config.estimated_counts_per_rev();
            load_table(path, cpr / 4, key)?
        }
        None => CalibrationTable::none(),
    };
    AnalogInterpolator::new(a.interpolator_config(), table)
        .map(Some)
        .map_err(AnalogSetupError::Settings)
}

/// Reads the table file at `path` for an encoder of `lines` lines (`key` holds its
/// resolution, for the error).
pub fn load_table(
    path: &Path,
    lines: u32,
    key: &str,
) -> Result<CalibrationTable, AnalogSetupError> {
    let t = model::Table::load(path).map_err(AnalogSetupError::Table)?;
    let path = path.to_path_buf();
    if t.lines != lines {
        return Err(AnalogSetupError::Lines { path, table: t.lines, key: key.to_string(), lines });
    }
    if t.points.len() > MAX_CALIBRATION_POINTS {
        return Err(AnalogSetupError::TooManyPoints { path, points: t.points.len() });
    }
    if let Some((index, value)) = t.points.iter().enumerate().find(|(_, v)| v.abs() > 0.5) {
        return Err(AnalogSetupError::PointTooLarge { path, index, value: *value });
    }
    CalibrationTable::new(&t.points).map_err(|reason| AnalogSetupError::Refused { path, reason })
}
