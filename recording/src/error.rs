//! The one error type of the crate: every variant names the file and, where a line is meaningful,
//! the 1-based line.

use std::io;
use std::path::{Path, PathBuf};

/// What went wrong reading or writing a recording (or its truth files).
///
/// Every variant carries the `path` of the file concerned; row-level variants carry the 1-based
/// `line` in that file (for the writer: the line the refused row would have occupied).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// An operating-system error while reading or writing `path`.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What was being done, e.g. "read", "create", "sync".
        action: &'static str,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// A required file of the recording does not exist.
    #[error("{}: missing file (required by stampd-recording/1)", path.display())]
    MissingFile {
        /// The file that should exist.
        path: PathBuf,
    },
    /// The writer refuses to overwrite an existing file.
    #[error("{}: already exists; refusing to overwrite it", path.display())]
    AlreadyExists {
        /// The existing file.
        path: PathBuf,
    },
    /// `meta.toml` is not valid TOML, or a key has the wrong type.
    #[error("{}{}: {message}", path.display(), at(*line))]
    MetaSyntax {
        /// The `meta.toml` file.
        path: PathBuf,
        /// The line of the offending text, when known.
        line: Option<u64>,
        /// The TOML parser's description.
        message: String,
    },
    /// A required key of `meta.toml` is absent.
    #[error("{}: missing required key `{key}`", path.display())]
    MissingKey {
        /// The `meta.toml` file.
        path: PathBuf,
        /// Dotted key, e.g. `ch1.counts_per_rev`.
        key: &'static str,
    },
    /// `format` is not `"stampd-recording/1"`.
    #[error("{}{}: format is {}, expected \"stampd-recording/1\"", path.display(), at(*line), excerpt(found.as_bytes()))]
    BadFormat {
        /// The `meta.toml` file.
        path: PathBuf,
        /// The line of the `format` key, when known.
        line: Option<u64>,
        /// What was found (as TOML text).
        found: String,
    },
    /// A `meta.toml` value has the right type but an impossible value (e.g. `clock_hz = 0.0`).
    #[error("{}{}: key `{key}`: {}", path.display(), at(*line), excerpt_of(message.as_bytes(), 400))]
    BadMetaValue {
        /// The `meta.toml` file.
        path: PathBuf,
        /// The line of the key, when known.
        line: Option<u64>,
        /// Dotted key.
        key: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A CSV file is empty: it has no header row.
    #[error("{}:1: empty file, expected a header row", path.display())]
    MissingHeader {
        /// The CSV file.
        path: PathBuf,
    },
    /// The header row lacks a required column.
    #[error("{}:1: missing required column `{column}`", path.display())]
    MissingColumn {
        /// The CSV file.
        path: PathBuf,
        /// The column name.
        column: &'static str,
    },
    /// The header row names a known column twice.
    #[error("{}:1: column `{column}` appears more than once", path.display())]
    DuplicateColumn {
        /// The CSV file.
        path: PathBuf,
        /// The column name.
        column: String,
    },
    /// A cell does not parse as its column's type (or a required cell is empty).
    #[error("{}:{line}: column `{column}`: {value:?} is not {expected}", path.display())]
    Malformed {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// The column.
        column: &'static str,
        /// The cell's text, at most [`MAX_EXCERPT_CHARS`] characters of it.
        value: String,
        /// What the column holds, e.g. "an unsigned 64-bit integer".
        expected: &'static str,
    },
    /// A row has a different number of fields than the header.
    #[error("{}:{line}: row has {found} fields, the header has {expected}", path.display())]
    FieldCount {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// The last line of a file has no end of line: the writer was interrupted mid-row.
    #[error("{}:{line}: truncated row (no end of line): {text:?}", path.display())]
    Truncated {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line of the incomplete row.
        line: u64,
        /// The incomplete text, at most [`MAX_EXCERPT_CHARS`] characters of it.
        text: String,
    },
    /// A CSV layer error (e.g. invalid quoting).
    #[error("{}:{line}: {message}", path.display())]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// The CSV parser's description.
        message: String,
    },
    /// `t` is smaller than the previous row's `t`.
    #[error("{}:{line}: t = {t} is before the previous row's t = {previous}", path.display())]
    TimeDecreasing {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// The previous row's `t`.
        previous: u64,
        /// This row's `t`.
        t: u64,
    },
    /// `cycle` is not larger than the previous row's (gaps are fine, repeats and steps back are not).
    #[error("{}:{line}: cycle {cycle} does not come after cycle {previous}", path.display())]
    CycleOrder {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// The previous row's cycle.
        previous: u64,
        /// This row's cycle.
        cycle: u64,
    },
    /// Two consecutive edges of a channel that stores all its transitions differ by more than
    /// `skip + 1` counts.
    #[error(
        "{}:{line}: channel {ch} count jumps from {previous} to {count}, more than {max} \
         (skip + 1) for a channel that stores all its transitions",
        path.display()
    )]
    CountJump {
        /// The edges file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// The channel, 1 or 2.
        ch: u8,
        /// Count of the previous edge of that channel.
        previous: i64,
        /// Count of this edge.
        count: i64,
        /// The largest allowed difference.
        max: u64,
    },
    /// A value for channel 2 while `meta.toml` has no `[ch2]`, or a channel number other than 1 or 2.
    #[error("{}:{line}: column `{column}`: channel {ch} is not described in meta.toml", path.display())]
    UnknownChannel {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// The column carrying the channel (`ch` or `ch2`).
        column: &'static str,
        /// The channel number.
        ch: u64,
    },
    /// The writer got a value for a column it was created without.
    #[error(
        "{}:{line}: value for column `{column}`, which this writer was created without",
        path.display()
    )]
    ColumnNotEnabled {
        /// The CSV file.
        path: PathBuf,
        /// The line the row would have occupied.
        line: u64,
        /// The column.
        column: &'static str,
    },
}

/// Longest quote of a file's text in an error, characters.
pub const MAX_EXCERPT_CHARS: usize = 80;

/// At most [`MAX_EXCERPT_CHARS`] characters of `bytes` (lossy UTF-8), with the full length
/// when cut: an error quoting a 1 GiB row must not print 1 GiB.
pub(crate) fn excerpt(bytes: &[u8]) -> String {
    excerpt_of(bytes, MAX_EXCERPT_CHARS)
}

/// At most `max` characters of `bytes`, as [`excerpt`].
pub(crate) fn excerpt_of(bytes: &[u8], max: usize) -> String {
    // A character is at most 4 bytes: decode only what can be shown.
    let head = &bytes[..bytes.len().min(4 * max)];
    let text = String::from_utf8_lossy(head);
    match text.char_indices().nth(max) {
        Some((at, _)) => format!("{}… ({} bytes)", &text[..at], bytes.len()),
        None if head.len() < bytes.len() => format!("{text}… ({} bytes)", bytes.len()),
        None => text.into_owned(),
    }
}

/// `":N"` for a known line, nothing otherwise.
fn at(line: Option<u64>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

impl RecordingError {
    /// The file this error is about.
    pub fn path(&self) -> &Path {
        self.place().0
    }

    /// The 1-based line this error is about, where one is meaningful.
    pub fn line(&self) -> Option<u64> {
        self.place().1
    }

    /// The file and the line, in one list of the variants.
    fn place(&self) -> (&Path, Option<u64>) {
        match self {
            Self::MetaSyntax { path, line, .. }
            | Self::BadFormat { path, line, .. }
            | Self::BadMetaValue { path, line, .. } => (path, *line),
            Self::MissingHeader { path }
            | Self::MissingColumn { path, .. }
            | Self::DuplicateColumn { path, .. } => (path, Some(1)),
            Self::Malformed { path, line, .. }
            | Self::FieldCount { path, line, .. }
            | Self::Truncated { path, line, .. }
            | Self::Csv { path, line, .. }
            | Self::TimeDecreasing { path, line, .. }
            | Self::CycleOrder { path, line, .. }
            | Self::CountJump { path, line, .. }
            | Self::UnknownChannel { path, line, .. }
            | Self::ColumnNotEnabled { path, line, .. } => (path, Some(*line)),
            Self::Io { path, .. }
            | Self::MissingFile { path }
            | Self::AlreadyExists { path }
            | Self::MissingKey { path, .. } => (path, None),
        }
    }

    /// An [`RecordingError::Io`].
    pub(crate) fn io(path: &Path, action: &'static str, source: io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), action, source }
    }

    /// The error for reading a required file: [`RecordingError::MissingFile`] when it is not
    /// there, [`RecordingError::Io`] otherwise.
    pub(crate) fn read(path: &Path, source: io::Error) -> Self {
        if source.kind() == io::ErrorKind::NotFound {
            Self::MissingFile { path: path.to_path_buf() }
        } else {
            Self::io(path, "read", source)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_excerpt_counts_characters_not_bytes() {
        // 80 two-byte characters are 160 bytes but fit: quoted whole.
        let two = "é".repeat(MAX_EXCERPT_CHARS);
        assert_eq!(excerpt(two.as_bytes()), two);
        // 81 four-byte characters: cut at 80, with the length in bytes.
        let four = "𝄞".repeat(MAX_EXCERPT_CHARS + 1);
        let cut = format!("{}… (324 bytes)", "𝄞".repeat(MAX_EXCERPT_CHARS));
        assert_eq!(excerpt(four.as_bytes()), cut);
        // Short ASCII is quoted as it is; long ASCII is cut.
        assert_eq!(excerpt(b"1,20"), "1,20");
        let long = "x".repeat(100);
        assert_eq!(excerpt(long.as_bytes()), format!("{}… (100 bytes)", &long[..80]));
    }
}
