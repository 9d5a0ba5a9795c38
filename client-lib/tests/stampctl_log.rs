//! `stampctl log` against the real daemon at 5 kHz for 30 s while the other core is loaded:
//! no gap, every transition of the encoder once, cycles with lost transitions marked, a
//! clean stop on SIGTERM, and the analysis side reads the recording back.

mod common;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use common::{json_output, stampctl_cmd, Daemon, Sandbox};
use recording::Recording;
use shm_schema::{FLAG_DEADLINE_MISSED, FLAG_LOST_STAMPS};

/// How long the logger records.
const SECONDS: u64 = 30;

#[test]
fn the_logger_records_every_cycle_at_5_khz_under_load_and_flushes_on_sigterm() {
    let sb = Sandbox::new("log");
    // The default sim plant: channel 1 at 700 counts/s (never more than five transitions a
    // cycle), the 20000-count reference at 35000 counts/s (seven a cycle: it loses some).
    let config = sb.config(
        "stampd.toml",
        "[loop]\nrate_hz = 5000.0\nstats_every = 500\n",
    );
    let _d = Daemon::start_rt(&sb, &config);
    let dir = sb.path("rec");
    let dir_arg = dir.display().to_string();
    let mut cmd = stampctl_cmd(&sb, "log", &["--out", &dir_arg, "--json"]);
    let logger = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();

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
    // SAFETY: signalling our own child.
    unsafe { libc::kill(logger.id() as i32, libc::SIGTERM) };
    let out = common::wait_output(logger, Duration::from_secs(120));
    let j = json_output(&out);

    assert_eq!(j["end"], "Signal", "{j}");
    assert_eq!(j["gaps"], 0, "the raw service lost nothing: {j}");
    assert_eq!(j["missing"], 0, "{j}");
    assert_eq!(j["edges_refused"], 0, "{j}");
    assert_eq!(j["device_error_cycles"], 0, "{j}");
    let cycles = j["cycles"].as_u64().unwrap();
    assert_eq!(cycles, j["snapshots"].as_u64().unwrap(), "{j}");
    assert!(cycles > 1000, "{j}");

    // One recording, unless the device lost channel-1 transitions (a daemon stalled for
    // more than five transitions): then the next segment starts there.
    let segments: Vec<PathBuf> = j["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| PathBuf::from(d.as_str().unwrap()))
        .collect();
    assert_eq!(segments[0], dir);
    let (mut rows, mut marked) = (0u64, 0u64);
    for (i, seg) in segments.iter().enumerate() {
        let rec = Recording::read(seg).unwrap();
        rows += rec.cycles.len() as u64;
        assert_eq!(rec.meta.servo_hz, 5000.0);
        assert_eq!(rec.cycles[0].cycle, 0);
        // Every missing cycle number is a deadline the daemon missed (it says so in the next
        // sample), never a cycle the logger lost.
        for gap in &rec.gaps {
            let after = rec
                .cycles
                .iter()
                .find(|c| c.cycle == gap.first_missing + gap.missing);
            let flags = after.unwrap().flags.unwrap();
            assert!(flags & FLAG_DEADLINE_MISSED != 0, "unexplained gap {gap:?}");
        }
        // Channel 1 moves up: every transition once, one count apart, in time order, up to
        // the count at the last freeze; the first recording from its first freeze on.
        let ch1: Vec<_> = rec.edges_of(1).collect();
        assert!(ch1
            .windows(2)
            .all(|w| w[1].t > w[0].t && w[1].count == w[0].count + 1));
        let last = rec.cycles.last().unwrap().ch1;
        assert_eq!(ch1.last().unwrap().count, last, "segment {i}");
        if i == 0 {
            assert_eq!(
                ch1.len() as i64,
                last - rec.cycles[0].ch1,
                "edges of channel 1"
            );
        }
        assert!(rec.edges_of(2).count() > 0);
        marked += rec
            .cycles
            .iter()
            .filter(|c| c.flags.unwrap() & FLAG_LOST_STAMPS != 0)
            .count() as u64;
    }
    assert_eq!(rows, cycles);
    // The reference outruns its registers: those cycles are marked, and counted.
    assert_eq!(marked, j["lost_cycles"].as_u64().unwrap(), "{j}");
    assert!(marked > 0, "{j}");
}

#[test]
fn the_logger_needs_a_daemon() {
    let sb = Sandbox::new("log-none");
    let dir = sb.path("rec").display().to_string();
    let mut cmd = stampctl_cmd(&sb, "log", &["--out", &dir, "--connect-timeout", "0.2"]);
    let out = common::run(
        std::mem::replace(&mut cmd, Command::new("true")),
        Duration::from_secs(30),
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no stampd serves"));
}
