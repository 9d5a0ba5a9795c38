//! What an estimator returns each cycle, and what it is asked.

use crate::Flags;

/// The question asked each cycle: where is the shaft at the freeze time?
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Sample {
    /// The freeze time, device ticks, unwrapped.
    pub t: u64,
    /// The count at the freeze, unwrapped: the true position lies in this count's cell.
    pub count: i64,
    /// Prediction horizon, ticks: estimate for `t + horizon` (0 for the freeze time).
    pub horizon: u64,
}

impl Sample {
    /// The question for the freeze time itself: freeze tick `t`, count `count`, horizon 0.
    ///
    /// ```
    /// let s = estimator::Sample::at_freeze(20_000, 3);
    /// assert_eq!((s.t, s.count, s.horizon), (20_000, 3, 0));
    /// ```
    pub const fn at_freeze(t: u64, count: i64) -> Sample {
        Sample { t, count, horizon: 0 }
    }
}

/// How far an estimate can be trusted.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Quality {
    /// Root-mean-square fit residual at the stamps, counts (0 for estimators without a fit).
    pub residual: f64,
    /// Stamps the estimate used.
    pub stamps_used: u8,
    /// Polynomial order used (0 for estimators without a fit).
    pub order: u8,
    /// Time from the newest stamp to the freeze, ticks (`u64::MAX` when there is none).
    pub age: u64,
    /// Quality flags.
    pub flags: Flags,
}

/// Position, velocity and acceleration at the sample time, with their quality.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Estimate {
    /// Position, counts (count `c` is the cell centred on `c`).
    pub position: f64,
    /// Velocity, counts per second.
    pub velocity: f64,
    /// Acceleration, counts per second².
    pub acceleration: f64,
    /// Quality of the estimate.
    pub quality: Quality,
}

impl Estimate {
    /// The plain count: position at the cell centre, no motion information.
    pub fn from_count(count: i64, flags: Flags) -> Estimate {
        Estimate {
            position: count as f64,
            velocity: 0.0,
            acceleration: 0.0,
            quality: Quality { age: u64::MAX, flags, ..Quality::default() },
        }
    }
}
