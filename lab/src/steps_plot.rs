//! The plot of `stamp-lab steps`: the residual and the replay's position error after each
//! added effect, on a log scale, against the plain count's level.

use std::path::Path;

use plot_style::log_tick_label;
use plot_style::palette::{AFTER, BEFORE, GREY};
use plotters::prelude::*;

use crate::report_plot::{DrawResult, SIZE};
use crate::steps::Step;
use crate::LabError;

/// Writes the plot of `stamp-lab steps`: residual RMS (and replay position error) per step.
pub fn write_steps_plot(path: &Path, steps: &[Step]) -> Result<(), LabError> {
    draw_steps(path, steps)
        .map_err(|e| LabError::Output { path: path.to_path_buf(), message: e.to_string() })
}

fn draw_steps(path: &Path, steps: &[Step]) -> DrawResult {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let residual: Vec<(f64, f64)> =
        steps.iter().enumerate().map(|(k, s)| (k as f64, s.rms.max(1e-9))).collect();
    let position: Vec<(f64, f64)> = steps
        .iter()
        .enumerate()
        .filter_map(|(k, s)| s.rms_position.map(|v| (k as f64, v.max(1e-9))))
        .collect();
    // What the plain count would give: its error is uniform over a cell, 1/sqrt(12) counts
    // RMS. Every step is read against it.
    let count_rms = 1.0 / 12f64.sqrt();
    let (y0, y1) = crate::report::range(
        residual.iter().chain(&position).map(|p| p.1).chain([count_rms]).map(f64::log10),
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Residual and replay error as each effect is added (final model: {})",
                steps.last().map_or("ideal".to_string(), |s| if s.model.is_empty() {
                    "ideal".to_string()
                } else {
                    s.model.join(" + ")
                })
            ),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            -0.2..(steps.len() as f64 - 0.8),
            (10f64.powf(y0)..10f64.powf(y1)).log_scale(),
        )?;
    let names: Vec<String> = steps
        .iter()
        .map(|s| s.model.last().map(|m| format!("+{m}")).unwrap_or_else(|| "ideal".into()))
        .collect();
    chart
        .configure_mesh()
        .x_labels(steps.len())
        .x_label_formatter(&|x| names.get(x.round().max(0.0) as usize).cloned().unwrap_or_default())
        .y_desc("RMS [counts], log scale")
        .y_label_formatter(&|y| log_tick_label(*y))
        .draw()?;
    // The residual is drawn wide underneath: where the two agree, both stay visible.
    for (pts, colour, width, name) in [
        (&residual, BEFORE, 4, "residual of the edges against the reference"),
        (&position, AFTER, 2, "replay's position error (estimate − reference)"),
    ] {
        let style = colour.stroke_width(width);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    }
    let grey = GREY;
    let last = steps.len() as f64 - 0.8;
    chart
        .draw_series(LineSeries::new([(-0.2, count_rms), (last, count_rms)], grey.stroke_width(2)))?
        .label("plain count (1/√12 = 0.289 counts RMS)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey.stroke_width(2)));
    plot_style::legend(&mut chart, SeriesLabelPosition::LowerLeft, 0.8, BLACK).draw()?;
    root.present()?;
    Ok(())
}
