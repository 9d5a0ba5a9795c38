//! The integration tests of this crate in one binary (`cargo test -p shm-schema --test suite`):
//! a module per subject.

mod c_layout;
mod type_names;
