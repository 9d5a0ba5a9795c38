//! `compare --report DIR`: PNG plots of where the model fails and a Markdown page.

use std::fmt::Write as _;
use std::path::Path;

use crate::compare::{residuals, Comparison, Group};
use crate::data::Data;
use crate::report_plot::{self, sig2, Figure, Layer};
use crate::{LabError, Model};

/// Most points drawn in one scatter plot (evenly subsampled beyond).
const MAX_POINTS: usize = 20_000;

fn out_err(path: &Path, e: impl std::fmt::Display) -> LabError {
    LabError::Output { path: path.to_path_buf(), message: e.to_string() }
}

/// A model's name in titles and legends: its effects, or "ideal".
fn model_name(effects: &[String]) -> String {
    if effects.is_empty() {
        "ideal".to_string()
    } else {
        effects.join(" + ")
    }
}

/// The comparison and residuals of the model drawn underneath.
type Before = Option<(Comparison, Vec<f64>)>;

/// Writes `index.md` and its plots into `dir` (created if needed): `c` is `model`'s
/// comparison. `before` is the model the plots show underneath, for a before/after
/// overlay: `compare` passes the ideal model (none when `model` is ideal), `add` the model
/// it started from.
pub fn write_report(
    dir: &Path,
    data: &Data,
    model: &Model,
    c: &Comparison,
    before: Option<&Model>,
) -> Result<(), LabError> {
    std::fs::create_dir_all(dir).map_err(|e| out_err(dir, e))?;
    let before: Before = before.map(|m| (crate::compare(data, m), residuals(data, m)));
    residual_plots(dir, data, &residuals(data, model), c, &before)?;
    bar_plots(dir, c, &before)?;
    let page = markdown(c, before.as_ref().map(|b| &b.0), data.has_command);
    let path = dir.join("index.md");
    std::fs::write(&path, page).map_err(|e| out_err(&path, e))
}

/// A legend: the model's role (before, after, or the only one), name and RMS.
fn legend(c: &Comparison, role: &str) -> String {
    format!("{role}: {} (RMS {} counts)", model_name(&c.model), sig2(c.rms))
}

/// The role of the model compared: "after" under an overlay, else just "model".
fn after_role(before: &Before) -> &'static str {
    if before.is_some() {
        "after"
    } else {
        "model"
    }
}

/// What a residual is drawn against: file, name, axis label, and the x of edge `i`.
type Against<'a> = (&'a str, &'a str, &'a str, Box<dyn Fn(usize) -> f64 + 'a>);

fn residual_plots(
    dir: &Path,
    data: &Data,
    after: &[f64],
    c: &Comparison,
    before: &Before,
) -> Result<(), LabError> {
    let d = &data.edges;
    let cpr = i64::from(data.counts_per_rev);
    let mut plots: Vec<Against<'_>> = vec![
        ("residual_vs_time.png", "time", "time [s]", Box::new(|i| d.t[i])),
        (
            "residual_vs_angle.png",
            "shaft angle",
            "edge within a revolution [counts]",
            Box::new(move |i| d.edge[i].rem_euclid(cpr) as f64),
        ),
        (
            "residual_vs_velocity.png",
            "velocity",
            "reference velocity [counts/s]",
            Box::new(|i| d.velocity[i]),
        ),
        (
            "residual_vs_acceleration.png",
            "acceleration",
            "reference acceleration [counts/s²]",
            Box::new(|i| d.acceleration[i]),
        ),
    ];
    if data.has_command {
        plots.push((
            "residual_vs_command.png",
            "command",
            "command [V]",
            Box::new(|i| d.command[i]),
        ));
    }
    let dots_of = |r: &[f64], x: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        let step = (r.len() / MAX_POINTS).max(1);
        (0..r.len()).step_by(step).map(|i| (x(i), r[i])).collect()
    };
    for (file, against, x_label, x) in &plots {
        let figure = Figure {
            title: format!("Residual against {against}, model: {}", model_name(&c.model)),
            x_label,
            y_label: "residual: measured − reference − model [counts]",
            before: before
                .as_ref()
                .map(|(bc, br)| Layer { name: legend(bc, "before"), points: dots_of(br, x) }),
            after: Layer { name: legend(c, after_role(before)), points: dots_of(after, x) },
        };
        let path = dir.join(file);
        report_plot::dots(&path, &figure, c.noise_floor).map_err(|e| out_err(&path, e))?;
    }
    Ok(())
}

/// The amplitude of each order of rotation shown.
fn orders(c: &Comparison) -> Vec<(f64, f64)> {
    c.orders.iter().map(|o| (f64::from(o.order), o.amplitude)).collect()
}

/// The mean residual in each quadrature state.
fn by_count_mod_4(c: &Comparison) -> Vec<(f64, f64)> {
    c.by_count_mod_4.iter().enumerate().map(|(k, g)| (k as f64, g.mean)).collect()
}

/// A bar plot: file, title (before the model's name), axis labels, and its bars.
type BarPlot =
    (&'static str, &'static str, &'static str, &'static str, fn(&Comparison) -> Vec<(f64, f64)>);

fn bar_plots(dir: &Path, c: &Comparison, before: &Before) -> Result<(), LabError> {
    let plots: [BarPlot; 2] = [
        (
            "orders.png",
            "Residual per order of rotation (largest orders)",
            "order of rotation [cycles/rev]",
            "amplitude [counts]",
            orders,
        ),
        (
            "count_mod_4.png",
            "Mean residual by count mod 4 (quadrature states)",
            "count mod 4",
            "mean residual [counts]",
            by_count_mod_4,
        ),
    ];
    for (file, title, x_label, y_label, points) in plots {
        let figure = Figure {
            title: format!("{title}, model: {}", model_name(&c.model)),
            x_label,
            y_label,
            before: before
                .as_ref()
                .map(|(bc, _)| Layer { name: legend(bc, "before"), points: points(bc) }),
            after: Layer { name: legend(c, after_role(before)), points: points(c) },
        };
        let path = dir.join(file);
        report_plot::bars(&path, &figure).map_err(|e| out_err(&path, e))?;
    }
    Ok(())
}

fn markdown(c: &Comparison, before: Option<&Comparison>, has_command: bool) -> String {
    let mut s = String::new();
    let model = model_name(&c.model);
    let _ = writeln!(s, "# stamp-lab compare\n\nModel: **{model}**; reference: {}.\n", c.reference);
    if let Some(b) = before {
        let _ = writeln!(
            s,
            "Before (drawn underneath in the plots): **{}**, residual RMS {:.5} counts, max {:.5} counts.\n",
            model_name(&b.model),
            b.rms,
            b.max
        );
    }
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
    let _ = writeln!(s, "## Against acceleration\n\n![](residual_vs_acceleration.png)\n");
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
    let _ =
        writeln!(s, "| group | transitions | mean [counts] | rms [counts] |\n|---|---|---|---|");
    for g in groups {
        let _ = writeln!(s, "| {} | {} | {:+.5} | {:.5} |", g.label, g.edges, g.mean, g.rms);
    }
    s.push('\n');
}

pub(crate) fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}
