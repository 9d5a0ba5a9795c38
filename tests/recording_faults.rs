//! Issue 10, "nothing lost, nothing hidden": every fault recorded by BOTH recorders at once —
//! the daemon's `[record]` (fed by the loop's events, as its housekeeping thread is) and
//! `stampctl log`'s receiver and writer (the logger's own [`LogReceiver`] and [`LogSetup`] on
//! a client of the daemon's real iceoryx2 services) — with the loop in lockstep on the virtual
//! clock: deterministic, no wall-clock speed in any check.
//!
//! | fault | daemon `[record]` | `stampctl log` |
//! |---|---|---|
//! | read failure 50 ms | here | here (and the wall-clock system test) |
//! | disconnect 0.5 s | here | here |
//! | overrun stall losing channel-1 transitions | here | here |
//! | vendor reconnect, restarted clock and counter | here | here |
//! | stamped glitch | here | here |
//! | stuck stamp register | here | here |
//! | daemon `kill -9` | here (and the system test) | here |
//! | logger `kill -9` | here | here (and the system test) |
//!
//! For each: one directory; every published cycle present or a reported gap; channel-1 edges
//! continue after the fault with `gap = 1` where transitions were lost; counts and times
//! consistent with the truth of each freeze, and every stored transition of both channels
//! where the truth was at its stamp; `stamp-lab compare` uses at least 90 % of the
//! cycles and its residual after the fault is that before it; the replay of the (gapped)
//! recording gives the estimates the daemon published live. The two recordings of a run are
//! the same rows.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::harness::Sandbox;
use daemon::{
    Config, DeviceError, Event, Link, LoopSettings, Recorder, RegisterBus, RegisterDevice,
    RegisterMap, ServoLoop, Timer, VirtualDevice, VirtualTimer,
};
use hw_sim::{
    register_map as reg, DeviceConfig, Fault, FaultSchedule, FaultTrigger, MicroGiant, Plant,
    ScriptedPlant, Simulator, VirtualClock,
};
use recorder::{LogReceiver, LogSetup, Pass, Received, RecorderCounts};
use recording::{Recording, Truth};
use shm_schema::{EstimateSample, RawSnapshot, Units};
use stampd_client::{Client, ClientRole};

/// Cycles run (2 s at 1 kHz).
const CYCLES: u64 = 2000;
/// The fault's window starts here, seconds of true time.
const START_S: f64 = 0.8;
/// The recorders' flush interval in cycles at 1 kHz: what a `kill -9` may lose.
const FLUSH_CYCLES: u64 = 200;
/// Channel 1's speed, counts/s (two transitions a cycle at 1 kHz; channel 2 at 50×).
const SPEED: f64 = 2000.0;

/// Which recorder wrote a recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Which {
    Daemon,
    Logger,
}

/// How a run ends for one recorder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kill {
    /// `kill -9` of the daemon after `at` cycles (its recorder flushes on its own).
    Daemon { at: u64 },
    /// `kill -9` of the logger after `at` cycles (it flushes on its own).
    Logger { at: u64 },
}

/// What a run does besides the device's own fault schedule.
#[derive(Clone, Debug)]
struct Scenario {
    cycles: u64,
    rate_hz: f64,
    /// The loop wakes this late once: (true time, s; how late, s).
    stalls: Vec<(f64, f64)>,
    kill: Option<Kill>,
    /// Loop cycles between two passes of the logger (1: it keeps up).
    logger_every: u64,
    /// Cycles run during which the logger takes nothing (a writer stalled once).
    logger_stalled: Range<u64>,
    /// Whether the daemon's recorder records (the long logger test runs without it).
    daemon_records: bool,
    /// Cycles run during which the daemon's housekeeping thread takes nothing from the loop's
    /// event queue (its recorder stalled once, as on a blocked disk).
    recorder_stalled: Range<u64>,
}

impl Scenario {
    fn new() -> Self {
        Scenario {
            cycles: CYCLES,
            rate_hz: 1000.0,
            stalls: Vec::new(),
            kill: None,
            logger_every: 1,
            logger_stalled: 0..0,
            daemon_records: true,
            recorder_stalled: 0..0,
        }
    }
}

/// One recording of a run.
struct Recorded {
    which: Which,
    dir: PathBuf,
    counts: RecorderCounts,
    /// Cut short by a `kill -9` (read leniently, up to what was flushed).
    killed: Option<u64>,
}

struct Run {
    _sb: Sandbox,
    config: Config,
    /// Per cycle run: (cycle, device ok).
    published: Vec<(u64, bool)>,
    stats: daemon::Stats,
    recordings: Vec<Recorded>,
    logger: Received,
}

impl Run {
    fn recording(&self, which: Which) -> &Recorded {
        self.recordings.iter().find(|r| r.which == which).unwrap()
    }

    /// The truth of each freeze, from beside the daemon's recording.
    fn truth(&self) -> Truth {
        Truth::read_lenient(&self.recording(Which::Daemon).dir).unwrap().0
    }
}

fn config(sb: &Sandbox, dir: &Path, rate_hz: f64) -> Config {
    let mut c = Config::parse(
        &format!(
            "[device]\nbackend = \"virtual\"\nreconnect_initial_cycles = 2\nreconnect_max_cycles = 8\n\
             [loop]\nrate_hz = {rate_hz:?}\nstats_every = 50\n\
             [ipc]\nprefix = \"{}\"\nroot = \"{}\"\n",
            sb.prefix,
            sb.root().display()
        ),
        "<test>",
    )
    .unwrap();
    c.record.dir = Some(dir.to_path_buf());
    c
}

/// A loop woken late at given times (a daemon preempted): the cycle runs late and the
/// deadlines it passed are skipped, as on a loaded machine, but on the virtual clock.
struct StallTimer {
    inner: VirtualTimer,
    /// (deadline from which, ns; how late, ns), in time order.
    stalls: Vec<(u64, u64)>,
}

impl Timer for StallTimer {
    fn now_ns(&self) -> u64 {
        self.inner.now_ns()
    }
    fn wait_until(&mut self, deadline_ns: u64) -> u64 {
        match self.stalls.first() {
            Some(&(at, late)) if deadline_ns >= at => {
                self.stalls.remove(0);
                self.inner.wait_until(deadline_ns + late)
            }
            _ => self.inner.wait_until(deadline_ns),
        }
    }
    fn pause(&mut self, until_ns: u64) {
        self.inner.pause(until_ns);
    }
}

/// `stampctl log` inside the test: a client of the daemon's services, the logger's receiver
/// and its recording (created at the first snapshot, as the logger's writer does).
struct Logger {
    client: Client,
    receiver: LogReceiver,
    setup: LogSetup,
    rec: Option<recorder::SnapshotRecorder>,
}

impl Logger {
    fn open(sb: &Sandbox, dir: &Path, rate_hz: f64) -> Logger {
        let role = ClientRole { raw: true, controller: false };
        Logger {
            client: Client::open(sb.ipc(), role).unwrap(),
            receiver: LogReceiver::new(),
            setup: LogSetup {
                dir: dir.to_path_buf(),
                clock_hz: 20e6,
                servo_hz: rate_hz,
                ch1_counts_per_rev: 400,
                ch2_counts_per_rev: 20_000,
                prefix: sb.prefix.clone(),
                units: Units::default(),
            },
            rec: None,
        }
    }

    /// Everything pending, as one pass of `stampctl log`'s receive loop.
    fn pass(&mut self) {
        let (setup, rec) = (&self.setup, &mut self.rec);
        let pass = self
            .receiver
            .receive_pending(&mut self.client, u64::MAX, |p| {
                let r = rec.get_or_insert_with(|| setup.create(&p.raw).unwrap());
                r.record(&p.raw, p.estimate.as_ref());
            })
            .unwrap();
        assert!(matches!(pass, Pass::Drained { .. }), "{pass:?}");
    }

    fn finish(self) -> (RecorderCounts, Received) {
        let got = self.receiver.received();
        (self.rec.unwrap().finish().unwrap(), got)
    }

    /// `kill -9`: nothing more is written or flushed.
    fn kill(self) -> (RecorderCounts, Received) {
        let got = self.receiver.received();
        let rec = self.rec.unwrap();
        let counts = rec.counts().clone();
        std::mem::forget(rec);
        (counts, got)
    }
}

/// Runs the daemon's loop on `dev` in lockstep through `sc`, recording with both recorders.
fn run<D: daemon::Device>(dev: D, sc: &Scenario) -> Run {
    let sb = Sandbox::new("rec-faults");
    std::fs::create_dir_all(sb.path("daemon")).unwrap();
    std::fs::create_dir_all(sb.path("logger")).unwrap();
    let daemon_dir = sb.path("daemon").join("rec");
    let logger_dir = sb.path("logger").join("rec");
    let config = config(&sb, &daemon_dir, sc.rate_hz);
    let ports = daemon::open_ports(&config).unwrap();
    let mut logger = Some(Logger::open(&sb, &logger_dir, sc.rate_hz));
    let mut recorder =
        sc.daemon_records.then(|| Recorder::create(&daemon_dir, &config, true).unwrap());
    let timer = StallTimer {
        inner: VirtualTimer::new(),
        stalls: sc
            .stalls
            .iter()
            .map(|&(at, late)| ((at * 1e9) as u64, (late * 1e9) as u64))
            .collect(),
    };
    let mut settings = LoopSettings::from_config(&config);
    settings.record_cycles = sc.daemon_records;
    let (tx, rx) = crossbeam_channel::bounded(64);
    let mut servo = ServoLoop::new(settings, dev, ports, timer).unwrap().with_events(tx);
    if let Some(r) = &recorder {
        servo = servo.with_record_status(r.status());
    }
    let mut published = Vec::new();
    let mut killed_daemon = None;
    let mut killed_logger = None;
    let mut ran = 0;
    while ran < sc.cycles {
        let out = servo.run_cycle();
        ran += 1;
        published.push((out.sample.cycle, out.device_ok));
        while let Some(e) =
            (!sc.recorder_stalled.contains(&ran)).then(|| rx.try_recv().ok()).flatten()
        {
            if let (Event::Cycle(r), Some(rec)) = (e, recorder.as_mut()) {
                rec.write(&r).unwrap();
            }
        }
        if ran % sc.logger_every == 0 && !sc.logger_stalled.contains(&ran) {
            if let Some(l) = logger.as_mut() {
                l.pass();
            }
        }
        match sc.kill {
            Some(Kill::Daemon { at }) if ran == at => {
                // The daemon dies: its recorder writes nothing more; the shared memory it
                // published stays readable for the logger.
                let rec = recorder.take().unwrap();
                killed_daemon = Some((rec.counts().clone(), at));
                std::mem::forget(rec);
                break;
            }
            Some(Kill::Logger { at }) if ran == at => {
                killed_logger = Some((logger.take().unwrap().kill(), at));
            }
            _ => {}
        }
    }
    let stats = servo.stats();
    let mut recordings = Vec::new();
    if let Some(rec) = recorder {
        let counts = rec.finish().unwrap();
        recordings.push(Recorded {
            which: Which::Daemon,
            dir: daemon_dir.clone(),
            counts,
            killed: None,
        });
    }
    if let Some((counts, at)) = killed_daemon {
        recordings.push(Recorded {
            which: Which::Daemon,
            dir: daemon_dir,
            counts,
            killed: Some(at),
        });
    }
    let (logger_counts, got, killed) = match (logger, killed_logger) {
        (Some(mut l), _) => {
            // What was published before the loop stopped is still there for the logger.
            l.pass();
            let (c, g) = l.finish();
            (c, g, None)
        }
        (None, Some(((c, g), at))) => (c, g, Some(at)),
        (None, None) => unreachable!(),
    };
    recordings.push(Recorded {
        which: Which::Logger,
        dir: logger_dir,
        counts: logger_counts,
        killed,
    });
    drop(servo);
    Run { _sb: sb, config, published, stats, recordings, logger: got }
}

/// A virtual device on channel 1 at [`SPEED`] with `faults`.
fn device(faults: FaultSchedule) -> VirtualDevice {
    let config = DeviceConfig { faults, ..DeviceConfig::default() };
    VirtualDevice::virtual_clock(MicroGiant::new(config).unwrap(), constant())
}

/// Channel 1 at [`SPEED`], channel 2 at 50 × that.
fn constant() -> Box<dyn Plant + Send> {
    Box::new(ScriptedPlant::constant_velocity([SPEED, 50.0 * SPEED]).unwrap())
}

fn fault(f: Fault, duration_s: f64) -> FaultSchedule {
    FaultSchedule::none().with(FaultTrigger::Time { start_s: START_S, duration_s }, f)
}

/// The checks every recording of every fault must pass (channel 1 within `tolerance` counts
/// of the truth); returns the recording.
fn check(run: &Run, r: &Recorded, fault_end_s: f64, tolerance: f64) -> Recording {
    let who = r.which;
    let (rec, dropped) = Recording::read_lenient(&r.dir).unwrap();
    if r.killed.is_none() {
        assert!(dropped.is_empty(), "{who:?}: {dropped:?}");
        assert_eq!(r.counts.cycles, rec.cycles.len() as u64, "{who:?}");
        assert_eq!(r.counts.edges, rec.edges.len() as u64, "{who:?}");
    }
    // One directory; nothing beside it but the daemon's truth.
    let beside: Vec<_> = std::fs::read_dir(r.dir.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    let expected = if who == Which::Daemon { 3 } else { 1 };
    assert_eq!(beside.len(), expected, "{who:?}: {beside:?}");
    // Every cycle with a measurement, from the recording's first to its last, is a row; every
    // other one is in a reported gap.
    let first = first_cycle(&rec);
    let rows: Vec<u64> = rec.cycles.iter().map(|c| c.cycle + first).collect();
    let last = *rows.last().unwrap();
    let ok: Vec<u64> =
        run.published.iter().filter(|p| p.1 && p.0 >= first && p.0 <= last).map(|p| p.0).collect();
    assert_eq!(rows, ok, "{who:?}");
    assert_eq!(
        rows.len() as u64 + rec.cycles_missing(),
        last - first + 1,
        "{who:?}: {:?}",
        rec.gap_report()
    );
    // Channel 1 continues: one count apart, or a row marked as after lost transitions.
    let ch1: Vec<_> = rec.edges_of(1).collect();
    for w in ch1.windows(2) {
        assert!(w[1].t > w[0].t, "{who:?}: {w:?}");
        assert!(w[1].gap || w[0].count.abs_diff(w[1].count) == 1, "{who:?}: {w:?}");
    }
    let last_row = rec.cycles.last().unwrap();
    let up_to_last: Vec<_> = ch1.iter().filter(|e| e.t <= last_row.t).collect();
    assert_eq!(up_to_last.last().unwrap().count, last_row.ch1, "{who:?}");
    if r.killed.is_none() {
        let end_t = (fault_end_s * rec.meta.clock_hz) as u64;
        let after = ch1.iter().filter(|e| e.t > end_t).count();
        assert!(after > 1000, "{who:?}: {after} channel-1 edges after the fault");
    }
    // Channel 2 is recorded, not only claimed.
    assert!(rec.meta.ch2.is_some_and(|c| !c.all_edges), "{who:?}");
    assert!(rec.edges_of(2).count() > 500, "{who:?}");
    // Counts and times agree with the truth taken at each freeze (the daemon's, beside its
    // recording, for the same cycles).
    let truth = run.truth();
    let mut t = truth.cycles.iter().peekable();
    for c in &rec.cycles {
        while t.peek().is_some_and(|x| x.cycle < c.cycle + first) {
            t.next();
        }
        let Some(x) = t.peek() else {
            // The daemon's truth ends at its own kill.
            break;
        };
        assert_eq!((c.cycle + first, c.t), (x.cycle, x.t), "{who:?}");
        assert!((c.ch1 as f64 - x.x_true).abs() <= tolerance, "{who:?}: {c:?} {x:?}");
    }
    edges_match_truth(&rec, &truth, first, who);
    rec
}

/// Every stored transition of both channels lies where the truth was at its stamp. Between
/// two consecutive recorded freezes the truth moves linearly (the plant turns at constant
/// velocity), so a transition's position (`count ∓ 0.5`) must be the truth interpolated at
/// its `t`, give or take a whole-count offset of the counter that changes only at a row after
/// lost transitions (a glitch's counts stay in the counter; the cycle rows bound the offset).
/// The bound is 0.01 counts: 100 ticks (5 µs) on channel 1, 2 ticks on channel 2.
fn edges_match_truth(rec: &Recording, truth: &Truth, first: u64, who: Which) {
    let by_cycle: std::collections::HashMap<u64, &recording::TruthCycle> =
        truth.cycles.iter().map(|x| (x.cycle, x)).collect();
    for ch in [1u8, 2] {
        let mut checked = 0;
        let mut offset: Option<f64> = None;
        let mut j = 1;
        for e in rec.edge_positions(ch) {
            let Some(p) = e.position else {
                // A channel's first row, or a row after lost transitions: a new offset.
                offset = None;
                continue;
            };
            while j < rec.cycles.len() && rec.cycles[j].t < e.t {
                j += 1;
            }
            let Some((a, b)) = rec.cycles.get(j).map(|b| (&rec.cycles[j - 1], b)) else {
                break;
            };
            let truth_at = |c: &recording::Cycle| {
                by_cycle.get(&(c.cycle + first)).map(|x| {
                    if ch == 1 {
                        x.x_true
                    } else {
                        x.x2_true.unwrap()
                    }
                })
            };
            let (Some(xa), Some(xb)) = (truth_at(a), truth_at(b)) else {
                continue;
            };
            if b.cycle != a.cycle + 1 || e.t <= a.t {
                continue;
            }
            let x = xa + (xb - xa) * (e.t - a.t) as f64 / (b.t - a.t) as f64;
            let off = *offset.get_or_insert((p - x).round());
            assert!(
                (p - off - x).abs() <= 0.01,
                "{who:?}: channel {ch} edge {e:?} at {p} (offset {off}), the truth {x}"
            );
            checked += 1;
        }
        assert!(checked > 1000, "{who:?}: {checked} channel-{ch} edges checked");
    }
}

/// The daemon cycle of the recording's cycle 0.
fn first_cycle(rec: &Recording) -> u64 {
    rec.meta.source.extra.get("first_cycle").map_or(0, |v| v.as_integer().unwrap() as u64)
}

/// `stamp-lab compare` on the recording: ≥ 90 % of the cycles used, the residual after the
/// fault as before it (when there is an after); the replay gives the live estimates.
fn analyse(run: &Run, who: Which, rec: &Recording, fault_end_s: Option<f64>) {
    let (data, model) = compare(who, rec, fault_end_s);
    replay_is_live(run, who, rec, &data, &model, None);
}

/// `stamp-lab compare`'s part of [`analyse`]; returns the data and model it used.
fn compare(who: Which, rec: &Recording, fault_end_s: Option<f64>) -> (lab::Data, lab::Model) {
    let data = lab::Data::new(rec).unwrap();
    let model = lab::Model::default();
    let cmp = lab::compare(&data, &model);
    assert!(cmp.coverage.fraction() >= 0.9, "{who:?}: {}", cmp.coverage.line());
    if let Some(end) = fault_end_s {
        let r = lab::residuals(&data, &model);
        let t0 = rec.cycles[0].t as f64 / rec.meta.clock_hz;
        let rms = |keep: &dyn Fn(f64) -> bool| {
            let v: Vec<f64> =
                (0..r.len()).filter(|i| keep(data.edges.t[*i] + t0)).map(|i| r[i]).collect();
            assert!(v.len() > 100, "{who:?}: {} residuals", v.len());
            (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
        };
        let before = rms(&|t| t > 0.2 && t < START_S);
        let after = rms(&|t| t > end + 0.1);
        assert!(
            after < 1.5 * before + 1e-3 && before < 1.5 * after + 1e-3,
            "{who:?}: residual before {before}, after {after}"
        );
    }
    (data, model)
}

/// How far a replayed position may lie from the published one, counts: the same arithmetic
/// on the same stamps, so rounding at most.
const REPLAY_TOLERANCE: f64 = 1e-9;

/// The replay with the daemon's estimator settings gives the estimates published live, gaps
/// and all, on every cycle but those of `late` (daemon cycles): the recording holds every
/// transition the live fit had (one the device handed over a snapshot late, as a stuck
/// newest-stamp register does, is written in its place in `edges.csv`'s time order, not
/// refused), and marks a gap only where the daemon saw transitions lost or cycles missing,
/// where the live fit restarted too.
///
/// What a recording cannot say is when a transition reached the daemon: the replay fits a
/// late transition at the first freeze after its stamp, the daemon a cycle later. So while a
/// device hands transitions over late (`late`: the stuck register's fault window, no fit
/// window after it) the two may differ; every other cycle is compared at [`REPLAY_TOLERANCE`].
fn replay_is_live(
    run: &Run,
    who: Which,
    rec: &Recording,
    data: &lab::Data,
    model: &lab::Model,
    late: Option<Range<u64>>,
) {
    let cfg = lab::ReplayConfig {
        adaptive: run.config.estimator.adaptive,
        order: run.config.estimator.order,
        stamps: run.config.estimator.stamps,
        mode: lab::StoreMode::Recorded,
    };
    let (rows, _) = lab::replay(rec, Some(data), model, &cfg, &mut |_, _| {}).unwrap();
    assert_eq!(rows.len(), rec.cycles.len(), "{who:?}");
    let first = first_cycle(rec);
    let late = late.unwrap_or(0..0);
    let compared: Vec<_> =
        rows.iter().zip(&rec.cycles).filter(|(r, _)| !late.contains(&(first + r.cycle))).collect();
    let differ: Vec<(u64, f64)> = compared
        .iter()
        .map(|(r, c)| (r.cycle, r.x_est - c.x_est.unwrap()))
        .filter(|(_, d)| d.abs() > REPLAY_TOLERANCE)
        .collect();
    assert!(
        differ.is_empty(),
        "{who:?}: replay differs from live at (cycle, difference) {differ:?}"
    );
}

/// Both recordings of a whole run: the checks, the analysis, the daemon's published
/// recorder figures, and the logger's accounting; the two hold the same rows. Returns them
/// (daemon's, logger's).
fn check_both(run: &Run, fault_end_s: f64, tolerance: f64) -> [Recording; 2] {
    let d = run.recording(Which::Daemon);
    let l = run.recording(Which::Logger);
    // The statistics service says what the daemon's recorder wrote, lost and refused.
    let s = &run.stats;
    assert_eq!(s.record_state, shm_schema::RECORD_ACTIVE);
    assert_eq!(
        [
            s.record_cycles,
            s.record_lost_cycles,
            s.record_lost_transition_cycles,
            s.record_refused_rows
        ],
        [
            d.counts.cycles,
            d.counts.lost_cycles,
            d.counts.lost_transition_cycles,
            d.counts.refused()
        ]
    );
    // The logger lost nothing the daemon published, every row has its estimate, and every
    // cycle it lacks is one the daemon skipped.
    let got = &run.logger;
    assert_eq!([got.gaps, got.missing, got.unpaired], [0, 0, 0], "{got:?}");
    assert_eq!(got.snapshots, l.counts.cycles + l.counts.refused_cycles);
    assert_eq!(got.skipped_by_daemon, l.counts.lost_cycles, "{got:?}");
    let dr = check(run, d, fault_end_s, tolerance);
    let lr = check(run, l, fault_end_s, tolerance);
    // One recorder: the same rows from the same snapshots.
    assert_eq!(first_cycle(&lr), 0);
    assert_eq!(dr.cycles, lr.cycles);
    assert_eq!(dr.edges, lr.edges);
    // The same counts, but for the device's failed cycles: the daemon knows them, the logger
    // sees only that those cycles have no snapshot.
    let device_errors = run.published.iter().filter(|p| !p.1).count() as u64;
    assert_eq!(d.counts.device_error_cycles, device_errors);
    let logger_counts = RecorderCounts {
        device_error_cycles: device_errors,
        first_refusal: (l.counts.first_refusal.as_ref())
            .map(|why| why.replace("/logger/rec/", "/daemon/rec/")),
        ..l.counts.clone()
    };
    assert_eq!(d.counts, logger_counts);
    [dr, lr]
}

#[test]
fn without_faults_both_recordings_are_whole() {
    let run = run(device(FaultSchedule::none()), &Scenario::new());
    for rec in check_both(&run, START_S, 1.0).iter().zip([Which::Daemon, Which::Logger]) {
        let (rec, who) = rec;
        assert!(rec.gaps.is_empty() && rec.edge_gaps_of(1).count() == 0);
        assert!(rec.cycles[0].x_est.is_some(), "{who:?}: an estimate from the first cycle");
        analyse(&run, who, rec, Some(START_S));
    }
    assert_eq!(run.recording(Which::Daemon).counts.refused(), 0);
}

/// The fault families through both recorders: one cycle gap for an outage, one marked edge
/// gap on channel 1 where it lost transitions, the residual after the fault as before.
#[test]
fn device_outages_are_one_cycle_gap_and_one_marked_edge_gap_in_both_recordings() {
    // (fault, its length, the channel-1 transitions lost: about SPEED × length, minus the
    // five the registers keep and the one the back-off's reconnect cycle adds).
    for (f, len) in [(Fault::ReadFailure, 0.05), (Fault::Disconnect, 0.5)] {
        let run = run(device(fault(f, len)), &Scenario::new());
        let end = START_S + len;
        for (rec, who) in check_both(&run, end, 1.0).iter().zip([Which::Daemon, Which::Logger]) {
            assert_eq!(rec.gaps.len(), 1, "{f:?} {who:?}: {:?}", rec.gap_report());
            let g: Vec<_> = rec.edge_gaps_of(1).collect();
            assert_eq!(g.len(), 1, "{f:?} {who:?}: {:?}", rec.gap_report());
            let happened = SPEED * len;
            let lost = g[0].min_lost() as f64;
            assert!(lost > happened - 30.0 && lost < happened + 40.0, "{f:?} {who:?}: {g:?}");
            assert!(rec.cycles.iter().any(|c| c.lost == Some(g[0].min_lost())));
            analyse(&run, who, rec, Some(end));
        }
    }
}

#[test]
fn an_overrun_stall_that_loses_channel_1_transitions_is_marked_in_both_recordings() {
    // The loop wakes 20 ms late once: 40 transitions pass between two freezes (the registers
    // keep five) and 20 deadlines are skipped.
    let sc = Scenario { stalls: vec![(START_S, 0.02)], ..Scenario::new() };
    let run = run(device(FaultSchedule::none()), &sc);
    assert_eq!(run.stats.overruns, 20, "{:?}", run.stats);
    let end = START_S + 0.02;
    for (rec, who) in check_both(&run, end, 1.0).iter().zip([Which::Daemon, Which::Logger]) {
        // The skipped deadlines are one reported cycle gap, the cycle after it says so.
        assert_eq!(rec.gaps.len(), 1, "{who:?}: {:?}", rec.gap_report());
        assert_eq!(rec.cycles_missing(), 20, "{who:?}");
        let g: Vec<_> = rec.edge_gaps_of(1).collect();
        assert_eq!(g.len(), 1, "{who:?}: {:?}", rec.gap_report());
        assert!((30..=40).contains(&g[0].min_lost()), "{who:?}: {g:?}");
        let marked = rec.cycles.iter().filter(|c| c.lost.is_some_and(|l| l > 0));
        assert_eq!(marked.count(), 1, "{who:?}");
        analyse(&run, who, rec, Some(end));
    }
}

#[test]
fn a_stamped_glitch_is_marked_not_refused_in_both_recordings() {
    let glitch = Fault::Glitch { channel: 0, jump: 10, stamped: true };
    let run = run(device(fault(glitch, 0.001)), &Scenario::new());
    // The counter carries the glitch's 10 counts from then on: the data says what the device
    // counted, and the jump is a marked gap, not a refused row.
    for (rec, who) in
        check_both(&run, START_S + 0.01, 11.0).iter().zip([Which::Daemon, Which::Logger])
    {
        let g: Vec<_> = rec.edge_gaps_of(1).collect();
        assert_eq!(g.len(), 1, "{who:?}: {:?}", rec.gap_report());
        assert!(g[0].after.1 - g[0].before.unwrap().1 >= 10, "{who:?}: {g:?}");
        // Compare reads across the marked jump, and the replay restarts at it as the live
        // estimator does (without the live restart the replay differed by up to 2e-5 counts
        // in 3 cycles 0.23 s later).
        analyse(&run, who, rec, Some(START_S + 0.01));
    }
    assert_eq!(run.recording(Which::Daemon).counts.refused(), 0);
}

#[test]
fn a_stuck_stamp_register_leaves_no_silent_hole_in_either_recording() {
    let stuck = Fault::StuckRegister { addr: reg::stamp_lo(0, 0) };
    let run = run(device(fault(stuck, 0.05)), &Scenario::new());
    for (rec, who) in
        check_both(&run, START_S + 0.05, 1.0).iter().zip([Which::Daemon, Which::Logger])
    {
        // A stuck newest-stamp register hands each transition over a snapshot late (from the
        // next register, its stamp right): the recorder writes it in its place in the one
        // time order of both channels, so no row is refused and no channel-1 row marked as
        // after a gap (channel 2, the fast reference, loses transitions every cycle).
        let counts = &run.recording(who).counts;
        assert_eq!(counts.refused(), 0, "{who:?}: {}", counts.summary());
        assert_eq!(counts.edge_gaps[0], 0, "{who:?}: {}", counts.summary());
        let (data, model) = compare(who, rec, Some(START_S + 0.05));
        // The daemon cycles of the fault: the transitions it hands over late.
        let rate = run.config.servo.rate_hz;
        let late = (START_S * rate) as u64..((START_S + 0.05) * rate).ceil() as u64;
        replay_is_live(&run, who, rec, &data, &model, Some(late));
    }
}

/// A vendor-library device (as hw-sim's C ABI): a lost link stays lost until the library
/// reopens the device, and the reopened device starts over — clock, counters and (as hw-sim's
/// `tdOpen` does) its world at zero. On the virtual clock, the outage a window of it.
struct ReopeningBus {
    sim: Simulator<Box<dyn Plant + Send>, VirtualClock>,
    outage: Range<u64>,
    now_ns: u64,
    /// When the open device's clock started.
    opened_ns: u64,
    /// The session died in the outage: every access fails until a reopen.
    lost: bool,
    opens: u32,
}

impl ReopeningBus {
    fn new(outage: Range<f64>) -> Self {
        ReopeningBus {
            sim: Self::open(),
            outage: (outage.start * 1e9) as u64..(outage.end * 1e9) as u64,
            now_ns: 0,
            opened_ns: 0,
            lost: false,
            opens: 1,
        }
    }

    fn open() -> Simulator<Box<dyn Plant + Send>, VirtualClock> {
        let device = MicroGiant::new(DeviceConfig::default()).unwrap();
        Simulator::new(device, constant(), VirtualClock::new())
    }

    fn up(&mut self) -> Result<(), DeviceError> {
        if self.outage.contains(&self.now_ns) {
            self.lost = true;
        }
        if self.lost {
            return Err(DeviceError::Disconnected);
        }
        Ok(())
    }
}

impl RegisterBus for ReopeningBus {
    fn put_word(&mut self, addr: u16, value: u16) -> Result<(), DeviceError> {
        self.up()?;
        self.sim.put_word(addr, value).map_err(DeviceError::from)
    }
    fn set_bits_word(&mut self, addr: u16, mask: u16) -> Result<(), DeviceError> {
        self.up()?;
        self.sim.set_bits_word(addr, mask).map_err(DeviceError::from)
    }
    fn get_long(&mut self, addr: u16) -> Result<u32, DeviceError> {
        self.up()?;
        self.sim.get_long(addr).map_err(DeviceError::from)
    }
}

impl Link for ReopeningBus {
    fn reconnect(&mut self) -> Result<(), DeviceError> {
        if self.outage.contains(&self.now_ns) {
            return Err(DeviceError::Disconnected);
        }
        self.sim = Self::open();
        self.opened_ns = self.now_ns;
        self.lost = false;
        self.opens += 1;
        Ok(())
    }
    fn set_virtual_time(&mut self, t_ns: u64) {
        self.now_ns = t_ns;
        let t = t_ns.saturating_sub(self.opened_ns) as f64 * 1e-9;
        self.sim.clock_mut().set(t);
    }
    fn is_virtual(&self) -> bool {
        true
    }
    fn truth(&self) -> Option<[f64; 2]> {
        Some(self.sim.truth_at_freeze())
    }
}

#[test]
fn a_vendor_reconnect_with_a_restarted_clock_keeps_every_row_in_both_recordings() {
    let dev = RegisterDevice::new(
        ReopeningBus::new(START_S..START_S + 0.1),
        RegisterMap::default(),
        "vendor-like",
    );
    let run = run(dev, &Scenario::new());
    let end = START_S + 0.1;
    for (rec, who) in check_both(&run, end, 1.0).iter().zip([Which::Daemon, Which::Logger]) {
        let counts = &run.recording(who).counts;
        assert_eq!(counts.clock_restarts, 1, "{who:?}: {}", counts.summary());
        // One time line: `t` never goes back, though the device's clock did.
        assert!(rec.cycles.windows(2).all(|w| w[1].t > w[0].t), "{who:?}");
        // The outage is one cycle gap; the counter's fall to 0 is a marked edge gap, never a
        // reason to drop rows.
        assert_eq!(rec.gaps.len(), 1, "{who:?}: {:?}", rec.gap_report());
        let reopened =
            rec.cycles.iter().position(|c| c.t as f64 / rec.meta.clock_hz > end).unwrap();
        assert!(rec.cycles[reopened].ch1 < rec.cycles[reopened - 1].ch1);
        assert_eq!(rec.edge_gaps_of(1).count(), 1, "{who:?}: {:?}", rec.gap_report());
        analyse(&run, who, rec, Some(end));
    }
}

#[test]
fn after_kill_9_of_the_daemon_both_recordings_read_up_to_what_reached_them() {
    assert_eq!(recorder::FLUSH_EVERY.as_millis() as u64, FLUSH_CYCLES);
    let sc = Scenario { kill: Some(Kill::Daemon { at: 1400 }), ..Scenario::new() };
    let run = run(device(FaultSchedule::none()), &sc);
    let d = run.recording(Which::Daemon);
    let l = run.recording(Which::Logger);
    // The daemon's recording holds all but at most its flush interval before its death (its
    // rows flush by their own time, so this holds on the virtual clock), nothing after it.
    let dr = check(&run, d, 0.0, 1.0);
    let last = dr.cycles.last().unwrap().cycle;
    assert!((1399 - FLUSH_CYCLES..1400).contains(&last), "the daemon's last row {last}");
    assert!(dr.edges_of(1).count() > 1000);
    analyse(&run, Which::Daemon, &dr, None);
    // The logger got every snapshot the daemon published before it died, and ends whole.
    let lr = check(&run, l, 0.0, 1.0);
    assert_eq!(lr.cycles.len(), 1400);
    assert_eq!(run.logger.missing + run.logger.unpaired, 0);
    assert_eq!(lr.cycles[..dr.cycles.len()], dr.cycles[..]);
    analyse(&run, Which::Logger, &lr, None);
}

#[test]
fn after_kill_9_of_the_logger_both_recordings_read_up_to_what_reached_them() {
    // Long enough after the kill for the dead logger's raw buffer (4096) to fill: the daemon
    // records on regardless.
    let sc = Scenario { cycles: 6000, kill: Some(Kill::Logger { at: 1400 }), ..Scenario::new() };
    let run = run(device(FaultSchedule::none()), &sc);
    let d = run.recording(Which::Daemon);
    let dr = check(&run, d, 1.0, 1.0);
    assert_eq!(dr.cycles.len(), 6000);
    assert!(dr.gaps.is_empty());
    // The daemon's recording after the logger's death is as good as before it.
    analyse(&run, Which::Daemon, &dr, Some(1.4));
    let l = run.recording(Which::Logger);
    let lr = check(&run, l, 0.0, 1.0);
    let last = lr.cycles.last().unwrap().cycle;
    assert!((1399 - FLUSH_CYCLES..1400).contains(&last), "the logger's last row {last}");
    assert_eq!(lr.cycles[..], dr.cycles[..lr.cycles.len()]);
    analyse(&run, Which::Logger, &lr, None);
}

/// The daemon's recorder stalled for 0.3 s (its housekeeping thread took nothing from the
/// loop's 64-deep event queue): the cycles the queue could not hold never reach it. They are
/// one reported cycle gap in its recording, every one counted as a row not written — in its
/// summary, and in the statistics service — and the logger, which did not stall, has them all.
#[test]
fn cycles_the_daemon_recorder_never_received_are_counted_as_rows_not_written() {
    let sc = Scenario { recorder_stalled: 500..800, ..Scenario::new() };
    let run = run(device(FaultSchedule::none()), &sc);
    let l = Recording::read(&run.recording(Which::Logger).dir).unwrap();
    assert_eq!(l.cycles.len() as u64, CYCLES);
    assert!(l.gaps.is_empty(), "{:?}", l.gap_report());
    let d = run.recording(Which::Daemon);
    let dr = Recording::read(&d.dir).unwrap();
    assert_eq!(dr.gaps.len(), 1, "{:?}", dr.gap_report());
    let dropped = dr.cycles_missing();
    // 300 cycles stalled, at most 64 queued (fewer: other events share the queue).
    assert!((236..=300).contains(&dropped), "{dropped}");
    assert_eq!(dr.cycles.len() as u64 + dropped, CYCLES);
    let c = &d.counts;
    assert_eq!([c.refused_cycles, c.refused()], [dropped, dropped], "{}", c.summary());
    assert!(
        c.summary().contains(&format!(
            "{dropped} rows could not be written (first: the loop's event queue was full"
        )),
        "{}",
        c.summary()
    );
    assert_eq!(run.stats.record_refused_rows, dropped);
    assert_eq!(run.stats.record_lost_cycles, dropped);
    // The rows it has are the logger's, but for the first after the gap, which says that
    // channel-1 transitions were lost before it; channel 1 goes on after a marked gap.
    let differ: Vec<_> = (dr.cycles.iter()).filter(|c| l.cycles[c.cycle as usize] != **c).collect();
    let after = dr.gaps[0].first_missing + dr.gaps[0].missing;
    assert_eq!(differ.len(), 1, "{differ:?}");
    assert_eq!(differ[0].cycle, after);
    assert!(differ[0].lost.is_some_and(|n| n > 400), "{:?}", differ[0]);
    assert_eq!(dr.edge_gaps_of(1).count(), 1, "{:?}", dr.gap_report());
    compare(Which::Daemon, &dr, Some(START_S));
}

#[test]
fn record_dir_must_not_exist_and_a_refused_start_leaves_nothing() {
    let sb = Sandbox::new("rec-dir");
    let tmp = tempfile::tempdir().unwrap();
    // The system's temporary directory, or any existing one: refused, nothing written.
    let e = Recorder::create(tmp.path(), &config(&sb, tmp.path(), 1000.0), true).unwrap_err();
    assert!(e.to_string().contains("already exists"), "{e}");
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    // Created, then discarded (what a start that fails later does): nothing is left, so
    // the retry succeeds.
    let dir = tmp.path().join("rec");
    let c = config(&sb, &dir, 1000.0);
    let r = Recorder::create(&dir, &c, true).unwrap();
    r.discard().unwrap();
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    Recorder::create(&dir, &c, true).unwrap().finish().unwrap();
}

/// The logger at 10 kHz for 60 s of the daemon's time (600 000 cycles), deliberately slow: it
/// takes what is pending only every 4000 cycles (0.4 s behind the daemon, as a writer stalled
/// on a loaded machine), while the daemon overruns now and then. The deep buffers absorb the
/// lag: no row without its estimate, no snapshot lost, and every cycle the daemon skipped is
/// a reported gap.
#[test]
fn a_slow_logger_at_10_khz_for_60_s_loses_nothing_and_reports_every_skipped_cycle() {
    let cycles = 600_000;
    // Every 0.5 s the loop wakes 0.35 ms late (three deadlines skipped), and once 2 ms.
    let mut stalls: Vec<(f64, f64)> = (1..120).map(|k| (k as f64 * 0.5, 0.000_35)).collect();
    stalls.insert(60, (30.2, 0.002));
    let sc = Scenario {
        cycles,
        rate_hz: 10_000.0,
        stalls,
        logger_every: 4000,
        daemon_records: false,
        ..Scenario::new()
    };
    let run = run(device(FaultSchedule::none()), &sc);
    let got = run.logger;
    assert_eq!([got.gaps, got.missing, got.unpaired], [0, 0, 0], "{got:?}");
    assert_eq!(got.snapshots, cycles);
    let l = run.recording(Which::Logger);
    let rec = Recording::read(&l.dir).unwrap();
    assert_eq!(rec.cycles.len() as u64, cycles);
    assert!(rec.cycles.iter().all(|c| c.x_est.is_some()));
    // 119 × 3 + 20 deadlines skipped, each a reported gap; nothing else missing.
    let overruns = run.stats.overruns;
    assert_eq!(overruns, 119 * 3 + 20);
    assert_eq!(rec.gaps.len(), 120, "{:?}", rec.gap_report());
    assert_eq!(rec.cycles_missing(), overruns);
    assert_eq!(got.skipped_by_daemon, overruns);
    assert_eq!(l.counts.lost_cycles, overruns);
    assert_eq!(l.counts.refused(), 0, "{}", l.counts.summary());
}

/// A logger stalled for longer than the daemon's raw buffer (4096 snapshots) lasts: what it
/// could not take is reported as snapshots the logger lost, never hidden, and the recording
/// goes on in the same directory. (The raw service keeps the oldest snapshots for a full
/// subscriber, the estimate service the newest: rows of the snapshots kept whose estimates
/// were overwritten are written without them, and counted.)
#[test]
fn a_logger_stalled_beyond_the_raw_buffer_reports_what_it_lost() {
    let sc = Scenario {
        cycles: 6000,
        rate_hz: 10_000.0,
        logger_stalled: 101..5101,
        daemon_records: false,
        ..Scenario::new()
    };
    let run = run(device(FaultSchedule::none()), &sc);
    let got = run.logger;
    // 5000 published in the stall, about 4096 kept for the logger.
    assert_eq!(got.gaps, 1, "{got:?}");
    assert!(got.missing.abs_diff(5000 - 4096) <= 2, "{got:?}");
    assert_eq!(got.snapshots + got.missing, 6000);
    assert_eq!(got.skipped_by_daemon, 0);
    let rec = Recording::read(&run.recording(Which::Logger).dir).unwrap();
    assert_eq!(rec.cycles.len() as u64, got.snapshots);
    assert_eq!(rec.gaps.len(), 1, "{:?}", rec.gap_report());
    assert_eq!(rec.cycles_missing(), got.missing);
    let without = rec.cycles.iter().filter(|c| c.x_est.is_none()).count() as u64;
    assert_eq!(without, got.unpaired);
    // The snapshots it lost hid channel-1 transitions: the next row says so.
    assert_eq!(rec.edge_gaps_of(1).count(), 1, "{:?}", rec.gap_report());
}

/// A logger joining a running daemon has the estimate of the first snapshot it receives (it
/// subscribes to the estimates before the raw snapshots): a daemon publishing at about
/// 10 kHz, twenty loggers joining at whatever moment. With the raw subscription first, the
/// snapshots published before the estimate subscription arrive without their estimates.
#[test]
fn a_logger_joining_a_running_daemon_has_the_estimate_of_its_first_snapshot() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let sb = Sandbox::new("rec-join");
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = crossbeam_channel::bounded(1);
    let publisher = {
        let (ipc, stop) = (sb.ipc(), Arc::clone(&stop));
        std::thread::spawn(move || {
            let mut ports = ipc::DaemonPorts::new(&ipc).unwrap();
            ready_tx.send(()).unwrap();
            let mut k = 0;
            while !stop.load(Ordering::Relaxed) {
                let e = EstimateSample { sequence: k, cycle: k, ..EstimateSample::default() };
                let raw = RawSnapshot { sequence: k, cycle: k, ..RawSnapshot::default() };
                ports.publish_estimate(&e).unwrap();
                // A logger that left may leave its buffer full: not this test's concern.
                let _ = ports.publish_raw(&raw);
                k += 1;
                std::thread::sleep(std::time::Duration::from_micros(100));
            }
        })
    };
    ready_rx.recv().unwrap();
    let role = ClientRole { raw: true, controller: false };
    for _ in 0..20 {
        let mut client = Client::open(sb.ipc(), role).unwrap();
        let mut receiver = LogReceiver::new();
        let mut first = None;
        while first.is_none() {
            receiver.receive_pending(&mut client, 1, |p| first = Some(p)).unwrap();
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        let first = first.unwrap();
        assert!(first.estimate.is_some(), "cycle {}", first.raw.cycle);
    }
    stop.store(true, Ordering::Relaxed);
    publisher.join().unwrap();
}
