//! The analog interpolator in the loop: on the seed's set-up (hw-sim's `analog-seed`
//! scenario) every sample carries the interpolated position, close to the simulator's truth
//! and closer still with a calibration table; bad analog input is flagged through the whole
//! chain; the configuration and the table file are checked; nothing allocates per cycle.

use crate::common;

use std::path::{Path, PathBuf};

use daemon::{Config, MemoryPublisher, ServoLoop, VirtualDevice, VirtualTimer};
use estimator::{rough_tau, AnalogFlags};
use hw_sim::{
    Analog, DeviceConfig, Fault, FaultSchedule, FaultTrigger, MicroGiant, Plant, Scenario,
};

// Counts per thread, so tests running in parallel do not see each other's allocations.
type Loop = ServoLoop<VirtualDevice, MemoryPublisher, VirtualTimer>;

fn seed_scenario(sets: &[String]) -> Scenario {
    Scenario::load(&testkit::scenario("analog-seed"), sets).unwrap()
}

/// The daemon's configuration for the seed's encoder, with `extra` TOML in `[analog]`.
fn config(analog_extra: &str) -> Config {
    let text = format!(
        "[device]\nbackend = \"virtual\"\n[channels]\nreference = 0\nch1_counts_per_rev = 4000\n\
         [analog]\nenabled = true\n{analog_extra}\n"
    );
    Config::parse(&text, "<test>").unwrap()
}

/// A loop over the scenario's world, driven by its triangle command, with `[analog]` on.
fn seed_loop(scenario: &Scenario, config: &Config, faults: FaultSchedule) -> Loop {
    let world = scenario.world().unwrap();
    let device = MicroGiant::new(DeviceConfig { faults, ..DeviceConfig::default() }).unwrap();
    let dev = VirtualDevice::virtual_clock(device, Box::new(world));
    let command = scenario.command.unwrap();
    let publisher = MemoryPublisher::new(4096).with_responder(common::responder(move |e| {
        // The answer is applied at the next cycle's start, as the recorder holds it.
        Some(command.volts((e.cycle + 1) as f64 * 1e-3))
    }));
    let settings = daemon::LoopSettings::from_config(config);
    let interp = daemon::load_analog(config).unwrap().unwrap();
    ServoLoop::new(settings, dev, publisher, VirtualTimer::new()).unwrap().with_analog(interp)
}

/// Runs `cycles` cycles; per cycle the published sample and the true channel-1 position.
fn run(servo: &mut Loop, cycles: usize) -> Vec<(daemon::EstimateSample, f64)> {
    (0..cycles)
        .map(|_| {
            let out = servo.run_cycle();
            let truth = servo.device().bus().simulator().plant().truth_counts()[0];
            (out.sample, truth)
        })
        .collect()
}

/// The "physical calibration": ε(τa) of the scenario's noise-free signals at `n` points.
fn physical_table(analog: &Analog, n: usize) -> Vec<f64> {
    let tau_a = |t: f64| {
        let s = analog.signals(t);
        rough_tau(s[0], s[1])
    };
    testkit::calibration_by_bisection(tau_a, n)
}

/// [`seed_loop`] with a calibration table of the seed's encoder (1000 lines) from `points`
/// exact points ([`physical_table`]).
fn calibrated_seed_loop(points: usize) -> Loop {
    let scenario = seed_scenario(&[]);
    let analog = scenario.encoders.ch1.analog.clone().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = write_table(dir.path(), 1000, &physical_table(&analog, points));
    let cfg = config(&format!("calibration = {:?}", path.display().to_string()));
    seed_loop(&scenario, &cfg, FaultSchedule::none())
}

fn write_table(dir: &Path, lines: u32, points: &[f64]) -> PathBuf {
    let path = dir.join("table.toml");
    let list: Vec<String> = points.iter().map(|p| format!("{p:?}")).collect();
    std::fs::write(
        &path,
        format!("[analog_calibration]\nlines = {lines}\npoints = [{}]\n", list.join(", ")),
    )
    .unwrap();
    path
}

fn worst(
    rows: &[(daemon::EstimateSample, f64)],
    f: impl Fn(&daemon::EstimateSample) -> f64,
) -> f64 {
    rows.iter().map(|(s, x)| (f(s) - x).abs()).fold(0.0, f64::max)
}

#[test]
fn the_seed_set_up_publishes_the_interpolated_position_beside_the_estimate() {
    let scenario = seed_scenario(&[]);
    let mut servo = seed_loop(&scenario, &config(""), FaultSchedule::none());
    let rows = run(&mut servo, 2000);
    for (s, _) in &rows {
        assert_eq!(s.analog_enabled, 1);
        assert_eq!(s.analog_flags, AnalogFlags::UNCALIBRATED.bits(), "cycle {}", s.cycle);
    }
    // The motion sweeps tens of lines, both ways.
    let xs: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let span = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - xs.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(span > 100.0, "swept {span} counts");
    // The rough analog position is within a few hundredths of a line (4 counts a line) of
    // the truth, far better than the count's half a count.
    let rough = worst(&rows, |s| s.analog_rough);
    let count = worst(&rows, |s| s.count as f64);
    assert!(rough < 0.15, "rough analog error {rough} counts");
    assert!(rough > 0.01, "the scenario's encoder is imperfect: {rough}");
    assert!(count > 0.45, "{count}");
    // Uncalibrated: the published position is the rough one.
    assert!(rows.iter().all(|(s, _)| s.analog_position == s.analog_rough));
    // The raw snapshot carries the ADC samples.
    let raw = servo.publisher().raws().last().copied().unwrap();
    assert!(raw.adc_raw[0] > 0 && raw.adc_raw[1] > 0);
    assert_eq!(&raw.adc_raw[2..], &[0, 0]);
}

#[test]
fn a_calibration_table_takes_out_the_encoder_error() {
    let mut servo = calibrated_seed_loop(1000);
    assert_eq!(servo.analog().unwrap().table().len(), 1000);
    let rows = run(&mut servo, 2000);
    assert!(rows.iter().all(|(s, _)| s.analog_flags == 0), "no flag with a table");
    let rough = worst(&rows, |s| s.analog_rough);
    let corrected = worst(&rows, |s| s.analog_position);
    // What is left is the ADC noise (~1e-4 line) and the table's interpolation.
    assert!(corrected < rough / 5.0, "corrected {corrected}, rough {rough}");
    assert!(corrected < 0.01, "corrected {corrected} counts");
}

#[test]
fn a_stuck_adc_is_flagged_and_the_digital_position_published() {
    let scenario = seed_scenario(&[]);
    // ADC input 2 stops updating from 0.5 s to 1 s of true time.
    let faults = FaultSchedule::none().with(
        FaultTrigger::Time { start_s: 0.5, duration_s: 0.5 },
        Fault::StuckRegister { addr: 0x71 },
    );
    let mut servo = seed_loop(&scenario, &config(""), faults);
    let rows = run(&mut servo, 1500);
    let flagged: Vec<_> = rows
        .iter()
        .filter(|(s, _)| s.analog_flags & AnalogFlags::DEAD_CHANNEL.bits() != 0)
        .collect();
    assert!(flagged.len() > 300, "{} flagged", flagged.len());
    for (s, x) in &flagged {
        assert!(s.analog_flags & AnalogFlags::INVALID.bits() != 0);
        assert!((500..1100).contains(&s.cycle), "cycle {}", s.cycle);
        // The digital position: the centre of the counter's quarter line, within a count.
        assert!((s.analog_position - x).abs() < 1.0);
    }
    // Every unflagged sample is a good one.
    for (s, x) in &rows {
        if s.analog_flags & AnalogFlags::INVALID.bits() == 0 {
            assert!((s.analog_position - x).abs() < 0.15, "cycle {}", s.cycle);
        }
    }
    // After the fault the channel lives again.
    assert!(rows[1400..].iter().all(|(s, _)| s.analog_flags == AnalogFlags::UNCALIBRATED.bits()));
}

#[test]
fn saturated_and_vanishing_signals_are_flagged_never_passed_off() {
    for (set, flag) in [
        ("encoders.ch1.analog.amplitude=2600.0", AnalogFlags::SATURATED),
        ("encoders.ch1.analog.amplitude=200.0", AnalogFlags::ZERO_RADIUS),
    ] {
        let scenario = seed_scenario(&[set.to_string()]);
        let mut servo = seed_loop(&scenario, &config(""), FaultSchedule::none());
        let rows = run(&mut servo, 800);
        let mut flagged = 0;
        for (s, x) in &rows {
            if s.analog_flags & flag.bits() != 0 {
                flagged += 1;
                assert!(s.analog_flags & AnalogFlags::INVALID.bits() != 0);
            }
            if s.analog_flags & AnalogFlags::INVALID.bits() == 0 {
                assert!((s.analog_position - x).abs() < 0.2, "{set}: cycle {}", s.cycle);
            }
        }
        assert!(flagged > 50, "{set}: {flagged} flagged");
    }
}

#[test]
fn estimator_analog_bits_are_copied_exactly() {
    let pairs = [
        (AnalogFlags::SATURATED, shm_schema::ANALOG_SATURATED),
        (AnalogFlags::DEAD_CHANNEL, shm_schema::ANALOG_DEAD_CHANNEL),
        (AnalogFlags::ZERO_RADIUS, shm_schema::ANALOG_ZERO_RADIUS),
        (AnalogFlags::DISAGREES_WITH_COUNT, shm_schema::ANALOG_DISAGREES_WITH_COUNT),
        (AnalogFlags::UNCALIBRATED, shm_schema::ANALOG_UNCALIBRATED),
        (AnalogFlags::INVALID, shm_schema::ANALOG_INVALID),
        (AnalogFlags::BAD_RADIUS, shm_schema::ANALOG_BAD_RADIUS),
    ];
    assert_eq!(pairs.len(), shm_schema::ANALOG_FLAG_NAMES.len());
    for (ours, copy) in pairs {
        assert_eq!(ours.bits(), copy, "{ours:?}");
    }
}

#[test]
fn bad_analog_settings_name_the_key() {
    let base = "[device]\nbackend = \"virtual\"\n[analog]\nenabled = true\n";
    for (extra, key) in [
        ("center = [5000.0, 2048.0]", "analog.center"),
        ("amplitude = [0.0, 1800.0]", "analog.amplitude"),
        ("first_quadrant_count = 4", "analog.first_quadrant_count"),
        ("min_radius = 1.5", "analog.min_radius"),
        ("max_radius_error = 0.0", "analog.max_radius_error"),
        ("max_disagreement = 0.1", "analog.max_disagreement"),
        ("[channels]\nch1_counts_per_rev = 402", "channels.ch1_counts_per_rev"),
        ("colour = 1", "colour"),
    ] {
        let err = Config::parse(&format!("{base}{extra}\n"), "<test>").unwrap_err();
        assert!(err.to_string().contains(key), "{extra}: {err}");
    }
    // Disabled, the section is not checked beyond its types.
    Config::parse("[analog]\nfirst_quadrant_count = 9\n", "<test>").unwrap();
}

#[test]
fn bad_calibration_tables_name_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(u32, Vec<f64>, &str); 3] = [
        (500, vec![0.0; 10], "500 lines"),
        (1000, vec![0.0; 2000], "2000 points"),
        (1000, vec![0.0, 0.7], "half a line"),
    ];
    for (lines, points, why) in cases {
        let path = write_table(dir.path(), lines, &points);
        let cfg = config(&format!("calibration = {:?}", path.display().to_string()));
        let err = testkit::error_chain(&daemon::load_analog(&cfg).unwrap_err());
        assert!(err.contains("table.toml") && err.contains(why), "{why}: {err}");
        assert!(err.starts_with("analog.calibration"), "{err}");
    }
    let missing = config("calibration = \"/nonexistent/table.toml\"");
    let err = testkit::error_chain(&daemon::load_analog(&missing).unwrap_err());
    assert!(err.contains("/nonexistent/table.toml"), "{err}");
    // A table without its key is stamp-lab's parser's error.
    std::fs::write(dir.path().join("table.toml"), "[other]\nx = 1\n").unwrap();
    let cfg =
        config(&format!("calibration = {:?}", dir.path().join("table.toml").display().to_string()));
    assert!(daemon::load_analog(&cfg).is_err());
}

#[test]
fn the_loop_with_the_analog_interpolator_allocates_nothing_per_cycle() {
    let mut servo = calibrated_seed_loop(600);
    for _ in 0..200 {
        servo.run_cycle();
    }
    let mut last = None;
    let ((), tally) = testkit::measure(|| {
        for _ in 0..2000 {
            last = Some(servo.run_cycle().sample);
        }
    });
    let n = tally.allocs;
    assert_eq!(n, 0, "{n} allocations in 2000 cycles");
    let last = last.unwrap();
    assert_eq!(last.analog_enabled, 1);
    assert_eq!(last.analog_flags, 0);
}

#[test]
fn without_analog_the_fields_stay_zero() {
    let s = common::settings("");
    let dev = common::device(common::constant(1000.0), FaultSchedule::none());
    let mut servo = common::virtual_loop(s, dev, MemoryPublisher::new(16));
    let e = servo.run_cycle().sample;
    assert_eq!((e.analog_enabled, e.analog_flags, e.analog_position), (0, 0, 0.0));
}

#[test]
fn recordings_carry_the_adc_samples_for_stamp_lab() {
    let scenario = seed_scenario(&[]);
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let mut cfg = config("");
    cfg.record.dir = Some(rec.clone());
    let mut recorder = daemon::Recorder::create(&rec, &cfg, true).unwrap();
    let (tx, rx) = crossbeam_channel::bounded(4096);
    let mut servo = seed_loop(&scenario, &cfg, FaultSchedule::none()).with_events(tx);
    let mut adc = Vec::new();
    for _ in 0..600 {
        servo.run_cycle();
        while let Ok(e) = rx.try_recv() {
            if let daemon::Event::Cycle(r) = e {
                let codes = r.raw.unwrap().adc_raw;
                adc.push([codes[0], codes[1]]);
                recorder.write(&r).unwrap();
            }
        }
    }
    recorder.finish().unwrap();
    assert_eq!(adc.len(), 600);
    let text = std::fs::read_to_string(rec.join("analog.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("cycle,t,adc_a,adc_b"));
    assert_eq!(lines.count(), 600);
    // What stamp-lab reads, through the recording crate as for hw-sim's recordings: the
    // codes of every cycle, each cycle in cycles.csv with its command, 1000 lines per rev.
    let data = recording::Recording::read(&rec).unwrap();
    assert_eq!(data.meta.ch1.counts_per_rev, 4000);
    let samples = recording::read_analog(&rec).unwrap().unwrap();
    assert_eq!(samples.len(), 600);
    for (k, s) in samples.iter().enumerate() {
        assert_eq!([s.adc_a, s.adc_b], adc[k]);
        let cycle = data.cycles.iter().find(|c| c.cycle == s.cycle).unwrap();
        assert!(cycle.u.is_some(), "cycle {} has no command", s.cycle);
    }
}
