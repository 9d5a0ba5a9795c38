//! The PNG of a latency run: one histogram per measurement, in logarithmic bins (each 25 %
//! wider than the one before, from 1 µs) on logarithmic axes, so the tail shows.

use std::path::Path;

use hdrhistogram::Histogram;
use plotters::prelude::*;

use crate::latency_report::{Latencies, KEYS};

/// First bin's upper edge, ns.
const FIRST_BIN_NS: f64 = 1000.0;
/// Growth of the bins.
const BIN_GROWTH: f64 = 1.25;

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
        let title = format!("{} (n = {})", KEYS[i], h.len());
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d((0.8..x_max).log_scale(), (0.5..y_max).log_scale())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("latency, µs (bins 25 % wide)")
            .y_desc("count")
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&(x, y)| Rectangle::new([(x / BIN_GROWTH, 0.5), (x, y)], BLUE.filled())),
            )
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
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
