//! The plain count.

use crate::{Estimate, EstimatorError, Flags, PositionEstimator, Sample, Transition};

/// The quantized measurement: the count at the freeze, no velocity.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountEstimator;

impl PositionEstimator for CountEstimator {
    fn name(&self) -> &'static str {
        "count"
    }

    fn push(&mut self, _transition: Transition) -> Result<(), EstimatorError> {
        Ok(())
    }

    fn estimate(&mut self, sample: Sample) -> Estimate {
        Estimate::from_count(sample.count, Flags::NO_VELOCITY)
    }

    fn reset(&mut self) {}
}
