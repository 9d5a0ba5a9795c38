//! `calibrate-analog --report DIR`: the seed's verification plots and a Markdown page.

use std::fmt::Write as _;
use std::path::Path;

use plot_style::palette::{AFTER, BEFORE, BLACK as INK, TRUTH};
use plot_style::{tick_label, tick_label_below};
use plotters::prelude::*;

use crate::report::range;

use super::{AnalogError, AnalogInput, Calibration, PlantDiagnosis, Verification};

type DrawResult = Result<(), Box<dyn std::error::Error>>;
type Series<'a> = (&'a str, Vec<(f64, f64)>, RGBColor);

/// Writes `index.md` and the plots into `dir`.
pub fn write(
    dir: &Path,
    input: &AnalogInput,
    cal: &Calibration,
    v: &Verification,
    diagnosis: &PlantDiagnosis,
) -> Result<(), AnalogError> {
    std::fs::create_dir_all(dir).map_err(|e| AnalogError::io(dir, e))?;
    let s = &cal.smoothed;
    let corrected = cal.corrected();
    let t = |k: usize| k as f64 * input.ts;
    let n = cal.rough.len();
    let before: Vec<(f64, f64)> = (0..n).map(|k| (t(k), s.position[k] - cal.rough[k])).collect();
    let after: Vec<(f64, f64)> = (0..n).map(|k| (t(k), s.position[k] - corrected[k])).collect();
    let fd = |x: &[f64]| -> Vec<(f64, f64)> {
        (1..n).map(|k| (t(k), (x[k] - x[k - 1]) / input.ts)).collect()
    };
    let mut plots: Vec<(&str, &str, &str, &str, Vec<Series<'_>>)> = vec![
        (
            "residual.png",
            "Analog position: smoothed − measured, rough and corrected (fig. 5.1)",
            "time [s]",
            "smoothed − measured [lines]",
            vec![
                ("rough (before the table)", before, BEFORE),
                ("corrected (after)", after, AFTER),
            ],
        ),
        (
            "velocity.png",
            "Analog velocity: first differences, rough and corrected, and the smoother's (fig. 5.2)",
            "time [s]",
            "velocity [lines/s]",
            vec![
                ("rough (before the table)", fd(&cal.rough), BEFORE),
                ("corrected (after)", fd(&corrected), AFTER),
                (
                    "smoothed",
                    (0..n).map(|k| (t(k), s.velocity[k])).collect(),
                    TRUTH,
                ),
            ],
        ),
    ];
    let table = |tb: &super::Table| -> Vec<(f64, f64)> {
        let m = tb.mean();
        tb.points
            .iter()
            .enumerate()
            .map(|(k, e)| (k as f64 / tb.points.len() as f64, e - m))
            .collect()
    };
    let mut tables = vec![("found by the Kalman smoother", table(&cal.table), AFTER)];
    if let Some(tc) = &v.truth {
        tables.push(("physical (the simulator's truth)", table(&tc.physical), TRUTH));
    }
    plots.push((
        "table.png",
        "Analog calibration table ε(τa), mean removed (fig. 5.6)",
        "τa [lines]",
        "ε [lines]",
        tables,
    ));
    for (name, par, title, x_label, legend) in [
        (
            "sensitivity_j.png",
            "j",
            // In words: plotters draws a capital J of the default font without its stem at
            // the legend's size (`table error with ¸ scaled`).
            "Table error against a wrong inertia (fig. 5.9)",
            "inertia used / nominal inertia",
            "table error with the inertia scaled",
        ),
        (
            "sensitivity_b_f.png",
            "b_f",
            "Table error against a wrong viscous friction B_F (fig. 5.10)",
            "B_F used / nominal B_F",
            "table error with B_F scaled",
        ),
        (
            "sensitivity_k_t.png",
            "k_t",
            "Table error against a wrong torque constant K_T (fig. 5.11)",
            "K_T used / nominal K_T",
            "table error with K_T scaled",
        ),
    ] {
        let pts: Vec<(f64, f64)> = v
            .sensitivity
            .iter()
            .filter(|r| r.parameter == par && r.table_error.is_finite())
            .map(|r| (r.factor, r.table_error))
            .collect();
        if !pts.is_empty() {
            plots.push((
                name,
                title,
                x_label,
                "largest table difference [lines]",
                vec![(legend, pts, AFTER)],
            ));
        }
    }
    let dist: Vec<(f64, f64)> = s.disturbance.iter().enumerate().map(|(k, a)| (t(k), *a)).collect();
    plots.push((
        "disturbance.png",
        "Smoother's disturbance: what the plant model leaves",
        "time [s]",
        "disturbance [lines/s²]",
        vec![("disturbance", dist, AFTER)],
    ));
    for (file, title, x, y, series) in &plots {
        let path = dir.join(file);
        draw(&path, title, x, y, series).map_err(|e| AnalogError::io(&path, e))?;
    }
    let md = dir.join("index.md");
    std::fs::write(&md, markdown(v, diagnosis, &plots.iter().map(|p| p.0).collect::<Vec<_>>()))
        .map_err(|e| AnalogError::io(&md, e))
}

fn markdown(v: &Verification, diagnosis: &PlantDiagnosis, files: &[&str]) -> String {
    let mut s = String::from("# Analog calibration\n\n");
    let _ = writeln!(s, "{} samples, {} in the table.\n", v.samples, v.kept);
    s += "| quantity | before | after |\n|---|---|---|\n";
    // Quantity, before, after, decimals.
    let mut rows = vec![
        ("smoothed − position, max (lines)", v.residual_before.max, v.residual_after.max, 4),
        ("smoothed − position, rms (lines)", v.residual_before.rms, v.residual_after.rms, 4),
        (
            "first-difference velocity − smoothed, rms (lines/s)",
            v.velocity_before.rms,
            v.velocity_after.rms,
            3,
        ),
    ];
    if let Some(t) = &v.truth {
        rows.push(("position − truth, max (lines)", t.rough_error.max, t.corrected_error.max, 4));
        rows.push(("position − truth, rms (lines)", t.rough_error.rms, t.corrected_error.rms, 4));
    }
    for (quantity, before, after, decimals) in rows {
        let _ = writeln!(s, "| {quantity} | {before:.decimals$} | {after:.decimals$} |");
    }
    if let Some(t) = &v.truth {
        let _ = writeln!(s, "\nTable against the physical calibration (truth), means removed: largest difference {:.4} lines.", t.table_error);
    }
    if !v.sensitivity.is_empty() {
        let reference = if v.truth.is_some() {
            "the physical calibration"
        } else {
            "the nominal plant's table"
        };
        let _ =
            writeln!(s, "\n## Sensitivity (largest table difference from {reference}, lines)\n");
        s += "| factor | J | B_F | K_T |\n|---|---|---|---|\n";
        for f in super::SENSITIVITY_FACTORS {
            let get = |p: &str| {
                v.sensitivity
                    .iter()
                    .find(|r| r.parameter == p && r.factor == f)
                    .map(|r| format!("{:.5}", r.table_error))
                    .unwrap_or_default()
            };
            let _ = writeln!(s, "| {f} | {} | {} | {} |", get("j"), get("b_f"), get("k_t"));
        }
    }
    let _ =
        writeln!(s, "\n## Plant diagnosis (diagnose-plant)\n\n```text\n{}```", diagnosis.text());
    s += "\n";
    for f in files {
        let _ = writeln!(s, "![{f}]({f})\n");
    }
    s
}

fn draw(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> DrawResult {
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let all = || series.iter().flat_map(|s| s.1.iter());
    let (x0, x1) = range(all().map(|p| p.0));
    let (y0, y1) = range(all().map(|p| p.1));
    // Headroom above the data for the legend, so that it covers no curve.
    let top = y1 + 0.12 * (y1 - y0) * series.len() as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..top)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|x| tick_label(*x, x1 - x0))
        .y_label_formatter(&|y| tick_label_below(*y, y1, y1 - y0))
        .light_line_style(WHITE)
        .draw()?;
    for (name, pts, colour) in series {
        let c = *colour;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
    }
    plot_style::legend(&mut chart, SeriesLabelPosition::UpperRight, 0.9, INK).draw()?;
    root.present()?;
    Ok(())
}
