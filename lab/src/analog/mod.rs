//! Analog sin/cos encoders: the in-place Kalman calibration of the interpolation between lines
//! (the second seed), its verification, and the plant model's own compare / diagnose / add
//! cycle. Documented in `lab/ANALOG.md`.
//!
//! - [`AnalogInput::read`]: a recording with `analog.csv`, checked.
//! - [`Plant`]: J, B_F, K_T, current scaling, Q, R (and the fitted Coulomb friction and cogging);
//!   [`Plant::discretise`] by Van Loan's matrix exponential.
//! - [`calibrate`]: rough position, forward / backward filter and smoother, table ε(τa)
//!   ([`Table`], whose file format is the `model` crate's).
//! - [`verify`]: residuals, first-difference velocity, truth, sensitivity.
//! - [`diagnose_plant`] and [`add_plant`]: missing plant effects from the smoother's disturbance.
//!
//! ## Example
//! ```
//! use lab::analog::{smooth, table_from_pairs, Plant, TableConfig};
//!
//! // The seed's plant at 1 kHz for a 1000-line encoder, discretised by Van Loan's method.
//! let plant = Plant::default();
//! let d = plant.discretise(1e-3, 1000);
//! assert!((d.phi[(1, 1)] - (-plant.b_f * 1e-3 / plant.j).exp()).abs() < 1e-12);
//!
//! // A shaft at a steady 100 lines/s seen through an encoder whose rough position is off by
//! // ε(τ) = 0.02 sin 2πτ; the smoother recovers the true position, the table the error.
//! let n = 2000;
//! let truth: Vec<f64> = (0..n).map(|k| 100.0 * k as f64 * 1e-3).collect();
//! let rough: Vec<f64> = truth.iter().map(|p| p - 0.02 * (std::f64::consts::TAU * p).sin()).collect();
//! let s = smooth(&d, &rough, &vec![0.0; n], plant.r);
//! let mut pairs: Vec<(f64, f64)> = (100..n - 100)
//!     .map(|k| (rough[k].rem_euclid(1.0), s.position[k] - rough[k]))
//!     .collect();
//! let table = table_from_pairs(1000, &mut pairs, &TableConfig::default()).unwrap();
//! // Corrected: τa + ε(τa) is within a few thousandths of a line of the truth.
//! let worst = (100..n - 100)
//!     .map(|k| (rough[k] + table.epsilon(rough[k]) - truth[k]).abs())
//!     .fold(0.0, f64::max);
//! assert!(worst < 0.003, "{worst}");
//! ```

mod calibrate;
mod error;
mod input;
mod plant;
mod plant_effects;
#[cfg(feature = "cli")]
mod report;
mod smoother;
mod table;
mod verify;

pub use ::model::{fract01, wrap, Table};
pub use calibrate::{calibrate, correct, rough_position, Calibration, MAX_MERGE_DISAGREEMENT};
pub use error::AnalogError;
pub use input::{
    rough_tau, truth_analog_path, AnalogInput, Signals, ADC_MAX, ADC_MID, ANALOG_FILE,
    DEAD_CHANNEL_SD, MIN_RADIUS_FRACTION,
};
pub use plant::{Cogging, Discrete, Plant, COULOMB_SMOOTHING};
pub use plant_effects::{
    add_plant, diagnose_plant, PlantCandidate, PlantDiagnosis, PlantEffect, MIN_PLANT_EXPLAINED,
};
#[cfg(feature = "cli")]
pub use report::write as write_report;
pub use smoother::{smooth, Smoothed};
pub use table::{table_from_pairs, TableConfig};
pub use verify::{
    physical_table, sensitivity_study, verify, Sensitivity, Spread, TruthCheck, Verification,
    SENSITIVITY_FACTORS,
};
