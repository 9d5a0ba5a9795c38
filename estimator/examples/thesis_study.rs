//! Reproduces the simulation study of chapter 4 of the time-stamping thesis (Verschuren,
//! 2006) with this crate's estimators, on exactly simulated transitions latched on a 50 ns
//! clock and sampled at 10 kHz.
//!
//! ```text
//! cargo run --release -p estimator --example thesis_study
//! ```
//!
//! Writes `target/thesis_study/study.csv` (one row per setting, estimator = the fit),
//! `study.md` (the tables) and one PNG plot per table.

#![allow(clippy::unwrap_used)]

#[path = "../tests/suite/support.rs"]
mod support;

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use estimator::{
    FiniteDifference, FitConfig, KalmanConfig, KalmanEstimator, PositionEstimator,
    TimeStampEstimator, Transition, TriggerMode,
};
use plot_style::{log_tick_label, palette, tick_label};
use plotters::prelude::*;
use support::*;

const FS: f64 = 10_000.0;
const SETTINGS: [(u8, u8); 9] =
    [(1, 3), (1, 4), (1, 5), (2, 3), (2, 4), (2, 5), (3, 4), (3, 5), (3, 5)];

/// One simulated input: the thesis' x = v t + A sin 2πft, given by its velocity ripple.
#[derive(Clone, Copy, Debug)]
struct Profile {
    v: f64,
    dv: f64,
    f: f64,
}

/// Everything measured for one setting.
#[derive(Clone, Debug)]
struct Result1 {
    case: &'static str,
    profile: Profile,
    order: u8,
    stamps: u8,
    skip: u32,
    delay_s: f64,
    rms_position: f64,
    rms_quantized: f64,
    rms_velocity: f64,
    rms_velocity_fd: f64,
    rms_position_kalman: f64,
    rms_velocity_kalman: f64,
}

/// A profile simulated once: its exact transitions and the sample times.
struct Simulated {
    profile: Profile,
    all: Vec<Exact>,
    times: Vec<f64>,
}

impl Simulated {
    fn new(profile: Profile) -> Simulated {
        let (x, _) = ripple(profile.v, profile.dv, profile.f);
        // Warm up 5 ms, then at least 50 ms and at least 2 ripple periods.
        let span = (2.0 / profile.f).max(0.05);
        let end = 0.005 + span + 0.001;
        let peak = (profile.v + profile.dv) * COUNTS_PER_RAD;
        let dt = (0.2 / peak).min(1e-5);
        let all = exact_transitions(&x, 0.0, end, dt);
        let times = sample_times(0.005, FS, (span * FS) as usize);
        Simulated { profile, all, times }
    }

    fn run(&self, est: &mut dyn PositionEstimator, stored: &[Transition]) -> Vec<Row> {
        let (x, v) = ripple(self.profile.v, self.profile.dv, self.profile.f);
        run(est, &x, &v, &self.all, stored, &self.times, 5, 0)
    }

    fn measure(&self, case: &'static str, order: u8, stamps: u8, mode: TriggerMode) -> Result1 {
        let stored = stored(&self.all, mode, 0);
        let cfg = FitConfig { order, stamps, mode, ..FitConfig::fixed(2, 3) };
        let mut fit: TimeStampEstimator<5> = TimeStampEstimator::new(cfg).unwrap();
        let rows = self.run(&mut fit, &stored);
        let mut fd = FiniteDifference::new(CLOCK_HZ).unwrap();
        let fd_rows = self.run(&mut fd, &stored);
        let kalman_rows = self.best_kalman(&stored, mode);
        let (skip, delay_s) = match mode {
            TriggerMode::Skip(s) => (s, 0.0),
            TriggerMode::Delay(ticks) => (0, ticks as f64 / CLOCK_HZ),
            TriggerMode::Normal => (0, 0.0),
        };
        Result1 {
            case,
            profile: self.profile,
            order,
            stamps,
            skip,
            delay_s,
            rms_position: rms_position(&rows),
            rms_quantized: rms_quantized(&rows),
            rms_velocity: rms_velocity(&rows),
            rms_velocity_fd: rms_velocity(&fd_rows),
            rms_position_kalman: rms_position(&kalman_rows),
            rms_velocity_kalman: rms_velocity(&kalman_rows),
        }
    }

    /// The Kalman baseline at its best: the jerk intensity chosen from a grid, per profile,
    /// by its position error (so it competes at full strength).
    fn best_kalman(&self, stored: &[Transition], mode: TriggerMode) -> Vec<Row> {
        let mut best: Option<(f64, Vec<Row>)> = None;
        for exp in (8..=18).step_by(2) {
            let cfg = KalmanConfig { mode, jerk_psd: 10f64.powi(exp), ..KalmanConfig::default() };
            let mut k = KalmanEstimator::new(cfg).unwrap();
            let rows = self.run(&mut k, stored);
            let rms = rms_position(&rows);
            if best.as_ref().is_none_or(|(b, _)| rms < *b) {
                best = Some((rms, rows));
            }
        }
        best.map(|(_, rows)| rows).unwrap_or_default()
    }
}

fn case_a() -> Vec<Result1> {
    let sim = Simulated::new(Profile { v: 100.0, dv: 10.0, f: 200.0 });
    [(1, 3), (1, 5), (2, 3), (2, 5), (3, 4), (3, 5)]
        .into_iter()
        .map(|(o, n)| sim.measure("a", o, n, TriggerMode::Normal))
        .collect()
}

fn case_b() -> Vec<Result1> {
    let speeds = [10.0, 20.0, 35.0, 50.0, 75.0, 100.0, 150.0, 200.0, 250.0, 300.0];
    speeds
        .iter()
        .flat_map(|&v| {
            let sim = Simulated::new(Profile { v, dv: 0.1 * v, f: 100.0 });
            distinct_settings()
                .map(move |(o, n)| sim.measure("b", o, n, TriggerMode::Normal))
                .collect::<Vec<_>>()
        })
        .collect()
}

fn case_c() -> Vec<Result1> {
    let freqs = [25.0, 50.0, 100.0, 200.0, 250.0, 350.0, 500.0, 750.0, 1000.0];
    freqs
        .iter()
        .flat_map(|&f| {
            let sim = Simulated::new(Profile { v: 250.0, dv: 25.0, f });
            distinct_settings()
                .map(move |(o, n)| sim.measure("c", o, n, TriggerMode::Normal))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Appendix B's eight profiles (amplitude A in radians), each in skip 0-10 and delay 0-1 ms,
/// with the thesis' order 3 through 5 stamps.
fn case_d() -> Vec<Result1> {
    let profiles = [
        (50.0, 0.1, 50.0),
        (50.0, 0.1, 500.0),
        (50.0, 0.75, 50.0),
        (50.0, 0.75, 500.0),
        (250.0, 0.1, 50.0),
        (250.0, 0.1, 500.0),
        (250.0, 0.75, 50.0),
        (250.0, 0.75, 500.0),
    ];
    let mut out = Vec::new();
    for (v, a, f) in profiles {
        let sim = Simulated::new(Profile { v, dv: a * 2.0 * std::f64::consts::PI * f, f });
        for (order, stamps) in [(3, 5), (4, 5)] {
            for s in 0..=10 {
                out.push(sim.measure("d", order, stamps, TriggerMode::Skip(s)));
            }
            for d in [0.05e-3, 0.1e-3, 0.25e-3, 0.5e-3, 0.75e-3, 1e-3] {
                let ticks = (d * CLOCK_HZ) as u64;
                out.push(sim.measure("d", order, stamps, TriggerMode::Delay(ticks)));
            }
        }
    }
    out
}

fn distinct_settings() -> impl Iterator<Item = (u8, u8)> + Clone {
    SETTINGS.into_iter().enumerate().filter(|(i, s)| !SETTINGS[..*i].contains(s)).map(|(_, s)| s)
}

fn workspace_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().unwrap_or(manifest).to_path_buf()
}

fn out_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"));
    target.join("thesis_study")
}

fn write_csv(path: &Path, rows: &[Result1]) -> Result<()> {
    let mut s = String::from(
        "case,v_rad_s,dv_rad_s,f_hz,order,stamps,skip,delay_s,rms_position,rms_quantized,rms_velocity,rms_velocity_fd,rms_position_kalman,rms_velocity_kalman\n",
    );
    for r in rows {
        let p = r.profile;
        writeln!(
            s,
            "{},{},{},{},{},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
            r.case,
            p.v,
            p.dv,
            p.f,
            r.order,
            r.stamps,
            r.skip,
            r.delay_s,
            r.rms_position,
            r.rms_quantized,
            r.rms_velocity,
            r.rms_velocity_fd,
            r.rms_position_kalman,
            r.rms_velocity_kalman
        )?;
    }
    fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

fn markdown(rows: &[Result1]) -> Result<String> {
    let mut s = String::from("# Thesis study (chapter 4), reproduced\n\n");
    s += "Made by `cargo run --release -p estimator --example thesis_study`. Errors are RMS \
          over the sampled cycles at 10 kHz: position in counts of a 400 counts/rev encoder, \
          velocity in counts/s. `fit` is the time-stamp polynomial; `FD` finite difference of \
          the count; `Kalman` the constant-acceleration Kalman filter on the transitions, its \
          jerk intensity tuned per row from a grid.\n\n";
    let header = "| v rad/s | dv rad/s | f Hz | order | stamps | skip | delay ms | count | fit | Kalman | v fit | v FD | v Kalman |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (case, title) in [
        ("a", "(a) v = 100 rad/s, 10 rad/s ripple at 200 Hz"),
        (
            "b",
            "(b) v from 10 to 300 rad/s, ripple 10 % of v at 100 Hz",
        ),
        (
            "c",
            "(c) ripple frequency 25-1000 Hz at v = 250 rad/s (ripple 25 rad/s)",
        ),
        (
            "d",
            "(d) skip 0-10 and delay 0-1 ms on the profiles of appendix B, orders 3 and 4, 5 stamps",
        ),
    ] {
        writeln!(s, "## {title}\n\n![{case}](case_{case}.png)\n")?;
        if case == "d" {
            s += "![d, delay](case_d_delay.png)\n\n";
        }
        s += header;
        for r in rows.iter().filter(|r| r.case == case) {
            let p = r.profile;
            writeln!(
                s,
                "| {} | {:.1} | {} | {} | {} | {} | {} | {:.4} | {:.5} | {:.5} | {:.1} | {:.1} | {:.1} |",
                p.v, p.dv, p.f, r.order, r.stamps, r.skip, r.delay_s * 1e3, r.rms_quantized,
                r.rms_position, r.rms_position_kalman, r.rms_velocity, r.rms_velocity_fd,
                r.rms_velocity_kalman
            )?;
        }
        s += "\n";
    }
    Ok(s)
}

type Series = (String, Vec<(f64, f64)>);

/// A series' colour and line width: the count in grey (the reference every fit is read
/// against), the fits in the shared colour-blind-safe palette, each its own. Case (d) has
/// two orders per profile, more series than the palette has colours: there a profile has
/// one colour, order 3 a thick line and order 4 a thin one.
fn style(series: &[Series], k: usize) -> (RGBColor, u32) {
    let name = series[k].0.as_str();
    if name == "count" {
        (palette::GREY, 2)
    } else if series.len() > palette::SERIES.len() {
        let width = if name.ends_with("order 4") { 1 } else { 3 };
        (palette::series(k / 2), width)
    } else {
        (palette::series(k), 2)
    }
}

/// A log axis' label: only at 1, 2 and 5 times a power of ten (the others crowd).
fn log_label(v: f64) -> String {
    let m = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0].iter().any(|r| (m - r).abs() < 1e-6) {
        log_tick_label(v)
    } else {
        String::new()
    }
}

/// The x axis: linear, logarithmic, or named points at 0, 1, 2, ...
enum XAxis<'a> {
    Linear,
    Log,
    Named(&'a [String]),
}

fn plot(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[Series],
    x_axis: XAxis<'_>,
) -> Result<()> {
    let root = BitMapBackend::new(path, (1080, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    // The legend to the right of the chart, where it covers no curve; wide enough for the
    // longest name of case (d).
    let (area, legend) = root.split_horizontally(800);
    let xs = series.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
    let (x_min, x_max) = xs.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let ys = series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1.max(1e-6)));
    let (y_min, y_max) = ys.fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
    let y_range = (y_min / 1.5..y_max * 1.5).log_scale();
    let mut builder = ChartBuilder::on(&area);
    let chart = builder
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70);
    macro_rules! draw {
        ($chart:expr, $x_label:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc("RMS position error [counts], log scale")
                .x_label_formatter(&$x_label)
                .y_label_formatter(&|y| log_label(*y))
                .draw()?;
            for (i, (_, points)) in series.iter().enumerate() {
                let (colour, width) = style(series, i);
                chart.draw_series(LineSeries::new(
                    points.iter().map(|&(x, y)| (x, y.max(1e-6))),
                    colour.stroke_width(width),
                ))?;
                chart.draw_series(
                    points.iter().map(|&(x, y)| Circle::new((x, y.max(1e-6)), 3, colour.filled())),
                )?;
            }
        }};
    }
    let pad = (x_max - x_min).max(1.0) * 0.03;
    let span = x_max - x_min + 2.0 * pad;
    match x_axis {
        XAxis::Log => draw!(
            chart.build_cartesian_2d((x_min * 0.9..x_max * 1.1).log_scale(), y_range)?,
            |x: &f64| log_label(*x)
        ),
        XAxis::Linear => {
            draw!(chart.build_cartesian_2d(x_min - pad..x_max + pad, y_range)?, |x: &f64| {
                tick_label(*x, span)
            })
        }
        XAxis::Named(names) => {
            draw!(chart.build_cartesian_2d(x_min - pad..x_max + pad, y_range)?, |x: &f64| {
                let i = x.round();
                let name = names.get(i.max(0.0) as usize);
                match name {
                    Some(n) if (x - i).abs() < 1e-6 => n.clone(),
                    _ => String::new(),
                }
            })
        }
    }
    for (i, (name, _)) in series.iter().enumerate() {
        let ((colour, width), y) = (style(series, i), 60 + 22 * i as i32);
        legend.draw(&PathElement::new([(8, y), (34, y)], colour.stroke_width(width + 1)))?;
        legend.draw(&Text::new(name.as_str(), (42, y - 7), ("sans-serif", 14).into_font()))?;
    }
    root.present()?;
    Ok(())
}

fn by_setting(rows: &[Result1], case: &str, x: impl Fn(&Result1) -> f64) -> Vec<Series> {
    let mut out: Vec<Series> = distinct_settings()
        .map(|(o, n)| {
            let points = rows
                .iter()
                .filter(|r| r.case == case && r.order == o && r.stamps == n)
                .map(|r| (x(r), r.rms_position))
                .collect();
            (format!("order {o}, {n} stamps"), points)
        })
        .filter(|(_, p): &Series| !p.is_empty())
        .collect();
    let quantized = rows.iter().filter(|r| r.case == case && r.order == 3 && r.stamps == 5);
    out.push(("count".into(), quantized.map(|r| (x(r), r.rms_quantized)).collect()));
    out
}

fn plots(dir: &Path, rows: &[Result1]) -> Result<()> {
    let a: Vec<Series> = ["fit", "Kalman", "count"]
        .iter()
        .map(|&name| {
            let points = rows
                .iter()
                .filter(|r| r.case == "a")
                .enumerate()
                .map(|(i, r)| {
                    let y = match name {
                        "fit" => r.rms_position,
                        "Kalman" => r.rms_position_kalman,
                        _ => r.rms_quantized,
                    };
                    (i as f64, y)
                })
                .collect();
            (name.to_string(), points)
        })
        .collect();
    let settings: Vec<String> = rows
        .iter()
        .filter(|r| r.case == "a")
        .map(|r| format!("order {}, {} stamps", r.order, r.stamps))
        .collect();
    let series_d = |use_delay: bool| -> Vec<Series> {
        let mut acc: Vec<Series> = Vec::new();
        for r in rows.iter().filter(|r| r.case == "d") {
            let x = if use_delay { r.delay_s * 1e3 } else { r.skip as f64 };
            let normal = r.skip == 0 && r.delay_s == 0.0;
            if !normal && use_delay != (r.delay_s > 0.0) {
                continue;
            }
            let p = r.profile;
            let a = p.dv / (2.0 * std::f64::consts::PI * p.f);
            let name = format!("v={} A={a:.2} f={} order {}", p.v, p.f, r.order);
            match acc.iter_mut().find(|(n, _)| *n == name) {
                Some((_, points)) => points.push((x, r.rms_position)),
                None => acc.push((name, vec![(x, r.rms_position)])),
            }
        }
        acc
    };
    let figures = [
        (
            "case_a.png",
            "(a) each fixed setting against the Kalman filter and the count",
            "setting of the fit",
            a,
            XAxis::Named(&settings),
        ),
        (
            "case_b.png",
            "(b) ripple 10 % of v at 100 Hz",
            "v [rad/s]",
            by_setting(rows, "b", |r| r.profile.v),
            XAxis::Log,
        ),
        (
            "case_c.png",
            "(c) v = 250 rad/s, ripple 25 rad/s",
            "ripple frequency [Hz]",
            by_setting(rows, "c", |r| r.profile.f),
            XAxis::Log,
        ),
        ("case_d.png", "(d) skip mode, 5 stamps", "skip", series_d(false), XAxis::Linear),
        (
            "case_d_delay.png",
            "(d) delay mode, 5 stamps",
            "delay [ms]",
            series_d(true),
            XAxis::Linear,
        ),
    ];
    for (file, title, x_label, series, x_axis) in figures {
        plot(&dir.join(file), title, x_label, &series, x_axis)?;
    }
    Ok(())
}

fn main() -> Result<()> {
    let dir = out_dir();
    fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut rows = case_a();
    rows.extend(case_b());
    rows.extend(case_c());
    rows.extend(case_d());
    write_csv(&dir.join("study.csv"), &rows)?;
    let md = markdown(&rows)?;
    fs::write(dir.join("study.md"), &md)?;
    plots(&dir, &rows)?;
    print!("{}", md.split("## (b)").next().unwrap_or(""));
    println!("wrote {}", dir.display());
    Ok(())
}
