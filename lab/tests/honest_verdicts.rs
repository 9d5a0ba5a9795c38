//! Honest verdicts: a noise floor never above the residual, implausible parameters marked,
//! and an effect the library does not have reported as such, with where the residual lives.

mod common;

use std::path::{Path, PathBuf};

use lab::Model;
use recording::{CycleColumns, Recording, RecordingWriter};

/// A copy of recording `src` whose channel-1 stamps are moved by `shift(t, v)` seconds
/// (`t` the stamp's time in seconds, `v` the local edge rate, counts/s), with the cycle
/// counts following the moved stamps.
fn shifted(src: &Path, dir: &Path, name: &str, shift: impl Fn(f64, f64) -> f64) -> PathBuf {
    let rec = Recording::read(src).unwrap();
    let clock = rec.meta.clock_hz;
    let ch1: Vec<usize> = (0..rec.edges.len())
        .filter(|i| rec.edges[*i].ch == 1)
        .collect();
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
    edges.sort_by_key(|e| e.t);
    let out = dir.join(name);
    let columns = CycleColumns {
        ch2: true,
        u: rec.cycles.iter().any(|c| c.u.is_some()),
        ..CycleColumns::NONE
    };
    let mut w = RecordingWriter::create(&out, &rec.meta, columns).unwrap();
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
    out
}

#[test]
fn a_vibration_the_library_lacks_gets_no_confident_candidate_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = common::record(
        &common::scenario(common::PROFILE, "", ""),
        tmp.path(),
        "plain",
    );
    // The encoder's mount vibrates at 37 Hz, 0.05 counts: a reading error periodic in time,
    // not in angle, velocity or anything the library's effects follow.
    let rec = shifted(&plain, tmp.path(), "vibration", |t, v| {
        if v > 0.0 {
            -0.05 * (std::f64::consts::TAU * 37.0 * t).sin() / v
        } else {
            0.0
        }
    });
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    assert_eq!(d.outcome, "unexplained", "{}", d.text());
    assert!(
        d.verdict
            .starts_with("no effect in the library explains it"),
        "{}",
        d.verdict
    );
    assert!(d.rms_left > 2.0 * d.noise_floor, "{}", d.text());
    let first = &d.left_structure[0];
    assert_eq!(first.axis, "time (periodic)", "{:?}", d.left_structure);
    assert!(first.detail.starts_with("37."), "{}", first.detail);
    assert!(d.verdict.contains("time (periodic)"), "{}", d.verdict);
}

#[test]
fn the_noise_floor_never_exceeds_the_residual() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.quadrature]\nphase_error_deg = 12.0\nduty_a = 0.48\n";
    let rec = common::record(
        &common::scenario(common::PROFILE, ch1, ""),
        tmp.path(),
        "quad",
    );
    let (_, data) = lab::open(&rec).unwrap();
    let ideal = Model::default();
    let c = lab::compare(&data, &ideal);
    assert!(
        c.noise_floor <= c.rms,
        "floor {} rms {}",
        c.noise_floor,
        c.rms
    );
    // Neighbouring residuals alternate with the quadrature pattern: differences of
    // neighbours alone would put the floor above the residual. Same-class differences see
    // only the noise.
    assert!(
        c.noise_floor < 0.2 * c.rms,
        "floor {} rms {}",
        c.noise_floor,
        c.rms
    );
    let d = lab::diagnose(&data, &ideal);
    assert!(d.noise_floor <= d.rms_left, "{}", d.text());
    assert_eq!(d.outcome, "explained", "{}", d.text());
    assert_eq!(d.candidates[0].effect, "quadrature_phase");
    assert!(d.noise_floor_method.contains("count mod 4"));
}

#[test]
fn a_lead_is_marked_implausible_and_says_what_it_would_mean() {
    let tmp = tempfile::tempdir().unwrap();
    let plain = common::record(
        &common::scenario(common::PROFILE, "", ""),
        tmp.path(),
        "plain",
    );
    // Stamps 20 µs early: no signal path does that.
    let rec = shifted(&plain, tmp.path(), "early", |_, _| -20e-6);
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    let first = &d.candidates[0];
    assert_eq!(first.effect, "delay", "{}", d.text());
    let seconds = first.params["seconds"].as_f64().unwrap();
    assert!((seconds + 20e-6).abs() < 2e-6, "delay {seconds}");
    let why = first.implausible.as_deref().unwrap_or_default();
    assert!(why.contains("is a lead"), "{why}");
    assert!(why.contains("viscous load"), "{why}");
    assert_ne!(d.outcome, "explained", "{}", d.text());
    assert!(d.verdict.contains("implausible"), "{}", d.verdict);
}
