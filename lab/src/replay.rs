//! `replay`: the real-time estimator run offline over a recording, with the model's
//! corrections applied to the stamps, scored against the reference.

use std::path::Path;

use ::model::{Drive, LoadFollower, MotorAt, OperatingTracker};
use estimator::{
    Estimate, FitConfig, PositionEstimator, Sample, TimeStampEstimator, Transition, TriggerMode,
};
use recording::{Cycle, Recording};
use serde::Serialize;

use crate::data::Data;
use crate::{LabError, Model};

/// Which transitions the replayed device stores.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StoreMode {
    /// As recorded (`ch1.skip` of the recording).
    Recorded,
    /// Store every `(s + 1)`-th transition (needs a recording of every transition).
    Skip(u32),
    /// After a stored transition store none for this many seconds.
    Delay(f64),
}

/// How to replay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayConfig {
    /// Choose order and window each cycle, up to `order` and `stamps` (the estimator's
    /// default, as the daemon runs it).
    pub adaptive: bool,
    /// Polynomial order (adaptive: the highest).
    pub order: u8,
    /// Stamps in the fit window (adaptive: the largest).
    pub stamps: u8,
    /// Which transitions are stored.
    pub mode: StoreMode,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        let fit = FitConfig::default();
        ReplayConfig {
            adaptive: fit.adaptive,
            order: fit.order,
            stamps: fit.stamps,
            mode: StoreMode::Recorded,
        }
    }
}

/// One cycle of the replay (a row of OUT.csv).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReplayRow {
    /// Cycle number.
    pub cycle: u64,
    /// Freeze tick.
    pub t: u64,
    /// Channel-1 count.
    pub ch1: i64,
    /// Estimated position, counts.
    pub x_est: f64,
    /// Estimated velocity, counts/s.
    pub v_est: f64,
    /// Estimated acceleration, counts/s².
    pub a_est: f64,
    /// Reference position, channel-1 counts, aligned to channel 1 (empty without one).
    pub x_ref: Option<f64>,
    /// Reference velocity, counts/s.
    pub v_ref: Option<f64>,
    /// Estimate flags.
    pub flags: u32,
}

/// The replay's errors against the reference; its JSON is `stamp-lab replay --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// RMS position error of the estimates, counts (constant alignment removed).
    pub rms_position: Option<f64>,
    /// RMS velocity error of the estimates, counts/s.
    pub rms_velocity: Option<f64>,
    /// RMS error of the plain count, counts (constant alignment removed).
    pub rms_quantized: Option<f64>,
    /// Cycles replayed.
    pub cycles: usize,
    /// Cycles scored.
    pub scored: usize,
    /// The effects whose corrections were applied.
    pub model: Vec<String>,
    /// What of the recording was usable (with a reference).
    pub coverage: Option<crate::Coverage>,
    /// Polynomial order.
    pub order: u8,
    /// Stamps in the window.
    pub stamps: u8,
    /// The estimator's trigger mode: `"normal"`, `"skip S"` or `"delay T ticks"`.
    pub mode: String,
}

/// stampd's flag (`shm-schema`'s `FLAG_DEVICE_RECONNECTED`) in `cycles.csv`'s `flags`: the
/// device reconnected before this freeze and the daemon restarted its estimator.
const FLAG_DEVICE_RECONNECTED: u32 = 1 << 24;

/// Transitions skipped at each end before scoring (the estimator and the reference's
/// differences settle).
const SETTLE: usize = 10;

/// Replays `rec` (prepared as `data` when it has a reference).
pub fn replay(
    rec: &Recording,
    data: Option<&Data>,
    model: &Model,
    cfg: &ReplayConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<ReplayRow>, ReplaySummary), LabError> {
    let meta = &rec.meta;
    let terms = model.correction_terms(meta.ch1.counts_per_rev)?;
    let corrections = model_estimator::from_terms(&terms, Path::new(""))?;
    let (edges, mode) = stored(rec, cfg.mode)?;
    let fit = FitConfig {
        adaptive: cfg.adaptive,
        order: cfg.order,
        stamps: cfg.stamps,
        clock_hz: corrections.clock_hz(meta.clock_hz),
        mode,
    };
    let mut est: TimeStampEstimator<{ estimator::MAX_STAMPS }> = TimeStampEstimator::new(fit)
        .map_err(|e| LabError::Config(format!("--order/--stamps: {e}")))?;
    let n = rec.cycles.len();
    let has_command = crate::data::has_command(rec);
    let drive_peak = match (has_command, data) {
        (true, _) => rec.cycles.iter().filter_map(|c| c.u).fold(0.0f64, |m, u| m.max(u.abs())),
        (false, Some(d)) => d.cycles.velocity.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        (false, None) => 0.0,
    };
    let drive = if has_command { Drive::Command } else { Drive::Velocity };
    let lag_s = model.backlash.map_or(0.0, |b| b.lag_s);
    let mut tracker = OperatingTracker::offline(meta.servo_hz, lag_s, drive, drive_peak);
    let mut rows: Vec<ReplayRow> = Vec::with_capacity(n);
    let mut next = 0usize;
    // The estimator's history restarts where the live one did: at a row after lost
    // transitions and at a device reconnect; it never fits across either.
    let gaps: Vec<u64> = rec.edge_gaps_of(1).map(|g| g.after.0).collect();
    // The drift's time origin: the first freeze, as `diagnose` fitted it.
    let t0 = rec.cycles.first().map_or(0, |c| c.t);
    // The driven load, followed from the motor's estimates as the loop would.
    let mut load = model.driven_load.map(|p| LoadFollower::new(p, 1.0 / meta.servo_hz));
    // Whether the estimator restarted at a reconnect and got no transition since: the
    // counter's restart makes the first transition after it a gap the live fit does not
    // restart at again (it keeps the counts read at the freezes since, which give that
    // transition its direction).
    let mut reconnected = false;
    for (k, c) in rec.cycles.iter().enumerate() {
        if c.flags.is_some_and(|f| f & FLAG_DEVICE_RECONNECTED != 0) {
            est.reset();
            load.iter_mut().for_each(LoadFollower::reset);
            reconnected = true;
        }
        while next < edges.len() && edges[next].t <= c.t {
            if !reconnected && gaps.binary_search(&edges[next].t).is_ok() {
                est.reset();
                load.iter_mut().for_each(LoadFollower::reset);
            }
            reconnected = false;
            est.push(edges[next])
                .map_err(|e| LabError::Config(format!("edge at tick {}: {e}", edges[next].t)))?;
            next += 1;
        }
        // Only what the daemon knows at this freeze: the command applied since the last
        // one, and the previous estimates.
        let op = model_estimator::operating(&tracker);
        let sample = Sample::at_freeze(c.t, c.ch1);
        let mut e = est.estimate_corrected(sample, &corrections, &op);
        let seconds = c.t.saturating_sub(t0) as f64 / meta.clock_hz;
        let raw = corrections.uncorrected_velocity(&op, e.velocity);
        model_estimator::add_after_estimate(&mut e, &terms, &corrections, seconds, &tracker);
        tracker.observe(raw, c.u.unwrap_or(0.0));
        // The load's start state is fitted at the first transition: it starts on the first
        // cycle after it.
        if let Some(f) = load.as_mut().filter(|_| next > 0) {
            let (twist, rate) = f.update(MotorAt { position: e.position, velocity: e.velocity });
            e.position -= twist;
            e.velocity -= rate;
        }
        let x_ref = data.filter(|d| d.reference_known(c.t)).map(|d| d.cycles.reference[k]);
        rows.push(ReplayRow::new(c, &e, x_ref, data.map(|d| d.cycles.velocity[k])));
        report_every(k, n, progress);
    }
    progress(n, n);
    let segments = cycle_segments(rec);
    let mut summary = score(&mut rows, &segments, model, cfg);
    summary.coverage = data.map(|d| d.coverage.clone());
    summary.mode = trigger_name(mode);
    Ok((rows, summary))
}

impl ReplayRow {
    /// The row of cycle `c` estimated as `e`, with the reference position and velocity there.
    pub(crate) fn new(c: &Cycle, e: &Estimate, x_ref: Option<f64>, v_ref: Option<f64>) -> Self {
        ReplayRow {
            cycle: c.cycle,
            t: c.t,
            ch1: c.ch1,
            x_est: e.position,
            v_est: e.velocity,
            a_est: e.acceleration,
            x_ref,
            v_ref,
            flags: e.quality.flags.bits(),
        }
    }
}

/// Calls `progress(k, n)` on every 4096th cycle `k` of `n`.
pub(crate) fn report_every(k: usize, n: usize, progress: &mut dyn FnMut(usize, usize)) {
    if k.is_multiple_of(4096) {
        progress(k, n);
    }
}

/// The trigger mode as [`ReplaySummary::mode`] names it.
pub(crate) fn trigger_name(mode: TriggerMode) -> String {
    match mode {
        TriggerMode::Normal => "normal".into(),
        TriggerMode::Skip(s) => format!("skip {s}"),
        TriggerMode::Delay(t) => format!("delay {t} ticks"),
    }
}

/// The transitions the replayed device stores, and the estimator's trigger mode.
pub(crate) fn stored(
    rec: &Recording,
    mode: StoreMode,
) -> Result<(Vec<Transition>, TriggerMode), LabError> {
    let all: Vec<Transition> =
        rec.edges_of(1).map(|e| Transition { t: e.t, count: e.count }).collect();
    let recorded = rec.meta.ch1.skip;
    match mode {
        StoreMode::Recorded if recorded == 0 => Ok((all, TriggerMode::Normal)),
        StoreMode::Recorded => Ok((all, TriggerMode::Skip(recorded))),
        StoreMode::Skip(_) | StoreMode::Delay(_) if recorded != 0 => Err(LabError::Config(format!(
            "--skip/--delay need a recording of every transition; this one has ch1.skip = {recorded}"
        ))),
        StoreMode::Skip(s) => Ok((
            all.into_iter().step_by(s as usize + 1).collect(),
            TriggerMode::Skip(s),
        )),
        StoreMode::Delay(seconds) => {
            if !(seconds.is_finite() && seconds >= 0.0) {
                return Err(LabError::Config(format!("--delay {seconds}: must be ≥ 0 s")));
            }
            let ticks = (seconds * rec.meta.clock_hz).round() as u64;
            let mut out: Vec<Transition> = Vec::new();
            for e in all {
                if out.last().is_none_or(|l| e.t >= l.t + ticks) {
                    out.push(e);
                }
            }
            Ok((out, TriggerMode::Delay(ticks)))
        }
    }
}

/// Per cycle, the stretch between losses it belongs to: a new one starts at the first cycle
/// after lost channel-1 transitions (`gap = 1`), where a counter may have restarted.
pub(crate) fn cycle_segments(rec: &Recording) -> Vec<usize> {
    let mut gaps = rec.edge_gaps_of(1).map(|g| g.after.0).peekable();
    let mut segment = 0;
    rec.cycles
        .iter()
        .map(|c| {
            while gaps.next_if(|t| *t <= c.t).is_some() {
                segment += 1;
            }
            segment
        })
        .collect()
}

pub(crate) fn score(
    rows: &mut [ReplayRow],
    segments: &[usize],
    model: &Model,
    cfg: &ReplayConfig,
) -> ReplaySummary {
    let n = rows.len();
    let idx: Vec<usize> =
        (SETTLE..n.saturating_sub(SETTLE)).filter(|k| rows[*k].x_ref.is_some()).collect();
    // The counters' alignment is arbitrary (and restarts with a counter): remove the
    // constant difference of the count, per stretch between losses.
    let stretches = segments.last().map_or(0, |s| s + 1);
    let align: Vec<Option<f64>> = (0..stretches)
        .map(|s| {
            mean(
                idx.iter()
                    .filter(|k| segments[**k] == s)
                    .map(|k| rows[*k].ch1 as f64 - rows[*k].x_ref.unwrap_or(0.0)),
            )
        })
        .collect();
    for (r, s) in rows.iter_mut().zip(segments) {
        r.x_ref = r.x_ref.map(|x| x + align[*s].unwrap_or(0.0));
    }
    let err = |f: &dyn Fn(&ReplayRow) -> f64| -> Option<f64> {
        let m = mean(idx.iter().map(|k| f(&rows[*k])))?;
        let v = mean(idx.iter().map(|k| (f(&rows[*k]) - m).powi(2)))?;
        Some(v.sqrt())
    };
    let rms_v = mean(idx.iter().map(|k| (rows[*k].v_est - rows[*k].v_ref.unwrap_or(0.0)).powi(2)))
        .map(f64::sqrt);
    ReplaySummary {
        rms_position: err(&|r| r.x_est - r.x_ref.unwrap_or(0.0)),
        rms_velocity: rms_v,
        rms_quantized: err(&|r| r.ch1 as f64 - r.x_ref.unwrap_or(0.0)),
        cycles: n,
        scored: idx.len(),
        model: model.effects().iter().map(|e| e.name().to_string()).collect(),
        order: cfg.order,
        stamps: cfg.stamps,
        mode: String::new(),
        coverage: None,
    }
}

fn mean(it: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = it.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Writes the replay rows as CSV.
pub fn write_csv(path: &Path, rows: &[ReplayRow]) -> Result<(), LabError> {
    let io = |e: csv::Error| LabError::Output { path: path.to_path_buf(), message: e.to_string() };
    let mut w = csv::Writer::from_path(path).map_err(io)?;
    for r in rows {
        w.serialize(r).map_err(io)?;
    }
    w.flush().map_err(|e| LabError::Output { path: path.to_path_buf(), message: e.to_string() })
}
