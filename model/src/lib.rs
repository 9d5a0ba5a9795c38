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
//! daemon reads them, and both copy [`CorrectionTerms`] into `estimator::Corrections` with
//! the `model-estimator` crate.
//!
//! ## Plausible ranges
//!
//! Every model parameter has a plausible range, from the encoder's resolution and the servo
//! rate: a model outside them is not a physical encoder or shaft, and would move published
//! estimates by absurd amounts (a `torsion.counts_per_volt` of 1e300 gave positions of
//! −1e300 counts), so the loader refuses it.
//!
//! | key | plausible | why |
//! |---|---|---|
//! | `counts_per_rev` | 1 ..= [`MAX_COUNTS_PER_REV`] | the per-edge table is allocated at start |
//! | `reference_offset` | \|x\| ≤ 2⁵³ counts | beyond it counts are not exact in `f64` |
//! | `eccentricity.amplitude` | 0 ..= cpr / 2π counts | the disk's centre cannot be off by more than its radius |
//! | `eccentricity.phase` | finite | any angle |
//! | `quadrature_phase.offsets` | \|o\| < 0.5 counts | a transition moved by half a count meets its neighbour |
//! | `line_errors.offsets` | \|o\| < 0.5 counts | a line moved by half a count is in the next one's place |
//! | `delay.seconds` | \|d\| ≤ one servo cycle | a later stamp belongs to an earlier cycle |
//! | `torsion.counts_per_volt` | \|k\| ≤ cpr counts/V | one volt of command twists the shaft by less than a revolution |
//! | `torsion.counts_per_acceleration` | \|k\| ≤ 1 / (2π · 1 Hz)² s² | a torsional resonance below 1 Hz is not a shaft |
//! | `torsion.counts_per_velocity` | \|k\| ≤ one servo cycle, s | a viscous twist acts as a delay |
//! | `backlash.gap` | \|g\| ≤ cpr counts | play of more than a revolution |
//! | `backlash.lag_s` | 0 ..= [`MAX_BACKLASH_LAG_S`] | the side's history is allocated at start |
//! | `clock_drift.ppm` | \|p\| < 10⁵ | the estimator's limit |
//! | `hysteresis.gap` | \|g\| ≤ cpr counts | play of more than a revolution |
//! | `inertial_torsion.counts_per_acceleration` | \|k\| ≤ 1 / (2π · 1 Hz)² s² | a torsional resonance below 1 Hz is not a shaft |
//! | `viscous_torsion.counts_per_velocity` | \|k\| ≤ 1 s | a twist beyond a second's worth of motion |
//! | `scale.error` | \|e\| < 0.5 | half of every distance is a wrong `counts_per_rev`, not a ratio |
//! | `driven_load.stiffness` | 0 < k ≤ (servo rate · 10⁴)² 1/s² | a resonance beyond 10⁴ servo cycles is a rigid shaft |
//! | `driven_load.damping`, `.viscous` | 0 ..= 10⁹ 1/s | a faster decay than 1 ns is no mechanics |
//! | `driven_load.coulomb`, `.torque` | finite, coulomb ≥ 0 | |
//! | `driven_load.coulomb_velocity` | > 0, finite | the tanh's scale |
//! | `driven_load.gap` | 0 ..= cpr counts | play of more than a revolution |
//! | `driven_load.start_twist` | \|d\| ≤ cpr counts | |
//! | `drift.offset_per_s`, `drift.delay_per_s` | finite | a trend of the run, from its first freeze ([`CorrectionTerms::after_estimate`]) |
//!
//! `cpr` is the encoder's counts per revolution: the model's own `counts_per_rev`, or the
//! recording's / the daemon's when it is loaded for one ([`Model::load_for`]). The servo
//! cycle is that of the recording or of the daemon; a model parsed on its own
//! ([`Model::parse`]) is checked against [`MIN_SERVO_HZ`] and, without a `counts_per_rev`,
//! [`MAX_COUNTS_PER_REV`]. Non-finite values are always errors.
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
mod driven_load;
mod effect;
mod error;
mod locate;
mod model;
mod operating;
mod plausible;
mod side_tracker;

pub use calibration_table::{fract01, wrap, Table};
pub use correction_terms::CorrectionTerms;
pub use driven_load::{hermite, DrivenLoad, LoadFollower, LoadState, MotorAt};
pub use effect::{Effect, UnknownEffect};
pub use error::ModelError;
pub use model::{
    angle, Backlash, ClockDrift, Conditions, Delay, Drift, Eccentricity, Hysteresis,
    InertialTorsion, LineErrors, Model, QuadraturePhase, Scale, Torsion, ViscousTorsion,
    MODEL_FORMAT,
};
pub use operating::{Drive, OperatingTracker};
pub use plausible::{MAX_BACKLASH_LAG_S, MAX_COUNTS_PER_REV, MIN_SERVO_HZ};
pub use side_tracker::SideTracker;
