//! The integration tests of this crate in one binary (`cargo test -p hw-sim --test suite`):
//! a module per subject.

mod device_support;
mod record_support;

mod analog_channel;
mod device_faults;
mod device_freeze;
mod device_modes;
mod device_registers;
mod device_simulator;
mod device_wrap;
mod record_cli;
mod record_command;
mod record_determinism;
mod record_effects;
mod record_exactness;
mod record_mechanics;
mod record_modes;
mod world_dynamics;
mod world_edges;
