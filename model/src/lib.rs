//! # model: what stamp-lab learns and the daemon applies
//!
//! The two file formats that flow from the lab back into the estimator, with their one
//! loader, and the operating condition the model's dynamic corrections need:
//!
//! - [`Model`] (`stamp-lab-model/1`, `lab/MODEL.md`): the physical effects ([`Effect`]) of
//!   the encoder and the shaft and their parameters; [`Model::load`] and [`Model::parse`]
//!   check every value and name the file, line and key of what is wrong;
//!   [`Model::correction_terms`] gives the numbers the estimator adds to the stamps.
//! - [`Table`] (`[analog_calibration]`, `lab/ANALOG.md`): the analog encoder's calibration
//!   ε(τa) between lines.
//! - [`OperatingTracker`]: command, acceleration and side of the play, cycle by cycle, from
//!   what a loop knows at each freeze (causal in the daemon, [`OperatingTracker::offline`]
//!   in a replay); allocation-free after construction.
//!
//! The crate depends on no other crate of the workspace: `stamp-lab` writes models, the
//! daemon reads them, and both copy [`CorrectionTerms`] into `estimator::Corrections`.
//!
//! ## Example
//! ```
//! use model::{Effect, Model};
//!
//! let text = r#"
//! format = "stamp-lab-model/1"
//! counts_per_rev = 400
//! [eccentricity]
//! amplitude = 0.1
//! phase = 0.0
//! [delay]
//! seconds = 2e-6
//! "#;
//! let model = Model::parse(text, "model.toml".as_ref())?;
//! assert_eq!(model.effects(), [Effect::Eccentricity, Effect::Delay]);
//! // The residual a quarter revolution in (edge 100 of 400 at angle 2π·99.5/400).
//! let residual = 0.1 * (std::f64::consts::TAU * 99.5 / 400.0).sin();
//! assert!((model.edge_residual(100, 400) - residual).abs() < 1e-12);
//! // The estimator adds the negated prediction to each stamp.
//! let terms = model.correction_terms(400)?;
//! assert!((terms.edges[100] + residual).abs() < 1e-12);
//! assert_eq!(terms.delay_s, 2e-6);
//!
//! // An error names the file, the line and the key.
//! let bad = "format = \"stamp-lab-model/1\"\n[delay]\nseconds = inf\n";
//! let e = Model::parse(bad, "bad.toml".as_ref()).unwrap_err();
//! assert!(e.to_string().starts_with("bad.toml:3: `delay.seconds`"), "{e}");
//! # Ok::<(), model::ModelError>(())
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod calibration_table;
mod correction_terms;
mod effect;
mod error;
mod locate;
mod model;
mod operating;
mod side_tracker;

pub use calibration_table::{fract01, wrap, Table};
pub use correction_terms::CorrectionTerms;
pub use effect::{Effect, UnknownEffect};
pub use error::ModelError;
pub use model::{
    angle, Backlash, ClockDrift, Conditions, Delay, Drift, Eccentricity, Hysteresis,
    InertialTorsion, LineErrors, Model, QuadraturePhase, Scale, Torsion, ViscousTorsion,
    MODEL_FORMAT,
};
pub use operating::{Drive, OperatingTracker};
pub use side_tracker::SideTracker;
