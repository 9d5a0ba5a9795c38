//! What can go wrong in the analog calibration.

use std::path::PathBuf;

/// An error of the analog calibration: the file (and line, where there is one) and what is
/// wrong.
#[derive(Debug, thiserror::Error)]
pub enum AnalogError {
    /// The recording itself breaks the format.
    #[error(transparent)]
    Recording(#[from] recording::RecordingError),
    /// The calibration table file cannot be read, written or used.
    #[error(transparent)]
    Table(#[from] ::model::ModelError),
    /// A file cannot be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A row or value of an input file is wrong (line 0: the file as a whole).
    #[error("{}:{line}: {message}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// 1-based line number, 0 when the problem is the whole file.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// The data do not determine the calibration (too short, too slow, ...).
    #[error("cannot calibrate: {0}")]
    Calibration(String),
}

impl AnalogError {
    pub(crate) fn input(path: &std::path::Path, line: u64, message: impl Into<String>) -> Self {
        AnalogError::Input { path: path.to_path_buf(), line, message: message.into() }
    }

    pub(crate) fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        AnalogError::Io { path: path.to_path_buf(), message: e.to_string() }
    }
}
