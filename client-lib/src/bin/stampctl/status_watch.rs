//! `stampctl status --watch`: one screen, refreshed, in human units (µs, s, the daemon's
//! units), until SIGINT. The screen is cleared only on a terminal; into a pipe each refresh
//! is a new block.

use std::io::{IsTerminal, Write};
use std::time::Duration;

use shm_schema::{EstimateSample, Stats, Units, FLAG_NAMES};
use stampd_client::{ClientError, ClientRole};

use crate::connect::Connect;
use crate::signals;

/// Refreshes every `every` until SIGINT or SIGTERM.
pub fn run(connect: &Connect, every: Duration) -> anyhow::Result<()> {
    signals::install()?;
    let mut client = connect.open(ClientRole::default())?;
    let terminal = std::io::stdout().is_terminal();
    let mut latest: Option<EstimateSample> = None;
    while !signals::stopping() {
        match client.wait(every, stampd_client::WaitMode::Event) {
            Ok(e) => latest = Some(e),
            Err(ClientError::Timeout) | Err(ClientError::Ipc(_)) => (),
            Err(ClientError::DaemonGone) => latest = None,
            Err(e) => return Err(e.into()),
        }
        let stats = client.stats()?;
        let units = client.units()?;
        let screen = summary(&connect.prefix, latest.as_ref(), stats.as_ref(), &units);
        let mut out = std::io::stdout().lock();
        if terminal {
            write!(out, "\x1b[H\x1b[2J")?; // home, clear
        }
        writeln!(out, "{screen}")?;
        out.flush()?;
        std::thread::sleep(every);
    }
    Ok(())
}

/// The screen's text.
fn summary(prefix: &str, e: Option<&EstimateSample>, s: Option<&Stats>, u: &Units) -> String {
    let mut lines = vec![format!("stampd on `{prefix}` (refreshing; Ctrl-C ends)")];
    match s {
        Some(s) => {
            lines.push(format!("  {}", crate::status::rate_line(s)));
            lines.push(format!(
                "  wake-up latency   min {:.1} µs   mean {:.1} µs   max {:.1} µs",
                s.wake_latency_min_ns as f64 / 1e3,
                s.wake_latency_mean_ns / 1e3,
                s.wake_latency_max_ns as f64 / 1e3
            ));
            lines.push(format!("  {}", crate::status::clients_line(s)));
            lines.push(format!("  {}", crate::status::recording_line(s)));
        }
        None => lines.push("  no statistics yet".into()),
    }
    match e {
        Some(e) => {
            let name = u.name();
            lines.push(format!(
                "  position {:.4} {name}   velocity {:.3} {name}/s   command {:.3} V",
                u.position(e.position),
                u.rate(e.velocity),
                e.command_volts
            ));
            let flags: Vec<&str> =
                FLAG_NAMES.iter().filter(|(bit, _)| e.flags & bit != 0).map(|(_, n)| *n).collect();
            lines.push(format!(
                "  cycle {}   flags {}",
                e.cycle,
                if flags.is_empty() { "none".into() } else { flags.join(",") }
            ));
        }
        None => lines.push("  no estimate (the daemon may be gone)".into()),
    }
    lines.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_is_in_microseconds_and_the_users_units() {
        let stats = Stats {
            rate_hz: 1000.0,
            wake_latency_min_ns: 1500,
            wake_latency_mean_ns: 63715.0,
            wake_latency_max_ns: 2_000_000,
            ..Stats::default()
        };
        let e = EstimateSample { position: 400.0, velocity: 100.0, ..EstimateSample::default() };
        let mm = Units::new("mm", 0.01, 1.0).unwrap();
        let text = summary("p", Some(&e), Some(&stats), &mm);
        assert!(text.contains("mean 63.7 µs"), "{text}");
        assert!(text.contains("max 2000.0 µs"), "{text}");
        assert!(text.contains("position 5.0000 mm"), "{text}");
        assert!(text.contains("velocity 1.000 mm/s"), "{text}");
        assert!(text.contains("recording: off"), "{text}");
    }
}
