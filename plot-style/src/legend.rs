//! The legend box.

use plotters::chart::SeriesLabelStyle;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

/// `chart`'s legend at `position`, on white of `opacity` (0 to 1, so that a curve under it
/// stays visible), framed in `border`; `.draw()` draws it (after any more settings, such as
/// `.label_font(..)`).
pub fn legend<'a, 'b, DB, CT>(
    chart: &'b mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    opacity: f64,
    border: impl Into<ShapeStyle>,
) -> SeriesLabelStyle<'a, 'b, DB, CT>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    let mut style = chart.configure_series_labels();
    style.position(position).background_style(WHITE.mix(opacity)).border_style(border);
    style
}
