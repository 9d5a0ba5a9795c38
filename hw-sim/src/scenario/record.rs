//! `hw-sim record`: a scenario run on the virtual clock, written as a recording with the
//! simulator's truth beside it.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use recording::{
    Channel1Meta, Channel2Meta, Cycle, CycleColumns, EdgeRow, Meta, RecordingError,
    RecordingWriter, SourceKind, TruthCycle, TruthEdge, TruthWriter,
};

use super::analog_files::{AnalogFiles, AnalogRow};
use super::Scenario;
use crate::clock::VirtualClock;
use crate::device::{DeviceError, MicroGiant, StoredTransition, TapOverflow};
use crate::plant::Plant;
use crate::register_map as reg;
use crate::simulator::Simulator;
use crate::world::{EdgeTruth, World, WorldError};

/// Room for stored transitions between two takes from the device's tap.
const TAP_CAPACITY: usize = 1 << 16;
/// Longest stretch of true time simulated between two takes, s (the device counts at most
/// 10^7 transitions per second, so 1 ms fits the tap on both channels).
const CHUNK_S: f64 = 1e-3;

/// What a finished recording holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordSummary {
    /// The recording directory.
    pub dir: PathBuf,
    /// Servo cycles written.
    pub cycles: u64,
    /// Stored transitions written, per channel.
    pub edges: [u64; 2],
}

/// Why a recording could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The scenario's world cannot be built.
    #[error("scenario: {0}")]
    World(#[from] WorldError),
    /// The scenario's device settings are invalid (key, reason).
    #[error("scenario: `{0}`: {1}")]
    Device(&'static str, String),
    /// A register access of the simulated device failed.
    #[error("device: {0}")]
    Access(#[from] DeviceError),
    /// More transitions were stored in one chunk than the tap holds.
    #[error("device: {0}")]
    Tap(#[from] TapOverflow),
    /// The device stored a transition the world did not emit (a fault, or a bug).
    #[error("truth: the device stored a transition on channel {ch} at tick {tick} (count {count}) that the world did not emit")]
    Unmatched {
        /// Channel, 1 or 2.
        ch: u8,
        /// Stamp tick.
        tick: u64,
        /// Count after the transition.
        count: i64,
    },
    /// Writing the recording or the truth failed.
    #[error(transparent)]
    Recording(#[from] RecordingError),
}

/// Runs `scenario` and writes the recording to `out` (which must not hold one yet) and
/// its truth beside it (`OUT.truth.csv`, `OUT.truth-edges.csv`). On any error nothing it
/// created is left (a half-made recording would read as a whole one, and would make the
/// retry fail); files that were there before are not touched. With an analog channel
/// (`encoders.ch1.analog`) the ADC samples of every freeze go to `OUT/analog.csv` and their
/// truth to `OUT.truth-analog.csv` (see `recording/FORMAT.md`). `progress` is called after
/// every cycle with (cycles done, cycles in total).
pub fn record(
    scenario: &Scenario,
    out: &Path,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RecordSummary, RecordError> {
    let skip = match scenario.device.ch1_skip() {
        Some(s) => s,
        // Delay mode stores a varying number of transitions: measure the largest gap first
        // (the run is deterministic, so the second pass stores the same ones).
        None => {
            let mut gaps = GapMeter::default();
            run(scenario, &mut gaps, &mut |_, _| {})?;
            gaps.largest.saturating_sub(1)
        }
    };
    let meta = meta(scenario, skip);
    let columns = CycleColumns {
        ch2: meta.ch2.is_some(),
        u: scenario.command.is_some(),
        ..CycleColumns::NONE
    };
    let mut files = Files::create(out, &meta, columns, scenario.encoders.ch1.analog.is_some())?;
    let cycles = match run(scenario, &mut files, progress) {
        Ok(c) => c,
        Err(e) => {
            files.discard();
            return Err(e);
        }
    };
    let edges = files.edges;
    files.finish()?;
    Ok(RecordSummary { dir: out.to_path_buf(), cycles, edges })
}

fn meta(scenario: &Scenario, skip: u32) -> Meta {
    let clock_hz = crate::device::DeviceConfig::default().clock_hz;
    let ch1 = Channel1Meta { counts_per_rev: scenario.encoders.ch1.counts_per_rev(), skip };
    let mut meta = Meta::new(clock_hz, scenario.servo_hz, ch1, SourceKind::HwSim);
    meta.ch2 = scenario.encoders.ch2.as_ref().map(|c| Channel2Meta {
        counts_per_rev: c.counts_per_rev(),
        all_edges: scenario.device.ch2_all_edges(),
    });
    let extra = &mut meta.source.extra;
    extra.insert("scenario".into(), scenario.name().into());
    let seed = match i64::try_from(scenario.seed) {
        Ok(s) => toml::Value::Integer(s),
        Err(_) => toml::Value::String(scenario.seed.to_string()),
    };
    extra.insert("seed".into(), seed);
    meta
}

/// Where a run's rows go.
trait Output {
    fn edge(&mut self, row: EdgeRow, truth: TruthEdge) -> Result<(), RecordError>;
    fn cycle(&mut self, row: Cycle, truth: TruthCycle) -> Result<(), RecordError>;
    /// The ADC samples of a freeze, with the true line phase (analog channel only).
    fn analog(&mut self, _row: &AnalogRow) -> Result<(), RecordError> {
        Ok(())
    }
}

struct Files {
    rec: RecordingWriter,
    truth: TruthWriter,
    analog: Option<AnalogFiles>,
    has_ch2: bool,
    has_u: bool,
    edges: [u64; 2],
}

impl Files {
    /// Creates the recording, its truth and (with `analog`) the analog files; on failure
    /// removes what it had created.
    fn create(
        out: &Path,
        meta: &Meta,
        columns: CycleColumns,
        analog: bool,
    ) -> Result<Self, RecordError> {
        let rec = RecordingWriter::create(out, meta, columns)?;
        let truth = match TruthWriter::create(out) {
            Ok(t) => t,
            Err(e) => {
                let _ = rec.discard();
                return Err(e.into());
            }
        };
        let analog = match analog.then(|| AnalogFiles::create(out)).transpose() {
            Ok(a) => a,
            Err(e) => {
                let _ = truth.discard();
                let _ = rec.discard();
                return Err(e.into());
            }
        };
        Ok(Files {
            rec,
            truth,
            analog,
            has_ch2: meta.ch2.is_some(),
            has_u: columns.u,
            edges: [0; 2],
        })
    }

    /// Flushes and syncs everything; a failure removes it all.
    fn finish(self) -> Result<(), RecordError> {
        let dir = self.rec.dir().to_path_buf();
        let truth = recording::truth_paths(&dir);
        let analog_truth = self.analog.is_some().then(|| recording::truth_analog_path(&dir));
        let result = self
            .rec
            .finish()
            .and_then(|()| self.truth.finish())
            .and_then(|()| self.analog.map_or(Ok(()), AnalogFiles::finish));
        if result.is_err() {
            let _ = std::fs::remove_dir_all(&dir);
            for p in [Some(truth.cycles), Some(truth.edges), analog_truth].into_iter().flatten() {
                let _ = std::fs::remove_file(p);
            }
        }
        Ok(result?)
    }

    /// Removes everything (a run that failed).
    fn discard(self) {
        if let Some(a) = self.analog {
            let _ = a.discard();
        }
        let _ = self.truth.discard();
        let _ = self.rec.discard();
    }
}

impl Output for Files {
    fn edge(&mut self, row: EdgeRow, truth: TruthEdge) -> Result<(), RecordError> {
        if row.ch == 2 && !self.has_ch2 {
            return Ok(());
        }
        self.rec.write_edge(row)?;
        self.truth.write_edge(truth)?;
        self.edges[usize::from(row.ch - 1)] += 1;
        Ok(())
    }

    fn cycle(&mut self, mut row: Cycle, mut truth: TruthCycle) -> Result<(), RecordError> {
        if !self.has_ch2 {
            row.ch2 = None;
            truth.x2_true = None;
        }
        if !self.has_u {
            row.u = None;
        }
        self.rec.write_cycle(row)?;
        self.truth.write_cycle(truth)?;
        Ok(())
    }

    fn analog(&mut self, row: &AnalogRow) -> Result<(), RecordError> {
        match &mut self.analog {
            Some(a) => Ok(a.write(row)?),
            None => Ok(()),
        }
    }
}

/// Measures the largest count step between consecutive stored channel-1 transitions.
#[derive(Default)]
struct GapMeter {
    last: Option<i64>,
    largest: u32,
}

impl Output for GapMeter {
    fn edge(&mut self, row: EdgeRow, _: TruthEdge) -> Result<(), RecordError> {
        if row.ch == 1 {
            if let Some(last) = self.last {
                let step = u32::try_from(row.count.abs_diff(last)).unwrap_or(u32::MAX);
                self.largest = self.largest.max(step);
            }
            self.last = Some(row.count);
        }
        Ok(())
    }

    fn cycle(&mut self, _: Cycle, _: TruthCycle) -> Result<(), RecordError> {
        Ok(())
    }
}

/// The simulation loop: advance, match stored transitions with their truth, freeze, read,
/// apply the next command. Returns the number of cycles.
fn run(
    scenario: &Scenario,
    out: &mut dyn Output,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<u64, RecordError> {
    let mut world = scenario.world()?;
    world.keep_edge_truths(true);
    let config = scenario
        .device
        .to_device_config(TAP_CAPACITY)
        .map_err(|(k, r)| RecordError::Device(k, r))?;
    let device =
        MicroGiant::new(config).map_err(|e| RecordError::Device("device", e.to_string()))?;
    let mut sim = Simulator::new(device, world, VirtualClock::new());
    let mut reader = FreezeReader::new(&sim);
    let mut matcher = TruthMatcher::default();
    let total = scenario.cycles();
    for k in 0..total {
        let t_k = freeze_time(k, scenario.servo_hz);
        advance_chunked(&mut sim, t_k, &mut matcher, out)?;
        let frozen = reader.freeze(&mut sim)?;
        let truth = sim.plant().truth_counts();
        if let Some(line_true) = sim.plant().analog_line_truth() {
            let d = sim.device_mut();
            let mut adc = [0; 2];
            for (v, addr) in adc.iter_mut().zip(reg::ADC_IN) {
                *v = (d.get_long(addr)? & u32::from(reg::ADC_MAX)) as u16;
            }
            out.analog(&AnalogRow { cycle: k, t: frozen.tick, adc, line_true })?;
        }
        let u = match &scenario.command {
            Some(c) => Some(write_dac(&mut sim, c.volts(t_k))?),
            None => None,
        };
        out.cycle(
            Cycle {
                cycle: k,
                t: frozen.tick,
                ch1: frozen.counts[0],
                ch2: Some(frozen.counts[1]),
                u,
                ..Cycle::default()
            },
            TruthCycle { cycle: k, t: frozen.tick, x_true: truth[0], x2_true: Some(truth[1]) },
        )?;
        progress(k + 1, total);
    }
    Ok(total)
}

/// True time of freeze `k`: `k / servo_hz`, nudged up by a few ulps so that a freeze on a
/// whole tick is not floored to the tick before by rounding.
fn freeze_time(k: u64, servo_hz: f64) -> f64 {
    let t = k as f64 / servo_hz;
    t + t * 4.0 * f64::EPSILON
}

/// Advances to `t_end` in chunks short enough for the tap, writing what was stored.
fn advance_chunked(
    sim: &mut Simulator<World>,
    t_end: f64,
    matcher: &mut TruthMatcher,
    out: &mut dyn Output,
) -> Result<(), RecordError> {
    let start = sim.time_s();
    let chunks = ((t_end - start) / CHUNK_S).ceil().max(1.0) as u64;
    for i in 1..=chunks {
        let t =
            if i == chunks { t_end } else { start + (t_end - start) * (i as f64 / chunks as f64) };
        sim.advance_to(t);
        matcher.drain(sim, out)?;
    }
    Ok(())
}

/// Writes `volts` to DAC output 1 and returns the voltage the device actually applies.
fn write_dac(sim: &mut Simulator<World>, volts: f64) -> Result<f64, RecordError> {
    let raw = (volts / reg::DAC_FULL_SCALE_V * 32768.0).round().clamp(-32768.0, 32767.0) as i16;
    let device = sim.device_mut();
    device.put_word(reg::DAC_OUT[0], raw as u16)?;
    Ok(device.dac_volts(0))
}

/// One freeze as read through the registers, unwrapped.
struct Frozen {
    tick: u64,
    counts: [i64; 2],
}

/// Reads freezes through the register interface, as the daemon does, and removes the
/// 50-bit time and 32-bit counter wraps.
struct FreezeReader {
    tick: u64,
    counts: [i64; 2],
}

impl FreezeReader {
    fn new(sim: &Simulator<World>) -> Self {
        let d = sim.device();
        Self {
            tick: d.tick_at(sim.time_s()),
            counts: [d.counter(0).unwrap_or(0), d.counter(1).unwrap_or(0)],
        }
    }

    fn freeze(&mut self, sim: &mut Simulator<World>) -> Result<Frozen, RecordError> {
        // Through the simulator, so the ADCs are sampled at the freeze.
        sim.put_word(reg::FREEZE, 1)?;
        let d = sim.device_mut();
        let hi = u64::from(d.get_long(reg::SYSTEM_TIME_HI)?);
        let lo = u64::from(d.get_long(reg::SYSTEM_TIME_LO)?);
        let raw = ((hi << 32) | lo) & reg::STAMP_MASK;
        self.tick += raw.wrapping_sub(self.tick) & reg::STAMP_MASK;
        for (ch, count) in self.counts.iter_mut().enumerate() {
            let raw = d.get_long(reg::QD_COUNTER[ch])?;
            // The counter moves by far less than 2^31 between freezes.
            *count += i64::from(raw.wrapping_sub(*count as u32) as i32);
        }
        Ok(Frozen { tick: self.tick, counts: self.counts })
    }
}

/// Pairs the device's stored transitions with the world's truth of the same transitions.
#[derive(Default)]
struct TruthMatcher {
    stored: Vec<StoredTransition>,
    truths: Vec<EdgeTruth>,
    pending: [VecDeque<EdgeTruth>; 2],
}

impl TruthMatcher {
    fn drain(
        &mut self,
        sim: &mut Simulator<World>,
        out: &mut dyn Output,
    ) -> Result<(), RecordError> {
        sim.plant_mut().take_edge_truths(&mut self.truths);
        for t in self.truths.drain(..) {
            if let Some(q) = self.pending.get_mut(usize::from(t.edge.channel)) {
                q.push_back(t);
            }
        }
        sim.device_mut().take_stored(&mut self.stored)?;
        for st in self.stored.drain(..) {
            let ch = usize::from(st.channel);
            let device = sim.device();
            let queue = &mut self.pending[ch];
            let found = loop {
                match queue.pop_front() {
                    None => break None,
                    Some(t)
                        if t.edge.count == st.count && device.tick_at(t.edge.time_s) == st.tick =>
                    {
                        break Some(t)
                    }
                    Some(_) => {}
                }
            };
            let truth = found.ok_or(RecordError::Unmatched {
                ch: st.channel + 1,
                tick: st.tick,
                count: st.count,
            })?;
            let row = EdgeRow { t: st.tick, ch: st.channel + 1, count: st.count, gap: false };
            out.edge(
                row,
                TruthEdge { t: st.tick, ch: row.ch, count: st.count, x_true: truth.x_true },
            )?;
        }
        // Every transition up to now has reached the device: the rest will never be stored.
        for q in &mut self.pending {
            q.clear();
        }
        Ok(())
    }
}
