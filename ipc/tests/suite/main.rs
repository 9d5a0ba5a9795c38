//! The integration tests of this crate in one binary (`cargo test -p ipc --test suite`):
//! a module per subject.

// The allocation tests count per thread, so the other tests running beside them never
// show in their tallies.
#[global_allocator]
static GLOBAL: testkit::CountingAllocator = testkit::CountingAllocator;

mod common;

mod allocation;
mod config;
mod controller;
mod raw_gap;
mod relay;
mod roundtrip;
