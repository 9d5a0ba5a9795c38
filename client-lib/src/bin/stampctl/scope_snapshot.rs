//! The scope's snapshot: what it holds, as a recording (cycles only; the estimates are in
//! counts, as the format wants) and as a PNG of the shown traces.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use recording::{Channel1Meta, Cycle, CycleColumns, Meta, RecordingWriter, SourceKind};
use shm_schema::Units;

use crate::scope_traces::{y_range, Traces, TRACES};

/// Writes `<base>.N/` (a recording) and `<base>.N.png`, N the first free number; returns
/// the PNG's path.
pub fn write(base: &Path, traces: &Traces, units: &Units) -> anyhow::Result<PathBuf> {
    let (dir, png) = (1..)
        .map(|n| {
            (
                PathBuf::from(format!("{}.{n}", base.display())),
                PathBuf::from(format!("{}.{n}.png", base.display())),
            )
        })
        .find(|(d, p)| !d.exists() && !p.exists())
        .ok_or_else(|| anyhow::anyhow!("no free snapshot name"))?;
    write_recording(&dir, traces, units)?;
    write_png(&png, traces, units)?;
    Ok(png)
}

fn write_recording(dir: &Path, traces: &Traces, units: &Units) -> anyhow::Result<()> {
    let clock_hz = 20e6;
    let mut meta = Meta::new(
        clock_hz,
        1000.0,
        Channel1Meta {
            counts_per_rev: 400,
            skip: 0,
        },
        SourceKind::Stampd,
    );
    let extra = &mut meta.source.extra;
    extra.insert("writer".into(), "stampctl scope".into());
    // The scale the scope showed (the recording itself is in counts).
    extra.insert("units_name".into(), units.name().into());
    extra.insert("units_per_count".into(), units.per_count.into());
    extra.insert("units_offset".into(), units.offset.into());
    let columns = CycleColumns {
        u: true,
        estimates: true,
        flags: true,
        ..CycleColumns::NONE
    };
    let mut w = RecordingWriter::create(dir, &meta, columns)?;
    for (k, p) in traces.all().enumerate() {
        let counts = units.counts(p.position);
        w.write_cycle(Cycle {
            cycle: k as u64,
            t: (p.t * clock_hz).round() as u64,
            ch1: counts.round() as i64,
            u: Some(p.command),
            x_est: Some(counts),
            v_est: Some(p.velocity / units.per_count),
            flags: Some(p.flags),
            ..Cycle::default()
        })?;
    }
    w.finish()?;
    Ok(())
}

fn write_png(path: &Path, traces: &Traces, units: &Units) -> anyhow::Result<()> {
    let (from, to, shown) = traces.visible_span();
    let root = BitMapBackend::new(path, (1200, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let panels = root.split_evenly((4, 1));
    let u = units.name();
    let titles = [
        format!("{} ({u})", TRACES[0]),
        format!("{} ({u}/s)", TRACES[1]),
        format!("{} (V)", TRACES[2]),
        format!("{} (µs)", TRACES[3]),
    ];
    for (k, area) in panels.iter().enumerate() {
        let values: Vec<(f64, f64)> = shown.iter().map(|p| (p.t, p.value(k))).collect();
        let (lo, hi) = y_range(values.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(format!("stampctl scope: {}", titles[k]), ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(from..to, lo..hi)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("time, s")
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new(values, &BLUE))
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("drawing the snapshot: {e}")
}
