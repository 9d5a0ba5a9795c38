//! What can go wrong reading a model or a calibration table.

use std::path::{Path, PathBuf};

/// A model file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file cannot be read or written.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The model file.
        path: PathBuf,
        /// "read" or "write".
        action: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not valid TOML for a model.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The model file.
        path: PathBuf,
        /// 1-based line of the problem.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A value is out of range.
    #[error("{}:{line}: `{key}`: {reason}", path.display())]
    Invalid {
        /// The model file (empty when the model did not come from a file).
        path: PathBuf,
        /// 1-based line of the key (0 when unknown).
        line: usize,
        /// The dotted key.
        key: String,
        /// What is wrong.
        reason: String,
    },
}

/// At most 300 characters of a parser's `message` (it may quote a value of any length), with
/// `…` when cut.
pub(crate) fn excerpt(message: &str) -> String {
    const MAX: usize = 300;
    match message.char_indices().nth(MAX) {
        Some((at, _)) => format!("{}…", &message[..at]),
        None => message.to_string(),
    }
}

/// The text of the file at `path`, or [`ModelError::Io`] naming it ("read").
pub(crate) fn read_text(path: &Path) -> Result<String, ModelError> {
    std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        action: "read",
        source,
    })
}

/// Writes `text` to `path`, or [`ModelError::Io`] naming it ("write").
pub(crate) fn write_text(path: &Path, text: &str) -> Result<(), ModelError> {
    std::fs::write(path, text).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        action: "write",
        source,
    })
}
