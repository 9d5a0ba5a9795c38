//! The storage mode of a time-stamping channel, and its encodings.

use core::fmt;
use core::str::FromStr;

use crate::registers::{MODE_DELAY, MODE_NORMAL, MODE_SKIP};

/// What a channel stores: every transition, every `(s+1)`-th, or the first after a delay
/// (the skip / delay count `s` is its own register, [`SKIP_DELAY`](crate::SKIP_DELAY)).
///
/// The one type for the device's storage mode: the simulator's channel settings, the
/// daemon's `[channels] mode`, and the raw snapshot's `trigger_mode` byte all use it.
/// Its encodings:
/// - the trigger mode select register: [`StorageMode::register`] /
///   [`StorageMode::from_register`] (`0`, `1`, `2`: simulator choice);
/// - configuration text: [`StorageMode::as_str`] / [`FromStr`] (`normal`, `skip`,
///   `delay`), and with the `serde` feature the same words in TOML.
///
/// ```
/// use microgiant::StorageMode;
/// assert_eq!(StorageMode::Skip.register(), microgiant::MODE_SKIP);
/// assert_eq!(StorageMode::from_register(2), Some(StorageMode::Delay));
/// assert_eq!("delay".parse(), Ok(StorageMode::Delay));
/// assert_eq!(StorageMode::Normal.to_string(), "normal");
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum StorageMode {
    /// Every transition is stored (register value `0`).
    #[default]
    Normal,
    /// After a stored transition the next `s` are not stored (register value `1`).
    Skip,
    /// After a stored transition, none is stored for `s × delay resolution` (register
    /// value `2`).
    Delay,
}

/// Every mode, in register order.
pub const STORAGE_MODES: [StorageMode; 3] =
    [StorageMode::Normal, StorageMode::Skip, StorageMode::Delay];

impl StorageMode {
    /// The trigger mode select register's value for this mode.
    pub const fn register(self) -> u16 {
        match self {
            StorageMode::Normal => MODE_NORMAL,
            StorageMode::Skip => MODE_SKIP,
            StorageMode::Delay => MODE_DELAY,
        }
    }

    /// The mode a trigger mode select register value selects; `None` for any other value.
    pub const fn from_register(value: u16) -> Option<StorageMode> {
        match value {
            MODE_NORMAL => Some(StorageMode::Normal),
            MODE_SKIP => Some(StorageMode::Skip),
            MODE_DELAY => Some(StorageMode::Delay),
            _ => None,
        }
    }

    /// The mode's name in configuration files: `normal`, `skip` or `delay`.
    pub const fn as_str(self) -> &'static str {
        match self {
            StorageMode::Normal => "normal",
            StorageMode::Skip => "skip",
            StorageMode::Delay => "delay",
        }
    }
}

impl fmt::Display for StorageMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A word that names no storage mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownStorageMode;

impl fmt::Display for UnknownStorageMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("not a storage mode (expected normal, skip or delay)")
    }
}

impl core::error::Error for UnknownStorageMode {}

impl FromStr for StorageMode {
    type Err = UnknownStorageMode;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        STORAGE_MODES.into_iter().find(|m| m.as_str() == s).ok_or(UnknownStorageMode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_encoding_round_trips() {
        for mode in STORAGE_MODES {
            assert_eq!(StorageMode::from_register(mode.register()), Some(mode));
            assert_eq!(mode.as_str().parse(), Ok(mode));
        }
        assert_eq!(StorageMode::from_register(3), None);
        assert_eq!("Skip".parse::<StorageMode>(), Err(UnknownStorageMode));
    }

    #[test]
    fn register_values_are_in_register_order() {
        for (i, mode) in STORAGE_MODES.into_iter().enumerate() {
            assert_eq!(usize::from(mode.register()), i);
        }
    }
}
