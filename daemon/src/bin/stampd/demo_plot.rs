//! The demo's PNG: for each phase (a column), the true angle, the position errors of the fit
//! and of the count, and the velocity errors of the fit and of the finite difference, on
//! the same fixed scales in both columns so that the phases compare at a glance.

use std::path::Path;

use plot_style::palette::{COUNT, FIT, TRUTH};
use plot_style::{nice_ceil, tick_label};
use plotters::prelude::*;

use crate::demo_score::{sig3, Point, Scored};

/// The count's error spans one count; the position panels show ±1 count.
const POSITION_SCALE: f64 = 1.0;

fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("drawing the demo's plot: {e}")
}

/// The velocity panels' scale, counts/s: the finite difference's largest error in any
/// phase, rounded up to a round value.
fn velocity_scale(scored: &[Scored]) -> f64 {
    nice_ceil(scored.iter().map(|s| s.diff_v.max).fold(1.0, f64::max))
}

/// One curve: its legend, its colour, its value at a point.
type Series = (String, RGBColor, fn(&Point) -> f64);

/// One panel: `series` (label, colour, value of a point) against seconds into the phase.
struct Panel<'a> {
    title: String,
    y_desc: &'a str,
    y_range: (f64, f64),
    series: Vec<Series>,
    /// Whether the series need a legend (headroom is left for it above the data).
    legend: bool,
}

/// A panel of errors on ±`scale`, with a legend: the count's (its label, its value at a
/// point) and the time-stamp fit's (its RMS, its value at a point).
fn error_panel(
    title: String,
    y_desc: &str,
    scale: f64,
    (count_label, count): (String, fn(&Point) -> f64),
    (fit_rms, fit): (f64, fn(&Point) -> f64),
) -> Panel<'_> {
    Panel {
        title,
        y_desc,
        y_range: (-scale, scale),
        series: vec![
            (count_label, COUNT, count),
            (format!("time-stamp fit (RMS {})", sig3(fit_rms)), FIT, fit),
        ],
        legend: true,
    }
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    points: &[Point],
    panel: &Panel<'_>,
) -> anyhow::Result<()> {
    let t_end = points.last().map_or(1.0, |p| p.t).max(0.1);
    let t_start = points.first().map_or(0.0, |p| p.t);
    let (lo, hi) = panel.y_range;
    // Headroom above the data for the legend, so that it never covers a curve.
    let top = if panel.legend { hi + 0.45 * (hi - lo) } else { hi };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(62)
        .build_cartesian_2d(t_start..t_end, lo..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("time in the phase [s]")
        .y_desc(panel.y_desc)
        .y_labels(7)
        .x_label_formatter(&|x| tick_label(*x, t_end - t_start))
        .y_label_formatter(&|y| {
            if *y > hi + 1e-9 {
                String::new()
            } else {
                tick_label(*y, hi - lo)
            }
        })
        .light_line_style(WHITE)
        .draw()
        .map_err(plot_err)?;
    for (label, colour, value) in &panel.series {
        let colour = *colour;
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|p| (p.t, value(p).clamp(lo, hi))),
                colour.stroke_width(1),
            ))
            .map_err(plot_err)?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
            });
    }
    if !panel.legend {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

/// Draws the traces of every phase into `path`.
pub fn draw(path: &Path, scored: &[Scored]) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (title, body) = root.split_vertically(40);
    title
        .titled(
            "stampd demo: the daemon's time-stamp fit against the simulator's true angle (100-line encoder, 400 counts/rev)",
            ("sans-serif", 20),
        )
        .map_err(plot_err)?;
    let columns = body.split_evenly((3, scored.len().max(1)));
    let v_scale = velocity_scale(scored);
    for (k, s) in scored.iter().enumerate() {
        let name = s.window.name;
        let (x_lo, x_hi) = s
            .points
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p.x_true), hi.max(p.x_true)));
        let pad = 0.05 * (x_hi - x_lo).max(1.0);
        let panels = [
            Panel {
                title: format!("{name}: {}", s.window.motion),
                y_desc: "true angle [counts]",
                y_range: (x_lo - pad, x_hi + pad),
                series: vec![("true angle".into(), TRUTH, |p| p.x_true)],
                legend: false,
            },
            error_panel(
                format!("{name}: position error"),
                "error [counts]",
                POSITION_SCALE,
                (format!("count (RMS {})", sig3(s.count_x.rms())), |p| p.count_x),
                (s.fit_x.rms(), |p| p.fit_x),
            ),
            error_panel(
                format!("{name}: velocity error"),
                "error [counts/s]",
                v_scale,
                (format!("count's difference over a cycle (RMS {})", sig3(s.diff_v.rms())), |p| {
                    p.diff_v
                }),
                (s.fit_v.rms(), |p| p.fit_v),
            ),
        ];
        for (row, panel) in panels.iter().enumerate() {
            draw_panel(&columns[row * scored.len() + k], &s.points, panel)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
