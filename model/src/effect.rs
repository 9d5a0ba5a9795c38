//! The physical effects a model may hold, by their fixed names.

use std::fmt;
use std::str::FromStr;

/// One physical effect; its name is used in model files, on the command line and in JSON.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Effect {
    /// `eccentricity`: once-per-revolution reading error, amplitude and phase.
    Eccentricity,
    /// `quadrature_phase`: offsets of the four transitions of a line.
    QuadraturePhase,
    /// `line_errors`: one offset per transition over a revolution.
    LineErrors,
    /// `delay`: seconds by which the stamps lag the reference.
    Delay,
    /// `torsion`: counts of twist per volt of command and per count/s² of acceleration.
    Torsion,
    /// `backlash`: the gap of play between motor and load.
    Backlash,
    /// `clock_drift`: error of the stamp clock, ppm.
    ClockDrift,
}

impl Effect {
    /// Every effect, in the order model files list them.
    pub const ALL: [Effect; 7] = [
        Effect::Eccentricity,
        Effect::QuadraturePhase,
        Effect::LineErrors,
        Effect::Delay,
        Effect::Torsion,
        Effect::Backlash,
        Effect::ClockDrift,
    ];

    /// The fixed name.
    pub fn name(self) -> &'static str {
        match self {
            Effect::Eccentricity => "eccentricity",
            Effect::QuadraturePhase => "quadrature_phase",
            Effect::LineErrors => "line_errors",
            Effect::Delay => "delay",
            Effect::Torsion => "torsion",
            Effect::Backlash => "backlash",
            Effect::ClockDrift => "clock_drift",
        }
    }

    /// A plain sentence naming the likely physical cause.
    pub fn cause(self) -> &'static str {
        match self {
            Effect::Eccentricity => {
                "The encoder disk is mounted off-centre (or the shaft runs out), so the reading \
                 leads and lags the true angle once per revolution."
            }
            Effect::QuadraturePhase => {
                "The two tracks of the encoder are not 90 electrical degrees apart or their duty \
                 cycle is not 50 %, so the four transitions of each line are unevenly spaced."
            }
            Effect::LineErrors => {
                "The lines of the encoder disk are not evenly spaced (pitch errors from \
                 manufacture), so each transition has its own fixed offset over a revolution."
            }
            Effect::Delay => {
                "The encoder signals reach the time-stamp logic late (filter, cable or line \
                 receiver delay), so every stamp lags the reference by a fixed time."
            }
            Effect::Torsion => {
                "The shaft between the encoder and the reference twists under the driving torque, \
                 so the offset between them follows the command or the acceleration."
            }
            Effect::Backlash => {
                "There is play in the coupling between the encoder and the reference, so the \
                 offset between them jumps by the gap whenever the driving torque changes sign."
            }
            Effect::ClockDrift => {
                "The device's stamp clock runs at a slightly different rate from its nominal \
                 frequency, so every time interval, and every velocity, is off by a fixed ratio."
            }
        }
    }
}

impl fmt::Display for Effect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is none of the effects.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown effect {0:?}; the effects are eccentricity, quadrature_phase, line_errors, delay, torsion, backlash, clock_drift")]
pub struct UnknownEffect(pub String);

impl FromStr for Effect {
    type Err = UnknownEffect;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Effect::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| UnknownEffect(s.to_string()))
    }
}
