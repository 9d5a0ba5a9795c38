//! The integration tests of this crate in one binary (`cargo test -p estimator --test suite`):
//! a module per subject.

// The allocation tests count per thread, so the other tests running beside them never
// show in their tallies.
#[global_allocator]
static GLOBAL: testkit::CountingAllocator = testkit::CountingAllocator;

mod support;

mod adaptive_no_allocation;
mod adaptive_spread;
mod analog_interpolation;
mod baselines;
mod core_checks;
mod corrected_cells;
mod edge_noise;
mod fit_behaviour;
mod fit_range;
mod guard_guarantee;
mod no_allocation;
mod noise_discount;
mod order_limits;
mod rule_4;
mod same_tick;
mod smooth_trajectories;
mod symmetry;
mod thesis_case_a;
mod velocity_choice;
mod wraps;
