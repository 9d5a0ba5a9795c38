//! Drawing the scope: one chart per trace, stacked, and a status line.

use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph};
use ratatui::Frame;
use shm_schema::Units;

use crate::scope_traces::{y_range, Traces, Trigger, TRACES};

/// The whole screen.
pub fn draw(f: &mut Frame<'_>, traces: &Traces, units: &Units, status: &str) {
    let rows = Layout::vertical([
        Constraint::Length(1),
        Constraint::Fill(1),
        Constraint::Fill(1),
        Constraint::Fill(1),
        Constraint::Fill(1),
        Constraint::Length(1),
    ])
    .split(f.area());
    let (from, to, shown) = traces.visible_span();
    let state = if traces.paused { "PAUSED" } else { "RUN" };
    let trigger = match traces.trigger {
        Trigger::Free => "free".to_string(),
        Trigger::Level(l) => format!("position rising through {l} {}", units.name()),
        Trigger::Flag(bit) => format!("flag {bit:#x}"),
    };
    let fired = traces
        .fired_at
        .map_or(String::new(), |t| format!(" (fired at {t:.3} s)"));
    f.render_widget(
        Paragraph::new(format!(
            "stampctl scope  {state}  time base {:.3} s  trigger {trigger}{fired}",
            traces.window
        )),
        rows[0],
    );
    let names = trace_titles(units);
    for (k, name) in names.iter().enumerate() {
        let data: Vec<(f64, f64)> = shown.iter().map(|p| (p.t, p.value(k))).collect();
        let extra: Vec<(f64, f64)> = if k == 0 {
            // The error against the reference, when the daemon has one.
            shown
                .iter()
                .filter_map(|p| Traces::error(p).map(|e| (p.t, e)))
                .collect()
        } else {
            Vec::new()
        };
        let latest = shown.last().map(|p| p.value(k));
        f.render_widget(chart(name, &data, &extra, from, to, latest), rows[k + 1]);
    }
    f.render_widget(
        Paragraph::new(Line::from(format!(
            "space pause  +/- time base  t re-arm trigger  s snapshot  q quit   {status}"
        ))),
        rows[5],
    );
}

/// Whether to colour the traces: not when NO_COLOR is set (no-color.org; the scope only
/// ever draws on a terminal).
fn colour() -> bool {
    std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

fn trace_titles(units: &Units) -> [String; 4] {
    let u = units.name();
    let error = if colour() {
        "error against the reference in red"
    } else {
        "error against the reference dotted"
    };
    [
        format!("{} ({u}; {error})", TRACES[0]),
        format!("{} ({u}/s)", TRACES[1]),
        format!("{} (V)", TRACES[2]),
        format!("{} (µs)", TRACES[3]),
    ]
}

fn chart<'a>(
    title: &'a str,
    data: &'a [(f64, f64)],
    extra: &'a [(f64, f64)],
    from: f64,
    to: f64,
    latest: Option<f64>,
) -> Chart<'a> {
    let (lo, hi) = y_range(data.iter().chain(extra).map(|p| p.1));
    // Without colour the error is told apart by its marker.
    let (trace, error, error_marker) = if colour() {
        (
            Style::default().fg(Color::Cyan),
            Style::default().fg(Color::Red),
            Marker::Braille,
        )
    } else {
        (Style::default(), Style::default(), Marker::Dot)
    };
    let mut sets = vec![Dataset::default()
        .marker(Marker::Braille)
        .graph_type(GraphType::Line)
        .style(trace)
        .data(data)];
    if !extra.is_empty() {
        sets.push(
            Dataset::default()
                .marker(error_marker)
                .graph_type(GraphType::Line)
                .style(error)
                .data(extra),
        );
    }
    let label = latest.map_or(String::new(), |v| format!("  now {v:.4}"));
    Chart::new(sets)
        .block(Block::bordered().title(format!("{title}{label}")))
        .x_axis(
            Axis::default()
                .bounds([from, to])
                .labels([format!("{from:.2} s"), format!("{to:.2} s")]),
        )
        .y_axis(
            Axis::default()
                .bounds([lo, hi])
                .labels([format!("{lo:.3}"), format!("{hi:.3}")]),
        )
}
