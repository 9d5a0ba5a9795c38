//! Drawing the scope: one chart per trace, stacked, and a status line.

use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph};
use ratatui::Frame;
use shm_schema::Units;

use crate::scope_traces::{y_range, Point, Traces, Trigger, TRACES};

/// One chart of the screen: its title and its points.
struct Panel {
    title: String,
    data: Vec<(f64, f64)>,
    /// A value that cannot be negative (a latency): its scale starts at zero at the lowest.
    non_negative: bool,
    /// The error against the reference, drawn in a colour of its own.
    error: bool,
}

/// The whole screen: the four traces, and the error against the reference on a scale of its
/// own after the position when the daemon has one (on the position's scale it would be a
/// flat line at zero).
pub fn draw(f: &mut Frame<'_>, traces: &Traces, units: &Units, status: &str) {
    let (from, to, shown) = traces.visible_span();
    let panels = panels(&shown, units);
    let mut constraints = vec![Constraint::Length(1)];
    constraints.extend(panels.iter().map(|_| Constraint::Fill(1)));
    constraints.push(Constraint::Length(1));
    let rows = Layout::vertical(constraints).split(f.area());
    let state = if traces.paused { "PAUSED" } else { "RUN" };
    let trigger = match traces.trigger {
        Trigger::Free => "free".to_string(),
        Trigger::Level(l) => format!("position rising through {l} {}", units.name()),
        Trigger::Flag(bit) => format!("flag {bit:#x}"),
    };
    let fired = traces.fired_at.map_or(String::new(), |t| format!(" (fired at {t:.3} s)"));
    let rate = traces.daemon_rate_hz.map_or(String::new(), |r| format!("  daemon at {r:.0} Hz"));
    f.render_widget(
        Paragraph::new(format!(
            "stampctl scope  {state}{rate}  time base {:.3} s  trigger {trigger}{fired}",
            traces.window
        )),
        rows[0],
    );
    for (k, panel) in panels.iter().enumerate() {
        f.render_widget(chart(panel, from, to), rows[k + 1]);
    }
    f.render_widget(
        Paragraph::new(Line::from(format!(
            "space pause  +/- time base  t re-arm trigger  s snapshot  q quit   {status}"
        ))),
        rows[panels.len() + 1],
    );
}

/// Whether to colour the traces: not when NO_COLOR is set (no-color.org; the scope only
/// ever draws on a terminal).
fn colour() -> bool {
    std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

fn panels(shown: &[Point], units: &Units) -> Vec<Panel> {
    let u = units.name();
    let trace = |k: usize, title: String| Panel {
        title,
        data: shown.iter().map(|p| (p.t, p.value(k))).collect(),
        non_negative: k == 3,
        error: false,
    };
    let mut panels = vec![trace(0, format!("{} ({u})", TRACES[0]))];
    let error: Vec<(f64, f64)> =
        shown.iter().filter_map(|p| Traces::error(p).map(|e| (p.t, e))).collect();
    if !error.is_empty() {
        panels.push(Panel {
            title: format!("error against the reference encoder ({u})"),
            data: error,
            non_negative: false,
            error: true,
        });
    }
    panels.push(trace(1, format!("{} ({u}/s)", TRACES[1])));
    panels.push(trace(2, format!("{} (V)", TRACES[2])));
    panels.push(trace(3, format!("{} (µs)", TRACES[3])));
    panels
}

/// One chart, its scale around its own values.
fn chart<'a>(panel: &'a Panel, from: f64, to: f64) -> Chart<'a> {
    let (mut lo, hi) = y_range(panel.data.iter().map(|p| p.1));
    if panel.non_negative {
        lo = lo.max(0.0);
    }
    let style = match (colour(), panel.error) {
        (false, _) => Style::default(),
        (true, false) => Style::default().fg(Color::Cyan),
        (true, true) => Style::default().fg(Color::Red),
    };
    let set = Dataset::default()
        .marker(Marker::Braille)
        .graph_type(GraphType::Line)
        .style(style)
        .data(&panel.data);
    let label = panel.data.last().map_or(String::new(), |p| format!("  now {:.4}", p.1));
    Chart::new(vec![set])
        .block(Block::bordered().title(format!("{}{label}", panel.title)))
        .x_axis(
            Axis::default()
                .bounds([from, to])
                .labels([format!("{from:.2} s"), format!("{to:.2} s")]),
        )
        .y_axis(Axis::default().bounds([lo, hi]).labels([format!("{lo:.3}"), format!("{hi:.3}")]))
}
