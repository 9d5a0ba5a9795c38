//! Removing the wraps of the device's narrow registers.

use crate::EstimatorError;

/// Unwraps a `BITS`-wide wrapping register (the MicroGiant's 32-bit counter, its 50-bit
/// stamp clock) into a 64-bit value.
///
/// Each raw value is taken as the one nearest to the newest value seen, so values a little
/// older than the newest (the older of the five stamp registers) unwrap correctly as well.
/// The first value seen defines the epoch: it unwraps to itself.
#[derive(Clone, Copy, Debug)]
pub struct Unwrapper<const BITS: u32> {
    newest_raw: u64,
    newest: i64,
    primed: bool,
}

/// The MicroGiant's 32-bit quadrature counter.
pub type CountUnwrapper = Unwrapper<32>;
/// The MicroGiant's 50-bit time-stamp clock.
pub type TickUnwrapper = Unwrapper<50>;

impl<const BITS: u32> Default for Unwrapper<BITS> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const BITS: u32> Unwrapper<BITS> {
    const VALID: () = assert!(BITS >= 2 && BITS <= 62, "unwrapper width out of range");
    const MASK: u64 = (1u64 << BITS) - 1;
    const HALF: i64 = 1i64 << (BITS - 1);

    /// An unwrapper that has seen nothing yet.
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::VALID;
        Unwrapper { newest_raw: 0, newest: 0, primed: false }
    }

    /// Forgets everything seen.
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Unwraps a raw register value (bits above `BITS` are ignored).
    pub fn unwrap(&mut self, raw: u64) -> i64 {
        let raw = raw & Self::MASK;
        if !self.primed {
            self.primed = true;
            self.newest_raw = raw;
            self.newest = raw as i64;
            return self.newest;
        }
        let delta = self.signed_delta(raw);
        let value = self.newest + delta;
        if delta > 0 {
            self.newest_raw = raw;
            self.newest = value;
        }
        value
    }

    /// Unwraps a raw counter value and returns it as a signed count (for counters that
    /// represent signed positions, the first value is read as two's complement).
    pub fn unwrap_signed(&mut self, raw: u64) -> i64 {
        if !self.primed {
            let raw = raw & Self::MASK;
            let signed =
                if raw as i64 >= Self::HALF { raw as i64 - (1i64 << BITS) } else { raw as i64 };
            self.primed = true;
            self.newest_raw = raw;
            self.newest = signed;
            return signed;
        }
        self.unwrap(raw)
    }

    /// Unwraps a raw stamp value into ticks; an error if it lies before the epoch.
    pub fn unwrap_ticks(&mut self, raw: u64) -> Result<u64, EstimatorError> {
        let value = self.unwrap(raw);
        u64::try_from(value).map_err(|_| EstimatorError::BeforeEpoch)
    }

    fn signed_delta(&self, raw: u64) -> i64 {
        let d = (raw.wrapping_sub(self.newest_raw) & Self::MASK) as i64;
        if d >= Self::HALF {
            d - (1i64 << BITS)
        } else {
            d
        }
    }
}
