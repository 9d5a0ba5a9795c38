//! The integration tests of this crate in one binary (`cargo test -p recording --test suite`):
//! a module per subject.

mod common;

mod analog;
mod edges_and_gaps;
mod errors;
mod losses;
mod reader_fuzz;
mod round_trip;
mod tolerance;
mod truth;
mod writer;
