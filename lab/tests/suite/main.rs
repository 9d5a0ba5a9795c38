//! The integration tests of this crate in one binary (`cargo test -p lab --test suite`):
//! a module per subject.

mod analog_common;
mod common;

mod analog_bad_input;
mod analog_calibration;
mod analog_hw_sim;
mod analog_plant;
mod analog_sensitivity;
mod bad_input;
mod cli;
mod degenerate_recordings;
mod estimators;
mod hidden_effects;
mod plant_reference;
mod verdicts;
