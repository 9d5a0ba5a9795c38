//! The verdict at the floor (issue 16, "honest verdicts"): a faint effect of the library is
//! named, not called absent from it; and a recording whose floor estimate falls below its
//! own quantization (no jitter, or a reference of channel-2 counts interpolated between
//! freezes) is held to that quantization, not to the estimate.

use crate::common;

use lab::{Data, Diagnosis, Model};

/// A jitter-free 0.3 s run at 60 rad/s swinging by 5 rad/s at 2 Hz (3.8 channel-1
/// transitions per 1 ms cycle), 100 lines on channel 1, an ideal 5000-line reference.
fn jitter_free() -> String {
    let encoders = "[encoders.ch1]\nlines = 100\nmount = \"motor\"\n\
                    [encoders.ch2]\nlines = 5000\nmount = \"load\"\n";
    let motion = common::profile(60.0, &[(5.0, 2.0)]);
    format!("servo_hz = 1000.0\nduration = 0.3\nseed = 7\n{motion}\n{encoders}")
}

/// The recording of `scenario`, read back.
fn recorded(scenario: &str) -> recording::Recording {
    let tmp = tempfile::tempdir().unwrap();
    let path = common::record(scenario, tmp.path(), "rec");
    recording::Recording::read(&path).unwrap()
}

/// `rec` without channel 2's stamps: the reference is its per-cycle counts.
fn counts_only(rec: &recording::Recording) -> recording::Recording {
    let mut out = rec.clone();
    out.edges.retain(|e| e.ch == 1);
    out
}

/// The ideal model's diagnosis of `rec`, and what one tick of the device clock is in counts
/// at the transitions' velocities (rms).
fn diagnosed(rec: &recording::Recording) -> (Data, Diagnosis, f64) {
    let data = Data::new(rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    let v = &data.edges.velocity;
    let spt = data.seconds_per_tick();
    let tick = (v.iter().map(|v| (v * spt).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    (data, d, tick)
}

/// Without jitter the stamps' ticks are the only noise, and the floor estimate from
/// neighbouring differences falls to nothing (the ticks of neighbouring transitions repeat).
/// Held to that estimate the round-off would be "clearly above"; held to the recording's
/// resolution (a tick on channel 1 and, interpolated, on the reference's two stamps around
/// it: `tick · sqrt(5/3 / 12)`) it is clean. Measured: 6.85e-5 counts left, floor 0, the
/// resolution 7.07e-5 (a tick 1.90e-4 counts). 0.19 s of CPU.
#[test]
fn a_jitter_free_recording_is_held_to_its_ticks_not_to_a_floor_of_nothing() {
    let (data, d, tick) = diagnosed(&recorded(&jitter_free()));
    assert_eq!(data.reference, lab::ReferenceKind::Stamps);
    eprintln!("left {:.3e}, floor {:.3e}, tick {tick:.3e}", d.rms_left, d.noise_floor);
    let resolution = tick * (5.0 / 3.0 / 12.0f64).sqrt();
    assert!(d.noise_floor < d.rms_left / 2.0, "{}", d.text());
    assert!(
        (d.rms_left - resolution).abs() < 0.15 * resolution,
        "resolution {resolution}\n{}",
        d.text()
    );
    assert_eq!(d.outcome, "clean", "{}", d.text());
}

/// A reference of channel-2 counts is quantized to a reference count (0.02 channel-1
/// counts), interpolated between freezes: its error is the same straight line for the
/// transitions of one cycle, so neighbouring differences see little of it. The residual is
/// that quantization, `sqrt((tick² + 2/3 · 0.02²) / 12)` = 4.7e-3 counts, 3.5x the floor
/// estimate: it reads clean because the verdict holds it to the resolution. Measured: 4.66e-3
/// left (the resolution 4.72e-3), floor 1.35e-3. 0.16 s of CPU.
#[test]
fn a_reference_of_counts_is_held_to_its_quantization() {
    let (data, d, tick) = diagnosed(&counts_only(&recorded(&jitter_free())));
    assert_eq!(data.reference, lab::ReferenceKind::Counts);
    eprintln!("left {:.3e}, floor {:.3e}, tick {tick:.3e}", d.rms_left, d.noise_floor);
    let step = data.reference_step;
    assert!((step - 0.02).abs() < 1e-12, "{step}");
    let resolution = ((tick * tick + 2.0 / 3.0 * step * step) / 12.0).sqrt();
    assert!(
        (d.rms_left - resolution).abs() < 0.05 * resolution,
        "resolution {resolution}\n{}",
        d.text()
    );
    assert!(d.noise_floor < d.rms_left / 2.0, "{}", d.text());
    assert!(d.candidates.is_empty(), "{}", d.text());
    assert_eq!(d.outcome, "clean", "{}", d.text());
}

/// An eccentricity of 7e-4 counts (5e-4 rms) with the usual jitter: what is left is 3.7x the
/// floor, and eccentricity explains 92 % of it beyond fitting noise but under the 1e-3
/// counts an effect must explain to be proposed. The verdict names it ("faint"); it used to
/// say "no effect in the library explains it". Measured: 5.2e-4 left, floor 1.4e-4;
/// eccentricity 92.1 %, line_errors 72.9 %. 0.29 s of CPU.
#[test]
fn a_faint_effect_of_the_library_is_named_not_called_absent() {
    let text = common::scenario_with(
        common::PROFILE,
        "[encoders.ch1.eccentricity]\namplitude = 7e-4\nphase = 0.7\n",
        "",
        7,
        1.0,
    );
    let (_, d, _) = diagnosed(&recorded(&text));
    eprintln!("{}", d.text());
    assert!(d.candidates.is_empty(), "{}", d.text());
    assert!(d.rms_left < lab::MIN_RMS && d.rms_left > 2.0 * d.noise_floor, "{}", d.text());
    assert_eq!(d.outcome, "faint", "{}", d.text());
    assert!(!d.verdict.contains("no effect in the library"), "{}", d.verdict);
    assert!(d.verdict.contains("eccentricity ("), "{}", d.verdict);
    assert!(d.left_structure.iter().any(|p| p.axis == "angle"), "{:?}", d.left_structure);
}

/// The 37 Hz mount vibration of `hidden_effects` at 7e-4 counts: the shift, seconds, of a
/// stamp at time `t` and edge rate `v` (`common::shifted`).
fn faint_vibration(t: f64, v: f64) -> f64 {
    if v > 0.0 {
        -7e-4 * (std::f64::consts::TAU * 37.0 * t).sin() / v
    } else {
        0.0
    }
}

/// A faint eccentricity (3e-4 counts) under the faint vibration: the eccentricity gains
/// beyond fitting noise but explains only part of what is left, so the verdict says that no
/// effect of the library explains most of it, and names the one that explains a part.
/// Measured: 5.6e-4 left, floor 1.7e-4, eccentricity 14.9 %, 75 % of what is left periodic
/// at 37.1 Hz. 0.4 s of CPU.
#[test]
fn a_faint_effect_under_an_unknown_one_is_named_as_a_part() {
    let text = common::scenario_with(
        common::PROFILE,
        "[encoders.ch1.eccentricity]\namplitude = 3e-4\nphase = 0.7\n",
        "",
        7,
        1.0,
    );
    let (_, d, _) = diagnosed(&common::shifted(&recorded(&text), faint_vibration));
    eprintln!("{}", d.text());
    assert!(d.candidates.is_empty(), "{}", d.text());
    assert_eq!(d.outcome, "unexplained", "{}", d.text());
    assert!(
        d.verdict.starts_with("no effect in the library explains most of it: "),
        "{}",
        d.verdict
    );
    assert!(d.verdict.contains("eccentricity ("), "{}", d.verdict);
}

/// Where channel 2 is silent across a transition (the body it measures stood or turned
/// within a count) the reference there is channel 2's straight line across the silence and
/// is known only within that count (`lab::Edges::slack`): what the residual holds within it
/// is set aside, what lies beyond is kept. The jitter-free recording's reference moved, at 10
/// transitions, 0.008 counts off the truth inside a count of ±0.01 (what a line across a
/// standstill does): "clean", the 10 set aside; without their slack not clean (the 0.008 is
/// 7.6e-4 counts rms over the recording, 10x its resolution). Moved 0.05 (beyond the count),
/// 0.04 of it is kept: not clean. 0.3 s of CPU.
#[test]
fn a_reference_interpolated_across_a_silence_is_known_only_within_its_count() {
    let data = Data::new(&recorded(&jitter_free())).unwrap();
    assert!(!data.edges.has_unresolved(), "a moving rigid shaft: channel 2 never silent");
    let moved = |off: f64, slack: bool| {
        let mut d = data.clone();
        let at = d.edges.len() / 2..d.edges.len() / 2 + 10;
        d.edges.slack = vec![None; d.edges.len()];
        for i in at {
            d.edges.reference[i] += off;
            d.edges.slack[i] = slack.then_some([-0.01, 0.01]);
        }
        lab::diagnose(&d, &Model::default())
    };
    let within = moved(0.008, true);
    eprintln!("{}", within.text());
    assert_eq!(within.outcome, "clean", "{}", within.text());
    let u = within.unresolved.expect("reported");
    assert_eq!((u.transitions, u.set_aside), (10, 10), "{u:?}");
    assert!(within.text().contains("reference unresolved at 10 transitions"), "{}", within.text());
    let unmarked = moved(0.008, false);
    assert_ne!(unmarked.outcome, "clean", "{}", unmarked.text());
    assert!(unmarked.unresolved.is_none());
    let beyond = moved(0.05, true);
    assert_ne!(beyond.outcome, "clean", "{}", beyond.text());
    assert!(beyond.rms_left > 0.03 * (10.0 / data.edges.len() as f64).sqrt(), "{}", beyond.text());
    assert_eq!(beyond.unresolved.map(|u| u.set_aside), Some(0));
}
