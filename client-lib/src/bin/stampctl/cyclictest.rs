//! rt-tests' `cyclictest`, run beside a latency run at the same interval and priority: the
//! machine's own wake-up floor, to judge the daemon's jitter against.

use std::process::{Child, Command, Stdio};

use anyhow::Context;

/// A running cyclictest.
#[derive(Debug)]
pub struct Cyclictest {
    child: Child,
}

/// cyclictest's result, µs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    /// Smallest latency.
    pub min_us: f64,
    /// Mean latency.
    pub avg_us: f64,
    /// Largest latency.
    pub max_us: f64,
}

impl Cyclictest {
    /// Starts `cyclictest` for `loops` wake-ups every `interval_us` at `priority`; `None`
    /// when it is not installed.
    pub fn start(interval_us: u64, priority: u8, loops: u64) -> anyhow::Result<Option<Self>> {
        let mut cmd = Command::new("cyclictest");
        cmd.args(["-q", "-m"])
            .arg(format!("-i{interval_us}"))
            .arg(format!("-p{priority}"))
            .arg(format!("-l{loops}"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        match cmd.spawn() {
            Ok(child) => Ok(Some(Cyclictest { child })),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e).context("starting cyclictest"),
        }
    }

    /// Waits for it and parses its summary line (`... Min: a Act: b Avg: c Max: d`).
    pub fn finish(self) -> anyhow::Result<Floor> {
        let out = self
            .child
            .wait_with_output()
            .context("waiting for cyclictest")?;
        let text = String::from_utf8_lossy(&out.stdout);
        if !out.status.success() {
            anyhow::bail!(
                "cyclictest failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        parse(&text).with_context(|| format!("cyclictest printed no summary line: {text:?}"))
    }
}

/// The first thread's summary line of cyclictest's output.
pub fn parse(text: &str) -> Option<Floor> {
    let line = text
        .lines()
        .find(|l| l.contains("Min:") && l.contains("Max:"))?;
    let field = |name: &str| -> Option<f64> {
        let rest = line.split(name).nth(1)?;
        rest.split_whitespace().next()?.parse().ok()
    };
    Some(Floor {
        min_us: field("Min:")?,
        avg_us: field("Avg:")?,
        max_us: field("Max:")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_summary_line() {
        let out =
            "T: 0 ( 1234) P:80 I:1000 C:   1000 Min:      3 Act:    5 Avg:    4 Max:      21\n";
        let f = parse(out).unwrap();
        assert_eq!((f.min_us, f.avg_us, f.max_us), (3.0, 4.0, 21.0));
        assert!(parse("nothing here").is_none());
    }
}
