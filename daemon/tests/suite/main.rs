//! The integration tests of this crate in one binary (`cargo test -p daemon --test suite`):
//! a module per subject.

// The allocation tests count per thread, so the other tests running beside them never
// show in their tallies.
#[global_allocator]
static GLOBAL: testkit::CountingAllocator = testkit::CountingAllocator;

mod common;

mod allocation;
mod analog;
mod binary;
mod command_path;
mod config_errors;
mod config_fuzz;
mod honest_estimates;
mod ipc_flags;
mod overrun;
mod safety;
mod virtual_mode;
