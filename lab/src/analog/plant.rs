//! The second-order plant of the calibration (`--plant P.toml`, `lab/ANALOG.md`) and its
//! discretisation by Van Loan's matrix exponential.

use std::f64::consts::TAU;
use std::path::Path;

use nalgebra::{Matrix2, SMatrix, Vector2};
use serde::{Deserialize, Serialize};

use super::AnalogError;

/// The shaft's plant: `J θ'' = K_T i − B_F θ' − F_C sign(θ') + cogging(θ)`, with the current
/// `i = current_per_volt · u` from the recorded command `u` (volts), process noise `q` into
/// the velocity and measurement variance `r` of the rough position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plant {
    /// Inertia, kg·m².
    pub j: f64,
    /// Viscous friction, N·m·s/rad.
    pub b_f: f64,
    /// Torque constant, N·m/A.
    pub k_t: f64,
    /// Motor current per volt of command, A/V.
    pub current_per_volt: f64,
    /// Spectral density of the process noise into the velocity state, rad²/s³.
    pub q: f64,
    /// Variance of the rough analog position as a measurement, lines².
    pub r: f64,
    /// Coulomb friction torque, N·m (0: none).
    #[serde(default)]
    pub coulomb: f64,
    /// Cogging torque `amplitude · sin(order · θ + phase)`, N·m (amplitude 0: none).
    #[serde(default)]
    pub cogging: Cogging,
}

/// A torque periodic in the shaft angle.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cogging {
    /// Periods per revolution.
    pub order: u32,
    /// Torque amplitude, N·m.
    pub amplitude: f64,
    /// Phase, rad.
    pub phase: f64,
}

/// The plant file: `[plant]` and its keys.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlantFile {
    plant: Plant,
}

impl Default for Plant {
    /// The seed's table 2 (K_T = 0.053 N·m/A, B_F = 1e-4 N·m·s, J = 9.2e-4 kg·m²), 0.1 A/V,
    /// `r` = (0.05 line)² as in eq. 4-7 and a `q` that suits it at 1 kHz.
    fn default() -> Self {
        Plant {
            j: 0.00092,
            b_f: 0.0001,
            k_t: 0.053,
            current_per_volt: 0.1,
            q: 1e-4,
            r: 0.0025,
            coulomb: 0.0,
            cogging: Cogging::default(),
        }
    }
}

/// The discrete plant at one sampling interval, in lines and lines/s: `x(k+1) = Φ x(k) + Ψ i(k)
/// + w`, `w ~ N(0, W)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discrete {
    /// State transition.
    pub phi: Matrix2<f64>,
    /// Input (current, A) distribution.
    pub psi: Vector2<f64>,
    /// Process noise covariance.
    pub w: Matrix2<f64>,
    /// Sampling interval, s.
    pub ts: f64,
}

impl Plant {
    /// Reads `[plant]` from `path`; a missing or wrong key is named with the file.
    pub fn load(path: &Path) -> Result<Plant, AnalogError> {
        let text = std::fs::read_to_string(path).map_err(|e| AnalogError::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Parses a plant file's text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Plant, AnalogError> {
        let file: PlantFile = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1) as u64)
                .unwrap_or(0);
            AnalogError::input(path, line, e.message().to_string())
        })?;
        file.plant.check().map_err(|m| AnalogError::input(path, 0, m))?;
        Ok(file.plant)
    }

    /// The plant file's text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&PlantFile { plant: *self }).unwrap_or_default()
    }

    /// Writes the plant file.
    pub fn save(&self, path: &Path) -> Result<(), AnalogError> {
        std::fs::write(path, self.to_toml()).map_err(|e| AnalogError::io(path, e))
    }

    /// Why the parameters are unusable, if they are.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("j", self.j),
            ("k_t", self.k_t),
            ("current_per_volt", self.current_per_volt),
            ("r", self.r),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("plant.{k} = {v}: must be a positive number"));
            }
        }
        for (k, v) in [("b_f", self.b_f), ("q", self.q), ("coulomb", self.coulomb)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("plant.{k} = {v}: must be a non-negative number"));
            }
        }
        Ok(())
    }

    /// Acceleration per ampere, lines/s² (`K_T/J` in lines for a `lines`-line encoder).
    pub fn gain(&self, lines: u32) -> f64 {
        self.k_t / self.j * f64::from(lines) / TAU
    }

    /// The current the known nonlinear torques (Coulomb, cogging) amount to at velocity `v`
    /// (lines/s) and position `p` (lines), A: added to the commanded current.
    pub fn extra_current(&self, v: f64, p: f64, lines: u32) -> f64 {
        let friction = -self.coulomb * v / v.abs().max(COULOMB_SMOOTHING);
        let angle = p * TAU / f64::from(lines);
        let c = self.cogging;
        let cogging = c.amplitude * (f64::from(c.order) * angle + c.phase).sin();
        (friction + cogging) / self.k_t
    }

    /// The plant at sampling interval `ts` for a `lines`-line encoder, by Van Loan's method:
    /// one matrix exponential of the block matrix of eq. 3-18 gives Φ, Ψ and W (eqs. 3-20 to 3-23).
    pub fn discretise(&self, ts: f64, lines: u32) -> Discrete {
        let a = Matrix2::new(0.0, 1.0, 0.0, -self.b_f / self.j);
        let b = Vector2::new(0.0, self.gain(lines));
        let scale = f64::from(lines) / TAU;
        let qc = Matrix2::new(0.0, 0.0, 0.0, self.q * scale * scale);
        // Van Loan's C with his system matrix taken as Aᵀ, so that the integrals come out as
        // ∫ e^{As} Q e^{Aᵀs} ds (the covariance of the discrete noise).
        let mut c = SMatrix::<f64, 8, 8>::zeros();
        let id = Matrix2::identity();
        c.fixed_view_mut::<2, 2>(0, 0).copy_from(&(-a));
        c.fixed_view_mut::<2, 2>(0, 2).copy_from(&id);
        c.fixed_view_mut::<2, 2>(2, 2).copy_from(&(-a));
        c.fixed_view_mut::<2, 2>(2, 4).copy_from(&qc);
        c.fixed_view_mut::<2, 2>(4, 4).copy_from(&a.transpose());
        c.fixed_view_mut::<2, 2>(4, 6).copy_from(&id);
        let s = (c * ts).exp();
        let f3: Matrix2<f64> = s.fixed_view::<2, 2>(4, 4).into_owned();
        let g2: Matrix2<f64> = s.fixed_view::<2, 2>(2, 4).into_owned();
        let g3: Matrix2<f64> = s.fixed_view::<2, 2>(4, 6).into_owned();
        let w = f3.transpose() * g2;
        Discrete {
            phi: f3.transpose(),
            psi: g3.transpose() * b,
            // Symmetric up to round-off; make it exactly so.
            w: (w + w.transpose()) * 0.5,
            ts,
        }
    }
}

/// Below this speed (lines/s) the Coulomb term is proportional to the velocity, so that the
/// smoother's noisy near-zero velocity does not switch it back and forth.
pub const COULOMB_SMOOTHING: f64 = 1.0;
