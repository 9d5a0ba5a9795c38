//! `stampctl scope`: a live terminal scope (works over SSH): position (and the reference
//! encoder's), velocity, command and wake-up latency, with a time base, pause, a trigger on
//! a level or a flag, and a one-key snapshot to a recording and a PNG.
//!
//! Keys: `space` pause/run, `+`/`-` time base, `t` arm the trigger again, `s` snapshot,
//! `q` quit.

use std::io::Stdout;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use crossterm::event::{self, Event, KeyCode, KeyEventKind};
use crossterm::terminal::{disable_raw_mode, enable_raw_mode};
use crossterm::terminal::{EnterAlternateScreen, LeaveAlternateScreen};
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use shm_schema::{Units, FLAG_NAMES};
use stampd_client::{Client, ClientError, ClientRole};

use crate::connect::{seconds, Connect};
use crate::scope_snapshot;
use crate::scope_traces::{Traces, Trigger};
use crate::scope_view;

/// `stampctl scope` arguments.
#[derive(Debug, clap::Args)]
pub struct ScopeArgs {
    #[command(flatten)]
    connect: Connect,
    /// Time base: the span shown, s (`+`/`-` double and halve it).
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    window: f64,
    /// Trigger when the position rises through this level (the daemon's units).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "trigger_flag")]
    trigger_level: Option<f64>,
    /// Trigger when this estimate flag becomes set (e.g. DEADLINE_MISSED, CLAMPED).
    #[arg(long)]
    trigger_flag: Option<String>,
    /// Reference counts per estimated count (channel 1 over channel 2 counts per
    /// revolution; the simulator's 400 / 20000), for the error against the reference.
    #[arg(long, default_value_t = 0.02)]
    reference_ratio: f64,
    /// Where `s` writes its snapshot: `OUT.N/` (a recording) and `OUT.N.png`, N the first
    /// free number (`--snapshot` is the old spelling).
    #[arg(
        short = 'o',
        long = "out",
        alias = "snapshot",
        value_name = "PATH",
        default_value = "scope-snapshot"
    )]
    snapshot: PathBuf,
    /// The device stamp clock, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 20e6)]
    clock_hz: f64,
    /// The daemon's servo rate, Hz, or a higher one: sizes the memory for the longest time
    /// base (`--max-rate-hz` is the old spelling).
    #[arg(long = "rate", alias = "max-rate-hz", value_name = "HZ", default_value_t = 20000.0)]
    max_rate_hz: f64,
}

/// The longest time base, s.
const MAX_WINDOW: f64 = 60.0;

/// Runs the scope until `q` (or the daemon goes away for good).
pub fn run(args: &ScopeArgs) -> anyhow::Result<()> {
    let window = seconds("--window", args.window)?.as_secs_f64().min(MAX_WINDOW);
    let trigger = trigger(args)?;
    if !(args.reference_ratio.is_finite() && args.reference_ratio > 0.0) {
        anyhow::bail!("--reference-ratio: {} must be > 0", args.reference_ratio);
    }
    let mut client = args.connect.open(ClientRole::default())?;
    let capacity = (MAX_WINDOW * args.max_rate_hz) as usize;
    let mut traces = Traces::new(capacity, window, args.clock_hz, args.reference_ratio);
    traces.trigger = trigger;
    let mut terminal = start_terminal()?;
    let result = scope_loop(args, &mut client, &mut traces, &mut terminal);
    stop_terminal(&mut terminal);
    result
}

fn trigger(args: &ScopeArgs) -> anyhow::Result<Trigger> {
    if let Some(level) = args.trigger_level {
        return Ok(Trigger::Level(level));
    }
    let Some(name) = &args.trigger_flag else {
        return Ok(Trigger::Free);
    };
    FLAG_NAMES
        .iter()
        .find(|(_, n)| n.eq_ignore_ascii_case(name))
        .map(|(bit, _)| Trigger::Flag(*bit))
        .ok_or_else(|| {
            let names: Vec<&str> = FLAG_NAMES.iter().map(|(_, n)| *n).collect();
            anyhow::anyhow!("--trigger-flag: `{name}` is not one of {}", names.join(", "))
        })
}

type Term = Terminal<CrosstermBackend<Stdout>>;

fn start_terminal() -> anyhow::Result<Term> {
    enable_raw_mode().context("the terminal refused raw mode (is this a terminal?)")?;
    crossterm::execute!(std::io::stdout(), EnterAlternateScreen)?;
    Ok(Terminal::new(CrosstermBackend::new(std::io::stdout()))?)
}

fn stop_terminal(terminal: &mut Term) {
    // Best effort: the terminal is left as usable as possible whatever failed.
    let _ = disable_raw_mode();
    let _ = crossterm::execute!(terminal.backend_mut(), LeaveAlternateScreen);
    let _ = terminal.show_cursor();
}

/// The screen's refresh period.
const FRAME: Duration = Duration::from_millis(50);

fn scope_loop(
    args: &ScopeArgs,
    client: &mut Client,
    traces: &mut Traces,
    terminal: &mut Term,
) -> anyhow::Result<()> {
    let mut units = Units::default();
    let mut status = String::from("running");
    let mut next_frame = Instant::now();
    loop {
        // Every estimate, in order (not only the newest, as a controller would).
        match client.wait_event(Duration::from_millis(10)) {
            Ok(_) | Err(ClientError::Ipc(_)) => (),
            Err(e) => return Err(e).context("waiting for estimates"),
        }
        while let Some(e) = client.receive_estimate()? {
            units = client.units()?;
            traces.push(&e, &units);
        }
        while event::poll(Duration::ZERO)? {
            if let Event::Key(key) = event::read()? {
                if key.kind != KeyEventKind::Press {
                    continue;
                }
                match key.code {
                    KeyCode::Char('q') | KeyCode::Esc => return Ok(()),
                    KeyCode::Char(' ') => traces.paused = !traces.paused,
                    KeyCode::Char('+') => traces.window = (traces.window * 2.0).min(MAX_WINDOW),
                    KeyCode::Char('-') => traces.window = (traces.window / 2.0).max(0.01),
                    KeyCode::Char('t') => traces.arm(),
                    KeyCode::Char('s') => {
                        status = match scope_snapshot::write(&args.snapshot, traces, &units) {
                            Ok(png) => format!("snapshot: {}", png.display()),
                            Err(e) => format!("snapshot failed: {e:#}"),
                        }
                    }
                    _ => (),
                }
            }
        }
        if Instant::now() >= next_frame {
            if let Some(stats) = client.stats()? {
                traces.daemon_rate_hz = Some(stats.rate_hz);
            }
            if !client.daemon_present() {
                status = "the daemon is gone".into();
            }
            terminal.draw(|f| scope_view::draw(f, traces, &units, &status))?;
            next_frame = Instant::now() + FRAME;
        }
    }
}
