//! The controller's supervisor: stops the loop (the caller then sends 0 V) when the
//! tracking error grows past a bound, when the output stays saturated too long, and when the
//! plant does not answer the command (saturated while the velocity does not move the way
//! the command pushes it).

/// The supervisor's bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Largest |tracking error| allowed.
    pub max_error: f64,
    /// Longest run of saturated cycles allowed, s.
    pub max_saturated_s: f64,
}

/// Why the supervisor stopped the controller.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Stop {
    /// The error passed the bound.
    #[error("diverging: the tracking error reached {error:.1} {unit}, past the bound of {bound:.1} (--max-error)")]
    Diverging {
        /// The error.
        error: f64,
        /// The bound.
        bound: f64,
        /// The error's unit.
        unit: &'static str,
    },
    /// The error passed the bound while the velocity did not follow the command.
    #[error("the plant does not respond to the command: the tracking error reached {error:.1} {unit} (bound {bound:.1}, --max-error) while the velocity's changes did not follow the command (correlation {correlation:.2})")]
    Ignored {
        /// The error.
        error: f64,
        /// The bound.
        bound: f64,
        /// The error's unit.
        unit: &'static str,
        /// Correlation of the command with the next velocity change.
        correlation: f64,
    },
    /// Saturated too long while the plant did follow.
    #[error("saturated at the output limit for {seconds:.2} s (--max-saturated): the gains or the limit do not suit this plant")]
    Saturated {
        /// How long.
        seconds: f64,
    },
    /// Saturated while the plant did not move the way the command pushes it.
    #[error("the plant does not respond to the command: {seconds:.2} s at the output limit ({volts:+.2} V) changed the velocity by {dv:+.1} counts/s")]
    NoResponse {
        /// How long.
        seconds: f64,
        /// The command, V.
        volts: f64,
        /// The velocity change over the saturated run, counts/s.
        dv: f64,
    },
}

/// The supervisor's state.
#[derive(Debug, Clone, Copy)]
pub struct Supervisor {
    bounds: Bounds,
    unit: &'static str,
    /// (start time s, velocity at the start, sign of the output) of the saturated run.
    saturated_since: Option<(f64, f64, f64)>,
    /// The previous cycle's output and velocity.
    previous: Option<(f64, f64)>,
    /// Σ u·Δv, Σ u², Σ Δv²: does the velocity follow the command?
    sums: [f64; 3],
}

impl Supervisor {
    /// A supervisor for errors in `unit`.
    pub fn new(bounds: Bounds, unit: &'static str) -> Self {
        Supervisor { bounds, unit, saturated_since: None, previous: None, sums: [0.0; 3] }
    }

    /// Checks the bounds.
    pub fn validate(bounds: &Bounds) -> anyhow::Result<()> {
        if !(bounds.max_error.is_finite() && bounds.max_error > 0.0) {
            anyhow::bail!("--max-error: {} must be > 0", bounds.max_error);
        }
        if !(bounds.max_saturated_s.is_finite() && bounds.max_saturated_s > 0.0) {
            anyhow::bail!("--max-saturated: {} s must be > 0", bounds.max_saturated_s);
        }
        Ok(())
    }

    /// Forgets a saturated run (after a daemon restart).
    pub fn reset(&mut self) {
        self.saturated_since = None;
        self.previous = None;
        self.sums = [0.0; 3];
    }

    /// Correlation of each output with the velocity change that followed it (1: the plant
    /// follows the command; about 0: it ignores it).
    fn correlation(&self) -> f64 {
        let [uv, uu, vv] = self.sums;
        if uu <= 0.0 || vv <= 0.0 {
            0.0
        } else {
            uv / (uu * vv).sqrt()
        }
    }

    /// One cycle at `t` s: the error, the output `volts` and whether it was saturated, the
    /// estimated velocity (counts/s).
    pub fn check(
        &mut self,
        t: f64,
        error: f64,
        volts: f64,
        saturated: bool,
        velocity: f64,
    ) -> Result<(), Stop> {
        if let Some((u, v)) = self.previous {
            let dv = velocity - v;
            if dv.is_finite() {
                self.sums[0] += u * dv;
                self.sums[1] += u * u;
                self.sums[2] += dv * dv;
            }
        }
        self.previous = Some((volts, velocity));
        if error.abs() > self.bounds.max_error || !error.is_finite() {
            let correlation = self.correlation();
            if correlation < 0.2 {
                return Err(Stop::Ignored {
                    error,
                    bound: self.bounds.max_error,
                    unit: self.unit,
                    correlation,
                });
            }
            return Err(Stop::Diverging { error, bound: self.bounds.max_error, unit: self.unit });
        }
        if !saturated {
            self.saturated_since = None;
            return Ok(());
        }
        let sign = volts.signum();
        let (since, v0, s0) = *self.saturated_since.get_or_insert((t, velocity, sign));
        if s0 != sign {
            self.saturated_since = Some((t, velocity, sign));
            return Ok(());
        }
        let seconds = t - since;
        if seconds < self.bounds.max_saturated_s {
            return Ok(());
        }
        let dv = velocity - v0;
        // At the limit the plant must accelerate the way the command pushes it: a plant
        // that ignores the DAC (or is blocked) does not.
        if dv * sign <= 0.0 {
            Err(Stop::NoResponse { seconds, volts, dv })
        } else {
            Err(Stop::Saturated { seconds })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: Bounds = Bounds { max_error: 100.0, max_saturated_s: 0.25 };

    #[test]
    fn a_growing_error_stops_it() {
        let mut s = Supervisor::new(B, "counts");
        // The velocity follows the previous cycle's command: diverging (bad gains), not
        // ignored.
        for k in 0..10 {
            let u = if k % 2 == 0 { 1.0 } else { -1.0 };
            assert!(s.check(k as f64, 99.0, u, false, -10.0 * u).is_ok());
        }
        let e = s.check(0.1, -101.0, 1.0, false, -10.0).unwrap_err();
        assert!(matches!(e, Stop::Diverging { .. }), "{e}");
        // A velocity that ignores the command.
        let mut s = Supervisor::new(B, "counts");
        for k in 0..10 {
            assert!(s.check(k as f64, 50.0, 1.0, false, 700.0).is_ok());
        }
        let e = s.check(0.1, -101.0, 1.0, false, 700.0).unwrap_err();
        assert!(matches!(e, Stop::Ignored { .. }), "{e}");
        assert!(e.to_string().contains("does not respond"), "{e}");
        assert!(s.check(0.1, f64::NAN, 1.0, false, 0.0).is_err());
    }

    #[test]
    fn saturation_without_response_is_told_apart() {
        let mut s = Supervisor::new(B, "counts");
        for k in 0..25 {
            // A plant that ignores the DAC: constant velocity at the limit.
            assert!(s.check(k as f64 * 0.01, 50.0, 5.0, true, 700.0).is_ok());
        }
        let e = s.check(0.25, 50.0, 5.0, true, 700.0).unwrap_err();
        assert!(matches!(e, Stop::NoResponse { .. }), "{e}");
        assert!(e.to_string().contains("does not respond"), "{e}");

        let mut s = Supervisor::new(B, "counts");
        for k in 0..25 {
            assert!(s.check(k as f64 * 0.01, 50.0, 5.0, true, k as f64).is_ok());
        }
        let e = s.check(0.25, 50.0, 5.0, true, 30.0).unwrap_err();
        assert!(matches!(e, Stop::Saturated { .. }), "{e}");
    }

    #[test]
    fn leaving_saturation_resets_the_run() {
        let mut s = Supervisor::new(B, "counts");
        for k in 0..100 {
            let sat = k % 20 != 0;
            assert!(s.check(k as f64 * 0.01, 1.0, 5.0, sat, 0.0).is_ok(), "{k}");
        }
    }
}
