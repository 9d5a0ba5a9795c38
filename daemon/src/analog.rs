//! The analog interpolator the loop runs when `[analog]` is enabled: its configuration and
//! the calibration table, read at start.
//!
//! The table file is stamp-lab's (`stamp-lab calibrate-analog -o TABLE.toml`):
//! `[analog_calibration]` with `lines` (the encoder's) and `points`, the N equally spaced
//! values of `ε(τa)` over `τa ∈ [0, 1)`, lines. It is read by the `model` crate's parser
//! ([`model::Table::load`]), the one the calibration writes with, and copied into the
//! estimator's fixed-size [`CalibrationTable`] (at most
//! [`MAX_CALIBRATION_POINTS`](estimator::MAX_CALIBRATION_POINTS) points, each within ±½ line).

use std::path::Path;

use estimator::{AnalogInterpolator, CalibrationTable, MAX_CALIBRATION_POINTS};

use crate::config::Config;

/// Why the analog interpolator could not be set up (the message names the file or key).
#[derive(Debug, thiserror::Error)]
#[error("analog.calibration: {0}")]
pub struct AnalogSetupError(String);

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
        .map_err(|e| AnalogSetupError(format!("[analog]: {e}")))
}

/// Reads the table file at `path` for an encoder of `lines` lines (`key` holds its
/// resolution, for the error).
pub fn load_table(
    path: &Path,
    lines: u32,
    key: &str,
) -> Result<CalibrationTable, AnalogSetupError> {
    let t = model::Table::load(path).map_err(|e| AnalogSetupError(e.to_string()))?;
    let at = path.display();
    if t.lines != lines {
        return Err(AnalogSetupError(format!(
            "{at}: the table is for an encoder of {} lines, but {key} gives {lines}",
            t.lines
        )));
    }
    if t.points.len() > MAX_CALIBRATION_POINTS {
        return Err(AnalogSetupError(format!(
            "{at}: {} points, more than the {MAX_CALIBRATION_POINTS} the loop holds",
            t.points.len()
        )));
    }
    if let Some((k, v)) = t.points.iter().enumerate().find(|(_, v)| v.abs() > 0.5) {
        return Err(AnalogSetupError(format!(
            "{at}: point {k} is {v} lines; a correction of more than half a line cannot be told \
             from the next line"
        )));
    }
    CalibrationTable::new(&t.points).map_err(|e| AnalogSetupError(format!("{at}: {e}")))
}
