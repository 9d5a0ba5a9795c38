//! Configuration of the time-stamp fit, checked once at start.

use crate::{EstimatorError, TriggerMode, MAX_ORDER};

/// The stamp clock the estimator's configurations assume unless told, Hz: the
/// MicroGiant's 20 MHz (the daemon checks at compile time that it is `microgiant::CLOCK_HZ`).
pub const DEFAULT_CLOCK_HZ: f64 = 20e6;

/// What the time-stamp estimator fits: order, window, clock and trigger mode.
///
/// Adaptive (the default): each cycle the estimator chooses the order (1 to
/// `min(order, 3)`) and the window (2 to `min(stamps, N)` stamps) that best foresaw the
/// recent stamps (see [`TimeStampEstimator`](crate::TimeStampEstimator)). Fixed
/// ([`FitConfig::fixed`]): always `order` through `stamps`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitConfig {
    /// Choose order and window each cycle, up to `order` and `stamps`.
    pub adaptive: bool,
    /// Polynomial order `m`, 0 to [`MAX_ORDER`] (adaptive: the highest, 1 to 3 are used).
    pub order: u8,
    /// Stamps in the fit window `n`, `m + 1 ≤ n ≤ N` (adaptive: the largest window, cut to
    /// the history's `N`).
    pub stamps: u8,
    /// Device stamp clock, Hz (MicroGiant: 20 MHz).
    pub clock_hz: f64,
    /// The device's trigger mode (decides how transitions are decoded and losses detected).
    pub mode: TriggerMode,
}

impl Default for FitConfig {
    /// Adaptive, orders 1 to 3 and windows up to 32 stamps, on a 20 MHz clock in normal
    /// mode: within 15 % of the best fixed setting of every row of the study, with and
    /// without edge noise (docs/thesis-study.md).
    fn default() -> Self {
        FitConfig {
            adaptive: true,
            order: 3,
            stamps: crate::MAX_STAMPS as u8,
            clock_hz: DEFAULT_CLOCK_HZ,
            mode: TriggerMode::Normal,
        }
    }
}

impl FitConfig {
    /// Always `order` through the newest `stamps` stamps (the thesis' best for a 100-line
    /// encoder without edge noise: order 2 through 3), 20 MHz clock, normal mode.
    pub fn fixed(order: u8, stamps: u8) -> Self {
        FitConfig { adaptive: false, order, stamps, ..FitConfig::default() }
    }

    /// Checks the configuration against a history of `capacity` stamps.
    pub fn validate(&self, capacity: usize) -> Result<(), EstimatorError> {
        if self.adaptive {
            if self.order > MAX_ORDER {
                return Err(EstimatorError::OrderTooHigh { order: self.order });
            }
            if self.order == 0 || self.stamps < 2 {
                return Err(EstimatorError::TooFewStamps {
                    stamps: self.stamps,
                    order: self.order.max(1),
                });
            }
            return crate::error::check_clock(self.clock_hz);
        }
        if self.order > MAX_ORDER {
            return Err(EstimatorError::OrderTooHigh { order: self.order });
        }
        if self.stamps < self.order + 1 {
            return Err(EstimatorError::TooFewStamps { stamps: self.stamps, order: self.order });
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
