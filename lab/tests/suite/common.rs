//! Recordings for the tests, made by hw-sim's library: short runs with edge jitter and the
//! reference's own quantization (a 5000-line channel 2), so that nothing is exact.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use recording::{CycleColumns, EdgeRow, Recording, RecordingWriter};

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

/// Records the scenario `text` into `dir/name` and returns the recording's path.
pub fn record(text: &str, dir: &Path, name: &str) -> PathBuf {
    let scenario = hw_sim::Scenario::parse(text, name, &[]).unwrap();
    let out = dir.join(name);
    hw_sim::record(&scenario, &out, &mut |_, _| {}).unwrap();
    out
}

/// A copy of recording `src` whose channel-1 stamps come `delay_s` late (as through a slow
/// line receiver), with the cycle counts following the late stamps.
pub fn delayed(src: &Path, dir: &Path, name: &str, delay_s: f64) -> PathBuf {
    let rec = Recording::read(src).unwrap();
    let ticks = (delay_s * rec.meta.clock_hz).round() as u64;
    let mut edges = rec.edges.clone();
    for e in edges.iter_mut().filter(|e| e.ch == 1) {
        e.t += ticks;
    }
    with_ch1_edges(&rec, edges, &dir.join(name))
}

/// A copy of recording `src` whose reference counts the other way (mounted mirrored).
pub fn mirrored(src: &Path, dir: &Path, name: &str) -> PathBuf {
    let rec = Recording::read(src).unwrap();
    let out = dir.join(name);
    let mut w = copy_writer(&rec, &out);
    for e in &rec.edges {
        let mut e = *e;
        if e.ch == 2 {
            e.count = -e.count;
        }
        w.write_edge(e).unwrap();
    }
    for c in &rec.cycles {
        let mut c = *c;
        c.ch2 = c.ch2.map(|x| -x);
        w.write_cycle(c).unwrap();
    }
    w.finish().unwrap();
    out
}

/// A copy of recording `src` whose channel-1 stamps are moved by `shift(t, v)` seconds
/// (`t` the stamp's time in seconds, `v` the local edge rate, counts/s), with the cycle
/// counts following the moved stamps.
pub fn shifted(src: &Path, dir: &Path, name: &str, shift: impl Fn(f64, f64) -> f64) -> PathBuf {
    let rec = Recording::read(src).unwrap();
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
    with_ch1_edges(&rec, edges, &dir.join(name))
}

/// A writer of a copy of `rec` at `out`: channel 2 and the command column as in `rec`.
fn copy_writer(rec: &Recording, out: &Path) -> RecordingWriter {
    let columns = CycleColumns {
        ch2: true,
        u: rec.cycles.iter().any(|c| c.u.is_some()),
        ..CycleColumns::NONE
    };
    RecordingWriter::create(out, &rec.meta, columns).unwrap()
}

/// Writes a copy of `rec` at `out` with `edges` (sorted here by time) instead of its own, the
/// cycles' channel-1 counts following the new channel-1 stamps.
fn with_ch1_edges(rec: &Recording, mut edges: Vec<EdgeRow>, out: &Path) -> PathBuf {
    edges.sort_by_key(|e| e.t);
    let mut w = copy_writer(rec, out);
    let mut count = rec.cycles[0].ch1;
    let mut next = 0;
    for c in &rec.cycles {
        while next < edges.len() && edges[next].t <= c.t {
            if edges[next].ch == 1 {
                count = edges[next].count;
            }
            w.write_edge(edges[next]).unwrap();
            next += 1;
        }
        let mut c2 = *c;
        c2.ch1 = count;
        w.write_cycle(c2).unwrap();
    }
    while next < edges.len() {
        w.write_edge(edges[next]).unwrap();
        next += 1;
    }
    w.finish().unwrap();
    out.to_path_buf()
}

/// A copy of recording `src` without its command column (as from an external drive).
pub fn without_command(src: &Path, dir: &Path, name: &str) -> PathBuf {
    let rec = Recording::read(src).unwrap();
    let out = dir.join(name);
    let columns = CycleColumns { ch2: true, ..CycleColumns::NONE };
    let mut w = RecordingWriter::create(&out, &rec.meta, columns).unwrap();
    for e in &rec.edges {
        w.write_edge(*e).unwrap();
    }
    for c in &rec.cycles {
        let mut c = *c;
        c.u = None;
        w.write_cycle(c).unwrap();
    }
    w.finish().unwrap();
    out
}
