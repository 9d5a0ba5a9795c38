//! Quality flags carried by every [`Estimate`](crate::Estimate).

use core::fmt;
use core::ops::{BitOr, BitOrAssign};

/// A set of quality flags, one bit each, stable across versions (they travel in shared
/// memory and recordings as a `u32`).
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Flags(u32);

impl Flags {
    /// No flag set.
    pub const NONE: Flags = Flags(0);
    /// No usable time stamp yet: the position is the plain count.
    pub const NO_STAMPS: Flags = Flags(1 << 0);
    /// The extrapolation left the current count's cell and was clamped to it.
    pub const CLAMPED: Flags = Flags(1 << 1);
    /// No transition for longer than the fit predicts: the velocity was bounded by the
    /// distance to the cell edge over the time since the last transition (standstill, very
    /// low speed, or a sudden stop).
    pub const VELOCITY_BOUNDED: Flags = Flags(1 << 2);
    /// Fewer stamps than configured, or a degenerate window: a lower order was fitted.
    pub const REDUCED_ORDER: Flags = Flags(1 << 3);
    /// Since the previous estimate, more transitions happened than the device stored in
    /// normal mode (stamps were lost); the newest stamps were used.
    pub const LOST_TRANSITIONS: Flags = Flags(1 << 4);
    /// A stamp whose direction could not be told from the counts (it returned to the
    /// previous count); its direction was guessed as a reversal.
    pub const DIRECTION_GUESSED: Flags = Flags(1 << 5);
    /// The estimator has no velocity information (the plain count).
    pub const NO_VELOCITY: Flags = Flags(1 << 6);
    /// The model's dynamic correction (torsion, play, delay × velocity) would have moved the
    /// estimate by more than its bound ([`Corrections::shift_limit`](crate::Corrections::shift_limit)),
    /// or was not finite: it was clamped to the bound (0 when not finite).
    pub const CORRECTION_CLAMPED: Flags = Flags(1 << 12);

    /// The raw bits.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// Flags from raw bits (unknown bits are kept, so newer producers round-trip).
    pub const fn from_bits(bits: u32) -> Flags {
        Flags(bits)
    }

    /// Whether every flag of `other` is set in `self`.
    pub const fn contains(self, other: Flags) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl BitOr for Flags {
    type Output = Flags;
    fn bitor(self, rhs: Flags) -> Flags {
        Flags(self.0 | rhs.0)
    }
}

impl BitOrAssign for Flags {
    fn bitor_assign(&mut self, rhs: Flags) {
        self.0 |= rhs.0;
    }
}

const NAMES: [(Flags, &str); 8] = [
    (Flags::NO_STAMPS, "NO_STAMPS"),
    (Flags::CLAMPED, "CLAMPED"),
    (Flags::VELOCITY_BOUNDED, "VELOCITY_BOUNDED"),
    (Flags::REDUCED_ORDER, "REDUCED_ORDER"),
    (Flags::LOST_TRANSITIONS, "LOST_TRANSITIONS"),
    (Flags::DIRECTION_GUESSED, "DIRECTION_GUESSED"),
    (Flags::NO_VELOCITY, "NO_VELOCITY"),
    (Flags::CORRECTION_CLAMPED, "CORRECTION_CLAMPED"),
];

impl fmt::Debug for Flags {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return f.write_str("NONE");
        }
        let mut first = true;
        for (flag, name) in NAMES {
            if self.contains(flag) {
                if !first {
                    f.write_str("|")?;
                }
                f.write_str(name)?;
                first = false;
            }
        }
        Ok(())
    }
}
