//! The driven mechanics: current amplifier, DC motor with friction and cogging, and a shaft
//! of two inertias joined by a torsional spring with optional play, integrated by RK4.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use super::error::WorldError;

/// The DC motor and the amplifier that drives it from the DAC.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorConfig {
    /// Current amplifier gain, A per DAC volt.
    pub amplifier_gain: f64,
    /// Amplifier output limit, A (none when absent).
    pub current_limit: Option<f64>,
    /// Torque constant, N·m/A.
    pub torque_constant: f64,
    /// Rotor inertia including the motor-end encoder disk, kg·m².
    pub inertia: f64,
    /// Viscous friction, N·m·s/rad.
    #[serde(default)]
    pub viscous: f64,
    /// Coulomb friction, N·m.
    #[serde(default)]
    pub coulomb: f64,
    /// Velocity over which Coulomb friction changes sign (tanh smoothing), rad/s.
    #[serde(default = "default_coulomb_velocity")]
    pub coulomb_velocity: f64,
    /// Cogging torque.
    pub cogging: Option<Cogging>,
}

fn default_coulomb_velocity() -> f64 {
    0.01
}

/// Cogging torque `amplitude · sin(periods · θ_motor + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cogging {
    /// Amplitude, N·m.
    pub amplitude: f64,
    /// Periods per revolution.
    pub periods: u32,
    /// Phase, rad.
    #[serde(default)]
    pub phase: f64,
}

/// The load inertia at the far end of the shaft.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadConfig {
    /// Inertia including the load-end encoder disk, kg·m².
    pub inertia: f64,
    /// Viscous friction, N·m·s/rad.
    #[serde(default)]
    pub viscous: f64,
    /// Coulomb friction, N·m.
    #[serde(default)]
    pub coulomb: f64,
    /// Constant external torque on the load, N·m.
    #[serde(default)]
    pub torque: f64,
}

/// The coupling between motor and load; without it the shaft is rigid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftConfig {
    /// Torsional stiffness, N·m/rad.
    pub stiffness: f64,
    /// Torsional damping, N·m·s/rad (acts only while the play is closed).
    #[serde(default)]
    pub damping: f64,
    /// Total play (backlash) in the coupling, rad.
    #[serde(default)]
    pub backlash: f64,
}

/// Motor angle and velocity, load angle and velocity: rad, rad/s.
pub(crate) type State = [f64; 4];

/// Validated mechanics, ready to integrate.
#[derive(Clone, Debug)]
pub(crate) struct Dynamics {
    motor: MotorConfig,
    /// Load inertia and friction (merged into the motor when the shaft is rigid).
    load: Option<LoadConfig>,
    shaft: Option<ShaftConfig>,
    /// 1 / motor inertia (rigid: of motor and load together).
    inv_jm: f64,
    /// 1 / load inertia (compliant shaft only).
    inv_jl: f64,
    /// External torque on the load.
    ext: f64,
}

impl Dynamics {
    /// Validates the parts; `step` is the integration step, checked against the fastest
    /// mode of the mechanics.
    pub(crate) fn new(
        motor: MotorConfig,
        load: Option<LoadConfig>,
        shaft: Option<ShaftConfig>,
        step: f64,
    ) -> Result<Self, WorldError> {
        check_motor(&motor)?;
        if let Some(l) = &load {
            positive(l.inertia, "plant.load.inertia")?;
            non_negative(l.viscous, "plant.load.viscous")?;
            non_negative(l.coulomb, "plant.load.coulomb")?;
            if !l.torque.is_finite() {
                return Err(WorldError::invalid("plant.load.torque", "must be finite"));
            }
        }
        let mut motor = motor;
        let mut load = load;
        match (&shaft, &load) {
            (Some(_), None) => {
                return Err(WorldError::invalid(
                    "plant.shaft",
                    "a compliant shaft needs a `plant.load` at its far end",
                ))
            }
            (Some(s), Some(l)) => check_shaft(s, &motor, l, step)?,
            // Rigid: one inertia.
            (None, Some(l)) => {
                motor.inertia += l.inertia;
                motor.viscous += l.viscous;
                motor.coulomb += l.coulomb;
                load =
                    Some(LoadConfig { inertia: 0.0, viscous: 0.0, coulomb: 0.0, torque: l.torque });
            }
            (None, None) => {}
        }
        check_friction_step(&motor, step)?;
        let inv_jl = match (&shaft, &load) {
            (Some(_), Some(l)) => 1.0 / l.inertia,
            _ => 0.0,
        };
        Ok(Self {
            inv_jm: 1.0 / motor.inertia,
            inv_jl,
            ext: load.map_or(0.0, |l| l.torque),
            motor,
            load,
            shaft,
        })
    }

    /// Whether motor and load are separate bodies.
    pub(crate) fn compliant(&self) -> bool {
        self.shaft.is_some()
    }

    /// The motor torque for DAC voltage `u`, N·m.
    fn drive_torque(&self, u: f64) -> f64 {
        let mut i = self.motor.amplifier_gain * u;
        if let Some(lim) = self.motor.current_limit {
            i = i.clamp(-lim, lim);
        }
        self.motor.torque_constant * i
    }

    /// Shaft torque from motor to load, N·m.
    #[inline(always)]
    pub(crate) fn shaft_torque(&self, s: &State) -> f64 {
        let Some(sh) = &self.shaft else {
            return 0.0;
        };
        let d = s[0] - s[2];
        let half = 0.5 * sh.backlash;
        // The twist beyond the play (exactly 0.0 inside it, where nothing is transmitted).
        let spring = d - d.max(-half).min(half);
        if spring == 0.0 {
            return 0.0;
        }
        sh.stiffness * spring + sh.damping * (s[1] - s[3])
    }

    #[inline(always)]
    fn derivative(&self, s: &State, drive: f64) -> State {
        let m = &self.motor;
        let motor_friction =
            friction(m.viscous, m.coulomb, m.coulomb_velocity, s[1]) + self.cogging(s[0]);
        let (Some(l), true) = (&self.load, self.compliant()) else {
            let acc = (drive - motor_friction + self.ext) * self.inv_jm;
            return [s[1], acc, s[1], acc];
        };
        let ts = self.shaft_torque(s);
        let load_friction = friction(l.viscous, l.coulomb, m.coulomb_velocity, s[3]);
        [
            s[1],
            (drive - motor_friction - ts) * self.inv_jm,
            s[3],
            (ts - load_friction + self.ext) * self.inv_jl,
        ]
    }

    #[inline(always)]
    fn cogging(&self, theta: f64) -> f64 {
        self.motor
            .cogging
            .map_or(0.0, |c| c.amplitude * (f64::from(c.periods) * theta + c.phase).sin())
    }

    /// One classical RK4 step of length `h` with DAC voltage `u` held.
    pub(crate) fn rk4(&self, s: &State, u: f64, h: f64) -> State {
        let drive = self.drive_torque(u);
        if !self.compliant() {
            return self.rk4_rigid(s, drive, h);
        }
        let k1 = self.derivative(s, drive);
        let k2 = self.derivative(&axpy(s, 0.5 * h, &k1), drive);
        let k3 = self.derivative(&axpy(s, 0.5 * h, &k2), drive);
        let k4 = self.derivative(&axpy(s, h, &k3), drive);
        let mut out = *s;
        for i in 0..4 {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }
}

/// Viscous plus (tanh-smoothed) Coulomb friction torque at velocity `w`.
#[inline]
fn friction(viscous: f64, coulomb: f64, coulomb_velocity: f64, w: f64) -> f64 {
    if coulomb == 0.0 {
        viscous * w
    } else {
        viscous * w + coulomb * (w / coulomb_velocity).tanh()
    }
}

impl Dynamics {
    /// RK4 of the rigid shaft: one angle and velocity, mirrored to the load end.
    #[inline]
    fn rk4_rigid(&self, s: &State, drive: f64, h: f64) -> State {
        let m = &self.motor;
        let acc = |th: f64, w: f64| {
            (drive - friction(m.viscous, m.coulomb, m.coulomb_velocity, w) - self.cogging(th)
                + self.ext)
                * self.inv_jm
        };
        let (th, w) = (s[0], s[1]);
        let a1 = acc(th, w);
        let (th2, w2) = (th + 0.5 * h * w, w + 0.5 * h * a1);
        let a2 = acc(th2, w2);
        let (th3, w3) = (th + 0.5 * h * w2, w + 0.5 * h * a2);
        let a3 = acc(th3, w3);
        let (th4, w4) = (th + h * w3, w + h * a3);
        let a4 = acc(th4, w4);
        let th_next = th + h / 6.0 * (w + 2.0 * w2 + 2.0 * w3 + w4);
        let w_next = w + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        [th_next, w_next, th_next, w_next]
    }
}

fn axpy(s: &State, h: f64, k: &State) -> State {
    [s[0] + h * k[0], s[1] + h * k[1], s[2] + h * k[2], s[3] + h * k[3]]
}

fn positive(v: f64, key: &str) -> Result<(), WorldError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(WorldError::invalid(key, "must be a finite number > 0"))
    }
}

fn non_negative(v: f64, key: &str) -> Result<(), WorldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(WorldError::invalid(key, "must be a finite number >= 0"))
    }
}

fn check_motor(m: &MotorConfig) -> Result<(), WorldError> {
    if !m.amplifier_gain.is_finite() {
        return Err(WorldError::invalid("plant.motor.amplifier_gain", "must be finite"));
    }
    if !m.torque_constant.is_finite() {
        return Err(WorldError::invalid("plant.motor.torque_constant", "must be finite"));
    }
    positive(m.inertia, "plant.motor.inertia")?;
    non_negative(m.viscous, "plant.motor.viscous")?;
    non_negative(m.coulomb, "plant.motor.coulomb")?;
    positive(m.coulomb_velocity, "plant.motor.coulomb_velocity")?;
    if let Some(l) = m.current_limit {
        positive(l, "plant.motor.current_limit")?;
    }
    if let Some(c) = m.cogging {
        if !(c.amplitude.is_finite() && c.phase.is_finite()) {
            return Err(WorldError::invalid("plant.motor.cogging", "must be finite"));
        }
    }
    Ok(())
}

fn check_shaft(
    s: &ShaftConfig,
    m: &MotorConfig,
    l: &LoadConfig,
    step: f64,
) -> Result<(), WorldError> {
    positive(s.stiffness, "plant.shaft.stiffness")?;
    non_negative(s.damping, "plant.shaft.damping")?;
    non_negative(s.backlash, "plant.shaft.backlash")?;
    if s.backlash >= TAU {
        return Err(WorldError::invalid("plant.shaft.backlash", "must be below one revolution"));
    }
    // RK4 needs the torsion mode well resolved for the edge times to be meaningful.
    let inv_j = 1.0 / m.inertia + 1.0 / l.inertia;
    let omega = (s.stiffness * inv_j).sqrt();
    if omega * step > 0.5 {
        return Err(WorldError::invalid(
            "plant.step",
            format!(
                "{step} s does not resolve the torsion mode of plant.shaft.stiffness \
                 ({:.0} Hz); use at most {:.3e} s",
                omega / TAU,
                0.5 / omega
            ),
        ));
    }
    if s.damping * inv_j * step > 1.0 {
        return Err(WorldError::invalid(
            "plant.step",
            "too large for plant.shaft.damping (damping·(1/J_motor + 1/J_load)·step must be <= 1)",
        ));
    }
    Ok(())
}

fn check_friction_step(m: &MotorConfig, step: f64) -> Result<(), WorldError> {
    // The slope of the smoothed Coulomb friction is a stiff pole near standstill.
    let rate = (m.coulomb / m.coulomb_velocity + m.viscous) / m.inertia;
    if rate * step > 1.0 {
        return Err(WorldError::invalid(
            "plant.motor.coulomb_velocity",
            format!(
                "friction makes the step {step} s unstable: raise coulomb_velocity or \
                 shorten plant.step (need (coulomb/coulomb_velocity + viscous)/inertia·step <= 1)"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motor() -> MotorConfig {
        MotorConfig {
            amplifier_gain: 1.0,
            current_limit: None,
            torque_constant: 0.1,
            inertia: 1e-4,
            viscous: 0.0,
            coulomb: 0.0,
            coulomb_velocity: 0.01,
            cogging: None,
        }
    }

    #[test]
    fn constant_torque_gives_constant_acceleration() {
        let d = Dynamics::new(motor(), None, None, 1e-5).unwrap();
        let mut s = [0.0; 4];
        for _ in 0..1000 {
            s = d.rk4(&s, 1.0, 1e-3);
        }
        // a = 0.1 / 1e-4 = 1000 rad/s², t = 1 s
        assert!((s[1] - 1000.0).abs() < 1e-6);
        assert!((s[0] - 500.0).abs() < 1e-6);
    }

    #[test]
    fn stiff_shaft_with_coarse_step_is_rejected() {
        let load = LoadConfig { inertia: 1e-4, viscous: 0.0, coulomb: 0.0, torque: 0.0 };
        let shaft = ShaftConfig { stiffness: 1e6, damping: 0.0, backlash: 0.0 };
        let err = Dynamics::new(motor(), Some(load), Some(shaft), 1e-4).unwrap_err();
        assert_eq!(err.key(), "plant.step");
    }
}
