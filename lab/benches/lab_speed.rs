//! Speed of `stamp-lab compare` and `diagnose` on a 60 s recording at 10 kHz (600,000 cycles,
//! about 76,000 channel-1 and 3.8 million channel-2 transitions), reading included.
//!
//! `cargo bench -p lab --bench lab_speed`; the figure is in `lab/README.md`.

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
            let Ok((_, data)) = lab::open(&rec) else {
                return;
            };
            let c = lab::compare(&data, &ideal);
            let d = lab::diagnose(&data, &ideal);
            std::hint::black_box((c.rms, d.candidates.len()));
        })
    });
    if let Ok((_, data)) = lab::open(&rec) {
        g.bench_function("compare + diagnose (prepared)", |b| {
            b.iter(|| {
                let c = lab::compare(&data, &ideal);
                let d = lab::diagnose(&data, &ideal);
                std::hint::black_box((c.rms, d.candidates.len()));
            })
        });
    }
    g.finish();
}

criterion_group!(benches, speed);
criterion_main!(benches);
