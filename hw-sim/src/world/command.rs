//! `[command]`: the DAC voltage a scenario applies, as a function of time. The recorder
//! evaluates it at the start of each servo cycle and holds it over the cycle, as a
//! controller's DAC would.

use serde::{Deserialize, Serialize};

use super::error::WorldError;

/// A DAC command profile, volts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Command {
    /// `volts` all the time.
    Constant {
        /// Output, V.
        volts: f64,
    },
    /// `before` until `time`, then `after`.
    Step {
        /// Output before the step, V.
        #[serde(default)]
        before: f64,
        /// Output from the step on, V.
        after: f64,
        /// Time of the step, s.
        time: f64,
    },
    /// `offset + amplitude · sin(2π f t + phase)`.
    Sine {
        /// Mean, V.
        #[serde(default)]
        offset: f64,
        /// Amplitude, V.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
        /// Phase, rad.
        #[serde(default)]
        phase: f64,
    },
    /// A triangle wave between `offset - amplitude` and `offset + amplitude`, starting at
    /// `offset` and rising.
    Triangle {
        /// Mean, V.
        #[serde(default)]
        offset: f64,
        /// Amplitude, V.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
    },
    /// A square wave: `offset + amplitude` for the first half of each period, then
    /// `offset - amplitude`.
    Square {
        /// Mean, V.
        #[serde(default)]
        offset: f64,
        /// Amplitude, V.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
    },
}

impl Command {
    /// The commanded voltage at time `t`, s.
    pub fn volts(&self, t: f64) -> f64 {
        match *self {
            Self::Constant { volts } => volts,
            Self::Step { before, after, time } => {
                if t < time {
                    before
                } else {
                    after
                }
            }
            Self::Sine { offset, amplitude, frequency, phase } => {
                offset + amplitude * (std::f64::consts::TAU * frequency * t + phase).sin()
            }
            Self::Triangle { offset, amplitude, frequency } => {
                // Phase in [0, 1): up over [0, 1/4), down to -1 at 3/4, up again.
                let p = (frequency * t + 0.25).rem_euclid(1.0);
                offset + amplitude * (1.0 - 4.0 * (p - 0.5).abs())
            }
            Self::Square { offset, amplitude, frequency } => {
                if (frequency * t).rem_euclid(1.0) < 0.5 {
                    offset + amplitude
                } else {
                    offset - amplitude
                }
            }
        }
    }

    /// Checks every number; `key` is where the command sits in the scenario.
    pub fn validate(&self, key: &str) -> Result<(), WorldError> {
        let (values, freq): (Vec<(&str, f64)>, Option<f64>) = match *self {
            Self::Constant { volts } => (vec![("volts", volts)], None),
            Self::Step { before, after, time } => {
                (vec![("before", before), ("after", after), ("time", time)], None)
            }
            Self::Sine { offset, amplitude, frequency, phase } => (
                vec![("offset", offset), ("amplitude", amplitude), ("phase", phase)],
                Some(frequency),
            ),
            Self::Triangle { offset, amplitude, frequency }
            | Self::Square { offset, amplitude, frequency } => {
                (vec![("offset", offset), ("amplitude", amplitude)], Some(frequency))
            }
        };
        for (name, v) in values {
            if !v.is_finite() {
                return Err(WorldError::invalid(format!("{key}.{name}"), "must be finite"));
            }
        }
        match freq {
            Some(f) if !(f.is_finite() && f > 0.0) => {
                Err(WorldError::invalid(format!("{key}.frequency"), "must be > 0"))
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_and_square_shapes() {
        let tri = Command::Triangle { offset: 1.0, amplitude: 2.0, frequency: 1.0 };
        assert!((tri.volts(0.0) - 1.0).abs() < 1e-12);
        assert!((tri.volts(0.25) - 3.0).abs() < 1e-12);
        assert!((tri.volts(0.75) + 1.0).abs() < 1e-12);
        let sq = Command::Square { offset: 0.0, amplitude: 1.0, frequency: 2.0 };
        assert_eq!(sq.volts(0.1), 1.0);
        assert_eq!(sq.volts(0.3), -1.0);
    }
}
