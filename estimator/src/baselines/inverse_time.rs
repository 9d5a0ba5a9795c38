//! Inverse-time velocity: the distance between the last two transitions over the time
//! between them.

use crate::{
    Estimate, EstimatorError, Flags, PositionEstimator, Quality, Sample, StampHistory, Transition,
    TriggerMode,
};

/// The count as position; velocity as one count (more in skip mode) over the time between
/// the two newest stored transitions. It keeps its last velocity when the shaft stops,
/// which is its known weakness.
#[derive(Clone, Copy, Debug)]
pub struct InverseTime {
    clock_hz: f64,
    history: StampHistory<2>,
}

impl InverseTime {
    /// An inverse-time estimator on a stamp clock of `clock_hz` for a device in `mode`.
    pub fn new(clock_hz: f64, mode: TriggerMode) -> Result<Self, EstimatorError> {
        crate::error::check_clock(clock_hz)?;
        Ok(InverseTime { clock_hz, history: StampHistory::new(mode) })
    }
}

impl PositionEstimator for InverseTime {
    fn name(&self) -> &'static str {
        "inverse_time"
    }

    fn push(&mut self, transition: Transition) -> Result<(), EstimatorError> {
        self.history.push(transition).map(|_| ())
    }

    fn estimate(&mut self, sample: Sample) -> Estimate {
        self.history.observe_count(sample.t, sample.count);
        let (Some(new), Some(old)) = (self.history.newest(0), self.history.newest(1)) else {
            return Estimate::from_count(sample.count, Flags::NO_STAMPS);
        };
        let dt = new.t.saturating_sub(old.t) as f64 / self.clock_hz;
        let v = if dt > 0.0 { (new.position() - old.position()) / dt } else { 0.0 };
        Estimate {
            position: sample.count as f64,
            velocity: v,
            acceleration: 0.0,
            quality: Quality {
                stamps_used: 2,
                age: sample.t.saturating_sub(new.t),
                ..Quality::default()
            },
        }
    }

    fn reset(&mut self) {
        self.history.clear();
    }
}
