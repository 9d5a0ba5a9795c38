//! The integration tests of this crate in one binary (`cargo test -p recorder --test suite`):
//! a module per subject.

mod clock_restart;
mod late_edge;
