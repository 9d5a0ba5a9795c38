//! The integration tests of this crate in one binary (`cargo test -p model --test suite`):
//! a module per subject.

mod plausible;
mod reader_fuzz;
