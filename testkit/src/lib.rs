//! # testkit: what the workspace's tests share
//!
//! No dependency on any crate of the workspace, so every crate may dev-depend on it.
//!
//! [`CountingAllocator`]: the one counting global allocator of the allocation tests. It
//! forwards every call to the system allocator and counts allocations, bytes and frees **per
//! thread**, so tests running in parallel (the test harness's threads, a daemon's other
//! threads) never see each other's allocations: measure on the thread that runs the code
//! under test, with [`measure`] or two [`Tally::current`] snapshots.
//!
//! [`beside_test_binary`]: a library a dependency builds (`libhw_sim.so`), found where cargo
//! puts it for the tests. [`scenario`]: a scenario file of `hw-sim/scenarios/` (overrides go
//! through hw-sim's loader). [`run_within`], [`wait_within`]: child processes with a timeout;
//! [`spawn_piped`]: one started with its output piped.
//! [`error_chain`]: an error and its sources in one line, as a binary prints them.
//! [`assert_success`]: a child process exited successfully (else its stderr);
//! [`assert_failure_says`]: it failed, saying so. [`poll`]: a condition awaited, with a timeout.
//! [`fuzz_cases`], [`toml_float`]: the property tests' case count and TOML floats.
//! [`calibration_by_bisection`]: the exact calibration table of an analog encoder.
//! [`temp_file`]: a file written for the code under test, in a directory of its own.
//! [`ram_temp_dir`]: a temporary directory in RAM, for tests that sync many files.
//!
//! ## Example
//! ```
//! #[global_allocator]
//! static GLOBAL: testkit::CountingAllocator = testkit::CountingAllocator;
//!
//! let mut v: Vec<u64> = Vec::with_capacity(16);
//! let ((), tally) = testkit::measure(|| {
//!     for k in 0..16 {
//!         v.push(k); // within the capacity: no allocation
//!     }
//! });
//! assert_eq!(tally.allocs, 0);
//! let (boxed, tally) = testkit::measure(|| Box::new([0u8; 64]));
//! assert_eq!((tally.allocs, tally.bytes), (1, 64));
//! drop(boxed);
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![warn(clippy::undocumented_unsafe_blocks)]

mod artefacts;
mod calibration;
mod errors;
mod fuzz;
mod process;
mod ram_temp_dir;
mod scenarios;
mod temp_file;

pub use artefacts::beside_test_binary;
pub use calibration::calibration_by_bisection;
pub use errors::error_chain;
pub use fuzz::{fuzz_cases, toml_float};
pub use process::{
    assert_failure_says, assert_success, poll, run_within, spawn_piped, wait_within,
};
pub use ram_temp_dir::ram_temp_dir;
pub use scenarios::scenario;
pub use temp_file::temp_file;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ops::{AddAssign, Sub};

/// A global allocator that counts, per thread, what it forwards to [`System`]. Install it
/// in a test binary with `#[global_allocator]`; without that, [`Tally::current`] stays zero.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

thread_local! {
    // `const` and `Copy` contents: no lazy initialisation and no destructor, so reading them
    // from inside the allocator never allocates (no recursion).
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
    static FREES: Cell<u64> = const { Cell::new(0) };
}

/// Adds `n` to this thread's counter; nothing once the thread's locals are gone (teardown).
fn bump(counter: &'static std::thread::LocalKey<Cell<u64>>, n: u64) {
    let _ = counter.try_with(|c| c.set(c.get().wrapping_add(n)));
}

// SAFETY: every method forwards its arguments unchanged to `System`, which upholds the
// `GlobalAlloc` contract; the counting touches only `const` thread-locals of `Copy` values,
// which neither allocate nor unwind.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump(&ALLOCS, 1);
        bump(&BYTES, layout.size() as u64);
        // SAFETY: the caller upholds `alloc`'s contract for `layout`; passed on unchanged.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump(&ALLOCS, 1);
        bump(&BYTES, layout.size() as u64);
        // SAFETY: as `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        bump(&FREES, 1);
        // SAFETY: `ptr` was allocated by this allocator, i.e. by `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // A reallocation is an allocation of `new_size` bytes (it may move the block).
        bump(&ALLOCS, 1);
        bump(&BYTES, new_size as u64);
        // SAFETY: `ptr` was allocated by `System` with `layout`; the caller upholds
        // `realloc`'s contract for `new_size`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// What the current thread allocated: allocations (reallocations included), bytes
/// requested, frees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Calls to `alloc`, `alloc_zeroed` and `realloc`.
    pub allocs: u64,
    /// Bytes those calls requested.
    pub bytes: u64,
    /// Calls to `dealloc`.
    pub frees: u64,
}

impl Tally {
    /// This thread's totals so far (zero unless [`CountingAllocator`] is the global
    /// allocator).
    pub fn current() -> Tally {
        let get = |k: &'static std::thread::LocalKey<Cell<u64>>| k.try_with(Cell::get).unwrap_or(0);
        Tally { allocs: get(&ALLOCS), bytes: get(&BYTES), frees: get(&FREES) }
    }
}

impl Sub for Tally {
    type Output = Tally;

    /// What happened between two snapshots of the same thread (`later - earlier`).
    fn sub(self, earlier: Tally) -> Tally {
        Tally {
            allocs: self.allocs.wrapping_sub(earlier.allocs),
            bytes: self.bytes.wrapping_sub(earlier.bytes),
            frees: self.frees.wrapping_sub(earlier.frees),
        }
    }
}

impl AddAssign for Tally {
    fn add_assign(&mut self, o: Tally) {
        self.allocs += o.allocs;
        self.bytes += o.bytes;
        self.frees += o.frees;
    }
}

/// Runs `f` on this thread and returns its result with what it allocated.
pub fn measure<R>(f: impl FnOnce() -> R) -> (R, Tally) {
    let before = Tally::current();
    let r = f();
    (r, Tally::current() - before)
}
