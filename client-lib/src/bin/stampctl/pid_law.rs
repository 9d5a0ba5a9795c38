//! The PID law: proportional, integral with anti-windup, derivative on the estimated
//! rate, feed-forward on the estimated velocity, output limit.

/// Gains and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Proportional gain, V per unit of error.
    pub kp: f64,
    /// Integral gain, V per unit of error and second.
    pub ki: f64,
    /// Derivative gain, V per unit of error rate (per second).
    pub kd: f64,
    /// Feed-forward gain on the estimated velocity, V per count/s.
    pub kff: f64,
    /// Output limit, V (the command is clamped to ±limit).
    pub limit: f64,
    /// The integrator only integrates while |error| is below this (0: always): a large
    /// error (a step) must not wind it up into an overshoot.
    pub integral_band: f64,
}

impl Gains {
    /// Checks the gains are finite and the limit positive.
    pub fn validate(&self) -> anyhow::Result<()> {
        for (name, v) in
            [("--kp", self.kp), ("--ki", self.ki), ("--kd", self.kd), ("--kff", self.kff)]
        {
            if !v.is_finite() {
                anyhow::bail!("{name}: {v} is not a finite number");
            }
        }
        if !(self.integral_band.is_finite() && self.integral_band >= 0.0) {
            anyhow::bail!("--integral-band: {} must be >= 0", self.integral_band);
        }
        if !(self.limit.is_finite() && self.limit > 0.0) {
            anyhow::bail!("--limit: {} V must be a finite number > 0", self.limit);
        }
        Ok(())
    }
}

/// A PID controller's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    gains: Gains,
    integral: f64,
    /// Cycles in which the output was at its limit.
    pub saturated: u64,
    /// Whether the last output was at its limit.
    pub saturated_now: bool,
}

impl Pid {
    /// A controller with an empty integrator.
    pub fn new(gains: Gains) -> Self {
        Pid { gains, integral: 0.0, saturated: 0, saturated_now: false }
    }

    /// Empties the integrator (after a daemon restart).
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// One step: `error` = setpoint − measurement, `error_rate` its derivative (setpoint
    /// rate − estimated rate), `velocity` the estimated velocity for the feed-forward, `dt`
    /// the time since the previous step, s. Returns the clamped output, V.
    ///
    /// Anti-windup by conditional integration: while the output is at its limit, the
    /// integrator only integrates errors that drive it back, and it never holds more than
    /// the whole output range.
    pub fn update(&mut self, error: f64, error_rate: f64, velocity: f64, dt: f64) -> f64 {
        let g = &self.gains;
        let outside = g.integral_band > 0.0 && error.abs() > g.integral_band;
        let step = if outside { 0.0 } else { g.ki * error * dt };
        let candidate = (self.integral + step).clamp(-g.limit, g.limit);
        let unclamped = g.kp * error + candidate + g.kd * error_rate + g.kff * velocity;
        let out = unclamped.clamp(-g.limit, g.limit);
        let winding_up = out != unclamped && error.signum() == unclamped.signum();
        self.saturated_now = out != unclamped;
        if winding_up {
            self.saturated += 1;
        } else {
            if out != unclamped {
                self.saturated += 1;
            }
            self.integral = candidate;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: Gains = Gains { kp: 1.0, ki: 10.0, kd: 0.0, kff: 0.0, limit: 2.0, integral_band: 0.0 };

    #[test]
    fn output_is_clamped_and_the_integrator_does_not_wind_up() {
        let mut pid = Pid::new(G);
        for _ in 0..10_000 {
            assert_eq!(pid.update(100.0, 0.0, 0.0, 1e-3), 2.0);
        }
        assert_eq!(pid.integral, 0.0, "a saturated output must not integrate");
        // The error reverses: the output leaves the limit at once, no wound-up integral.
        let out = pid.update(-0.5, 0.0, 0.0, 1e-3);
        assert!((out - (-0.5 - 0.005)).abs() < 1e-12, "{out}");
    }

    #[test]
    fn integral_removes_a_constant_offset() {
        let mut pid = Pid::new(Gains { kp: 0.0, ..G });
        let mut out = 0.0;
        for _ in 0..100 {
            out = pid.update(0.1, 0.0, 0.0, 1e-3);
        }
        assert!((out - 0.1).abs() < 1e-9, "{out}");
    }

    #[test]
    fn the_integrator_rests_outside_its_band() {
        let mut pid = Pid::new(Gains { kp: 0.0, integral_band: 1.0, ..G });
        assert_eq!(pid.update(5.0, 0.0, 0.0, 1e-3), 0.0);
        assert!(pid.update(0.5, 0.0, 0.0, 1e-3) > 0.0);
    }

    #[test]
    fn feed_forward_and_derivative_add() {
        let mut pid = Pid::new(Gains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.5,
            kff: 0.01,
            limit: 10.0,
            integral_band: 0.0,
        });
        assert!((pid.update(0.0, 2.0, 100.0, 1e-3) - 2.0).abs() < 1e-12);
    }
}
