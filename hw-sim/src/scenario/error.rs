//! Why a scenario could not be loaded or recorded.

use std::path::PathBuf;

/// A scenario that cannot be loaded: every variant names the file (or `--set` argument)
/// and, where there is one, the key.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read scenario: {source}")]
    Read {
        /// The scenario file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML, or a key is unknown, missing or of the wrong type (the
    /// message names the key and, for the file, the line).
    #[error("{origin}: {message}")]
    Parse {
        /// The scenario file (or `<string>`).
        origin: String,
        /// What the TOML reader said, naming the key.
        message: String,
    },
    /// A `--set KEY=VALUE` override is malformed, names an unknown key or gives a bad value.
    #[error("--set {arg}: {message}")]
    Set {
        /// The override as given.
        arg: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// The values parse but cannot be simulated.
    #[error("{origin}: `{key}`: {reason}")]
    Invalid {
        /// The scenario file (or `<string>`).
        origin: String,
        /// Dotted path of the offending key.
        key: String,
        /// What is wrong.
        reason: String,
    },
}
