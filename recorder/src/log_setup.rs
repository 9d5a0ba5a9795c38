//! [`LogSetup`]: how `stampctl log` starts its recording, from what it knows of the daemon
//! and the first snapshot it received.

use std::path::PathBuf;

use recording::{Channel1Meta, Channel2Meta, Meta, RecordingError, SourceKind};
use shm_schema::{RawSnapshot, Units, TRIGGER_SKIP};

use crate::{RecorderOptions, SnapshotRecorder, FLUSH_EVERY};

/// What the logger knows before its first row.
#[derive(Debug, Clone)]
pub struct LogSetup {
    /// The recording directory (must not exist).
    pub dir: PathBuf,
    /// Device stamp clock, Hz.
    pub clock_hz: f64,
    /// Servo rate, Hz.
    pub servo_hz: f64,
    /// Channel 1 counts per revolution.
    pub ch1_counts_per_rev: u32,
    /// Channel 2 counts per revolution.
    pub ch2_counts_per_rev: u32,
    /// The daemon's prefix, noted in `[source]`.
    pub prefix: String,
    /// The daemon's units, noted in `[source]` (the rows stay in counts).
    pub units: Units,
}

impl LogSetup {
    /// Creates the logger's recording for a run whose first received snapshot is `first`:
    /// device channel 1 estimated, channel 2 recorded as the reference when it is enabled,
    /// the first snapshot's cycle as cycle 0 (noted as `first_cycle` in `[source]`).
    pub fn create(&self, first: &RawSnapshot) -> Result<SnapshotRecorder, RecordingError> {
        let has_ch2 = first.channels[1].enabled != 0;
        let options = RecorderOptions {
            estimate: 0,
            reference: has_ch2.then_some(1),
            // The logger joins a running daemon: its first snapshot is cycle 0.
            cycle_origin: None,
            flush_every: FLUSH_EVERY,
        };
        SnapshotRecorder::create(&self.dir, &self.meta(first), options)
    }

    fn meta(&self, first: &RawSnapshot) -> Meta {
        let ch = &first.channels[0];
        let skip = if ch.trigger_mode == TRIGGER_SKIP { u32::from(ch.skip_delay) } else { 0 };
        let ch1 = Channel1Meta { counts_per_rev: self.ch1_counts_per_rev, skip };
        let mut meta = Meta::new(self.clock_hz, self.servo_hz, ch1, SourceKind::Stampd);
        if first.channels[1].enabled != 0 {
            // A fast reference outruns the five registers: only some of its transitions are
            // kept.
            meta.ch2 =
                Some(Channel2Meta { counts_per_rev: self.ch2_counts_per_rev, all_edges: false });
        }
        let extra = &mut meta.source.extra;
        extra.insert("writer".into(), "stampctl log".into());
        extra.insert("prefix".into(), self.prefix.clone().into());
        extra.insert("first_cycle".into(), (first.cycle as i64).into());
        crate::note_units(&mut meta.source, &self.units);
        meta
    }
}
