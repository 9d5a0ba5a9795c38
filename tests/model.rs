//! The stamp-lab model applied live: a model fitted by the lab library on an hw-sim
//! recording lowers the real `stampd`'s estimation error on the same world; model files
//! that cannot be used stop the daemon at start with the file, the line and the key; the
//! dynamic corrections (torsion, play) lower the error in closed loop.
//! Every wait has a timeout; nothing depends on how fast the machine is.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

use daemon::{Config, RunError};
use lab::{Effect, Model};

const TIMEOUT: Duration = Duration::from_secs(120);

fn eccentricity_scenario() -> PathBuf {
    testkit::scenario("eccentricity")
}

/// Waits for the child, killing it after `TIMEOUT`.
fn wait_with_timeout(child: Child) -> Output {
    testkit::wait_within(child, TIMEOUT, "stampd")
}

/// `stampd` on the virtual backend with its services under a unique prefix and a private
/// iceoryx2 root.
fn stampd(dir: &Path, name: &str) -> Command {
    let mut cmd = Command::new(crate::harness::stampd());
    cmd.args([
        "--prefix",
        &format!("stampd-test/{}-model-{name}", std::process::id()),
        "--backend",
        "virtual",
        "--no-rt",
    ])
    .arg("--ipc-root")
    .arg(dir.join(format!("iox-{name}")))
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    cmd
}

/// The model `stamp-lab add --effect eccentricity` fits on an hw-sim recording of
/// `scenario`, written to `dir/model.toml`.
fn fit_eccentricity(scenario: &Path, dir: &Path) -> (PathBuf, Model) {
    let s = hw_sim::Scenario::load(scenario, &[]).unwrap();
    let rec = dir.join("lab-rec");
    hw_sim::record(&s, &rec, &mut |_, _| {}).unwrap();
    let (_, data) = lab::open(&rec).unwrap();
    let model = lab::add(&data, &Model::default(), Effect::Eccentricity).unwrap();
    let path = dir.join("model.toml");
    model.save(&path).unwrap();
    (path, model)
}

/// Estimation error of a daemon recording against its reference (channel 2 scaled to
/// channel-1 counts), RMS with the counters' constant alignment removed: (estimate, count).
fn rms_errors(rec: &Path) -> (f64, f64, usize) {
    let r = recording::Recording::read(rec).unwrap();
    let ch2 = r.meta.ch2.as_ref().unwrap();
    let scale = f64::from(r.meta.ch1.counts_per_rev) / f64::from(ch2.counts_per_rev);
    let pairs: Vec<(f64, f64)> = r
        .cycles
        .iter()
        .skip(20)
        .map(|c| {
            let reference = c.ch2.unwrap() as f64 * scale;
            (c.x_est.unwrap() - reference, c.ch1 as f64 - reference)
        })
        .collect();
    let rms = |f: &dyn Fn(&(f64, f64)) -> f64| {
        let n = pairs.len() as f64;
        let mean = pairs.iter().map(f).sum::<f64>() / n;
        (pairs.iter().map(|p| (f(p) - mean).powi(2)).sum::<f64>() / n).sqrt()
    };
    (rms(&|p| p.0), rms(&|p| p.1), pairs.len())
}

fn run_daemon(dir: &Path, name: &str, model: Option<&Path>) -> (f64, f64, String) {
    let rec = dir.join(name);
    let mut cmd = stampd(dir, name);
    cmd.args(["--max-cycles", "3000", "--scenario"])
        .arg(eccentricity_scenario())
        .arg("--record")
        .arg(&rec);
    if let Some(m) = model {
        cmd.arg("--model").arg(m);
    }
    let out = wait_with_timeout(cmd.spawn().unwrap());
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    let (est, count, n) = rms_errors(&rec);
    assert!(n > 2900, "{n} cycles scored");
    (est, count, stderr)
}

#[test]
fn the_model_stamp_lab_fits_lowers_the_live_estimation_error() {
    let dir = tempfile::tempdir().unwrap();
    let (model_path, model) = fit_eccentricity(&eccentricity_scenario(), dir.path());
    // The fit found the hidden 0.1-count eccentricity.
    let e = model.eccentricity.unwrap();
    assert!((e.amplitude - 0.1).abs() < 0.02, "{e:?}");

    let (plain, count_plain, _) = run_daemon(dir.path(), "ideal", None);
    let (fixed, count_fixed, stderr) = run_daemon(dir.path(), "model", Some(&model_path));
    eprintln!(
        "RMS estimation error against the reference: {plain:.4} counts without the model, \
         {fixed:.4} with it (plain count: {count_plain:.4})"
    );
    assert!(stderr.contains("eccentricity"), "the model is named: {stderr}");
    // Same world, same counts: only the estimates changed.
    assert!((count_plain - count_fixed).abs() < 1e-12);
    // Without the model the eccentricity dominates the error (0.1 counts peak, 0.07 RMS).
    assert!(plain > 0.05, "ideal-model error {plain}");
    assert!(fixed < plain / 3.0, "with the model {fixed}, without {plain}");

    // The daemon applied what `stamp-lab replay` applies: replaying the daemon's own
    // recording with the model gives its live estimates.
    let (rec, data) = lab::open(&dir.path().join("model")).unwrap();
    let (rows, _) =
        lab::replay(&rec, Some(&data), &model, &lab::ReplayConfig::default(), &mut |_, _| {})
            .unwrap();
    assert_eq!(rows.len(), rec.cycles.len());
    let worst = rows
        .iter()
        .zip(&rec.cycles)
        .map(|(r, c)| (r.x_est - c.x_est.unwrap()).abs())
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-9, "live and replayed estimates differ by {worst}");
}

/// The drift's trend and the acceleration-driven twist's rate are added outside the
/// estimator, by the daemon as by replay (one function): on a run that accelerates and
/// reverses, the daemon's published estimates (position and velocity) are replay's, and
/// the drift moved them (so a daemon that skipped it would differ).
#[test]
fn the_daemon_applies_drift_and_the_twists_rate_as_replay_does() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hw-sim/scenarios/ramps.toml");
    let text = "format = \"stamp-lab-model/1\"\ncounts_per_rev = 400\n\
                [inertial_torsion]\ncounts_per_acceleration = 1e-4\n\
                [drift]\noffset_per_s = 0.5\ndelay_per_s = 2e-5\n";
    let model_path = dir.path().join("model.toml");
    std::fs::write(&model_path, text).unwrap();
    let model = Model::load(&model_path).unwrap();
    let rec = dir.path().join("live");
    let out = wait_with_timeout(
        stampd(dir.path(), "drift")
            .args(["--max-cycles", "900", "--scenario"])
            .arg(&scenario)
            .arg("--record")
            .arg(&rec)
            .arg("--model")
            .arg(&model_path)
            .spawn()
            .unwrap(),
    );
    testkit::assert_success(&out);
    let (rec, data) = lab::open(&rec).unwrap();
    let replayed = |m: &Model| {
        lab::replay(&rec, Some(&data), m, &lab::ReplayConfig::default(), &mut |_, _| {}).unwrap().0
    };
    let worst = |rows: &[lab::ReplayRow]| {
        assert_eq!(rows.len(), rec.cycles.len());
        rows.iter().zip(&rec.cycles).fold((0.0f64, 0.0f64), |(x, v), (r, c)| {
            (x.max((r.x_est - c.x_est.unwrap()).abs()), v.max((r.v_est - c.v_est.unwrap()).abs()))
        })
    };
    let (x, v) = worst(&replayed(&model));
    assert!(x < 1e-9 && v < 1e-9, "live and replayed differ by {x} counts, {v} counts/s");
    // Without the drift (and the twist) the replay is visibly elsewhere: the check above
    // sees both.
    let (x, v) = worst(&replayed(&Model::default()));
    assert!(x > 0.1 && v > 0.1, "the model moved the estimates by {x} counts, {v} counts/s");
}

/// `stamp-lab estimators` writes the daemon's `[estimator]` section: on the thesis scenario
/// (0.2 s) it is order 3, and the daemon's own configuration parser takes it as written, with
/// the same order, window and clock.
#[test]
fn the_estimator_section_stamp_lab_writes_is_accepted_by_the_daemon() {
    let dir = tempfile::tempdir().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hw-sim/scenarios/thesis-4-2-1.toml");
    let s = hw_sim::Scenario::load(&path, &["duration=0.2".to_string()]).unwrap();
    let rec = dir.path().join("thesis");
    hw_sim::record(&s, &rec, &mut |_, _| {}).unwrap();
    let (r, data) = lab::open(&rec).unwrap();
    let report = lab::estimators(&r, &data, &Model::default(), &mut |_, _| {}).unwrap();
    let written: toml::Table = report.config.parse().unwrap();
    let e = written["estimator"].as_table().unwrap();
    let config = Config::parse(&report.config, "<stamp-lab estimators>")
        .unwrap_or_else(|err| panic!("{err}\n{}", report.config));
    assert_eq!(config.estimator.order, 3, "{}", report.config);
    assert!(!config.estimator.adaptive, "the fixed fit that ranked first: {}", report.config);
    assert_eq!(i64::from(config.estimator.stamps), e["stamps"].as_integer().unwrap());
    assert_eq!(config.estimator.clock_hz, e["clock_hz"].as_float().unwrap());
}

/// The lab README's estimator example as written, through the binaries: `hw-sim record` of
/// the thesis scenario (0.2 s), `stamp-lab estimators --config est.toml`, then `stampd
/// --check-config est.toml` accepts the file (exit 0). The same file with a window too short
/// for its order is refused naming `estimator.stamps` (exit 2): the check reads the section.
#[test]
fn stampd_check_config_accepts_the_estimator_snippet_stamp_lab_writes() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("thesis");
    let mut cmd = Command::new(crate::harness::binaries().join("hw-sim"));
    cmd.arg("record")
        .arg("--scenario")
        .arg(testkit::scenario("thesis-4-2-1"))
        .args(["--set", "duration=0.2", "--out"])
        .arg(&rec);
    let out = crate::harness::run(cmd, TIMEOUT);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (png, est) = (dir.path().join("est.png"), dir.path().join("est.toml"));
    let mut cmd = Command::new(crate::harness::stamp_lab());
    cmd.arg("estimators").arg(&rec).arg("--plot").arg(&png).arg("--config").arg(&est);
    let out = crate::harness::run(cmd, TIMEOUT);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("| 1 | fit | order 3"), "{stdout}");
    let check = |path: &Path| {
        let mut cmd = Command::new(crate::harness::stampd());
        cmd.arg("--check-config").arg(path);
        crate::harness::run(cmd, TIMEOUT)
    };
    let out = check(&est);
    let snippet = std::fs::read_to_string(&est).unwrap();
    assert!(
        out.status.success(),
        "stampd refused the snippet: {}\n{snippet}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(snippet.contains("order = 3"), "{snippet}");
    let broken = dir.path().join("broken.toml");
    let stamps = snippet
        .lines()
        .find(|l| l.starts_with("stamps = "))
        .unwrap_or_else(|| panic!("no stamps in {snippet}"));
    std::fs::write(&broken, snippet.replace(stamps, "stamps = 3")).unwrap();
    let out = check(&broken);
    assert_eq!(out.status.code(), Some(2), "a window of 3 for order 3");
    assert!(String::from_utf8_lossy(&out.stderr).contains("estimator.stamps"));
}

/// A configuration naming the model file `text`.
fn config_with_model(dir: &Path, text: &str) -> (Config, PathBuf) {
    let path = dir.join("m.toml");
    std::fs::write(&path, text).unwrap();
    let mut c = Config::default();
    c.model.path = Some(path.clone());
    (c, path)
}

fn model_error(text: &str) -> (String, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let (config, path) = config_with_model(dir.path(), text);
    match daemon::load_model(&config) {
        Err(e @ RunError::Model(_)) => (testkit::error_chain(&e), path),
        other => panic!("expected a model error, got {other:?}"),
    }
}

#[test]
fn model_file_errors_name_the_file_the_line_and_the_key() {
    let head = "format = \"stamp-lab-model/1\"\n";
    let (e, path) = model_error(&format!("{head}counts_per_rev = 400\n[eccentricty]\n"));
    let file = path.display().to_string();
    assert!(e.starts_with(&format!("model.path: {file}:3:")) && e.contains("eccentricty"), "{e}");
    let (e, _) = model_error(&format!("{head}[eccentricity]\namplitude = -0.1\nphase = 0.0\n"));
    assert!(e.contains(":3:") && e.contains("eccentricity.amplitude"), "{e}");
    // A model for another encoder: the key of both files is named.
    let (e, _) = model_error(&format!("{head}counts_per_rev = 1000\n"));
    assert!(
        e.contains(":2:")
            && e.contains("`counts_per_rev`")
            && e.contains("1000")
            && e.contains("channels.ch1_counts_per_rev"),
        "{e}"
    );
    let (e, _) = model_error(&format!("{head}[line_errors]\noffsets = [0.1, -0.1]\n"));
    assert!(e.contains(":3:") && e.contains("line_errors.offsets") && e.contains("400"), "{e}");
    // Offsets that would put transitions out of order are outside their plausible range.
    let (e, _) =
        model_error(&format!("{head}[quadrature_phase]\noffsets = [0.6, -0.6, 0.6, -0.6]\n"));
    assert!(
        e.contains(":3:") && e.contains("quadrature_phase.offsets") && e.contains("neighbour"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let mut c = Config::default();
    c.model.path = Some(dir.path().join("missing.toml"));
    let e = daemon::load_model(&c).unwrap_err().to_string();
    assert!(e.contains("missing.toml") && e.contains("read"), "{e}");
    // A good model loads.
    let (c, _) = config_with_model(dir.path(), &format!("{head}[delay]\nseconds = 1e-6\n"));
    let m = daemon::load_model(&c).unwrap().unwrap();
    assert_eq!(m.effects(), [Effect::Delay]);
    assert_eq!(m.corrections().delay(), 1e-6);
    assert!(daemon::load_model(&Config::default()).unwrap().is_none());
}

#[test]
fn check_config_and_start_refuse_a_bad_model() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.toml");
    std::fs::write(&model, "format = \"stamp-lab-model/1\"\n[torsion]\ncounts_per_volt = nan\n")
        .unwrap();
    let cfg = dir.path().join("stampd.toml");
    std::fs::write(&cfg, format!("[model]\npath = {:?}\n", model.display().to_string())).unwrap();
    let out =
        Command::new(crate::harness::stampd()).arg("--check-config").arg(&cfg).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let named = format!("{}:3:", model.display());
    assert!(stderr.contains(&named) && stderr.contains("torsion.counts_per_volt"), "{stderr}");
    // The daemon does not start with it.
    let out = wait_with_timeout(
        stampd(dir.path(), "bad")
            .arg("--config")
            .arg(&cfg)
            .args(["--max-cycles", "10"])
            .spawn()
            .unwrap(),
    );
    let stderr = testkit::assert_failure_says(&out, &named);
    assert!(stderr.contains("torsion.counts_per_volt"), "{stderr}");
    assert!(!stderr.contains("stopped after"), "{stderr}");
    // Fixed, it checks.
    std::fs::write(&model, "format = \"stamp-lab-model/1\"\n[torsion]\ncounts_per_volt = 2.0\n")
        .unwrap();
    let out =
        Command::new(crate::harness::stampd()).arg("--check-config").arg(&cfg).output().unwrap();
    testkit::assert_success(&out);
}

/// Estimation error, RMS against the reference (alignment removed), of a daemon loop on
/// the virtual backend running the shipped `scenario` with a controller that applies the
/// scenario's own command, with the model at `model` if any.
fn closed_loop_error(scenario: &Path, model: Option<&Path>, cycles: u64) -> f64 {
    let mut config = Config::parse("[device]\nbackend = \"virtual\"\n", "<test>").unwrap();
    config.device.scenario = Some(scenario.to_path_buf());
    config.model.path = model.map(Path::to_path_buf);
    let command = hw_sim::Scenario::load(scenario, &[]).unwrap().command.unwrap();
    let mut seq = 0;
    // The answer to cycle k's estimate is applied in cycle k + 1, at (k + 1) ms.
    let responder: daemon::Responder = Box::new(move |s| {
        seq += 1;
        Some(daemon::Command {
            sequence: seq,
            cycle_answered: s.cycle,
            volts: command.volts((s.cycle + 1) as f64 * 1e-3),
            flags: daemon::COMMAND_ENABLE,
            _reserved: 0,
        })
    });
    let publisher = daemon::MemoryPublisher::new(cycles as usize).with_responder(responder);
    let device = daemon::open_device(&config).unwrap();
    let mut servo = daemon::ServoLoop::new(
        daemon::LoopSettings::from_config(&config),
        device,
        publisher,
        daemon::VirtualTimer::new(),
    )
    .unwrap();
    if let Some(m) = daemon::load_model(&config).unwrap() {
        servo = servo.with_model(m).unwrap();
    }
    for _ in 0..cycles {
        servo.run_cycle();
    }
    let scale = f64::from(config.channels.ch1_counts_per_rev)
        / f64::from(config.channels.ch2_counts_per_rev);
    let errors: Vec<f64> = servo
        .publisher()
        .estimates()
        .skip(100)
        .map(|s| s.position - s.reference_count as f64 * scale)
        .collect();
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// The dynamic corrections (torsion from the command, play from the drive's side) need the
/// operating condition the loop builds each cycle: a model fitted by the lab library on an
/// hw-sim recording lowers the live error in closed loop.
#[test]
fn dynamic_corrections_lower_the_live_error_in_closed_loop() {
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("../hw-sim/scenarios");
    for (name, effect) in [("torsion", Effect::Torsion), ("backlash", Effect::Backlash)] {
        let dir = tempfile::tempdir().unwrap();
        let scenario = scenarios.join(format!("{name}.toml"));
        let s = hw_sim::Scenario::load(&scenario, &[]).unwrap();
        let rec = dir.path().join("rec");
        hw_sim::record(&s, &rec, &mut |_, _| {}).unwrap();
        let (_, data) = lab::open(&rec).unwrap();
        let model = lab::add(&data, &Model::default(), effect).unwrap();
        let path = dir.path().join("model.toml");
        model.save(&path).unwrap();
        let plain = closed_loop_error(&scenario, None, 2000);
        let fixed = closed_loop_error(&scenario, Some(&path), 2000);
        eprintln!(
            "{name}: RMS estimation error {plain:.4} counts without the model, {fixed:.4} with it"
        );
        assert!(fixed < plain / 4.0, "{name}: with the model {fixed}, without {plain}");
    }
}

/// `clock_drift` runs the fit on the true stamp clock: at constant velocity the live
/// velocity estimate is off by the drift without the model and right with it.
#[test]
fn clock_drift_corrects_the_fit_clock() {
    let (dir, scenario) = testkit::temp_file(
        "drift.toml",
        "servo_hz = 1000.0\nduration = 1.0\n[device]\ndrift_ppm = 200.0\n\
         [plant]\nkind = \"profile\"\n[plant.profile]\nvelocity = 20.0\n\
         [encoders.ch1]\nlines = 100\nmount = \"motor\"\n\
         [encoders.ch2]\nlines = 5000\nmount = \"load\"\n",
    );
    let model = dir.path().join("model.toml");
    std::fs::write(&model, "format = \"stamp-lab-model/1\"\n[clock_drift]\nppm = 200.0\n").unwrap();
    let truth = 20.0 * 400.0 / std::f64::consts::TAU;
    let mean_velocity = |model: Option<&Path>| {
        let mut config = Config::parse("[device]\nbackend = \"virtual\"\n", "<test>").unwrap();
        config.device.scenario = Some(scenario.clone());
        config.model.path = model.map(Path::to_path_buf);
        let mut servo = daemon::ServoLoop::new(
            daemon::LoopSettings::from_config(&config),
            daemon::open_device(&config).unwrap(),
            daemon::MemoryPublisher::new(1000),
            daemon::VirtualTimer::new(),
        )
        .unwrap();
        if let Some(m) = daemon::load_model(&config).unwrap() {
            servo = servo.with_model(m).unwrap();
        }
        for _ in 0..1000 {
            servo.run_cycle();
        }
        let v: Vec<f64> = servo.publisher().estimates().skip(100).map(|s| s.velocity).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let plain = mean_velocity(None) / truth - 1.0;
    let fixed = mean_velocity(Some(&model)) / truth - 1.0;
    assert!((plain + 200e-6).abs() < 20e-6, "without the model: {plain:e}");
    assert!(fixed.abs() < 20e-6, "with the model: {fixed:e}");
}
