//! `stampctl log` against the real daemon at 5 kHz for 30 s while the other core is loaded:
//! no gap, every transition of the encoder once, cycles with lost transitions marked, a
//! clean stop on SIGTERM, and the analysis side reads the recording back. After `kill -9`
//! of the daemon (with `[record]`) or of the logger the recording reads up to the recorder's
//! flush interval before the kill, and `stamp-lab` drops a cut last row with a warning. A
//! 50 ms device read failure is one directory with a reported cycle gap and a marked edge
//! gap, and channel 1 continues after it.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::harness::{json_output, stampctl_cmd, Daemon, Sandbox};
use recorder::FLUSH_EVERY;
use recording::{Recording, CYCLES_FILE as CYCLES, EDGES_FILE as EDGES};
use shm_schema::{FLAG_DEADLINE_MISSED, FLAG_DEVICE_RECONNECTED};
use stampd_client::{Client, ClientRole};

/// How long the logger records.
const SECONDS: u64 = 30;

/// Stops the logger `logger` (from [`log_cmd`], its output piped) with SIGTERM: its JSON
/// summary, which says it ended on the signal.
fn stop_logger(logger: Child) -> serde_json::Value {
    // SAFETY: signalling our own child.
    unsafe { libc::kill(logger.id() as i32, libc::SIGTERM) };
    let out = crate::harness::wait_output(logger, Duration::from_secs(120));
    let j = json_output(&out);
    assert_eq!(j["end"], "Signal", "{j}");
    j
}

/// `stampctl log` writing its recording to `dir`, its summary as JSON.
fn log_cmd(sb: &Sandbox, dir: &Path) -> Command {
    stampctl_cmd(sb, "log", &["--out", &dir.display().to_string(), "--json"])
}

/// A measurement run on the real clock, not part of the test run (issue 17: a test must not
/// depend on the machine's speed; on a 2-core machine loaded by a parallel build the logger
/// cannot keep up with 5 kHz). The same checks hold in CI in lockstep:
/// `recording_faults::a_slow_logger_at_10_khz_for_60_s_loses_nothing_and_reports_every_skipped_cycle`.
/// Run it with `cargo test -p system-tests --test system -- --ignored stampctl_log::`.
#[test]
#[ignore = "measurement run on the real clock; the lockstep slow-logger test holds its checks"]
fn the_logger_records_every_cycle_at_5_khz_under_load_and_flushes_on_sigterm() {
    let sb = Sandbox::new("log");
    // The default sim plant: channel 1 at 700 counts/s (never more than five transitions a
    // cycle), the 20000-count reference at 35000 counts/s (seven a cycle: it loses some).
    let _d = Daemon::start_rt(&sb, &sb.loop_config(5000.0, 500));
    let dir = sb.path("rec");
    let mut cmd = log_cmd(&sb, &dir);
    let logger = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();

    // Load the other core while recording.
    let stop = Arc::new(AtomicBool::new(false));
    let load = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut x = 0u64;
            while !stop.load(Ordering::Relaxed) {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                std::hint::black_box(x);
            }
        })
    };
    std::thread::sleep(Duration::from_secs(SECONDS));
    stop.store(true, Ordering::Relaxed);
    load.join().unwrap();
    let j = stop_logger(logger);
    assert_eq!(j["gaps"], 0, "the raw service lost nothing: {j}");
    assert_eq!(j["missing"], 0, "{j}");
    assert_eq!(j["refused_edges"], 0, "{j}");
    assert_eq!(j["refused_cycles"], 0, "{j}");
    assert_eq!(j["unpaired"], 0, "every row has its estimate: {j}");
    let cycles = j["cycles"].as_u64().unwrap();
    assert_eq!(cycles, j["snapshots"].as_u64().unwrap(), "{j}");
    assert!(cycles > 1000, "{j}");

    // One recording for the whole run, whatever was lost on the way.
    let rec = Recording::read(&dir).unwrap();
    assert_eq!(rec.cycles.len() as u64, cycles);
    assert_eq!(rec.meta.servo_hz, 5000.0);
    assert_eq!(rec.cycles[0].cycle, 0);
    assert!(rec.cycles[0].x_est.is_some(), "an estimate from the first cycle");
    // Every missing cycle number is a deadline the daemon missed (it says so in the next
    // sample), never a cycle the logger lost; the summary counts them all.
    for gap in &rec.gaps {
        let after = rec.cycles.iter().find(|c| c.cycle == gap.first_missing + gap.missing);
        let flags = after.unwrap().flags.unwrap();
        assert!(flags & FLAG_DEADLINE_MISSED != 0, "unexplained gap {gap:?}");
    }
    assert_eq!(rec.cycles_missing(), j["lost_cycles"].as_u64().unwrap(), "{j}");
    assert_eq!(rec.cycles_missing(), j["skipped_by_daemon"].as_u64().unwrap(), "{j}");
    // Channel 1 moves up: every transition once, one count apart, in time order, up to the
    // count at the last freeze, except across a marked gap (a daemon stalled for more than
    // five transitions), which the summary counts.
    let ch1: Vec<_> = rec.edges_of(1).collect();
    assert!(ch1.windows(2).all(|w| w[1].t > w[0].t && (w[1].gap || w[1].count == w[0].count + 1)));
    let marked = ch1.iter().filter(|e| e.gap).count() as u64;
    assert_eq!(marked, j["edge_gaps_ch1"].as_u64().unwrap(), "{j}");
    let last = rec.cycles.last().unwrap().ch1;
    assert_eq!(ch1.last().unwrap().count, last);
    if marked == 0 {
        assert_eq!(ch1.len() as i64, last - rec.cycles[0].ch1, "edges of channel 1");
    }
    // The reference outruns its registers: it is recorded, its losses marked and counted.
    assert!(rec.edges_of(2).count() > 0);
    assert!(rec.edge_gaps_of(2).count() > 0);
    let lost_ch1 = rec.cycles.iter().filter(|c| c.lost.is_some_and(|l| l > 0)).count() as u64;
    assert!(lost_ch1 <= j["lost_transition_cycles"].as_u64().unwrap(), "{j}");
}

#[test]
fn the_logger_needs_a_daemon() {
    let sb = Sandbox::new("log-none");
    let dir = sb.path("rec").display().to_string();
    let mut cmd = stampctl_cmd(&sb, "log", &["--out", &dir, "--connect-timeout", "0.2"]);
    let out = crate::harness::run(
        std::mem::replace(&mut cmd, Command::new("true")),
        Duration::from_secs(30),
    );
    testkit::assert_failure_says(&out, "no stampd serves");
}

/// Slack beyond the recorder's flush interval for the writer thread to be scheduled on a
/// loaded machine (generous: the bound is what reached the disk, not a speed).
const SCHEDULING_SLACK: Duration = Duration::from_millis(300);

/// `stamp-lab compare REC`: it must succeed; returns its stderr.
fn stamp_lab_compare(rec: &std::path::Path) -> String {
    let mut cmd = Command::new(crate::harness::stamp_lab());
    cmd.arg("compare").arg(rec);
    let out = crate::harness::run(cmd, Duration::from_secs(300));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "stamp-lab compare failed: {stderr}");
    stderr
}

/// What the daemon published, sampled while a recording runs: (when, newest estimate's
/// cycle, the recorder's written cycles from the statistics service).
struct Published {
    samples: Vec<(Instant, u64, u64)>,
}

impl Published {
    /// Samples until `done` says so (at most 60 s: then the test fails).
    fn watch(sb: &Sandbox, mut done: impl FnMut(&[(Instant, u64, u64)]) -> bool) -> Published {
        let mut client = Client::open(sb.ipc(), ClientRole::default()).unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut samples = Vec::new();
        while !done(&samples) {
            assert!(Instant::now() < deadline, "no progress in 60 s");
            let cycle = client.latest().unwrap().map(|s| s.cycle);
            let written = client.stats().unwrap().map(|s| s.record_cycles);
            if let (Some(c), Some(w)) = (cycle, written) {
                samples.push((Instant::now(), c, w));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Published { samples }
    }

    /// The newest sample taken at least the flush interval (plus slack) before `kill`: all
    /// it shows must have reached the files.
    fn flushed_by(&self, kill: Instant) -> (u64, u64) {
        let before = kill - FLUSH_EVERY - SCHEDULING_SLACK;
        let s = self
            .samples
            .iter()
            .rev()
            .find(|s| s.0 <= before)
            .expect("a sample before the flush interval");
        (s.1, s.2)
    }
}

/// Whether `path` ends in the middle of a row (what a killed writer may leave).
fn cut(path: &std::path::Path) -> bool {
    std::fs::read(path).unwrap().last() != Some(&b'\n')
}

/// Removes the last newline and the characters before it: the last row is cut, as a kill
/// mid-write leaves it.
fn cut_last_row(path: &std::path::Path) {
    let bytes = std::fs::read(path).unwrap();
    let keep = bytes.len() - 4;
    std::fs::write(path, &bytes[..keep]).unwrap();
}

/// Channel 1's edges up to the last cycle row: in time order, one count apart except across
/// a marked gap, as many as the counts advanced when none is marked. Returns their number.
fn check_ch1(rec: &Recording) -> usize {
    let last = rec.cycles.last().unwrap();
    let ch1: Vec<_> = rec.edges_of(1).filter(|e| e.t <= last.t).collect();
    assert!(ch1.windows(2).all(|w| w[1].t > w[0].t && (w[1].gap || w[1].count == w[0].count + 1)));
    if ch1.iter().all(|e| !e.gap) {
        let first = rec.cycles[0].ch1;
        assert_eq!(ch1.len() as i64, last.ch1 - first, "edges of channel 1");
    }
    ch1.len()
}

#[test]
fn after_kill_9_of_the_daemon_its_recording_reads_up_to_the_flush_interval() {
    let sb = Sandbox::new("kill-daemon");
    let dir = sb.path("rec");
    let config = sb.config(
        "stampd.toml",
        &format!(
            "[loop]\nrate_hz = 1000.0\nstats_every = 50\n[record]\ndir = \"{}\"\n",
            dir.display()
        ),
    );
    let mut d = Daemon::start_rt(&sb, &config);
    // At least 1.5 s recorded, and long enough after it to kill with a flush well behind.
    let published = Published::watch(&sb, |s| {
        s.iter().find(|x| x.2 >= 1500).is_some_and(|x| x.0.elapsed() > Duration::from_secs(1))
    });
    let (last_cycle, _) = published.samples.last().map(|s| (s.1, s.2)).unwrap();
    let kill = Instant::now();
    d.kill9();
    let (flushed_cycle, flushed_rows) = published.flushed_by(kill);

    // Readable; only a last row cut by the kill is dropped.
    let (rec, dropped) = Recording::read_lenient(&dir).unwrap();
    let cut_files = [CYCLES, EDGES].iter().filter(|f| cut(&dir.join(f))).count();
    assert_eq!(dropped.len(), cut_files, "{dropped:?}");
    // Everything the recorder had written a flush interval before the kill is there, and
    // every cycle from 0 to the last row is a row or in a reported gap.
    let rows = rec.cycles.len() as u64;
    assert!(
        rows >= flushed_rows,
        "{rows} rows; the daemon said {flushed_rows} were written by {:?} before the kill",
        FLUSH_EVERY + SCHEDULING_SLACK
    );
    let last = rec.cycles.last().unwrap().cycle;
    assert!(last >= flushed_cycle, "last row cycle {last}, published {flushed_cycle}");
    assert!(last <= last_cycle + 1000, "rows beyond what was published");
    assert_eq!(rec.cycles[0].cycle, 0);
    assert_eq!(rows + rec.cycles_missing(), last + 1, "{:?}", rec.gap_report());
    // Channel 1's transitions are there (not 0 as before the one recorder).
    let edges = check_ch1(&rec);
    assert!(edges > 500, "{edges} channel-1 edges in {rows} cycles");
    // The truth beside it agrees with every row both hold, and lags at most the flush.
    let (truth, _) = recording::Truth::read_lenient(&dir).unwrap();
    assert!(truth.cycles.len() as u64 >= flushed_rows, "{} truth rows", truth.cycles.len());
    for (c, t) in rec.cycles.iter().zip(&truth.cycles) {
        assert_eq!((c.cycle, c.t), (t.cycle, t.t));
        assert!((c.ch1 as f64 - t.x_true).abs() <= 1.0, "{c:?} {t:?}");
    }
    // stamp-lab reads it, and says so when it drops a cut row.
    let stderr = stamp_lab_compare(&dir);
    assert_eq!(stderr.contains("stopped mid-row"), !dropped.is_empty(), "{stderr}");
}

#[test]
fn after_kill_9_of_the_logger_its_recording_reads_up_to_the_kill() {
    let sb = Sandbox::new("kill-log");
    let _d = Daemon::start_rt(&sb, &sb.loop_config(1000.0, 50));
    let dir = sb.path("rec");
    let mut cmd = log_cmd(&sb, &dir);
    let mut logger = cmd.stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    // Logging for at least 1.5 s (its first row exists), then on for 1 s more.
    let started = Instant::now();
    let mut meta_seen: Option<Instant> = None;
    let published = Published::watch(&sb, |_| {
        if meta_seen.is_none() && dir.join(CYCLES).exists() {
            meta_seen = Some(Instant::now());
        }
        assert!(started.elapsed() < Duration::from_secs(30), "the logger wrote nothing");
        meta_seen.is_some_and(|t| t.elapsed() > Duration::from_millis(2500))
    });
    let kill = Instant::now();
    // SAFETY: signalling our own child.
    unsafe { libc::kill(logger.id() as i32, libc::SIGKILL) };
    let _ = logger.wait();
    let (flushed_cycle, _) = published.flushed_by(kill);

    let (rec, dropped) = Recording::read_lenient(&dir).unwrap();
    let cut_files = [CYCLES, EDGES].iter().filter(|f| cut(&dir.join(f))).count();
    assert_eq!(dropped.len(), cut_files, "{dropped:?}");
    // The logger's cycle 0 is the daemon's `first_cycle`: every cycle published up to a
    // flush interval before the kill is a row, or a reported gap (a missed deadline).
    let first = rec.meta.source.extra["first_cycle"].as_integer().unwrap() as u64;
    let last = first + rec.cycles.last().unwrap().cycle;
    assert!(
        last >= flushed_cycle,
        "the logger's last row is daemon cycle {last}; {flushed_cycle} was published {:?} before the kill",
        FLUSH_EVERY + SCHEDULING_SLACK
    );
    let rows = rec.cycles.len() as u64;
    assert_eq!(rows + rec.cycles_missing(), last - first + 1);
    for gap in &rec.gaps {
        let after = rec.cycles.iter().find(|c| c.cycle == gap.first_missing + gap.missing);
        let flags = after.unwrap().flags.unwrap();
        assert!(flags & FLAG_DEADLINE_MISSED != 0, "unexplained gap {gap:?}");
    }
    let edges = check_ch1(&rec);
    assert!(edges > 500, "{edges} channel-1 edges in {rows} cycles");

    // stamp-lab reads it; a cut last row is dropped with a warning, the rows before it read.
    let stderr = stamp_lab_compare(&dir);
    assert_eq!(stderr.contains("stopped mid-row"), !dropped.is_empty(), "{stderr}");
    if !cut(&dir.join(CYCLES)) {
        cut_last_row(&dir.join(CYCLES));
    }
    let (recut, dropped) = Recording::read_lenient(&dir).unwrap();
    assert!(dropped.iter().any(|d| d.path.ends_with(CYCLES)), "{dropped:?}");
    assert!(recut.cycles.len() as u64 >= rows - 1);
    let stderr = stamp_lab_compare(&dir);
    assert!(stderr.contains("warning:") && stderr.contains("stopped mid-row"), "{stderr}");
    assert!(Recording::read(&dir).is_err(), "strict reading refuses a cut row");
}

/// Channel 1 at 700 counts/s, channel 2 at 1400 (both well under five transitions a cycle at
/// 1 kHz: only the fault loses transitions).
const SLOW_WORLD: &str = r#"
description = "constant velocity, both channels slow"
servo_hz = 1000.0
duration = 60.0
seed = 1

[plant]
kind = "profile"

[plant.profile]
velocity = 10.995574287564276

[encoders.ch1]
lines = 100
mount = "motor"

[encoders.ch2]
lines = 200
mount = "load"
"#;

/// The read failure's window, seconds of the simulator's time (from the daemon's start).
const FAULT_START_S: f64 = 3.0;
const FAULT_S: f64 = 0.05;

#[test]
fn a_50_ms_read_failure_through_the_logger_is_one_directory_with_marked_gaps() {
    let sb = Sandbox::new("log-fault");
    let world = sb.path("world.toml");
    std::fs::write(&world, SLOW_WORLD).unwrap();
    let device = sb.path("device.toml");
    std::fs::write(
        &device,
        format!(
            "[[faults]]\nwhen = {{ time = {{ start_s = {FAULT_START_S}, duration_s = {FAULT_S} }} }}\nfault = \"read_failure\"\n"
        ),
    )
    .unwrap();
    let config = sb.config(
        "stampd.toml",
        &format!(
            "[device]\nscenario = \"{}\"\nsim_device = \"{}\"\n[loop]\nrate_hz = 1000.0\nstats_every = 50\n",
            world.display(),
            device.display()
        ),
    );
    let _d = Daemon::start_rt(&sb, &config);
    let dir = sb.path("rec");
    let mut cmd = log_cmd(&sb, &dir);
    let logger = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    // Until 1.5 s of cycles after the fault were published.
    let end_cycle = ((FAULT_START_S + FAULT_S + 1.5) * 1000.0) as u64;
    Published::watch(&sb, |s| s.last().is_some_and(|x| x.1 >= end_cycle));
    let j = stop_logger(logger);
    assert_eq!(j["refused_edges"], 0, "{j}");
    assert_eq!(j["refused_cycles"], 0, "{j}");

    // One directory for the run: nothing beside it but what the test wrote.
    let mut names: Vec<_> = std::fs::read_dir(sb.dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("rec"))
        .collect();
    names.sort();
    assert_eq!(names, ["rec"]);
    let rec = Recording::read(&dir).unwrap();
    let first = rec.meta.source.extra["first_cycle"].as_integer().unwrap() as u64;
    assert!(
        (first as f64) < FAULT_START_S * 1000.0 - 100.0,
        "the logger started at daemon cycle {first}, after the fault"
    );
    assert_eq!(rec.cycles.len() as u64, j["cycles"].as_u64().unwrap(), "{j}");
    assert_eq!(rec.cycles_missing(), j["lost_cycles"].as_u64().unwrap(), "{j}");
    // The logger lost nothing the daemon published; every cycle missing is the daemon's:
    // the outage (the daemon has no snapshot while reads fail), a reported cycle gap of at
    // least its 50 cycles ending in the reconnect, or a deadline it missed on this machine.
    assert_eq!([&j["gaps"], &j["missing"]], [0, 0], "{j}");
    let flags_after = |g: &recording::CycleGap| {
        let next = rec.cycles.iter().find(|c| c.cycle == g.first_missing + g.missing);
        next.unwrap().flags.unwrap()
    };
    let (outage, missed): (Vec<&recording::CycleGap>, Vec<_>) =
        rec.gaps.iter().partition(|g| flags_after(g) & FLAG_DEVICE_RECONNECTED != 0);
    assert_eq!(outage.len(), 1, "{:?}", rec.gap_report());
    let at = first + outage[0].first_missing;
    let fault_cycle = (FAULT_START_S * 1000.0) as u64;
    assert!(at.abs_diff(fault_cycle) < 100, "the outage at cycle {at}");
    assert!(outage[0].missing >= 45, "{:?}", outage[0]);
    for g in missed {
        assert!(flags_after(g) & FLAG_DEADLINE_MISSED != 0, "unexplained gap {g:?}");
    }
    // Channel 1: the transitions lost in the outage are one marked gap (about 35 happened,
    // the five newest were kept; a missed deadline may mark a small one), and the edges
    // continue after it.
    let clock = rec.meta.clock_hz;
    let marked: Vec<_> = rec.edge_gaps_of(1).collect();
    assert_eq!(marked.len() as u64, j["edge_gaps_ch1"].as_u64().unwrap(), "{j}");
    let big: Vec<_> = marked.iter().filter(|g| g.min_lost() >= 20).collect();
    assert_eq!(big.len(), 1, "{:?}", rec.gap_report());
    let s = rec.edges[big[0].index].t as f64 / clock;
    assert!(s > FAULT_START_S && s < FAULT_START_S + 0.5, "the marked gap at {s} s");
    check_ch1(&rec);
    let after =
        rec.edges_of(1).filter(|e| e.t as f64 / clock > FAULT_START_S + FAULT_S + 0.2).count();
    assert!(after > 500, "{after} channel-1 edges after the fault");
    assert_eq!(rec.edges_of(1).last().unwrap().count, rec.cycles.last().unwrap().ch1);
    // stamp-lab reads across the gap and uses at least 90 % of the cycles.
    let stderr = stamp_lab_compare(&dir);
    assert!(stderr.contains("analysed"), "{stderr}");
    assert!(!stderr.contains("could be used"), "{stderr}");
}
