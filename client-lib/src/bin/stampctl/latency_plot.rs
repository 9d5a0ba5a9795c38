//! The PNG of a latency run: one histogram per measurement, in logarithmic bins (each 25 %
//! wider than the one before, from 1 µs) on logarithmic axes, so the tail shows.

use std::path::Path;

use hdrhistogram::Histogram;
use plot_style::log_tick_label;
use plot_style::palette::{AFTER, BEFORE, BLACK as INK};
use plotters::prelude::*;

use crate::cyclictest::Distribution;
use crate::latency_report::{Latencies, Metric};

/// First bin's upper edge, ns.
const FIRST_BIN_NS: f64 = 1000.0;
/// Growth of the bins.
const BIN_GROWTH: f64 = 1.25;

/// Each histogram's title: what is measured, and the CSV's key.
const KEY_TITLES: [(&str, &str); 4] = [
    ("wake-up latency: how late each cycle started", "wakeup"),
    ("publish to receive, client spinning", "ipc_spin"),
    ("publish to receive, client waiting on the event", "ipc_event"),
    ("round trip: publish to the freeze applying the command", "round_trip"),
];

/// Draws the four histograms (count per bin against latency in µs).
pub fn draw(lat: &Latencies, path: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (1200, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let panels = root.split_evenly((2, 2));
    for (i, area) in panels.iter().enumerate() {
        let h = &lat.hists[i];
        let points = log_bins(h);
        let x_max = points.iter().map(|p| p.0).fold(2.0, f64::max) * 1.3;
        let y_max = points.iter().map(|p| p.1).fold(1.0, f64::max) * 2.0;
        let (what, key) = KEY_TITLES[i];
        let title = format!("{what} [{key}, n = {}]", h.len());
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d((0.8..x_max).log_scale(), (0.5..y_max).log_scale())
            .map_err(plot_err)?;
        draw_axes(&mut chart, "cycles per bin, log scale")?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&(x, y)| Rectangle::new([(x / BIN_GROWTH, 0.5), (x, y)], AFTER.filled())),
            )
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Draws the daemon's wake-up distribution over cyclictest's, in the same logarithmic bins
/// as fractions of each run's wake-ups (the runs need not be equally long), with the p50,
/// p99, p99.9 and max of each marked.
pub fn draw_comparison(lat: &Latencies, cyclic: &Distribution, path: &Path) -> anyhow::Result<()> {
    let h = &lat.hists[Metric::Wakeup as usize];
    let daemon = fractions(log_bins(h));
    let mut ch = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3)
        .map_err(|e| anyhow::anyhow!("creating a histogram: {e}"))?;
    for (us, &c) in cyclic.buckets.iter().enumerate() {
        if c > 0 {
            // The bucket's centre: cyclictest rounds down to the µs.
            let _ = ch.record_n(us as u64 * 1000 + 500, c);
        }
    }
    if cyclic.overflows > 0 {
        let _ = ch.record_n(cyclic.max_us * 1000, cyclic.overflows);
    }
    let theirs = fractions(log_bins(&ch));
    let x_max = daemon.iter().chain(&theirs).map(|p| p.0).fold(2.0, f64::max) * 1.3;
    let y_min = daemon.iter().chain(&theirs).map(|p| p.1).fold(1.0, f64::min).max(1e-7) / 2.0;
    let root = BitMapBackend::new(path, (1200, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "wake-up latency: daemon (n = {}) vs cyclictest (n = {}), same interval and priority",
                h.len(),
                cyclic.count()
            ),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((0.8..x_max).log_scale(), (y_min..1.5).log_scale())
        .map_err(plot_err)?;
    draw_axes(&mut chart, "fraction of wake-ups, log scale")?;
    let p = crate::cyclictest::Percentiles {
        p50_ns: h.value_at_quantile(0.5),
        p99_ns: h.value_at_quantile(0.99),
        p999_ns: h.value_at_quantile(0.999),
        max_ns: h.max(),
        count: h.len(),
    };
    for (name, points, colour, marks) in
        [("daemon", &daemon, AFTER, p), ("cyclictest", &theirs, BEFORE, cyclic.percentiles())]
    {
        let steps = step_line(points, y_min);
        chart
            .draw_series(LineSeries::new(steps, colour.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!(
                "{name}: p50 {:.1}, p99 {:.1}, p99.9 {:.1}, max {:.1} µs",
                marks.p50_ns as f64 / 1e3,
                marks.p99_ns as f64 / 1e3,
                marks.p999_ns as f64 / 1e3,
                marks.max_ns as f64 / 1e3
            ))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        for (_, ns) in marks.values() {
            let x = (ns as f64 / 1e3).max(0.9);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(x, y_min), (x, 1.5)],
                    colour.mix(0.35).stroke_width(1),
                )))
                .map_err(plot_err)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(INK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// A latency chart's axes: µs in the logarithmic bins across, `y_desc` up, both with
/// logarithmic labels.
fn draw_axes(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>,
    y_desc: &str,
) -> anyhow::Result<()> {
    chart
        .configure_mesh()
        .x_desc("latency, µs (bins 25 % wide), log scale")
        .y_desc(y_desc)
        .x_label_formatter(&|x| log_tick_label(*x))
        .y_label_formatter(&|y| log_tick_label(*y))
        .draw()
        .map_err(plot_err)
}

/// Counts as fractions of their sum.
fn fractions(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let total: f64 = points.iter().map(|p| p.1).sum::<f64>().max(1.0);
    points.into_iter().map(|(x, y)| (x, y / total)).collect()
}

/// A histogram's outline: flat across each bin, down to `floor` across empty bins.
fn step_line(points: &[(f64, f64)], floor: f64) -> Vec<(f64, f64)> {
    let mut line = Vec::with_capacity(4 * points.len());
    for (k, &(x, y)) in points.iter().enumerate() {
        let lower = x / BIN_GROWTH;
        let gap = k > 0 && lower > points[k - 1].0 * 1.01;
        if gap {
            line.push((points[k - 1].0, floor));
            line.push((lower, floor));
        }
        line.push((lower, y));
        line.push((x, y));
    }
    line
}

/// (upper edge µs, count) of each non-empty logarithmic bin (empty ones are left out: no
/// zero on a log axis).
fn log_bins(h: &Histogram<u64>) -> Vec<(f64, f64)> {
    let mut bins: Vec<u64> = Vec::new();
    for v in h.iter_recorded() {
        let ns = v.value_iterated_to().max(1) as f64;
        let k = if ns <= FIRST_BIN_NS {
            0
        } else {
            ((ns / FIRST_BIN_NS).ln() / BIN_GROWTH.ln()).ceil() as usize
        };
        if bins.len() <= k {
            bins.resize(k + 1, 0);
        }
        bins[k] += v.count_at_value();
    }
    bins.iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(k, &c)| (FIRST_BIN_NS * BIN_GROWTH.powi(k as i32) / 1000.0, c as f64))
        .collect()
}

fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("drawing the histogram: {e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_bins_keep_every_count() {
        let mut h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).unwrap();
        for v in [10, 900, 1000, 1100, 1300, 50_000, 50_100] {
            h.record(v).unwrap();
        }
        let bins = log_bins(&h);
        assert_eq!(bins.iter().map(|b| b.1).sum::<f64>(), 7.0);
        assert_eq!(bins[0], (1.0, 3.0));
        assert!(bins.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
