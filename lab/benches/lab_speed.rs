//! Speed of `stamp-lab compare` and `diagnose` on a 60 s recording at 10 kHz (600,000 cycles,
//! about 76,000 channel-1 and 3.8 million channel-2 transitions), reading included; and of
//! `diagnose` where it escalates to the driven load's equation of motion (2 s at 1 kHz of play
//! crossed on the load's inertia: the hidden-effects backlash case, seed 7, motion 0), where it
//! also identifies the play from the recording alone. `diagnose` is what `stamp-lab diagnose`
//! runs: [`lab::diagnose_recording`].
//!
//! `cargo bench -p lab --bench lab_speed`; the figures are in `lab/README.md`.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

fn record(dir: &Path) -> Result<std::path::PathBuf, Box<dyn std::error::Error>> {
    let out = dir.join("long");
    let scenario = hw_sim::Scenario::load(&testkit::scenario("tests/lab-speed-minute"), &[])?;
    hw_sim::record(&scenario, &out, &mut |_, _| {})?;
    Ok(out)
}

fn speed(c: &mut Criterion) {
    let Ok(tmp) = tempfile::tempdir() else { return };
    let rec = match record(tmp.path()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("cannot record the benchmark's input: {e}");
            return;
        }
    };
    let ideal = lab::Model::default();
    let mut g = c.benchmark_group("60 s at 10 kHz");
    g.sample_size(10);
    g.bench_function("read + compare + diagnose", |b| {
        b.iter(|| {
            let Ok((recording, data)) = lab::open(&rec) else {
                return;
            };
            let c = lab::compare(&data, &ideal);
            let d = lab::diagnose_recording(&recording, &data, &ideal);
            std::hint::black_box((c.rms, d.candidates.len()));
        })
    });
    if let Ok((recording, data)) = lab::open(&rec) {
        g.bench_function("compare + diagnose (prepared)", |b| {
            b.iter(|| {
                let c = lab::compare(&data, &ideal);
                let d = lab::diagnose_recording(&recording, &data, &ideal);
                std::hint::black_box((c.rms, d.candidates.len()));
            })
        });
    }
    g.finish();
}

/// The backlash case of `lab/tests/suite/hidden_effects.rs` (seed 7, motion 0).
const BACKLASH: &str = include_str!("backlash.toml");

fn escalated(c: &mut Criterion) {
    let Ok(tmp) = tempfile::tempdir() else { return };
    let out = tmp.path().join("backlash");
    let recorded = hw_sim::Scenario::parse(BACKLASH, "backlash", &[])
        .map_err(|e| e.to_string())
        .and_then(|s| hw_sim::record(&s, &out, &mut |_, _| {}).map_err(|e| e.to_string()));
    if let Err(e) = recorded {
        eprintln!("cannot record the benchmark's input: {e}");
        return;
    }
    let Ok((recording, data)) = lab::open(&out) else { return };
    let ideal = lab::Model::default();
    let mut g = c.benchmark_group("2 s at 1 kHz, backlash");
    g.sample_size(10);
    g.bench_function("diagnose (escalates to the driven load)", |b| {
        b.iter(|| {
            let d = lab::diagnose_recording(&recording, &data, &ideal);
            std::hint::black_box(d.candidates.first().map(|c| c.effect));
        })
    });
    g.finish();
}

criterion_group!(benches, speed, escalated);
criterion_main!(benches);
