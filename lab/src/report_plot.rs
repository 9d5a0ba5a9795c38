//! The drawing behind `compare --report` and `add --report`: residuals as dots, before
//! (the earlier model) under after (the model compared), with the noise floor marked; and
//! bars, before beside after.

use std::path::Path;

use plot_style::palette::{AFTER, BEFORE, GREY};
use plot_style::{nice_ceil, symmetric_range, tick_label, tick_label_below};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A picture's size, pixels.
pub(crate) const SIZE: (u32, u32) = (900, 560);

pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// One set of points: its legend, its points.
pub(crate) struct Layer {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// What a plot shows: its title, axes and layers (before first, when there is one).
pub(crate) struct Figure<'a> {
    pub title: String,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// The earlier model's points (drawn underneath), if any.
    pub before: Option<Layer>,
    pub after: Layer,
}

/// The layers with their colours: before in [`BEFORE`], after in [`AFTER`].
fn coloured<'a>(f: &'a Figure<'_>) -> Vec<(&'a Layer, RGBColor)> {
    f.before.iter().map(|l| (l, BEFORE)).chain([(&f.after, AFTER)]).collect()
}

fn x_range(f: &Figure<'_>) -> (f64, f64) {
    crate::report::range(coloured(f).iter().flat_map(|(l, _)| l.points.iter().map(|p| p.0)))
}

/// Dots of every layer on a scale symmetric about zero, never narrower than five times
/// `noise_floor` (counts), with the noise floor drawn as two grey lines: a pattern inside
/// them is noise, not an effect.
pub(crate) fn dots(path: &Path, f: &Figure<'_>, noise_floor: f64) -> DrawResult {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let layers = coloured(f);
    let (x0, x1) = x_range(f);
    let values = layers.iter().flat_map(|(l, _)| l.points.iter().map(|p| p.1));
    let (y0, y1) = symmetric_range(values, 5.0 * noise_floor);
    let mut chart = chart_of(&root, f, (x0, x1), (y0, y1))?;
    chart
        .configure_mesh()
        .x_desc(f.x_label)
        .y_desc(f.y_label)
        .x_label_formatter(&|x| tick_label(*x, x1 - x0))
        .y_label_formatter(&|y| tick_label_below(*y, y1 + 1e-12, y1 - y0))
        .light_line_style(WHITE)
        .draw()?;
    for (layer, colour) in &layers {
        let c = *colour;
        chart
            .draw_series(layer.points.iter().map(|&p| Circle::new(p, 2, c.mix(0.6).filled())))?
            .label(layer.name.clone())
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
    }
    let floor_style = GREY.stroke_width(1);
    for (k, level) in [noise_floor, -noise_floor].into_iter().enumerate() {
        let line = chart.draw_series(LineSeries::new([(x0, level), (x1, level)], floor_style))?;
        if k == 0 {
            line.label(format!("noise floor ±{} counts", sig2(noise_floor)))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], floor_style));
        }
    }
    legend(&mut chart)?;
    root.present()?;
    Ok(())
}

/// Bars at each x (orders, count mod 4), before beside after.
pub(crate) fn bars(path: &Path, f: &Figure<'_>) -> DrawResult {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let layers = coloured(f);
    // Half a step beyond the first and the last bar: no empty slot (a "4" of count mod 4).
    let xs = || layers.iter().flat_map(|(l, _)| l.points.iter().map(|p| p.0));
    let first = xs().fold(f64::INFINITY, f64::min).min(0.0);
    let last = xs().fold(f64::NEG_INFINITY, f64::max).max(first);
    let (x0, x1) = (first.round() - 0.5, last.round() + 0.5);
    let values = || layers.iter().flat_map(|(l, _)| l.points.iter().map(|p| p.1));
    let lo = values().fold(0.0f64, f64::min);
    let hi = values().fold(0.0f64, f64::max);
    // From zero (or a round value below it) to a round value above.
    let lo = if lo < 0.0 { -nice_ceil(-lo) } else { 0.0 };
    let hi = if hi > 0.0 || lo == 0.0 { nice_ceil(hi) } else { 0.0 };
    let mut chart = chart_of(&root, f, (x0, x1), (lo, hi))?;
    chart
        .configure_mesh()
        .x_desc(f.x_label)
        .y_desc(f.y_label)
        // Whole numbers only: orders and residues of 4 are integers.
        .x_labels(((x1 - x0) as usize).min(25))
        .x_label_formatter(&|x| {
            if (x - x.round()).abs() < 1e-6 {
                format!("{}", x.round())
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|y| tick_label_below(*y, hi + 1e-12, hi - lo))
        .light_line_style(WHITE)
        .draw()?;
    let n = layers.len() as f64;
    for (k, (layer, colour)) in layers.iter().enumerate() {
        let c = *colour;
        // Side by side within a width of 0.6 around each x.
        let (w, offset) = (0.6 / n, -0.3 + 0.6 * k as f64 / n);
        chart
            .draw_series(layer.points.iter().map(|&(x, y)| {
                Rectangle::new([(x + offset, 0.0), (x + offset + w, y)], c.filled())
            }))?
            .label(layer.name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
    }
    legend(&mut chart)?;
    root.present()?;
    Ok(())
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> DrawResult {
    plot_style::legend(chart, SeriesLabelPosition::UpperRight, 0.9, BLACK.mix(0.4))
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// The chart of figure `f` on `root`, from `x0` to `x1` and `y0` to `y1`, with headroom
/// above `y1` for the legend, so that it covers no point.
fn chart_of<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    f: &Figure<'_>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<Chart<'a, 'b>, Box<dyn std::error::Error>> {
    let top = y1 + 0.35 * (y1 - y0);
    let chart = ChartBuilder::on(root)
        .caption(&f.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..top)?;
    Ok(chart)
}

/// Two significant digits.
pub(crate) fn sig2(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}
