//! # recording: the `stampd-recording/1` format
//!
//! The one reader ([`Recording::read`]) and the one writer ([`RecordingWriter`]) of the
//! workspace's interchange format for measurements. `hw-sim record`, `stampctl log` and anyone
//! with their own rig write it; `stamp-lab` reads it. The contract is
//! `contracts/recording-format.md`; the project's documentation of it is `recording/FORMAT.md`,
//! rendered here as [`format`](mod@format): read it for the details this page summarises.
//!
//! ## Files
//! A recording is a directory:
//!
//! | file | what | Rust |
//! |---|---|---|
//! | `meta.toml` | what the numbers mean; written first | [`Meta`] |
//! | `cycles.csv` | one row per servo cycle: what the daemon saw at each freeze | [`Cycle`] |
//! | `edges.csv` | one row per stored transition, all channels, in time order | [`EdgeRow`] |
//! | `analog.csv` | optional: the two ADC codes of each freeze ([`AnalogWriter`], [`read_analog`]) | [`AnalogSample`] |
//!
//! Readers ignore files, keys and columns they do not know; columns may come in any order and
//! empty cells of optional columns mean `None`. A simulator's truth lives *beside* the
//! directory, never inside: `REC.truth.csv` and `REC.truth-edges.csv` ([`truth_paths`],
//! [`TruthWriter`], [`Truth`]), and with an analog channel `REC.truth-analog.csv`
//! ([`truth_analog_path`], [`AnalogTruthWriter`], [`read_analog_truth`]).
//!
//! ## Units and conventions
//! - Time `t`: device clock ticks (`u64`, [`Meta::clock_hz`] per second), unwrapped, never
//!   decreasing.
//! - Counts: quadrature counts (4 per line), `i64`, unwrapped.
//! - Count `c` is the cell centred on `c`: the transition from `c-1` to `c` lies at `c - 0.5`
//!   ([`Recording::edge_positions`]).
//! - Commands `u`: volts at the DAC. Estimates: counts, counts/s, counts/s².
//!
//! ## Guarantees
//! - The writer writes `meta.toml` complete and synced before anything else, and rows only in
//!   whole lines; it refuses (with an error, writing nothing) every row the reader would refuse.
//! - The reader checks the contract and names file, line and problem in every
//!   [`RecordingError`]: missing files, keys and columns, a wrong `format`, malformed cells,
//!   decreasing `t`, count jumps larger than `skip + 1` on a channel that stores all its
//!   transitions (unless the later row is marked `gap = 1`), truncated rows. Losses are not
//!   errors, they are reported: gaps in `cycle` (lost cycles) in [`Recording::gaps`], rows
//!   after lost transitions in [`Recording::edge_gaps`], both in words by
//!   [`Recording::gap_report`]; the optional `lost` column of `cycles.csv` is [`Cycle::lost`].
//! - The writer refuses a directory that already exists (a recording is one new directory) and
//!   removes what it created when it fails; [`RecordingWriter::discard`] removes a recording
//!   whose run failed to start. [`Recording::read_lenient`] drops a truncated final row
//!   (what a killed writer may leave) and returns it as a [`DroppedRow`] warning.
//! - Floats round-trip exactly (shortest representation that parses back to the same `f64`).
//!
//! ## Example
//! ```
//! use recording::{Channel1Meta, Cycle, CycleColumns, EdgeRow, Meta, Recording, RecordingWriter,
//!                 SourceKind};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let tmp = tempfile::tempdir()?;
//! let dir = tmp.path().join("run1");
//! let meta = Meta::new(20e6, 1000.0, Channel1Meta { counts_per_rev: 400, skip: 0 },
//!                      SourceKind::External);
//! let columns = CycleColumns { u: true, ..CycleColumns::NONE };
//!
//! let mut w = RecordingWriter::create(&dir, &meta, columns)?;
//! for (t, count) in [(1_000, 1), (9_000, 2), (15_000, 1)] {
//!     w.write_edge(EdgeRow::new(t, 1, count))?;
//! }
//! // Transitions were lost here (more than the device keeps): the row says so.
//! w.write_edge(EdgeRow::after_gap(40_000, 1, 7))?;
//! w.write_cycle(Cycle { cycle: 0, t: 20_000, ch1: 1, u: Some(0.25), ..Cycle::default() })?;
//! w.write_cycle(Cycle { cycle: 2, t: 60_000, ch1: 1, u: Some(-0.5), ..Cycle::default() })?;
//! w.finish()?;
//!
//! let rec = Recording::read(&dir)?;
//! assert_eq!(rec.meta, meta);
//! assert_eq!(rec.cycles[1].u, Some(-0.5));
//! assert_eq!(rec.gaps[0].first_missing, 1); // cycle 1 was lost
//! let pos: Vec<_> = rec.edge_positions(1).iter().map(|p| p.position).collect();
//! assert_eq!(pos, [None, Some(1.5), Some(1.5), None]); // up into 2, down into 1, a gap
//! assert_eq!(rec.edge_gaps[0].before, Some((15_000, 1)));
//! for line in rec.gap_report() {
//!     println!("{line}"); // where and how much was lost
//! }
//! # Ok(())
//! # }
//! ```

#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod analog;
mod csv_table;
mod edge_position;
mod error;
mod files;
mod line_file;
mod meta;
mod meta_read;
mod order;
mod recording;
mod rows;
mod truth;
mod writer;

pub use analog::{
    read_analog, read_analog_truth, truth_analog_path, AnalogRowWriter, AnalogSample,
    AnalogTruthSample, AnalogTruthWriter, AnalogWriter, ANALOG_FILE,
};
pub use csv_table::{DroppedRow, ReadMode};
pub use edge_position::{position, EdgePosition};
pub use error::{RecordingError, MAX_EXCERPT_CHARS};
pub use files::{truth_paths, TruthPaths, CYCLES_FILE, EDGES_FILE, META_FILE};
pub use meta::{
    Channel1Meta, Channel2Meta, Meta, SourceKind, SourceMeta, UnknownSourceKind, FORMAT,
};
pub use recording::{CycleGap, EdgeGap, Recording};
pub use rows::{Cycle, CycleColumns, EdgeRow};
pub use truth::{Truth, TruthCycle, TruthEdge, TruthWriter};
pub use writer::RecordingWriter;

/// The format in full: `recording/FORMAT.md`, the project's documentation of the contract.
#[doc = include_str!("../FORMAT.md")]
pub mod format {}
