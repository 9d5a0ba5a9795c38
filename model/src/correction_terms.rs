//! The numbers the estimator applies, derived from a model: the model's predictions negated
//! (and what the estimator has no input for, which a caller adds to its estimates with
//! [`CorrectionTerms::after_estimate`]: the drift's trend and the twist's rate).

use crate::OperatingTracker;

/// What the estimator adds to channel-1 positions under a model, for one encoder
/// resolution. Plain numbers, so that this crate needs no estimator: the daemon and
/// stamp-lab copy them into `estimator::Corrections` with `model-estimator` (its setters take
/// exactly these).
#[derive(Clone, Debug, PartialEq)]
pub struct CorrectionTerms {
    /// Counts per revolution the terms are for.
    pub counts_per_rev: u32,
    /// `edges[e]` is added to the position of edge `e` (between counts `e - 1` and `e`).
    pub edges: Vec<f64>,
    /// Seconds by which the stamps lag the reference (the estimate moves ahead by
    /// velocity × delay).
    pub delay_s: f64,
    /// Counts added per volt of command.
    pub per_volt: f64,
    /// Counts added per count/s² of acceleration.
    pub per_acceleration: f64,
    /// Counts added times the side of the play (±1).
    pub half_gap: f64,
    /// Counts added times the side of the motion (±1): play that follows the motion.
    pub half_gap_motion: f64,
    /// Added times the estimated position (and velocity): the encoders' ratio error.
    pub scale: f64,
    /// The stamp clock's error, ppm (positive: it runs fast).
    pub drift_ppm: f64,
    /// The offset's trend, counts per second of run time (`[drift] offset_per_s`): not an
    /// estimator correction (its time origin is the run's start), applied by [`trend`](Self::trend).
    pub drift_offset_per_s: f64,
    /// The delay's trend, seconds per second of run time (`[drift] delay_per_s`).
    pub drift_delay_per_s: f64,
}

impl CorrectionTerms {
    /// What the daemon and `stamp-lab replay` add to the estimator's corrected position and
    /// velocity, `seconds` after the run's first freeze, moving at `velocity` counts/s under
    /// the operating condition `op` holds for this cycle (read it before `op` observes the
    /// cycle): the drift's [`trend`](Self::trend), and the rate of the acceleration-driven
    /// twist's correction, `per_acceleration · jerk`, which `estimator::Corrections` cannot
    /// add (its operating condition has no jerk). A term that is not finite adds nothing.
    #[inline]
    pub fn after_estimate(&self, seconds: f64, velocity: f64, op: &OperatingTracker) -> (f64, f64) {
        let (dx, dv) = self.trend(seconds, velocity, op.acceleration());
        let rate =
            if self.per_acceleration == 0.0 { 0.0 } else { self.per_acceleration * op.jerk() };
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        (finite(dx), finite(dv) + finite(rate))
    }

    /// What the drift adds to a position and a velocity estimate `t` seconds after the start
    /// of the run, moving at `velocity` counts/s with `acceleration` counts/s²: the drift's
    /// residual `c·t − v·t·d` negated, and its time derivative `c − d·(v + a·t)` negated.
    /// `(0, 0)` without a drift.
    #[inline]
    pub fn trend(&self, t: f64, velocity: f64, acceleration: f64) -> (f64, f64) {
        let (c, d) = (self.drift_offset_per_s, self.drift_delay_per_s);
        if c == 0.0 && d == 0.0 {
            return (0.0, 0.0);
        }
        (-c * t + velocity * t * d, -c + d * (velocity + acceleration * t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The velocity's trend is the time derivative of the position's, along a motion with
    /// constant acceleration; both undo the drift's residual.
    #[test]
    fn the_velocity_trend_is_the_rate_of_the_position_trend() {
        // The terms of a model with only a drift.
        let drift = crate::Drift { offset_per_s: 0.5, delay_per_s: 2e-5 };
        let model = crate::Model { drift: Some(drift), ..crate::Model::default() };
        let terms = model.correction_terms(400).expect("400 counts is a valid resolution");
        let (v0, a) = (1000.0, 300.0);
        let at = |t: f64| terms.trend(t, v0 + a * t, a);
        let (t, h) = (1.5, 1e-4);
        let rate = (at(t + h).0 - at(t - h).0) / (2.0 * h);
        assert!((rate - at(t).1).abs() < 1e-6, "{rate} vs {}", at(t).1);
        // The residual c·t − v·t·d, undone.
        let v = v0 + a * t;
        assert!((at(t).0 + 0.5 * t - v * t * 2e-5).abs() < 1e-12);
        let none = CorrectionTerms { drift_offset_per_s: 0.0, drift_delay_per_s: 0.0, ..terms };
        assert_eq!(none.trend(t, v, a), (0.0, 0.0));
    }
}
