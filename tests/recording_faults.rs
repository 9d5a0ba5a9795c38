//! Issue 10, "nothing lost, nothing hidden": the daemon's recorder through faults injected on
//! a schedule in the simulated device, in lockstep on the virtual clock (deterministic, no
//! wall-clock dependence). For each fault: one directory; every published cycle present or
//! a reported gap; channel-1 edges continue after the fault with `gap = 1` where transitions
//! were lost; counts consistent with the truth beside the recording; `stamp-lab compare`
//! uses at least 90 % of the cycles and its residual after the fault is that before it; the
//! replay of the gapped recording gives the estimates the daemon published live.

use std::path::{Path, PathBuf};

use daemon::{
    Command, Config, Event, LoopSettings, MemoryPublisher, Recorder, Responder, ServoLoop,
    VirtualDevice, VirtualTimer, COMMAND_ENABLE,
};
use hw_sim::{
    register_map as reg, DeviceConfig, Fault, FaultSchedule, FaultTrigger, MicroGiant, Plant,
    ScriptedPlant,
};
use recording::{Recording, Truth};

/// Cycles run (2 s at 1 kHz).
const CYCLES: usize = 2000;
/// The fault's window, seconds of true time.
const START_S: f64 = 0.8;

struct Run {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    config: Config,
    /// Per cycle run: (cycle, device ok).
    published: Vec<(u64, bool)>,
    /// What the recorder reported when it ended.
    counts: recorder::RecorderCounts,
    /// The loop's statistics after the last cycle was recorded.
    stats: daemon::Stats,
}

fn config(dir: &Path) -> Config {
    let mut c = Config::parse(
        "[device]\nbackend = \"virtual\"\nreconnect_initial_cycles = 2\nreconnect_max_cycles = 8\n",
        "<test>",
    )
    .unwrap();
    c.record.dir = Some(dir.to_path_buf());
    c
}

/// Runs the daemon's loop on a virtual device with `fault` during `[START_S, START_S +
/// duration_s)` and records through the daemon's own recorder.
fn run(fault: Option<(Fault, f64)>) -> Run {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rec");
    let config = config(&dir);
    let faults = match fault {
        Some((f, duration_s)) => FaultSchedule::none().with(
            FaultTrigger::Time {
                start_s: START_S,
                duration_s,
            },
            f,
        ),
        None => FaultSchedule::none(),
    };
    let dev = device(constant(2000.0), faults);
    let publisher = MemoryPublisher::new(CYCLES + 16).with_responder(responder(|_| Some(1.0)));
    let (tx, rx) = crossbeam_channel::bounded(64);
    let mut recorder = Recorder::create(&dir, &config, true).unwrap();
    let mut servo = virtual_loop(LoopSettings::from_config(&config), dev, publisher)
        .with_events(tx)
        .with_record_status(recorder.status());
    let mut published = Vec::new();
    for _ in 0..CYCLES {
        let out = servo.run_cycle();
        published.push((out.sample.cycle, out.device_ok));
        while let Ok(e) = rx.try_recv() {
            if let Event::Cycle(r) = e {
                recorder.write(&r).unwrap();
            }
        }
    }
    let stats = servo.stats();
    let counts = recorder.finish().unwrap();
    Run {
        _tmp: tmp,
        dir,
        config,
        published,
        counts,
        stats,
    }
}

/// The checks every fault must pass (channel 1 within `tolerance` counts of the truth);
/// returns the recording.
fn check(run: &Run, fault_end_s: f64, tolerance: f64) -> Recording {
    let rec = Recording::read(&run.dir).unwrap();
    assert_eq!(run.counts.cycles, rec.cycles.len() as u64);
    // The statistics service says what the recorder wrote, lost and refused.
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
            run.counts.cycles,
            run.counts.lost_cycles,
            run.counts.lost_transition_cycles,
            run.counts.refused()
        ]
    );
    assert_eq!(run.counts.edges, rec.edges.len() as u64);
    // One directory, nothing beside it but the truth.
    let parent: Vec<_> = std::fs::read_dir(run.dir.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(parent.len(), 3, "{parent:?}");
    // Every cycle with a measurement is a row; every other one is in a reported gap.
    let ok: Vec<u64> = run.published.iter().filter(|p| p.1).map(|p| p.0).collect();
    let rows: Vec<u64> = rec.cycles.iter().map(|c| c.cycle).collect();
    assert_eq!(rows, ok);
    let last = *rows.last().unwrap();
    let failed = run.published.iter().filter(|p| !p.1 && p.0 < last).count() as u64;
    assert_eq!(rec.cycles_missing(), failed, "{:?}", rec.gap_report());
    // Channel 1 continues: one count apart, or a row marked as after lost transitions.
    let ch1: Vec<_> = rec.edges_of(1).collect();
    for w in ch1.windows(2) {
        assert!(w[1].t > w[0].t, "{w:?}");
        assert!(w[1].gap || w[0].count.abs_diff(w[1].count) == 1, "{w:?}");
    }
    assert_eq!(ch1.last().unwrap().count, rec.cycles.last().unwrap().ch1);
    let end_t = (fault_end_s * rec.meta.clock_hz) as u64;
    assert!(
        ch1.iter().filter(|e| e.t > end_t).count() > 1000,
        "edges after the fault"
    );
    // Channel 2 is recorded, not only claimed.
    assert!(rec.meta.ch2.is_some_and(|c| !c.all_edges));
    assert!(rec.edges_of(2).count() > 1000);
    // Counts and times agree with the truth written at each freeze.
    let truth = Truth::read(&run.dir).unwrap();
    assert_eq!(truth.cycles.len(), rec.cycles.len());
    for (c, t) in rec.cycles.iter().zip(&truth.cycles) {
        assert_eq!((c.cycle, c.t), (t.cycle, t.t));
        assert!((c.ch1 as f64 - t.x_true).abs() <= tolerance, "{c:?} {t:?}");
    }
    rec
}

/// `stamp-lab compare` on the recording: ≥ 90 % of the cycles used, the residual after the
/// fault as before it; the replay gives the live estimates.
fn analyse(run: &Run, rec: &Recording, fault_end_s: f64) {
    let data = lab::Data::new(rec).unwrap();
    let model = lab::Model::default();
    let cmp = lab::compare(&data, &model);
    assert!(cmp.coverage.fraction() >= 0.9, "{}", cmp.coverage.line());
    let r = lab::residuals(&data, &model);
    let t0 = rec.cycles[0].t as f64 / rec.meta.clock_hz;
    let rms = |keep: &dyn Fn(f64) -> bool| {
        let v: Vec<f64> = (0..r.len())
            .filter(|i| keep(data.edges.t[*i] + t0))
            .map(|i| r[i])
            .collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    };
    let before = rms(&|t| t > 0.2 && t < START_S);
    let after = rms(&|t| t > fault_end_s + 0.1);
    assert!(
        after < 1.5 * before + 1e-3 && before < 1.5 * after + 1e-3,
        "residual before {before}, after {after}"
    );
    // The replay with the daemon's estimator settings gives the estimates published live.
    let cfg = lab::ReplayConfig {
        adaptive: run.config.estimator.adaptive,
        order: run.config.estimator.order,
        stamps: run.config.estimator.stamps,
        mode: lab::StoreMode::Recorded,
    };
    let (rows, _) = lab::replay(rec, Some(&data), &model, &cfg, &mut |_, _| {}).unwrap();
    let differ: Vec<u64> = rows
        .iter()
        .zip(&rec.cycles)
        .filter(|(r, c)| (r.x_est - c.x_est.unwrap()).abs() > 1e-6)
        .map(|(r, _)| r.cycle)
        .collect();
    assert!(differ.is_empty(), "replay differs from live at {differ:?}");
}

#[test]
fn without_faults_the_recording_is_whole() {
    let run = run(None);
    assert_eq!(run.counts.refused(), 0, "{}", run.counts.summary());
    let rec = check(&run, START_S, 1.0);
    assert!(rec.gaps.is_empty() && rec.edge_gaps_of(1).count() == 0);
    analyse(&run, &rec, START_S);
}

#[test]
fn a_50_ms_read_failure_is_a_cycle_gap_and_a_marked_edge_gap() {
    let run = run(Some((Fault::ReadFailure, 0.05)));
    assert_eq!(run.counts.refused(), 0, "{}", run.counts.summary());
    let rec = check(&run, START_S + 0.05, 1.0);
    assert_eq!(rec.gaps.len(), 1, "{:?}", rec.gap_report());
    let g: Vec<_> = rec.edge_gaps_of(1).collect();
    assert_eq!(g.len(), 1, "{:?}", rec.gap_report());
    // About 100 transitions happened in the outage; the five newest were kept.
    assert!((80..=120).contains(&g[0].min_lost()), "{g:?}");
    assert!(rec.cycles.iter().any(|c| c.lost == Some(g[0].min_lost())));
    analyse(&run, &rec, START_S + 0.05);
}

#[test]
fn a_half_second_disconnect_is_one_directory_with_one_gap() {
    let run = run(Some((Fault::Disconnect, 0.5)));
    assert_eq!(run.counts.refused(), 0, "{}", run.counts.summary());
    let rec = check(&run, START_S + 0.5, 1.0);
    assert_eq!(rec.gaps.len(), 1, "{:?}", rec.gap_report());
    assert_eq!(rec.edge_gaps_of(1).count(), 1, "{:?}", rec.gap_report());
    analyse(&run, &rec, START_S + 0.5);
}

#[test]
fn a_stamped_glitch_is_marked_not_refused() {
    let glitch = Fault::Glitch {
        channel: 0,
        jump: 10,
        stamped: true,
    };
    let run = run(Some((glitch, 0.001)));
    assert_eq!(run.counts.refused(), 0, "{}", run.counts.summary());
    // The counter carries the glitch's 10 counts from then on: the data says what the
    // device counted, and the jump is a marked gap, not a refused row.
    let rec = check(&run, START_S + 0.01, 11.0);
    let g: Vec<_> = rec.edge_gaps_of(1).collect();
    assert_eq!(g.len(), 1, "{:?}", rec.gap_report());
    assert!(g[0].after.1 - g[0].before.unwrap().1 >= 10, "{g:?}");
}

#[test]
fn a_stuck_stamp_register_leaves_no_silent_hole() {
    let stuck = Fault::StuckRegister {
        addr: reg::stamp_lo(0, 0),
    };
    let run = run(Some((stuck, 0.05)));
    // A stuck newest-stamp register gives stamps that go back in time: those rows cannot be
    // written. They are counted and said, never dropped silently, and the recording reads.
    let refused = run.counts.refused_edges;
    assert!(refused > 0 && refused < 100, "{}", run.counts.summary());
    assert!(run
        .counts
        .summary()
        .contains(&format!("{refused} rows could not be written")));
    let rec = check(&run, START_S + 0.05, 1.0);
    analyse(&run, &rec, START_S + 0.05);
}

#[test]
fn record_dir_must_not_exist_and_a_refused_start_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    // The system's temporary directory, or any existing one: refused, nothing written.
    let e = Recorder::create(tmp.path(), &config(tmp.path()), true).unwrap_err();
    assert!(e.to_string().contains("already exists"), "{e}");
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    // Created, then discarded (what a start that fails later does): nothing is left, so
    // the retry succeeds.
    let dir = tmp.path().join("rec");
    let r = Recorder::create(&dir, &config(&dir), true).unwrap();
    r.discard().unwrap();
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    Recorder::create(&dir, &config(&dir), true)
        .unwrap()
        .finish()
        .unwrap();
}

/// A virtual device on `plant` with `faults`.
fn device(plant: Box<dyn Plant + Send>, faults: FaultSchedule) -> VirtualDevice {
    let config = DeviceConfig {
        faults,
        ..DeviceConfig::default()
    };
    VirtualDevice::virtual_clock(MicroGiant::new(config).unwrap(), plant)
}

/// Channel 1 at `v` counts/s, channel 2 at 50 × `v`.
fn constant(v: f64) -> Box<dyn Plant + Send> {
    Box::new(ScriptedPlant::constant_velocity([v, 50.0 * v]).unwrap())
}

/// A controller that answers every estimate with `volts(sample)`.
fn responder(
    mut volts: impl FnMut(&daemon::EstimateSample) -> Option<f64> + Send + 'static,
) -> Responder {
    let mut sequence = 0;
    Box::new(move |s| {
        let v = volts(s)?;
        sequence += 1;
        Some(Command {
            sequence,
            cycle_answered: s.cycle,
            volts: v,
            flags: COMMAND_ENABLE,
            _reserved: 0,
        })
    })
}

/// A loop on the virtual device, in lockstep on the virtual clock.
fn virtual_loop(
    s: LoopSettings,
    dev: VirtualDevice,
    publisher: MemoryPublisher,
) -> ServoLoop<VirtualDevice, MemoryPublisher, VirtualTimer> {
    ServoLoop::new(s, dev, publisher, VirtualTimer::new()).unwrap()
}
