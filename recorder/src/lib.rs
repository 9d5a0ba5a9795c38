//! # recorder: the one recorder
//!
//! The daemon's `[record]` and `stampctl log` turn the daemon's raw snapshots into a
//! `stampd-recording/1` with this one piece of code, so both write the same rows for the same
//! run. It sits between the shared-memory schema and the recording format in the data flow
//! (device → daemon → shared memory → clients → recordings): it depends on `shm-schema` (the
//! snapshot), `estimator` (the register decoder) and `recording` (the writer), and on nothing
//! that depends on it; `recording` itself stays free of our other crates.
//!
//! What [`SnapshotRecorder`] guarantees (the contract's "Losses are marked, never hidden"):
//! - one directory for the whole run, whatever is lost on the way;
//! - each channel's transitions exactly once, from the five-deep registers of consecutive
//!   snapshots ([`SnapshotDecoder`]); the first row after lost transitions (more than the
//!   device keeps, a missed snapshot that hid some, a reconnect) is marked `gap = 1`, and
//!   `cycles.csv`'s `lost` says how many channel-1 transitions were lost, where the counts tell;
//! - `edges.csv` in one time order across both channels, with a transition the device hands
//!   over up to one snapshot late (a stuck newest-stamp register) written in its place: each
//!   snapshot's edges younger than the previous freeze wait in an [`EdgeWindow`] for the next
//!   snapshot, so the periodic flush ends at the previous cycle's row and its edges, and
//!   `flush`, `finish` and drop write the held ones; only a row older than what was already
//!   written is refused (counted, the channel's next row marked `gap = 1`);
//! - missing cycles (a failed device read, an overrun, a logger that fell behind) are left out
//!   and show as gaps in `cycle`;
//! - a device whose clock restarts after a reconnect is continued on one monotonic time line
//!   ([`TimeLine`]) instead of dropping rows until the clock catches up;
//! - a row that cannot be written is counted ([`RecorderCounts`]), never silently dropped and
//!   never fatal; rows reach the OS every [`FLUSH_EVERY`] of recorded time (the rows' `t`, so
//!   the same on the virtual clock as on the wall clock), which bounds what a `kill -9` loses.
//!
//! `stampctl log` receives through [`LogReceiver`]: each raw snapshot paired with its
//! estimate, the snapshots it lost told apart from the cycles the daemon skipped.
//!
//! Both writers note the daemon's `[units]` in `[source]`'s free keys ([`note_units`]); the
//! rows stay in counts, and [`noted_units`] reads the scale back.
//!
//! ## Example
//! ```
//! use recording::{Channel1Meta, Meta, Recording, SourceKind};
//! use shm_schema::{RawChannel, RawSnapshot, RawStampPair};
//! use recorder::{RecorderOptions, SnapshotRecorder, FLUSH_EVERY};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let tmp = tempfile::tempdir()?;
//! let dir = tmp.path().join("run");
//! let ch1 = Channel1Meta { counts_per_rev: 400, skip: 0 };
//! let meta = Meta::new(20e6, 1000.0, ch1, SourceKind::Stampd);
//! let options = RecorderOptions {
//!     estimate: 0,
//!     reference: None,
//!     cycle_origin: Some(0),
//!     flush_every: FLUSH_EVERY,
//! };
//! let mut rec = SnapshotRecorder::create(&dir, &meta, options)?;
//! // One transition per cycle into count `c`, stamped at 100 c ticks; cycle 2 is lost.
//! for c in [0u64, 1, 3, 4] {
//!     let mut ch = RawChannel { enabled: 1, count: c as i64, ..RawChannel::default() };
//!     for k in 0..5u64 {
//!         let n = (c + 5).saturating_sub(k);
//!         ch.pairs[k as usize] = RawStampPair { count: n as u32, _reserved: 0, stamp: 100 * n };
//!     }
//!     let raw = RawSnapshot {
//!         cycle: c,
//!         freeze_ticks: 100 * (c + 5) + 50,
//!         channels: [ch, RawChannel::default()],
//!         ..RawSnapshot::default()
//!     };
//!     rec.record(&raw, None);
//! }
//! let counts = rec.finish()?;
//! assert_eq!((counts.cycles, counts.lost_cycles, counts.refused()), (4, 1, 0));
//! let back = Recording::read(&dir)?;
//! assert_eq!(back.gaps[0].first_missing, 2);
//! assert_eq!(back.edges.len(), 4); // the first snapshot only primes the decoder
//! assert!(back.edge_gaps.is_empty()); // the registers overlapped: no transition lost
//! # Ok(())
//! # }
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod counts;
mod decoder;
mod edge_window;
mod log_receiver;
mod log_setup;
mod recorder;
mod time_line;
mod units_keys;

pub use counts::RecorderCounts;
pub use decoder::{SnapshotDecoder, SnapshotEdges, MAX_EDGES};
pub use edge_window::{EdgeWindow, WINDOW_ROWS};
pub use log_receiver::{LogReceiver, Paired, Pass, Received, SampleSource, PAIRING};
pub use log_setup::LogSetup;
pub use recorder::{Recorded, RecorderOptions, SnapshotRecorder, FLUSH_EVERY};
pub use time_line::TimeLine;
pub use units_keys::{
    note_units, noted_units, UNITS_NAME_KEY, UNITS_OFFSET_KEY, UNITS_PER_COUNT_KEY,
};
