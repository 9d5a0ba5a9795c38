//! The user's units: what the daemon's `[units]` configuration says a count is.

use core::mem::{align_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

/// Bytes of [`Units::name`], NUL-padded UTF-8.
pub const UNITS_NAME_LEN: usize = 24;

/// A unit name that does not fit [`Units`]: empty, longer than [`UNITS_NAME_LEN`] bytes, or
/// holding a NUL.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InvalidUnitsName;

impl core::fmt::Display for InvalidUnitsName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "a unit name is 1 to {UNITS_NAME_LEN} bytes of UTF-8 without NUL")
    }
}

impl std::error::Error for InvalidUnitsName {}

/// The scale from counts to the user's units (mm, deg, rev, ...), published once on
/// [`Service::Units`](crate::Service::Units) (history 1: a client connecting later still
/// gets it). Like LinuxCNC's `scale`: `value = offset + counts * per_count`; velocities
/// scale by `per_count` alone. Estimates, commands and recordings stay in counts; clients
/// convert for people.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("stampd::Units::v1")]
pub struct Units {
    /// Units per count (finite, not zero; negative reverses the direction).
    pub per_count: f64,
    /// The value, in units, at count 0.
    pub offset: f64,
    /// The unit's name (`"mm"`), NUL-padded UTF-8; `"counts"` when none is configured.
    pub name: [u8; UNITS_NAME_LEN],
}

const _: () = assert!(size_of::<Units>() == 40);
const _: () = assert!(align_of::<Units>() == 8);

impl Default for Units {
    /// Counts: scale 1, offset 0, named `counts`.
    fn default() -> Self {
        let mut name = [0; UNITS_NAME_LEN];
        name[..6].copy_from_slice(b"counts");
        Units { per_count: 1.0, offset: 0.0, name }
    }
}

impl Units {
    /// Units named `name`, `per_count` units per count, `offset` at count 0.
    pub fn new(name: &str, per_count: f64, offset: f64) -> Result<Units, InvalidUnitsName> {
        let bytes = name.as_bytes();
        if bytes.is_empty() || bytes.len() > UNITS_NAME_LEN || bytes.contains(&0) {
            return Err(InvalidUnitsName);
        }
        let mut padded = [0; UNITS_NAME_LEN];
        padded[..bytes.len()].copy_from_slice(bytes);
        Ok(Units { per_count, offset, name: padded })
    }

    /// The unit's name (up to the first NUL; `"?"` if a foreign writer left bad UTF-8).
    pub fn name(&self) -> &str {
        let end = self.name.iter().position(|&b| b == 0).unwrap_or(UNITS_NAME_LEN);
        core::str::from_utf8(&self.name[..end]).unwrap_or("?")
    }

    /// A position in counts, in units.
    pub fn position(&self, counts: f64) -> f64 {
        self.offset + counts * self.per_count
    }

    /// A position in units, in counts.
    pub fn counts(&self, value: f64) -> f64 {
        (value - self.offset) / self.per_count
    }

    /// A velocity (or acceleration, or a position difference) in counts/s, in units/s.
    pub fn rate(&self, counts_per_s: f64) -> f64 {
        counts_per_s * self.per_count
    }

    /// Whether these are plain counts (scale 1, offset 0).
    pub fn is_counts(&self) -> bool {
        self.per_count == 1.0 && self.offset == 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converts_both_ways_and_keeps_the_name() {
        let u = Units::new("mm", 0.005, -2.0).unwrap();
        assert_eq!(u.name(), "mm");
        assert_eq!(u.position(400.0), 0.0);
        assert!((u.counts(u.position(123.25)) - 123.25).abs() < 1e-12);
        assert_eq!(u.rate(1000.0), 5.0);
        assert!(!u.is_counts());
        assert!(Units::default().is_counts());
        assert_eq!(Units::default().name(), "counts");
    }

    #[test]
    fn names_must_fit() {
        assert_eq!(Units::new("", 1.0, 0.0), Err(InvalidUnitsName));
        assert_eq!(Units::new("a\0b", 1.0, 0.0), Err(InvalidUnitsName));
        assert!(Units::new(&"x".repeat(UNITS_NAME_LEN), 1.0, 0.0).is_ok());
        assert!(Units::new(&"x".repeat(UNITS_NAME_LEN + 1), 1.0, 0.0).is_err());
        assert_eq!(Units::new("°", 1.0, 0.0).unwrap().name(), "°");
    }
}
