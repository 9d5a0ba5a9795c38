//! The daemon's configuration: one TOML file (`deploy/stampd.toml` documents every key),
//! validated at start with errors that name the key and the reason.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

mod analog;
mod device;
mod sections;
mod validate;

pub use analog::AnalogSection;
pub use device::{Backend, ChannelsSection, DeviceSection, StorageMode, VendorSection};
pub use sections::{
    EstimatorSection, IpcSection, LoopSection, ModelSection, OutputSection, RealtimeSection,
    RecordSection, UnitsSection,
};

/// Lowest servo rate, Hz.
pub const MIN_RATE_HZ: f64 = 100.0;
/// Highest servo rate, Hz.
pub const MAX_RATE_HZ: f64 = 20_000.0;

/// Largest configuration file, bytes (the shipped one is 8 KiB).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;
/// Largest `realtime.prefault_stack_kib`, KiB: the loop thread's stack is this much larger
/// than the prefaulted part, and all of it is locked in memory.
pub const MAX_PREFAULT_STACK_KIB: u32 = 64 * 1024;
/// Highest CPU number the affinity call can name (`CPU_SETSIZE - 1`).
pub const MAX_CPU: i32 = 1023;
/// Longest `ipc.prefix`, bytes: iceoryx2 service names are at most 255 bytes, and the
/// longest of ours is `<prefix>/estimate-event`.
pub const MAX_PREFIX_BYTES: usize = 255 - "/estimate-event".len();
/// Plausible device stamp clocks, Hz (the MicroGiant's is 20 MHz).
pub const CLOCK_HZ_RANGE: std::ops::RangeInclusive<f64> = 1e3..=1e10;

/// `x` for a message: plain when short, in exponent form when plain would be long (1e300
/// has 301 digits).
fn number(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-6..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Reads at most [`MAX_CONFIG_BYTES`] of the file at `path`; a larger one is an error
/// (nothing unbounded is read into memory).
fn read_bounded(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    let mut text = String::new();
    file.take(MAX_CONFIG_BYTES + 1).read_to_string(&mut text)?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {MAX_CONFIG_BYTES} bytes: not a stampd configuration"),
        ));
    }
    Ok(text)
}

/// A configuration that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path:?}: cannot read: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message, not a `source`: it would be printed twice).
        error: std::io::Error,
    },
    /// The file is not valid TOML for a configuration (unknown key, wrong type, ...).
    #[error("{origin}: {message}")]
    Parse {
        /// The file, or `<string>`.
        origin: String,
        /// The parser's message (names the key and the line).
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{origin}: {key}: {reason}")]
    Invalid {
        /// The file, or `<string>`.
        origin: String,
        /// The key, dotted (`loop.rate_hz`).
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// The whole configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// `[loop]`.
    #[serde(rename = "loop")]
    pub servo: LoopSection,
    /// `[estimator]`.
    pub estimator: EstimatorSection,
    /// `[channels]`.
    pub channels: ChannelsSection,
    /// `[device]`.
    pub device: DeviceSection,
    /// `[output]`.
    pub output: OutputSection,
    /// `[realtime]`.
    pub realtime: RealtimeSection,
    /// `[ipc]`.
    pub ipc: IpcSection,
    /// `[model]`.
    pub model: ModelSection,
    /// `[record]`.
    pub record: RecordSection,
    /// `[analog]`.
    pub analog: AnalogSection,
    /// `[units]`.
    pub units: UnitsSection,
}

impl Config {
    /// Reads and validates the file at `path`.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = read_bounded(path)
            .map_err(|error| ConfigError::Read { path: path.to_path_buf(), error })?;
        Config::parse(&text, &path.display().to_string())
    }

    /// Parses and validates TOML `text`; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Config, ConfigError> {
        let config: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_string(),
            // The parser quotes the offending line: a short excerpt of it.
            message: crate::excerpt::shorten(e.to_string().trim_end()),
        })?;
        config.validate(origin)?;
        Ok(config)
    }

    /// Checks every value; the first problem found is returned, naming its key.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        self.check().map_err(|(key, reason)| ConfigError::Invalid {
            origin: origin.to_string(),
            key,
            reason,
        })
    }

    /// The servo period, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.servo.rate_hz).round() as u64
    }

    /// The estimated channel's counts per revolution and the key that holds it.
    pub fn estimated_counts_per_rev(&self) -> (u32, &'static str) {
        let ch = &self.channels;
        match ch.estimate {
            2 => (ch.ch2_counts_per_rev, "channels.ch2_counts_per_rev"),
            _ => (ch.ch1_counts_per_rev, "channels.ch1_counts_per_rev"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_file_is_the_defaults() {
        assert_eq!(Config::parse("", "<test>").expect("valid"), Config::default());
        assert_eq!(Config::default().period_ns(), 1_000_000);
    }

    #[test]
    fn an_unknown_key_names_the_file_and_the_key() {
        let e = Config::parse("[loop]\nrat_hz = 5\n", "f.toml").expect_err("unknown key");
        assert!(matches!(e, ConfigError::Parse { .. }), "{e:?}");
        let text = e.to_string();
        assert!(text.starts_with("f.toml: ") && text.contains("rat_hz"), "{text}");
    }

    #[test]
    fn a_file_larger_than_the_limit_is_refused_unread() {
        let mut file = tempfile::NamedTempFile::new().expect("temp file");
        let line = "# a comment line that makes the file long\n";
        let n = MAX_CONFIG_BYTES as usize / line.len() + 1;
        std::io::Write::write_all(&mut file, line.repeat(n).as_bytes()).expect("write");
        let e = Config::load(file.path()).expect_err("too large");
        assert!(matches!(e, ConfigError::Read { .. }), "{e:?}");
        assert!(e.to_string().contains("larger than"), "{e}");
    }

    #[test]
    fn a_missing_file_names_the_path() {
        let e = Config::load(Path::new("/nonexistent/stampd.toml")).expect_err("missing");
        assert!(e.to_string().contains("/nonexistent/stampd.toml"), "{e}");
    }

    #[test]
    fn long_and_tiny_numbers_are_written_in_exponent_form() {
        assert_eq!(number(1000.0), "1000");
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(1e-9), "1e-9");
        assert_eq!(number(0.0), "0");
    }

    #[test]
    fn the_estimated_channels_counts_per_revolution_come_with_their_key() {
        let mut c = Config::default();
        assert_eq!(c.estimated_counts_per_rev(), (400, "channels.ch1_counts_per_rev"));
        c.channels.estimate = 2;
        assert_eq!(c.estimated_counts_per_rev(), (20_000, "channels.ch2_counts_per_rev"));
    }
}
