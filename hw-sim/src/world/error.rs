//! Why a world could not be built.

/// A world configuration that cannot be simulated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// A parameter is out of range or inconsistent; `key` is its dotted scenario path.
    #[error("`{key}`: {reason}")]
    Invalid {
        /// Dotted path of the offending key, e.g. `encoders.ch1.lines`.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl WorldError {
    pub(crate) fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid { key: key.into(), reason: reason.into() }
    }

    /// The dotted path of the offending key.
    pub fn key(&self) -> &str {
        match self {
            Self::Invalid { key, .. } => key,
        }
    }
}
