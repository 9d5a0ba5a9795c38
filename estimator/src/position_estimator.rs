//! The trait every estimator implements, so that the fit and its baselines can be swapped
//! and compared everywhere.

use crate::{Estimate, EstimatorError, Sample, Transition};

/// An encoder position and velocity estimator driven by stored transitions and per-cycle
/// samples.
///
/// Each cycle the caller pushes the transitions the device stored since the previous cycle,
/// in time order, then asks for the estimate at the freeze time. Implementations allocate
/// nothing and do bounded work per call.
pub trait PositionEstimator {
    /// A short stable name, used in tables and JSON (`"fit"`, `"count"`, ...).
    fn name(&self) -> &'static str;

    /// Feeds one stored transition.
    fn push(&mut self, transition: Transition) -> Result<(), EstimatorError>;

    /// The estimate for `sample`; also records the sample's count for what follows.
    fn estimate(&mut self, sample: Sample) -> Estimate;

    /// Forgets all history (after a device reconnect, say).
    fn reset(&mut self);
}
