//! Configuration of the time-stamp fit, checked once at start.

use crate::{EstimatorError, TriggerMode, MAX_ORDER};

/// What the time-stamp estimator fits: order, window, clock and trigger mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitConfig {
    /// Polynomial order `m`, 0 to [`MAX_ORDER`].
    pub order: u8,
    /// Stamps in the fit window `n`, `m + 1 ≤ n ≤ N`.
    pub stamps: u8,
    /// Device stamp clock, Hz (MicroGiant: 20 MHz).
    pub clock_hz: f64,
    /// The device's trigger mode (decides how transitions are decoded and losses detected).
    pub mode: TriggerMode,
}

impl Default for FitConfig {
    /// Order 2 through 3 stamps on a 20 MHz clock in normal mode: the best setting of the
    /// thesis' study for a 100-line encoder.
    fn default() -> Self {
        FitConfig {
            order: 2,
            stamps: 3,
            clock_hz: 20e6,
            mode: TriggerMode::Normal,
        }
    }
}

impl FitConfig {
    /// Checks the configuration against a history of `capacity` stamps.
    pub fn validate(&self, capacity: usize) -> Result<(), EstimatorError> {
        if self.order > MAX_ORDER {
            return Err(EstimatorError::OrderTooHigh { order: self.order });
        }
        if self.stamps < self.order + 1 {
            return Err(EstimatorError::TooFewStamps {
                stamps: self.stamps,
                order: self.order,
            });
        }
        if usize::from(self.stamps) > capacity {
            return Err(EstimatorError::WindowExceedsHistory {
                stamps: self.stamps,
                capacity: capacity as u8,
            });
        }
        crate::error::check_clock(self.clock_hz)?;
        Ok(())
    }
}
