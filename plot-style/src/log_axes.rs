//! The mesh of a chart with two logarithmic axes.

use plotters::chart::MeshStyle;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

use crate::log_tick_label;

/// `chart`'s mesh with both axes logarithmic: described by `x_desc` and `y_desc`, every tick
/// labelled by [`log_tick_label`]; `.draw()` draws it (after any more settings).
pub fn log_mesh<'a, 'b, DB, X, Y>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    x_desc: &str,
    y_desc: &str,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc).y_desc(y_desc).x_label_formatter(&log_label).y_label_formatter(&log_label);
    mesh
}

fn log_label(value: &f64) -> String {
    log_tick_label(*value)
}
