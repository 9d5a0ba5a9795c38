//! Analog sin/cos encoders: the in-place Kalman calibration of the interpolation between lines
//! (the second seed), its verification, and the plant model's own compare / diagnose / add
//! cycle. Documented in `lab/ANALOG.md`.
//!
//! - [`AnalogInput::read`]: a recording with `analog.csv`, checked.
//! - [`Plant`]: J, B_F, K_T, current scaling, Q, R (and the fitted Coulomb friction and cogging);
//!   [`Plant::discretise`] by Van Loan's matrix exponential.
//! - [`calibrate`]: rough position, forward / backward filter and smoother, table ε(τa).
//! - [`verify`]: residuals, first-difference velocity, truth, sensitivity.
//! - [`diagnose_plant`] and [`add_plant`]: missing plant effects from the smoother's disturbance.

mod calibrate;
#[cfg(feature = "cli")]
mod command;
mod error;
mod input;
mod plant;
mod plant_effects;
#[cfg(feature = "cli")]
mod report;
mod smoother;
mod table;
mod verify;

pub use calibrate::{calibrate, correct, rough_position, Calibration, MAX_MERGE_DISAGREEMENT};
#[cfg(feature = "cli")]
pub use command::AnalogCommand;
pub use error::AnalogError;
pub use input::{
    rough_tau, truth_analog_path, AnalogInput, ADC_CENTER, ADC_MAX, ANALOG_FILE, DEAD_CHANNEL_SD,
    MIN_RADIUS_FRACTION,
};
pub use plant::{Cogging, Discrete, Plant, COULOMB_SMOOTHING};
pub use plant_effects::{
    add_plant, diagnose_plant, PlantCandidate, PlantDiagnosis, PlantEffect, MIN_PLANT_EXPLAINED,
};
pub use smoother::{smooth, Smoothed};
pub use table::{fract01, wrap, Table, TableConfig};
pub use verify::{
    physical_table, sensitivity_study, verify, Sensitivity, Spread, TruthCheck, Verification,
    SENSITIVITY_FACTORS,
};
