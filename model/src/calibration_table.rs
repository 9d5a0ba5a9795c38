//! The analog calibration table ε(τa) (seed §3.4 and §4.3.3, `lab/ANALOG.md`): written and
//! read as `[analog_calibration]` TOML, applied by linear interpolation. stamp-lab builds it
//! (`stamp-lab calibrate-analog`), the daemon applies it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{read_text, write_text};
use crate::locate::{line_at, line_of};
use crate::ModelError;

/// ε(τa) at `points.len()` equally spaced τa = k/N over [0, 1), in lines, for an encoder of
/// `lines` lines: the true intra-line position is τa + ε(τa).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Lines of the encoder.
    pub lines: u32,
    /// ε at τa = k/N, lines.
    pub points: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct TableFile {
    analog_calibration: Table,
}

/// `x` wrapped into [−0.5, 0.5).
pub fn wrap(x: f64) -> f64 {
    x - (x + 0.5).floor()
}

/// `x` wrapped into [0, 1).
pub fn fract01(x: f64) -> f64 {
    x - x.floor()
}

impl Table {
    /// ε at `tau_a` (any real; taken mod 1) by linear interpolation between the points.
    pub fn epsilon(&self, tau_a: f64) -> f64 {
        let n = self.points.len();
        if n == 0 {
            return 0.0;
        }
        let x = fract01(tau_a) * n as f64;
        let i = (x.floor() as usize).min(n - 1);
        let f = x - i as f64;
        self.points[i] * (1.0 - f) + self.points[(i + 1) % n] * f
    }

    /// The table's mean (the constant no in-place calibration can observe).
    pub fn mean(&self) -> f64 {
        self.points.iter().sum::<f64>() / self.points.len().max(1) as f64
    }

    /// Largest |self − other| over τa after removing each table's mean, lines.
    pub fn max_difference(&self, other: &Table) -> f64 {
        let (ma, mb) = (self.mean(), other.mean());
        let n = self.points.len().max(other.points.len()).max(1);
        (0..n)
            .map(|k| {
                let t = k as f64 / n as f64;
                ((self.epsilon(t) - ma) - (other.epsilon(t) - mb)).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The table file's text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&TableFile { analog_calibration: self.clone() }).unwrap_or_default()
    }

    /// Writes the table file.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        write_text(path, &self.to_toml())
    }

    /// Reads a table file; a missing key or an empty or non-finite table is an error naming
    /// the file, the line and the key.
    pub fn load(path: &Path) -> Result<Table, ModelError> {
        let text = read_text(path)?;
        Table::parse(&text, path)
    }

    /// Parses and checks table TOML `text`; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Table, ModelError> {
        let file: TableFile = toml::from_str(text).map_err(|e| ModelError::Parse {
            path: path.to_path_buf(),
            line: e.span().map_or(0, |s| line_at(text, s.start)),
            message: crate::error::excerpt(e.message().trim_end()),
        })?;
        let t = file.analog_calibration;
        let invalid = |key: &str, reason: &str| ModelError::Invalid {
            path: PathBuf::from(path),
            line: line_of(text, key),
            key: key.to_string(),
            reason: reason.to_string(),
        };
        if t.lines == 0 {
            return Err(invalid("analog_calibration.lines", "must be at least 1"));
        }
        if t.points.is_empty() {
            return Err(invalid(
                "analog_calibration.points",
                "must be a non-empty list of finite numbers",
            ));
        }
        if t.points.iter().any(|v| !v.is_finite()) {
            return Err(invalid(
                "analog_calibration.points",
                "holds a value that is not a finite number",
            ));
        }
        Ok(t)
    }
}
