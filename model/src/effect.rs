//! The physical effects a model may hold, by their fixed names.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// One physical effect; its name is used in model files, on the command line and in JSON
/// (serialized as [`Effect::name`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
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
    /// `hysteresis`: play whose side follows the motion (a friction-dominated load).
    Hysteresis,
    /// `inertial_torsion`: twist while the shaft accelerates the load's inertia.
    InertialTorsion,
    /// `viscous_torsion`: twist under the load's viscous friction, growing with velocity.
    ViscousTorsion,
    /// `scale`: the encoders do not turn by the declared ratio.
    Scale,
    /// `drift`: offset and delay changing slowly over the recording.
    Drift,
    /// `driven_load`: the load's angle simulated from the motor's motion (play and twist
    /// with their transients; [`crate::DrivenLoad`]).
    DrivenLoad,
}

impl Effect {
    /// Every effect, in the order model files list them.
    pub const ALL: [Effect; 13] = [
        Effect::Eccentricity,
        Effect::QuadraturePhase,
        Effect::LineErrors,
        Effect::Delay,
        Effect::Torsion,
        Effect::Backlash,
        Effect::ClockDrift,
        Effect::Hysteresis,
        Effect::InertialTorsion,
        Effect::ViscousTorsion,
        Effect::Scale,
        Effect::Drift,
        Effect::DrivenLoad,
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
            Effect::Hysteresis => "hysteresis",
            Effect::InertialTorsion => "inertial_torsion",
            Effect::ViscousTorsion => "viscous_torsion",
            Effect::Scale => "scale",
            Effect::Drift => "drift",
            Effect::DrivenLoad => "driven_load",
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
                 so the offset between them follows the command (without one, the acceleration) \
                 and, through the load's friction and the shaft's damping, the velocity."
            }
            Effect::Backlash => {
                "There is play in the coupling between the encoder and the reference and the \
                 contact follows the torque (an inertia-dominated load), so the offset between \
                 them jumps by the gap whenever the driving torque changes sign."
            }
            Effect::Hysteresis => {
                "There is play in the coupling between the encoder and the reference and the load \
                 is held by friction: when the motor reverses the load stops while the motor \
                 crosses the gap, so the offset between them jumps by the gap whenever the \
                 motion reverses (hysteresis, a dead zone)."
            }
            Effect::InertialTorsion => {
                "The shaft between the encoder and the reference twists while it accelerates the \
                 load's inertia, so the offset between them follows the acceleration."
            }
            Effect::ViscousTorsion => {
                "The shaft between the encoder and the reference twists under the load's viscous \
                 friction, so the offset between them grows with the velocity (the encoder on the \
                 driving side leads)."
            }
            Effect::Scale => {
                "The encoders do not turn by the declared ratio (a line count or a gear ratio not \
                 as declared, a slipping belt), so the offset between them grows in proportion to \
                 the distance travelled."
            }
            Effect::Drift => {
                "The offset or the delay between the encoders changes slowly over the recording \
                 (the shaft, the mount or the electronics warming up): a slow trend in time."
            }
            Effect::DrivenLoad => {
                "The load is a second body driven through the shaft: its angle follows the \
                 motor's through the shaft's spring and damping, the play and the load's \
                 friction and inertia, transients included (the motor crossing the gap, the \
                 shaft's ring)."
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
        f.pad(self.name())
    }
}

/// A name that is none of the effects.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown effect {0:?}; the effects are eccentricity, quadrature_phase, line_errors, delay, torsion, backlash, clock_drift, hysteresis, inertial_torsion, viscous_torsion, scale, drift, driven_load")]
pub struct UnknownEffect(pub String);

impl FromStr for Effect {
    type Err = UnknownEffect;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Effect::ALL.into_iter().find(|e| e.name() == s).ok_or_else(|| UnknownEffect(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// JSON (diagnose --json) and the command line spell every effect by the same name.
    #[test]
    fn serde_and_from_str_use_the_fixed_name() {
        for e in Effect::ALL {
            let json = serde_json::to_string(&e).unwrap();
            assert_eq!(json, format!("\"{}\"", e.name()));
            assert_eq!(serde_json::from_str::<Effect>(&json).unwrap(), e);
            assert_eq!(e.name().parse::<Effect>().unwrap(), e);
            assert_eq!(format!("{e:<18}|"), format!("{:<18}|", e.name()));
        }
        assert!("twist".parse::<Effect>().is_err());
    }
}
