//! The PNG of a latency run: one histogram per measurement.

use std::path::Path;

use plotters::prelude::*;

use crate::latency_report::{Latencies, KEYS};

/// Draws the four histograms (count per bucket against latency in µs, log count).
pub fn draw(lat: &Latencies, path: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let panels = root.split_evenly((2, 2));
    for (i, area) in panels.iter().enumerate() {
        let h = &lat.hists[i];
        let points: Vec<(f64, f64)> = h
            .iter_recorded()
            .map(|v| {
                (
                    v.value_iterated_to() as f64 / 1000.0,
                    v.count_at_value() as f64,
                )
            })
            .collect();
        let x_max = points.iter().map(|p| p.0).fold(1.0, f64::max) * 1.05;
        let y_max = points.iter().map(|p| p.1).fold(1.0, f64::max) * 2.0;
        let title = format!("{} (n = {})", KEYS[i], h.len());
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..x_max, (0.5..y_max).log_scale())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("latency, µs")
            .y_desc("count")
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&(x, y)| Circle::new((x, y), 2, BLUE.filled())),
            )
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("drawing the histogram: {e}")
}
