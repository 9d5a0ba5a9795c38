//! `stampctl log` against the real daemon at 5 kHz for 30 s while the other core is loaded:
//! no gap, every transition of the encoder once, cycles with lost transitions marked, a
//! clean stop on SIGTERM, and the analysis side reads the recording back.

use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::harness::{json_output, stampctl_cmd, Daemon, Sandbox};
use recording::Recording;
use shm_schema::FLAG_DEADLINE_MISSED;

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
    let out = crate::harness::wait_output(logger, Duration::from_secs(120));
    let j = json_output(&out);

    assert_eq!(j["end"], "Signal", "{j}");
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
    assert!(
        rec.cycles[0].x_est.is_some(),
        "an estimate from the first cycle"
    );
    // Every missing cycle number is a deadline the daemon missed (it says so in the next
    // sample), never a cycle the logger lost; the summary counts them all.
    for gap in &rec.gaps {
        let after = rec
            .cycles
            .iter()
            .find(|c| c.cycle == gap.first_missing + gap.missing);
        let flags = after.unwrap().flags.unwrap();
        assert!(flags & FLAG_DEADLINE_MISSED != 0, "unexplained gap {gap:?}");
    }
    assert_eq!(
        rec.cycles_missing(),
        j["lost_cycles"].as_u64().unwrap(),
        "{j}"
    );
    assert_eq!(
        rec.cycles_missing(),
        j["skipped_by_daemon"].as_u64().unwrap(),
        "{j}"
    );
    // Channel 1 moves up: every transition once, one count apart, in time order, up to the
    // count at the last freeze, except across a marked gap (a daemon stalled for more than
    // five transitions), which the summary counts.
    let ch1: Vec<_> = rec.edges_of(1).collect();
    assert!(ch1
        .windows(2)
        .all(|w| w[1].t > w[0].t && (w[1].gap || w[1].count == w[0].count + 1)));
    let marked = ch1.iter().filter(|e| e.gap).count() as u64;
    assert_eq!(marked, j["edge_gaps_ch1"].as_u64().unwrap(), "{j}");
    let last = rec.cycles.last().unwrap().ch1;
    assert_eq!(ch1.last().unwrap().count, last);
    if marked == 0 {
        assert_eq!(
            ch1.len() as i64,
            last - rec.cycles[0].ch1,
            "edges of channel 1"
        );
    }
    // The reference outruns its registers: it is recorded, its losses marked and counted.
    assert!(rec.edges_of(2).count() > 0);
    assert!(rec.edge_gaps_of(2).count() > 0);
    let lost_ch1 = rec
        .cycles
        .iter()
        .filter(|c| c.lost.is_some_and(|l| l > 0))
        .count() as u64;
    assert!(
        lost_ch1 <= j["lost_transition_cycles"].as_u64().unwrap(),
        "{j}"
    );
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
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no stampd serves"));
}
