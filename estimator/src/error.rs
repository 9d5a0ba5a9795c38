//! Errors of the estimation core: small `Copy` values, safe to return from the servo loop.

use core::fmt;

/// What went wrong when configuring an estimator or feeding it a transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EstimatorError {
    /// The polynomial order is above [`MAX_ORDER`](crate::MAX_ORDER).
    OrderTooHigh {
        /// The order asked for.
        order: u8,
    },
    /// The fit window must hold at least `order + 1` stamps.
    TooFewStamps {
        /// The stamps asked for.
        stamps: u8,
        /// The order asked for.
        order: u8,
    },
    /// The fit window is larger than the history `N` keeps.
    WindowExceedsHistory {
        /// The stamps asked for.
        stamps: u8,
        /// The history length `N`.
        capacity: u8,
    },
    /// The stamp clock frequency must be finite and positive.
    BadClock,
    /// A transition's time stamp is earlier than the newest one already stored.
    TimeWentBackwards {
        /// The newest stored time stamp, ticks.
        newest: u64,
        /// The offending time stamp, ticks.
        got: u64,
    },
    /// A raw register value unwrapped to before the first value seen.
    BeforeEpoch,
    /// A model parameter is out of range (not finite, or negative where it must not be).
    BadParameter,
}

impl fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            EstimatorError::OrderTooHigh { order } => {
                write!(f, "polynomial order {order} is above {}", crate::MAX_ORDER)
            }
            EstimatorError::TooFewStamps { stamps, order } => write!(
                f,
                "a fit of order {order} needs at least {} stamps, got {stamps}",
                order + 1
            ),
            EstimatorError::WindowExceedsHistory { stamps, capacity } => {
                write!(f, "fit window of {stamps} stamps exceeds the history of {capacity}")
            }
            EstimatorError::BadClock => f.write_str("stamp clock frequency must be positive"),
            EstimatorError::TimeWentBackwards { newest, got } => {
                write!(f, "time stamp {got} is earlier than the newest stored stamp {newest}")
            }
            EstimatorError::BeforeEpoch => {
                f.write_str("register value unwraps to before the first value seen")
            }
            EstimatorError::BadParameter => f.write_str("parameter out of range"),
        }
    }
}

impl core::error::Error for EstimatorError {}

/// Checks a stamp clock frequency: finite and positive.
pub(crate) fn check_clock(clock_hz: f64) -> Result<(), EstimatorError> {
    if clock_hz.is_finite() && clock_hz > 0.0 {
        Ok(())
    } else {
        Err(EstimatorError::BadClock)
    }
}
