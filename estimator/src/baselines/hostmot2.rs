//! LinuxCNC hostmot2-style velocity: Δcount/Δt between time-stamped transitions of
//! successive samples, with the one-count bound when nothing moved.

use crate::cell_guard::{guard, LastEdge, RawPrediction};
use crate::{
    Estimate, EstimatorError, Flags, PositionEstimator, Quality, Sample, Stamp, StampHistory,
    Transition, TriggerMode,
};

/// Velocity from the newest stamp of this sample and the newest stamp of an earlier
/// sample (all transitions in between averaged); position extrapolated linearly from the
/// newest stamp; both guarded like the fit (cell clamp, velocity bound at standstill).
#[derive(Clone, Copy, Debug)]
pub struct Hostmot2 {
    clock_hz: f64,
    history: StampHistory<1>,
    /// The newest stamp at the end of the previous sample that had one.
    anchor: Option<Stamp>,
    velocity: f64,
}

impl Hostmot2 {
    /// A hostmot2-style estimator on a stamp clock of `clock_hz` for a device in `mode`.
    pub fn new(clock_hz: f64, mode: TriggerMode) -> Result<Self, EstimatorError> {
        crate::error::check_clock(clock_hz)?;
        Ok(Hostmot2 { clock_hz, history: StampHistory::new(mode), anchor: None, velocity: 0.0 })
    }

    fn update_velocity(&mut self, newest: Stamp) {
        if let Some(anchor) = self.anchor {
            if newest.t > anchor.t {
                let dt = (newest.t - anchor.t) as f64 / self.clock_hz;
                self.velocity = (newest.position() - anchor.position()) / dt;
            }
        }
        self.anchor = Some(newest);
    }
}

impl PositionEstimator for Hostmot2 {
    fn name(&self) -> &'static str {
        "hostmot2"
    }

    fn push(&mut self, transition: Transition) -> Result<(), EstimatorError> {
        self.history.push(transition).map(|_| ())
    }

    fn estimate(&mut self, sample: Sample) -> Estimate {
        self.history.observe_count(sample.t, sample.count);
        let Some(&newest) = self.history.newest(0) else {
            return Estimate::from_count(sample.count, Flags::NO_STAMPS);
        };
        if self.anchor.is_none_or(|a| a.t != newest.t) {
            self.update_velocity(newest);
        }
        let age = sample.t.saturating_sub(newest.t);
        let dt = age as f64 / self.clock_hz;
        let ahead = (age.saturating_add(sample.horizon)) as f64 / self.clock_hz;
        let raw = RawPrediction {
            x: newest.position() + self.velocity * dt,
            x_ahead: newest.position() + self.velocity * ahead,
            v_ahead: self.velocity,
            a_ahead: 0.0,
            uncertainty: 0.0,
            spread: None,
        };
        let last = LastEdge {
            t: newest.t,
            position: newest.position(),
            direction: newest.direction.sign(),
        };
        let (v, hz) = (self.velocity, self.clock_hz);
        let g = guard(raw, &sample, last, hz, |t| {
            last.position + v * t.saturating_sub(last.t) as f64 / hz
        });
        Estimate {
            position: g.x,
            velocity: g.v,
            acceleration: 0.0,
            quality: Quality {
                stamps_used: 2,
                order: 1,
                age,
                flags: g.flags,
                ..Quality::default()
            },
        }
    }

    fn reset(&mut self) {
        self.history.clear();
        self.anchor = None;
        self.velocity = 0.0;
    }
}
