//! `stampctl scope` in a real terminal: tmux (its own server socket) runs it against the
//! real daemon; the test reads the screen (capture-pane) and types keys (send-keys):
//! traces appear in the daemon's units, `s` writes a recording and a PNG, space pauses,
//! `q` quits; and `stampctl status --watch` refreshing one screen. CI installs tmux with apt
//! (`.ci/run`).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use crate::harness::{stampctl, Daemon, Sandbox};

/// A tmux server of this test's own, killed at the end.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn start(socket: String, command: &str) -> Tmux {
        let t = Tmux { socket };
        let ok = t.cmd(&["new-session", "-d", "-x", "160", "-y", "48", command]).status.success();
        assert!(ok, "tmux new-session failed (`.ci/run` installs tmux)");
        t
    }

    fn cmd(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux is not installed (`.ci/run` installs it)")
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.cmd(&["capture-pane", "-p"]).stdout).into_owned()
    }

    /// The screen with its attributes as escape sequences (colours included).
    fn screen_escaped(&self) -> String {
        String::from_utf8_lossy(&self.cmd(&["capture-pane", "-p", "-e"]).stdout).into_owned()
    }

    fn keys(&self, keys: &str) {
        assert!(self.cmd(&["send-keys", keys]).status.success());
    }

    fn alive(&self) -> bool {
        self.cmd(&["has-session"]).status.success()
    }

    /// Waits (at most 30 s) until the screen satisfies `ok`.
    fn wait_for(&self, what: &str, ok: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let screen = self.screen();
            if ok(&screen) {
                return screen;
            }
            assert!(
                Instant::now() < deadline && self.alive(),
                "no {what} on the scope's screen:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd(&["kill-server"]);
    }
}

fn wait_file(path: &Path) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while !path.exists() {
        assert!(Instant::now() < deadline, "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The sim daemon at 500 Hz in units `name`, `per_count` of them a count. Statistics every
/// 0.1 s: the scope snapshot's rate is the daemon's figure from them (a loaded machine's
/// overruns space the estimates out, and their median spacing with).
fn start_in_units(sb: &Sandbox, name: &str, per_count: f64) -> Daemon {
    let units = format!("[units]\nname = {name:?}\nper_count = {per_count:?}\n");
    let config = sb.config(
        "stampd.toml",
        &format!("[device]\nbackend = \"sim\"\n[loop]\nrate_hz = 500.0\nstats_every = 50\n{units}"),
    );
    Daemon::start(sb, &config)
}

#[test]
fn the_scope_shows_traces_takes_a_snapshot_pauses_and_quits() {
    let sb = Sandbox::new("scope");
    let _d = start_in_units(&sb, "deg", 0.9);
    let snapshot = sb.path("snap");
    let command = format!(
        "{} scope --prefix {} --ipc-root {} --out {} --window 1",
        stampctl().display(),
        sb.prefix,
        sb.root().display(),
        snapshot.display()
    );
    let socket = format!("stampd-scope-{}", std::process::id());
    let tmux = Tmux::start(socket, &command);

    let screen = tmux.wait_for("traces", |s| {
        s.contains("position (deg") && s.contains("velocity (deg/s)") && s.contains("now ")
    });
    assert!(screen.contains("wake-up latency (µs)"), "{screen}");
    assert!(screen.contains("RUN"), "{screen}");
    // The simulator's channel 2 is a reference: its error gets a chart and a scale of its
    // own (on the position's, thousands of degrees, it was a flat line at zero), a small one.
    let screen = tmux.wait_for("the error chart", |s| {
        s.contains("error against the reference encoder (deg)  now ")
    });
    let error_now: f64 = screen
        .split("error against the reference encoder (deg)  now ")
        .nth(1)
        .and_then(|r| r.split(|c: char| c != '-' && c != '.' && !c.is_ascii_digit()).next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no error figure:\n{screen}"));
    assert!(error_now.abs() < 0.9, "error {error_now} deg:\n{screen}");

    // The daemon's rate from its statistics, which the snapshot notes.
    tmux.wait_for("the daemon's rate", |s| s.contains("daemon at 500 Hz"));
    tmux.keys("s");
    let png = sb.path("snap.1.png");
    wait_file(&png);
    tmux.wait_for("snapshot message", |s| s.contains("snapshot: "));
    let facts = plot_style::PngFacts::read(&png).unwrap();
    assert!(facts.is_plot(1200, 1100), "{facts:?}");
    let rec = recording::Recording::read(&sb.path("snap.1")).unwrap();
    // The daemon's rate, from the estimates' spacing (not a constant).
    assert!((rec.meta.servo_hz - 500.0).abs() < 5.0, "{}", rec.meta.servo_hz);
    assert!(rec.cycles.len() >= 20, "{} cycles", rec.cycles.len());
    // The units as every writer notes them (recorder::note_units).
    let units = recorder::noted_units(&rec.meta.source).expect("units noted");
    assert_eq!(units.name(), "deg");
    // The recording is in counts: the default motion moves channel 1 at 700 counts/s.
    let v = rec.cycles.last().unwrap().v_est.unwrap();
    assert!((v - 700.0).abs() < 50.0, "v_est {v}");

    tmux.keys("Space");
    tmux.wait_for("pause", |s| s.contains("PAUSED"));
    // Kept for a look: the PNG of this run.
    if let Ok(dir) = std::env::var("STAMPD_SCOPE_PNG") {
        std::fs::copy(&png, dir).unwrap();
    }
    tmux.keys("q");
    let deadline = Instant::now() + Duration::from_secs(10);
    while tmux.alive() {
        assert!(Instant::now() < deadline, "q did not quit:\n{}", tmux.screen());
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_bad_trigger_flag_is_named() {
    let out = Command::new(stampctl()).args(["scope", "--trigger-flag", "NOPE"]).output().unwrap();
    testkit::assert_failure_says(&out, "--trigger-flag: `NOPE` is not one of");
}

#[test]
fn status_watch_refreshes_one_screen_in_human_units() {
    let sb = Sandbox::new("watch");
    let _d = start_in_units(&sb, "mm", 0.01);
    let command = format!(
        "{} status --prefix {} --ipc-root {} --watch 0.2",
        stampctl().display(),
        sb.prefix,
        sb.root().display()
    );
    let tmux = Tmux::start(format!("stampd-watch-{}", std::process::id()), &command);
    let cycle_of = |s: &str| -> Option<u64> {
        let rest = s.split("  cycle ").nth(1)?;
        rest.split_whitespace().next()?.parse().ok()
    };
    let first = tmux.wait_for("a summary", |s| {
        s.contains("wake-up latency   min") && s.contains(" µs") && cycle_of(s).is_some()
    });
    assert!(first.contains(" mm   velocity "), "{first}");
    assert!(first.contains(" mm/s "), "{first}");
    // One screen: the header once, however many refreshes went by.
    let c1 = cycle_of(&first).unwrap();
    let later = tmux.wait_for("a refresh", |s| cycle_of(s).is_some_and(|c| c > c1));
    assert_eq!(later.matches("stampd on `").count(), 1, "{later}");
    tmux.keys("C-c");
    let deadline = Instant::now() + Duration::from_secs(10);
    while tmux.alive() {
        assert!(Instant::now() < deadline, "Ctrl-C did not end it");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Whether `screen` (captured with its escape sequences) sets a foreground colour.
fn has_colour(screen: &str) -> bool {
    screen.split("\x1b[").skip(1).any(|seq| {
        let params = seq.split('m').next().unwrap_or("");
        params.split(';').any(|p| matches!(p.parse::<u32>(), Ok(30..=38 | 90..=97)))
    })
}

/// Colours only on a terminal, and not with NO_COLOR (no-color.org): the scope's traces
/// and the daemon's log, each run in tmux with and without it.
#[test]
fn the_scope_and_the_daemon_log_colour_a_terminal_unless_no_color() {
    let sb = Sandbox::new("no-color");
    let config = sb.config("stampd.toml", "[device]\nbackend = \"sim\"\n");
    let _d = Daemon::start(&sb, &config);
    for no_color in [false, true] {
        let env = if no_color { "NO_COLOR=1 " } else { "" };
        let scope = format!(
            "{env}{} scope --prefix {} --ipc-root {} --out {} --window 1",
            stampctl().display(),
            sb.prefix,
            sb.root().display(),
            sb.path("snap").display()
        );
        let tmux = Tmux::start(format!("stampd-nocolor-{}-{no_color}", std::process::id()), &scope);
        tmux.wait_for("traces", |s| s.contains("velocity (") && s.contains("now "));
        let screen = tmux.screen_escaped();
        assert_eq!(has_colour(&screen), !no_color, "NO_COLOR {no_color}:\n{screen:?}");
        tmux.keys("q");
        // Let the scope end by itself: killed by the tmux server instead, it leaves a dead
        // iceoryx2 node, whose clean-up by the next daemon prints iceoryx2's own warning
        // (coloured by iceoryx2's logger whatever NO_COLOR says).
        let deadline = Instant::now() + Duration::from_secs(10);
        while tmux.alive() {
            assert!(Instant::now() < deadline, "q did not end the scope");
            std::thread::sleep(Duration::from_millis(100));
        }
        drop(tmux);

        // A second daemon on its own prefix, in the terminal, stopping after 20 cycles.
        let log_config =
            sb.config("log.toml", "[device]\nbackend = \"virtual\"\n[loop]\nmax_cycles = 20\n");
        let daemon = format!(
            "{env}{} -c {} --no-rt --prefix {}-log-{no_color}; sleep 30",
            crate::harness::stampd().display(),
            log_config.display(),
            sb.prefix
        );
        let tmux =
            Tmux::start(format!("stampd-nocolor-log-{}-{no_color}", std::process::id()), &daemon);
        let screen = tmux.wait_for("the daemon's log", |s| s.contains("INFO"));
        let escaped = tmux.screen_escaped();
        assert_eq!(has_colour(&escaped), !no_color, "NO_COLOR {no_color}:\n{screen}\n{escaped:?}");
    }
}
