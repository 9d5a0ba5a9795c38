//! Finite-difference velocity on the sampled count.

use crate::{Estimate, EstimatorError, PositionEstimator, Quality, Sample, Transition};

/// The count as position; velocity as the count difference between two samples over the
/// time between them; acceleration as the difference of those.
#[derive(Clone, Copy, Debug)]
pub struct FiniteDifference {
    clock_hz: f64,
    previous: Option<(u64, i64)>,
    velocity: f64,
}

impl FiniteDifference {
    /// A finite-difference estimator on a stamp clock of `clock_hz`.
    pub fn new(clock_hz: f64) -> Result<Self, EstimatorError> {
        crate::error::check_clock(clock_hz)?;
        Ok(FiniteDifference { clock_hz, previous: None, velocity: 0.0 })
    }
}

impl PositionEstimator for FiniteDifference {
    fn name(&self) -> &'static str {
        "finite_difference"
    }

    fn push(&mut self, _transition: Transition) -> Result<(), EstimatorError> {
        Ok(())
    }

    fn estimate(&mut self, sample: Sample) -> Estimate {
        let (mut v, mut a) = (self.velocity, 0.0);
        if let Some((t0, c0)) = self.previous {
            if sample.t > t0 {
                let dt = (sample.t - t0) as f64 / self.clock_hz;
                v = (sample.count - c0) as f64 / dt;
                a = (v - self.velocity) / dt;
            }
        }
        self.previous = Some((sample.t, sample.count));
        self.velocity = v;
        Estimate {
            position: sample.count as f64,
            velocity: v,
            acceleration: a,
            quality: Quality { age: u64::MAX, ..Quality::default() },
        }
    }

    fn reset(&mut self) {
        self.previous = None;
        self.velocity = 0.0;
    }
}
