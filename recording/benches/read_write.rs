//! Reading and writing a long recording: 600,000 cycles (10 minutes at 1 kHz, every optional
//! column) and 1.2 million edges on two channels.
//! Run with `cargo bench -p recording`.

use std::error::Error;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::Criterion;
use recording::{
    Channel1Meta, Channel2Meta, Cycle, CycleColumns, EdgeRow, Meta, Recording, RecordingError,
    RecordingWriter, SourceKind,
};

/// Ticks per cycle at 20 MHz and 1 kHz.
const PERIOD: u64 = 20_000;

fn meta() -> Meta {
    let mut m =
        Meta::new(20e6, 1000.0, Channel1Meta { counts_per_rev: 400, skip: 0 }, SourceKind::HwSim);
    m.ch2 = Some(Channel2Meta { counts_per_rev: 20_000, all_edges: false });
    m
}

/// A shaft going back and forth, reversing every 1000 cycles: one ch1 and one ch2 edge per
/// cycle, so 1.2 M edge rows.
fn write(dir: &Path, cycles: u64) -> Result<(), RecordingError> {
    let mut w = RecordingWriter::create(dir, &meta(), CycleColumns::ALL)?;
    let mut count = 0i64;
    for k in 0..cycles {
        let t = k * PERIOD;
        let up = (k / 1000) % 2 == 0;
        count += if up { 1 } else { -1 };
        w.write_edge(EdgeRow { t: t + 7, ch: 1, count, gap: false })?;
        w.write_edge(EdgeRow { t: t + 11, ch: 2, count: count * 50, gap: false })?;
        let x = count as f64 + 0.123_456_789;
        w.write_cycle(Cycle {
            cycle: k,
            t: t + PERIOD - 1,
            ch1: count,
            ch2: Some(count * 50),
            u: Some(0.001 * (k % 1000) as f64 - 0.5),
            x_est: Some(x),
            v_est: Some(x * 1000.0 / 3.0),
            a_est: Some(-x / 7.0),
            flags: Some((k % 4) as u32),
            lost: None,
        })?;
    }
    w.finish()
}

fn main() -> Result<(), Box<dyn Error>> {
    // `cargo bench` passes --bench; `cargo test --benches` does not and only smoke-tests.
    let cycles = if std::env::args().any(|a| a == "--bench") { 600_000 } else { 1_000 };
    let tmp = tempfile::tempdir()?;
    let dir = tmp.path().join("long");
    write(&dir, cycles)?;
    let rec = Recording::read(&dir)?;
    println!("{} cycles, {} edges", rec.cycles.len(), rec.edges.len());

    let mut c = Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .configure_from_args();
    c.bench_function("read 600k cycles + 1.2M edges", |b| {
        b.iter(|| black_box(Recording::read(black_box(&dir)).map(|r| r.cycles.len())))
    });
    let mut n = 0u32;
    c.bench_function("write 600k cycles + 1.2M edges", |b| {
        b.iter(|| {
            n += 1;
            let d = tmp.path().join(format!("w{n}"));
            let r = write(&d, cycles);
            let _ = std::fs::remove_dir_all(&d);
            black_box(r.is_ok())
        })
    });
    c.final_summary();
    Ok(())
}
