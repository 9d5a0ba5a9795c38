//! A Kalman filter on the transition events, constant-acceleration model, in the spirit of
//! Bélanger (1992): the strongest conventional competitor of the polynomial fit.

use nalgebra::{Matrix3, RowVector3, Vector3};

use crate::cell_guard::{guard, LastEdge, RawPrediction};
use crate::{
    Estimate, EstimatorError, Flags, PositionEstimator, Quality, Sample, Stamp, StampHistory,
    Transition, TriggerMode,
};

/// Tuning of the [`KalmanEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanConfig {
    /// Device stamp clock, Hz.
    pub clock_hz: f64,
    /// The device's trigger mode.
    pub mode: TriggerMode,
    /// Power spectral density of the white jerk that drives the model, counts²/s⁵.
    pub jerk_psd: f64,
    /// Variance of a transition's position (edge placement error), counts².
    pub measurement_var: f64,
}

impl Default for KalmanConfig {
    /// 20 MHz clock, normal mode, and a jerk intensity that suits a 400 counts/rev encoder
    /// near 100 rad/s with a 10 % velocity ripple at 200 Hz (the thesis' case (a)); tune
    /// `jerk_psd` to the motion at hand (the thesis study picks it from a grid).
    fn default() -> Self {
        KalmanConfig {
            clock_hz: crate::DEFAULT_CLOCK_HZ,
            mode: TriggerMode::Normal,
            jerk_psd: 1e16,
            measurement_var: 1e-4,
        }
    }
}

/// State `[x, v, a]` (counts, counts/s, counts/s²) updated at every stored transition with
/// its exact position; predicted to the freeze time and guarded like the fit.
#[derive(Clone, Copy, Debug)]
pub struct KalmanEstimator {
    config: KalmanConfig,
    history: StampHistory<1>,
    state: Vector3<f64>,
    covariance: Matrix3<f64>,
    /// Time of the last update, ticks; `None` before the first stamp.
    t: Option<u64>,
}

impl KalmanEstimator {
    /// A Kalman estimator; an error if a parameter is not finite and positive.
    pub fn new(config: KalmanConfig) -> Result<Self, EstimatorError> {
        crate::error::check_clock(config.clock_hz)?;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(config.jerk_psd) || !positive(config.measurement_var) {
            return Err(EstimatorError::BadParameter);
        }
        Ok(KalmanEstimator {
            config,
            history: StampHistory::new(config.mode),
            state: Vector3::zeros(),
            covariance: Matrix3::zeros(),
            t: None,
        })
    }

    fn transition_matrix(dt: f64) -> Matrix3<f64> {
        Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0)
    }

    fn process_noise(&self, dt: f64) -> Matrix3<f64> {
        let q = self.config.jerk_psd;
        let (d2, d3) = (dt * dt, dt * dt * dt);
        let (d4, d5) = (d3 * dt, d3 * d2);
        q * Matrix3::new(
            d5 / 20.0,
            d4 / 8.0,
            d3 / 6.0,
            d4 / 8.0,
            d3 / 3.0,
            d2 / 2.0,
            d3 / 6.0,
            d2 / 2.0,
            dt,
        )
    }

    fn start(&mut self, stamp: &Stamp) {
        self.state = Vector3::new(stamp.position(), 0.0, 0.0);
        // Knowing nothing of the motion yet: velocity up to ~10^6 counts/s is plausible.
        self.covariance =
            Matrix3::from_diagonal(&Vector3::new(self.config.measurement_var, 1e12, 1e16));
        self.t = Some(stamp.t);
    }

    fn update(&mut self, stamp: &Stamp, t_prev: u64) {
        let dt = (stamp.t - t_prev) as f64 / self.config.clock_hz;
        let f = Self::transition_matrix(dt);
        let x = f * self.state;
        let p = f * self.covariance * f.transpose() + self.process_noise(dt);
        let h = RowVector3::new(1.0, 0.0, 0.0);
        let innovation = stamp.position() - x[0];
        let s = p[(0, 0)] + self.config.measurement_var;
        let gain = p * h.transpose() / s;
        self.state = x + gain * innovation;
        let joseph = Matrix3::identity() - gain * h;
        self.covariance =
            joseph * p * joseph.transpose() + gain * gain.transpose() * self.config.measurement_var;
        self.t = Some(stamp.t);
    }

    fn predict(&self, t_from: u64, t_to: u64) -> Vector3<f64> {
        let dt = (i128::from(t_to) - i128::from(t_from)) as f64 / self.config.clock_hz;
        Self::transition_matrix(dt) * self.state
    }
}

impl PositionEstimator for KalmanEstimator {
    fn name(&self) -> &'static str {
        "kalman"
    }

    fn push(&mut self, transition: Transition) -> Result<(), EstimatorError> {
        let outcome = self.history.push(transition)?;
        if outcome.primed_only {
            return Ok(());
        }
        if let Some(&stamp) = self.history.newest(0) {
            match self.t {
                None => self.start(&stamp),
                Some(t_prev) => self.update(&stamp, t_prev),
            }
        }
        Ok(())
    }

    fn estimate(&mut self, sample: Sample) -> Estimate {
        self.history.observe_count(sample.t, sample.count);
        let (Some(t_last), Some(&newest)) = (self.t, self.history.newest(0)) else {
            return Estimate::from_count(sample.count, Flags::NO_STAMPS);
        };
        let now = self.predict(t_last, sample.t);
        let ahead = self.predict(t_last, sample.t.saturating_add(sample.horizon));
        let raw = RawPrediction {
            x: now[0],
            x_ahead: ahead[0],
            v_ahead: ahead[1],
            a_ahead: ahead[2],
            uncertainty: 0.0,
            spread: None,
        };
        let age = sample.t.saturating_sub(newest.t);
        let last = LastEdge {
            t: newest.t,
            position: newest.position(),
            direction: newest.direction.sign(),
        };
        let g = guard(raw, &sample, last, self.config.clock_hz, |t| self.predict(t_last, t)[0]);
        Estimate {
            position: g.x,
            velocity: g.v,
            acceleration: g.a,
            quality: Quality { age, flags: g.flags, ..Quality::default() },
        }
    }

    fn reset(&mut self) {
        self.history.clear();
        self.t = None;
    }
}
