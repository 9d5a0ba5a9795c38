//! Setpoint profiles: what `stampctl pid` tracks.

/// The shape of the setpoint over time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Shape {
    /// `offset` all the time.
    Constant,
    /// `offset`, then `offset + amplitude` from `--at` on.
    Step,
    /// `offset`, then rising at `slope` per second from `--at` on.
    Ramp,
    /// `offset + amplitude·sin(2π·frequency·t)`.
    Sine,
    /// Back and forth: a triangle between `offset` and `offset + amplitude` at `frequency`
    /// (in velocity mode: a square wave ±amplitude), so the motor reverses.
    Reversal,
}

/// A setpoint profile, evaluated at seconds since the start of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    /// The shape.
    pub shape: Shape,
    /// Level before the step or ramp, and the sine's centre.
    pub offset: f64,
    /// Step height, sine amplitude, reversal span.
    pub amplitude: f64,
    /// Ramp slope, per second.
    pub slope: f64,
    /// Sine and reversal frequency, Hz.
    pub frequency: f64,
    /// When the step or ramp starts, s.
    pub at: f64,
    /// Velocity mode: a reversal is a square wave, not a triangle.
    pub velocity_mode: bool,
}

impl Profile {
    /// Checks the numbers.
    pub fn validate(&self) -> anyhow::Result<()> {
        for (name, v) in [
            ("--offset", self.offset),
            ("--amplitude", self.amplitude),
            ("--slope", self.slope),
            ("--frequency", self.frequency),
            ("--at", self.at),
        ] {
            if !v.is_finite() {
                anyhow::bail!("{name}: {v} is not a finite number");
            }
        }
        let periodic = matches!(self.shape, Shape::Sine | Shape::Reversal);
        if periodic && self.frequency <= 0.0 {
            anyhow::bail!("--frequency: {} must be > 0 for sine and reversal", self.frequency);
        }
        Ok(())
    }

    /// The setpoint and its time derivative at `t` seconds.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let (value, rate) = match self.shape {
            Shape::Constant => (0.0, 0.0),
            Shape::Step if t >= self.at => (self.amplitude, 0.0),
            Shape::Step => (0.0, 0.0),
            Shape::Ramp if t >= self.at => (self.slope * (t - self.at), self.slope),
            Shape::Ramp => (0.0, 0.0),
            Shape::Sine => {
                let w = 2.0 * core::f64::consts::PI * self.frequency;
                (self.amplitude * (w * t).sin(), self.amplitude * w * (w * t).cos())
            }
            Shape::Reversal => self.reversal(t),
        };
        (self.offset + value, rate)
    }

    fn reversal(&self, t: f64) -> (f64, f64) {
        let phase = (t * self.frequency).fract();
        if self.velocity_mode {
            let v = if phase < 0.5 { self.amplitude } else { -self.amplitude };
            return (v, 0.0);
        }
        let speed = 2.0 * self.amplitude * self.frequency;
        if phase < 0.5 {
            (speed * phase / self.frequency, speed)
        } else {
            (speed * (1.0 - phase) / self.frequency, -speed)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(shape: Shape) -> Profile {
        Profile {
            shape,
            offset: 1.0,
            amplitude: 10.0,
            slope: 4.0,
            frequency: 2.0,
            at: 0.5,
            velocity_mode: false,
        }
    }

    #[test]
    fn step_and_ramp_start_at_their_time() {
        let step = profile(Shape::Step);
        assert_eq!(step.at(0.49), (1.0, 0.0));
        assert_eq!(step.at(0.5), (11.0, 0.0));
        let ramp = profile(Shape::Ramp);
        assert_eq!(ramp.at(0.2), (1.0, 0.0));
        assert_eq!(ramp.at(1.5), (5.0, 4.0));
    }

    #[test]
    fn reversal_is_a_continuous_triangle_between_offset_and_span() {
        let p = profile(Shape::Reversal);
        // Period 0.5 s: top at 0.25 s, back at 0.5 s.
        let (top, up) = p.at(0.25 - 1e-9);
        assert!((top - 11.0).abs() < 1e-6 && up > 0.0);
        let (back, down) = p.at(0.5 - 1e-9);
        assert!((back - 1.0).abs() < 1e-6 && down < 0.0);
        let mut v = p;
        v.velocity_mode = true;
        assert_eq!(v.at(0.1).0, 11.0);
        assert_eq!(v.at(0.3).0, -9.0);
    }

    #[test]
    fn sine_rate_is_the_derivative() {
        let p = profile(Shape::Sine);
        let h = 1e-6;
        let (a, rate) = p.at(0.1);
        let (b, _) = p.at(0.1 + h);
        assert!(((b - a) / h - rate).abs() < 1e-3 * rate.abs().max(1.0));
    }
}
