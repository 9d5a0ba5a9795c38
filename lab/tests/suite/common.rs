//! Recordings for the tests, made by hw-sim's library: short runs with edge jitter and the
//! reference's own quantization (a 5000-line channel 2), so that nothing is exact.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use recording::{Cycle, EdgeRow, Recording};

/// A plain 2 s run at 20 rad/s (about 6 revolutions) with 100 ns jitter on both channels;
/// `extra_ch1` is appended to channel 1's table, `extra` to the file.
pub fn scenario(plant: &str, extra_ch1: &str, extra: &str) -> String {
    scenario_with(plant, extra_ch1, extra, 7, 2.0)
}

/// [`scenario`] with the simulator's `seed` and the recording's `duration` (s): 100 ns of
/// edge jitter on channel 1 (100 lines), 20 ns on the reference (5000 lines).
pub fn scenario_with(
    plant: &str,
    extra_ch1: &str,
    extra: &str,
    seed: u64,
    duration: f64,
) -> String {
    format!(
        r#"
servo_hz = 1000.0
duration = {duration:?}
seed = {seed}
{plant}

[encoders.ch1]
lines = 100
mount = "motor"
{extra_ch1}

[encoders.ch1.jitter]
sigma = 100e-9

[encoders.ch2]
lines = 5000
mount = "load"

[encoders.ch2.jitter]
sigma = 20e-9
{extra}
"#
    )
}

/// Constant 20 rad/s with a 10 rad/s, 2 Hz velocity swing (so velocity-dependent effects
/// are visible).
pub const PROFILE: &str = r#"
[plant]
kind = "profile"

[plant.profile]
velocity = 20.0

[[plant.profile.sine]]
velocity_amplitude = 10.0
frequency = 2.0
"#;

/// A `[plant]` of kind "profile": constant `velocity`, rad/s, plus one sine per
/// `(velocity amplitude rad/s, frequency Hz)` in `sines`.
pub fn profile(velocity: f64, sines: &[(f64, f64)]) -> String {
    let mut text =
        format!("[plant]\nkind = \"profile\"\n[plant.profile]\nvelocity = {velocity:?}\n");
    for (amplitude, frequency) in sines {
        text += &format!(
            "[[plant.profile.sine]]\nvelocity_amplitude = {amplitude:?}\nfrequency = {frequency:?}\n"
        );
    }
    text
}

/// Records the scenario `text` into `dir/name` and returns the recording's path.
pub fn record(text: &str, dir: &Path, name: &str) -> PathBuf {
    let scenario = hw_sim::Scenario::parse(text, name, &[]).unwrap();
    let out = dir.join(name);
    hw_sim::record(&scenario, &out, &mut |_, _| {}).unwrap();
    out
}

/// Recording `rec` with its channel-1 stamps `delay_s` late (as through a slow line
/// receiver), the cycle counts following the late stamps. In memory: what a copy written and
/// read back would hold (the tests' recordings have no lost rows, which a copy would move).
pub fn delayed(rec: &Recording, delay_s: f64) -> Recording {
    let ticks = (delay_s * rec.meta.clock_hz).round() as u64;
    let mut edges = rec.edges.clone();
    for e in edges.iter_mut().filter(|e| e.ch == 1) {
        e.t += ticks;
    }
    with_ch1_edges(rec, edges)
}

/// Recording `rec` with its reference counting the other way (mounted mirrored), in memory.
pub fn mirrored(rec: &Recording) -> Recording {
    let mut out = whole(rec);
    for e in out.edges.iter_mut().filter(|e| e.ch == 2) {
        e.count = -e.count;
    }
    for c in &mut out.cycles {
        c.ch2 = c.ch2.map(|x| -x);
    }
    out
}

/// Recording `rec` with its channel-1 stamps moved by `shift(t, v)` seconds (`t` the stamp's
/// time in seconds, `v` the local edge rate, counts/s), the cycle counts following the moved
/// stamps; in memory.
pub fn shifted(rec: &Recording, shift: impl Fn(f64, f64) -> f64) -> Recording {
    let clock = rec.meta.clock_hz;
    let ch1: Vec<usize> = (0..rec.edges.len()).filter(|i| rec.edges[*i].ch == 1).collect();
    let mut edges = rec.edges.clone();
    for (k, i) in ch1.iter().enumerate() {
        let (a, b) = (ch1[k.saturating_sub(1)], ch1[(k + 1).min(ch1.len() - 1)]);
        let dt = (rec.edges[b].t - rec.edges[a].t) as f64 / clock;
        let span = (k + 1).min(ch1.len() - 1) - k.saturating_sub(1);
        let v = if dt > 0.0 { span as f64 / dt } else { 0.0 };
        let t = rec.edges[*i].t as f64 / clock;
        let s = shift(t, v);
        edges[*i].t = (rec.edges[*i].t as f64 + s * clock).round().max(0.0) as u64;
    }
    with_ch1_edges(rec, edges)
}

/// A copy of `rec` (which must have no lost rows: an edited copy would move them).
fn whole(rec: &Recording) -> Recording {
    assert!(rec.gaps.is_empty() && rec.edge_gaps.is_empty(), "a recording with lost rows");
    rec.clone()
}

/// `rec` with `edges` (sorted here by time) instead of its own, the cycles' channel-1 counts
/// following the new channel-1 stamps.
fn with_ch1_edges(rec: &Recording, mut edges: Vec<EdgeRow>) -> Recording {
    assert!(rec.gaps.is_empty() && rec.edge_gaps.is_empty(), "a recording with lost rows");
    edges.sort_by_key(|e| e.t);
    let mut count = rec.cycles[0].ch1;
    let mut next = 0;
    let cycles = rec
        .cycles
        .iter()
        .map(|c| {
            while next < edges.len() && edges[next].t <= c.t {
                if edges[next].ch == 1 {
                    count = edges[next].count;
                }
                next += 1;
            }
            Cycle { ch1: count, ..*c }
        })
        .collect();
    Recording { meta: rec.meta.clone(), cycles, edges, gaps: Vec::new(), edge_gaps: Vec::new() }
}

/// Recording `rec` without its command column (as from an external drive), in memory.
pub fn without_command(rec: &Recording) -> Recording {
    let mut out = whole(rec);
    for c in &mut out.cycles {
        c.u = None;
    }
    out
}
