//! What can go wrong in the lab.

use std::path::PathBuf;

/// An error of the lab library.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// The recording breaks the format (the error names file, line and problem).
    #[error(transparent)]
    Recording(#[from] recording::RecordingError),
    /// The model file cannot be used.
    #[error(transparent)]
    Model(#[from] crate::ModelError),
    /// The recording has no reference: neither channel-2 stamps nor channel-2 counts.
    #[error("the recording has no reference channel 2 (no ch2 stamps in edges.csv and no ch2 column in cycles.csv): there is nothing to compare channel 1 with")]
    NoReference,
    /// Too little data to analyse.
    #[error("the recording is too short to analyse: {0}")]
    TooShort(String),
    /// A setting is unusable.
    #[error("{0}")]
    Config(String),
    /// The fit is degenerate (the data do not determine the effect's parameters).
    #[error("cannot fit {0}: the recording does not determine its parameters")]
    Fit(String),
    /// An output file cannot be written.
    #[error("{}: {message}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}
