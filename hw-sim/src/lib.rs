//! hw-sim: a deterministic, register-level simulation of the TUeDACS/1 MicroGiant and the
//! motor, shaft and encoders behind it (work in progress).

mod plant;

pub use plant::{Edge, Plant};
