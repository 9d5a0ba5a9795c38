//! `compare --report DIR`: PNG plots of where the model fails and a Markdown page.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use crate::compare::{residuals, Comparison, Group};
use crate::data::Data;
use crate::steps::Step;
use crate::{LabError, Model};

/// A plot: file, x label, points, bars or scatter.
type Plot<'a> = (&'a str, &'a str, Vec<(f64, f64)>, bool);

/// Most points drawn in one scatter plot (evenly subsampled beyond).
const MAX_POINTS: usize = 20_000;

fn out_err(path: &Path, e: impl std::fmt::Display) -> LabError {
    LabError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `index.md` and its plots into `dir` (created if needed).
pub fn write_report(
    dir: &Path,
    data: &Data,
    model: &Model,
    c: &Comparison,
) -> Result<(), LabError> {
    std::fs::create_dir_all(dir).map_err(|e| out_err(dir, e))?;
    let r = residuals(data, model);
    let d = &data.edges;
    let cpr = data.counts_per_rev;
    let pts = |x: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        let step = (r.len() / MAX_POINTS).max(1);
        (0..r.len()).step_by(step).map(|i| (x(i), r[i])).collect()
    };
    let plots: Vec<Plot<'_>> = vec![
        ("residual_vs_time.png", "time [s]", pts(&|i| d.t[i]), false),
        (
            "residual_vs_angle.png",
            "edge within a revolution",
            pts(&|i| d.edge[i].rem_euclid(i64::from(cpr)) as f64),
            false,
        ),
        (
            "residual_vs_velocity.png",
            "reference velocity [counts/s]",
            pts(&|i| d.velocity[i]),
            false,
        ),
        (
            "residual_vs_acceleration.png",
            "reference acceleration [counts/s²]",
            pts(&|i| d.acceleration[i]),
            false,
        ),
        (
            "orders.png",
            "order of rotation [cycles/rev]",
            c.orders
                .iter()
                .map(|o| (f64::from(o.order), o.amplitude))
                .collect(),
            true,
        ),
        (
            "count_mod_4.png",
            "count mod 4",
            c.by_count_mod_4
                .iter()
                .enumerate()
                .map(|(k, g)| (k as f64, g.mean))
                .collect(),
            true,
        ),
    ];
    for (file, x_label, points, bars) in &plots {
        let y_label = if file.starts_with("orders") {
            "amplitude [counts]"
        } else {
            "residual [counts]"
        };
        let path = dir.join(file);
        scatter(
            &path,
            file.trim_end_matches(".png"),
            x_label,
            y_label,
            points,
            *bars,
        )
        .map_err(|e| out_err(&path, e))?;
    }
    if data.has_command {
        let path = dir.join("residual_vs_command.png");
        scatter(
            &path,
            "residual_vs_command",
            "command [V]",
            "residual [counts]",
            &pts(&|i| d.command[i]),
            false,
        )
        .map_err(|e| out_err(&path, e))?;
    }
    let page = markdown(c, data.has_command);
    let path = dir.join("index.md");
    std::fs::write(&path, page).map_err(|e| out_err(&path, e))
}

fn markdown(c: &Comparison, has_command: bool) -> String {
    let mut s = String::new();
    let model = if c.model.is_empty() {
        "ideal".to_string()
    } else {
        c.model.join(" + ")
    };
    let _ = writeln!(
        s,
        "# stamp-lab compare\n\nModel: **{model}**; reference: {}.\n",
        c.reference
    );
    let _ = writeln!(
        s,
        "Residual RMS **{:.5}** counts, max {:.5} counts over {} transitions ({:.3} s); noise floor {:.5} counts.\n",
        c.rms, c.max, c.edges, c.duration, c.noise_floor
    );
    let _ = writeln!(
        s,
        "Freeze timing: clock measured {:+.3} ppm, model {:+.3} ppm, RMS {:.2} ticks.\n",
        c.freeze.measured_ppm, c.freeze.model_ppm, c.freeze.rms_ticks
    );
    let _ = writeln!(s, "## Against time\n\n![](residual_vs_time.png)\n");
    table(&mut s, &c.by_time);
    let _ = writeln!(s, "## Against shaft angle\n\n![](residual_vs_angle.png)\n\n![](orders.png)\n\n| order | amplitude [counts] |\n|---|---|");
    for o in &c.orders {
        let _ = writeln!(s, "| {} | {:.5} |", o.order, o.amplitude);
    }
    let _ = writeln!(s, "\n## Against count mod 4\n\n![](count_mod_4.png)\n");
    table(&mut s, &c.by_count_mod_4);
    let _ = writeln!(s, "## Against velocity\n\n![](residual_vs_velocity.png)\n");
    table(&mut s, &c.by_velocity);
    let _ = writeln!(
        s,
        "## Against acceleration\n\n![](residual_vs_acceleration.png)\n"
    );
    table(&mut s, &c.by_acceleration);
    if has_command {
        let _ = writeln!(s, "## Against command\n\n![](residual_vs_command.png)\n");
        table(&mut s, &c.by_command);
    }
    let _ = writeln!(s, "## Reversals and standstill\n");
    table(&mut s, &[c.near_reversals.clone(), c.standstill.clone()]);
    let _ = writeln!(s, "## Worst segments\n\n| from [s] | to [s] | rms | max | velocity [counts/s] | \\|acc\\| [counts/s²] | command [V] | reversal | standstill |\n|---|---|---|---|---|---|---|---|---|");
    for w in &c.worst_segments {
        let _ = writeln!(
            s,
            "| {:.3} | {:.3} | {:.5} | {:.5} | {:.1} | {:.1} | {:+.3} | {} | {} |",
            w.t0,
            w.t1,
            w.rms,
            w.max,
            w.velocity,
            w.acceleration,
            w.command,
            w.reversal,
            w.standstill
        );
    }
    s
}

fn table(s: &mut String, groups: &[Group]) {
    let _ = writeln!(
        s,
        "| group | transitions | mean [counts] | rms [counts] |\n|---|---|---|---|"
    );
    for g in groups {
        let _ = writeln!(
            s,
            "| {} | {} | {:+.5} | {:.5} |",
            g.label, g.edges, g.mean, g.rms
        );
    }
    s.push('\n');
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn scatter(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
    bars: bool,
) -> DrawResult {
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let (x0, x1) = range(points.iter().map(|p| p.0));
    let (y0, y1) = range(points.iter().map(|p| p.1).chain([0.0]));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()?;
    if bars {
        chart.draw_series(
            points
                .iter()
                .map(|&(x, y)| PathElement::new(vec![(x, 0.0), (x, y)], BLUE.stroke_width(3))),
        )?;
        chart.draw_series(
            points
                .iter()
                .map(|&(x, y)| Circle::new((x, y), 3, BLUE.filled())),
        )?;
    } else {
        chart.draw_series(
            points
                .iter()
                .map(|&(x, y)| Circle::new((x, y), 1, BLUE.mix(0.5).filled())),
        )?;
    }
    root.present()?;
    Ok(())
}

pub(crate) fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Writes the plot of `stamp-lab steps`: residual RMS (and replay position error) per step.
pub fn write_steps_plot(path: &Path, steps: &[Step]) -> Result<(), LabError> {
    draw_steps(path, steps).map_err(|e| out_err(path, e))
}

fn draw_steps(path: &Path, steps: &[Step]) -> DrawResult {
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let residual: Vec<(f64, f64)> = steps
        .iter()
        .enumerate()
        .map(|(k, s)| (k as f64, s.rms.max(1e-9)))
        .collect();
    let position: Vec<(f64, f64)> = steps
        .iter()
        .enumerate()
        .filter_map(|(k, s)| s.rms_position.map(|v| (k as f64, v.max(1e-9))))
        .collect();
    // What the plain count would give: its error is uniform over a cell, 1/sqrt(12) counts
    // RMS. Every step is read against it.
    let count_rms = 1.0 / 12f64.sqrt();
    let (y0, y1) = range(
        residual
            .iter()
            .chain(&position)
            .map(|p| p.1)
            .chain([count_rms])
            .map(f64::log10),
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Residual and replay error as each effect is added",
            ("sans-serif", 20),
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
        .map(|s| {
            s.model
                .last()
                .map(|m| format!("+{m}"))
                .unwrap_or_else(|| "ideal".into())
        })
        .collect();
    chart
        .configure_mesh()
        .x_labels(steps.len())
        .x_label_formatter(&|x| {
            names
                .get(x.round().max(0.0) as usize)
                .cloned()
                .unwrap_or_default()
        })
        .y_desc("RMS [counts]")
        .draw()?;
    // The residual is drawn wide underneath: where the two agree, both stay visible.
    for (pts, colour, width, name) in [
        (&residual, &BLUE, 4, "residual"),
        (&position, &RED, 1, "replay position error"),
    ] {
        let style = colour.stroke_width(width);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    }
    let grey = RGBColor(110, 110, 110);
    let last = steps.len() as f64 - 0.8;
    chart
        .draw_series(LineSeries::new(
            [(-0.2, count_rms), (last, count_rms)],
            grey.stroke_width(2),
        ))?
        .label("plain count (1/√12 = 0.289 counts RMS)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
