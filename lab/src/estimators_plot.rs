//! The plot of `stamp-lab estimators --plot`: every estimator's position error against its
//! velocity error (both log scales), one colour per estimator, the best ringed and the five
//! best listed.

use std::path::Path;

use plot_style::palette::{self, BLACK as INK, GREY};
use plotters::prelude::*;

use crate::estimators::EstimatorsReport;
use crate::LabError;

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The estimators in the plot's legend, in the palette's order (each its own colour).
const FAMILIES: [&str; 7] =
    ["fit", "adaptive", "count", "finite-difference", "inverse-time", "hostmot2", "kalman"];

/// Writes the plot of `report` to `path` (PNG).
pub fn write_estimators_plot(path: &Path, report: &EstimatorsReport) -> Result<(), LabError> {
    draw(path, report)
        .map_err(|e| LabError::Output { path: path.to_path_buf(), message: e.to_string() })
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (1e-3, 1.0);
    }
    (lo / 1.5, hi * 1.5)
}

fn draw(path: &Path, report: &EstimatorsReport) -> DrawResult {
    let root = BitMapBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (x0, x1) = span(report.ranked.iter().map(|r| r.rms_position));
    let (y0, y1) = span(report.ranked.iter().map(|r| r.rms_velocity));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Estimators on this recording, model: {} (best: {})",
                if report.model.is_empty() {
                    "ideal".to_string()
                } else {
                    report.model.join(" + ")
                },
                report.best
            ),
            ("sans-serif", 18),
        )
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    let x_desc = "position error RMS [counts], log scale";
    plot_style::log_mesh(&mut chart, x_desc, "velocity error RMS [counts/s], log scale").draw()?;
    for (k, name) in FAMILIES.into_iter().enumerate() {
        let colour = palette::series(k);
        let pts: Vec<(f64, f64)> = report
            .ranked
            .iter()
            .filter(|r| r.estimator == name)
            .map(|r| (r.rms_position, r.rms_velocity))
            .collect();
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 5, colour.filled())))?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, colour.filled()));
    }
    if let Some(b) = report.ranked.first() {
        // The best, ringed (in grey: black is a family's colour).
        chart.draw_series(std::iter::once(Circle::new(
            (b.rms_position, b.rms_velocity),
            11,
            GREY.stroke_width(3),
        )))?;
    }
    plot_style::legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.85, INK).draw()?;
    // The five best, listed below the legend (labels at the points would overlap).
    for (k, r) in report.ranked.iter().take(5).enumerate() {
        root.draw_text(
            &format!(
                "{}. {} {}: {:.5} counts, {:.1} counts/s",
                k + 1,
                r.estimator,
                r.setting,
                r.rms_position,
                r.rms_velocity
            ),
            &("sans-serif", 14).into_font().color(&INK),
            (110, 230 + 20 * k as i32),
        )?;
    }
    root.present()?;
    Ok(())
}
