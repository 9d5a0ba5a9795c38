//! The scope's snapshot: what it holds, as a recording (cycles only; the estimates are in
//! counts, as the format wants) and as a PNG of the shown traces.

use std::path::{Path, PathBuf};

use plot_style::palette::FIT;
use plot_style::tick_label;
use plotters::prelude::*;
use recording::{Channel1Meta, Cycle, CycleColumns, Meta, RecordingWriter, SourceKind};
use shm_schema::Units;

use crate::scope_traces::{y_range, Point, Traces, TRACES};

/// The PNG's size, pixels.
pub const PNG_SIZE: (u32, u32) = (1200, 1100);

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
    let clock_hz = traces.clock_hz();
    let mut meta = Meta::new(
        clock_hz,
        traces.rate_hz(),
        Channel1Meta { counts_per_rev: 400, skip: 0 },
        SourceKind::Stampd,
    );
    meta.source.extra.insert("writer".into(), "stampctl scope".into());
    // The scale the scope showed, as the other writers note it (the rows are in counts).
    recorder::note_units(&mut meta.source, units);
    let columns = CycleColumns { u: true, estimates: true, flags: true, ..CycleColumns::NONE };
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

/// One panel of the PNG: its title and its points.
type Panel = (String, Vec<(f64, f64)>);

/// The panels: the four traces, and the error against the reference after the position
/// when the daemon has one.
fn panels(shown: &[Point], units: &Units) -> Vec<Panel> {
    let u = units.name();
    let trace = |k: usize| -> Vec<(f64, f64)> { shown.iter().map(|p| (p.t, p.value(k))).collect() };
    let mut panels = vec![(format!("{} [{u}]", TRACES[0]), trace(0))];
    let error: Vec<(f64, f64)> =
        shown.iter().filter_map(|p| Traces::error(p).map(|e| (p.t, e))).collect();
    if !error.is_empty() {
        panels.push((format!("error against the reference encoder [{u}]"), error));
    }
    panels.push((format!("{} [{u}/s]", TRACES[1]), trace(1)));
    panels.push((format!("{} applied [V]", TRACES[2]), trace(2)));
    panels.push((format!("{}: how late each cycle started [µs]", TRACES[3]), trace(3)));
    panels
}

fn write_png(path: &Path, traces: &Traces, units: &Units) -> anyhow::Result<()> {
    let (from, to, shown) = traces.visible_span();
    let panels = panels(&shown, units);
    let root = BitMapBackend::new(path, PNG_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (title, body) = root.split_vertically(36);
    title
        .titled(
            &format!(
                "stampctl scope snapshot: the daemon's estimates over {:.3} s (units: {})",
                to - from,
                units.name()
            ),
            ("sans-serif", 20),
        )
        .map_err(plot_err)?;
    let areas = body.split_evenly((panels.len(), 1));
    for (area, (name, values)) in areas.iter().zip(&panels) {
        let (lo, hi) = y_range(values.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(name, ("sans-serif", 16))
            .margin(6)
            .x_label_area_size(28)
            .y_label_area_size(80)
            .build_cartesian_2d(from..to, lo..hi)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("time since the scope started [s]")
            .x_label_formatter(&|x| tick_label(*x, to - from))
            .y_label_formatter(&|y| tick_label(*y, hi - lo))
            .y_labels(5)
            .light_line_style(WHITE)
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new(values.iter().copied(), FIT.stroke_width(1)))
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("drawing the snapshot: {e}")
}
