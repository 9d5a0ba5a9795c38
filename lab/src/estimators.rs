//! `estimators`: every estimator and setting replayed on a recording against its reference,
//! ranked by position and velocity error, and the best one the daemon can run written as
//! its `[estimator]` configuration.
//!
//! The time-stamp fit (fixed or adaptive) replays with the model's corrections; the
//! baselines (count, finite difference, inverse time, hostmot2, Kalman) know no model and
//! replay on the raw stamps. All are scored like `replay`: RMS against the reference with
//! the counters' constant alignment removed, 10 cycles at each end left out.

use std::fmt;
use std::str::FromStr;

use estimator::{
    CountEstimator, FiniteDifference, Hostmot2, InverseTime, KalmanConfig, KalmanEstimator,
    PositionEstimator, Sample,
};
use recording::Recording;
use serde::Serialize;

use crate::data::Data;
use crate::replay::{cycle_segments, report_every, score, stored, trigger_name};
use crate::{LabError, Model, ReplayConfig, ReplayRow, ReplaySummary, StoreMode};

/// One estimator with its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Choice {
    /// The time-stamp fit of `order` through `stamps` stamps (the daemon's).
    Fit {
        /// Polynomial order.
        order: u8,
        /// Stamps in the window.
        stamps: u8,
    },
    /// The fit choosing order (up to `order`) and window (up to `stamps`) each cycle.
    Adaptive {
        /// Highest order.
        order: u8,
        /// Largest window.
        stamps: u8,
    },
    /// The plain count.
    Count,
    /// Count differences per cycle.
    FiniteDifference,
    /// Counts over the time between the newest stamps.
    InverseTime,
    /// LinuxCNC hostmot2's rule.
    Hostmot2,
    /// A constant-acceleration Kalman filter updated at each stamp.
    Kalman {
        /// Power spectral density of the white jerk, counts²/s⁵.
        jerk_psd: f64,
    },
}

/// The names `--estimator` takes.
pub const ESTIMATOR_NAMES: &str =
    "fit, adaptive, count, finite-difference, inverse-time, hostmot2, kalman";

impl Choice {
    /// The estimator's name, as `--estimator` takes it.
    pub fn name(&self) -> &'static str {
        match self {
            Choice::Fit { .. } => "fit",
            Choice::Adaptive { .. } => "adaptive",
            Choice::Count => "count",
            Choice::FiniteDifference => "finite-difference",
            Choice::InverseTime => "inverse-time",
            Choice::Hostmot2 => "hostmot2",
            Choice::Kalman { .. } => "kalman",
        }
    }

    /// Its settings as text (empty when it has none).
    pub fn setting(&self) -> String {
        match self {
            Choice::Fit { order, stamps } => format!("order {order}, {stamps} stamps"),
            Choice::Adaptive { order, stamps } => {
                format!("orders 1-{order}, up to {stamps} stamps")
            }
            Choice::Kalman { jerk_psd } => format!("jerk psd {jerk_psd:.0e}"),
            _ => String::new(),
        }
    }

    /// With `--order`, `--stamps` and `--jerk-psd` applied where the estimator has them.
    pub fn with_settings(self, order: u8, stamps: u8, jerk_psd: f64) -> Choice {
        match self {
            Choice::Fit { .. } => Choice::Fit { order, stamps },
            Choice::Adaptive { .. } => Choice::Adaptive { order, stamps },
            Choice::Kalman { .. } => Choice::Kalman { jerk_psd },
            c => c,
        }
    }

    /// Whether the daemon's `[estimator]` section can name it: a fixed fit of at most
    /// [`estimator::MAX_ORDER`] through at most [`estimator::MAX_STAMPS`] stamps (the
    /// daemon keeps that many stamps across cycles, as replay does; `stampd --check-config`
    /// takes the same limits).
    pub fn daemon_runs(&self) -> bool {
        matches!(self, Choice::Fit { order, stamps }
            if *order <= estimator::MAX_ORDER && usize::from(*stamps) <= estimator::MAX_STAMPS)
    }
}

impl fmt::Display for Choice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.setting();
        if s.is_empty() {
            f.write_str(self.name())
        } else {
            write!(f, "{} ({s})", self.name())
        }
    }
}

/// A name that is none of the estimators.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown estimator {0:?}; the estimators are {ESTIMATOR_NAMES}")]
pub struct UnknownEstimator(pub String);

impl FromStr for Choice {
    type Err = UnknownEstimator;

    /// The estimator with its default settings.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "fit" => Choice::Fit { order: 2, stamps: 3 },
            "adaptive" => Choice::Adaptive { order: 3, stamps: estimator::MAX_STAMPS as u8 },
            "count" => Choice::Count,
            "finite-difference" => Choice::FiniteDifference,
            "inverse-time" => Choice::InverseTime,
            "hostmot2" => Choice::Hostmot2,
            "kalman" => Choice::Kalman { jerk_psd: KalmanConfig::default().jerk_psd },
            other => return Err(UnknownEstimator(other.to_string())),
        })
    }
}

/// Replays `rec` with `choice` (the model's corrections apply to the fit only).
pub fn replay_with(
    rec: &Recording,
    data: Option<&Data>,
    model: &Model,
    choice: Choice,
    mode: StoreMode,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<ReplayRow>, ReplaySummary), LabError> {
    let fit = |order, stamps, adaptive| ReplayConfig { order, stamps, mode, adaptive };
    let clock_hz = rec.meta.clock_hz;
    let bad = |e: estimator::EstimatorError| LabError::Config(format!("--estimator {choice}: {e}"));
    let (edges, trigger) = stored(rec, mode)?;
    let mut est: Box<dyn PositionEstimator> = match choice {
        Choice::Fit { order, stamps } => {
            return crate::replay(rec, data, model, &fit(order, stamps, false), progress)
        }
        Choice::Adaptive { order, stamps } => {
            return crate::replay(rec, data, model, &fit(order, stamps, true), progress)
        }
        Choice::Count => Box::new(CountEstimator),
        Choice::FiniteDifference => Box::new(FiniteDifference::new(clock_hz).map_err(bad)?),
        Choice::InverseTime => Box::new(InverseTime::new(clock_hz, trigger).map_err(bad)?),
        Choice::Hostmot2 => Box::new(Hostmot2::new(clock_hz, trigger).map_err(bad)?),
        Choice::Kalman { jerk_psd } => Box::new(
            KalmanEstimator::new(KalmanConfig {
                clock_hz,
                mode: trigger,
                jerk_psd,
                ..KalmanConfig::default()
            })
            .map_err(bad)?,
        ),
    };
    let n = rec.cycles.len();
    let mut rows = Vec::with_capacity(n);
    let mut next = 0;
    for (k, c) in rec.cycles.iter().enumerate() {
        while next < edges.len() && edges[next].t <= c.t {
            est.push(edges[next])
                .map_err(|e| LabError::Config(format!("edge at tick {}: {e}", edges[next].t)))?;
            next += 1;
        }
        let e = est.estimate(Sample::at_freeze(c.t, c.ch1));
        let (x_ref, v_ref) =
            (data.map(|d| d.cycles.reference[k]), data.map(|d| d.cycles.velocity[k]));
        rows.push(ReplayRow::new(c, &e, x_ref, v_ref));
        report_every(k, n, progress);
    }
    progress(n, n);
    let segments = cycle_segments(rec);
    let mut summary = score(&mut rows, &segments, &Model::default(), &fit(0, 0, false));
    summary.mode = trigger_name(trigger);
    Ok((rows, summary))
}

/// One estimator's errors and ranks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ranked {
    /// The estimator's name.
    pub estimator: &'static str,
    /// Its settings.
    pub setting: String,
    /// RMS position error against the reference, counts.
    pub rms_position: f64,
    /// RMS velocity error, counts/s.
    pub rms_velocity: f64,
    /// Rank by position error, 1 = best.
    pub rank_position: usize,
    /// Rank by velocity error, 1 = best.
    pub rank_velocity: usize,
    /// The ranking score: position error over the best position error plus velocity error
    /// over the best velocity error (2 for an estimator best at both).
    pub score: f64,
    /// Whether the daemon can run it.
    pub daemon_runs: bool,
    #[serde(skip)]
    choice: Option<Choice>,
}

/// The comparison; its JSON is `stamp-lab estimators --json`.
#[derive(Clone, Debug, Serialize)]
pub struct EstimatorsReport {
    /// Every estimator and setting, best first (lowest score).
    pub ranked: Vec<Ranked>,
    /// The best overall.
    pub best: String,
    /// The best the daemon runs, as its `[estimator]` section.
    pub config: String,
    /// The model whose corrections the fit used.
    pub model: Vec<String>,
    /// Cycles scored.
    pub scored: usize,
}

/// The settings tried: the fit at orders 1 to 3 with every window up to 8 stamps, the
/// adaptive fit, the baselines, and the Kalman filter over a grid of jerk intensities.
pub fn candidates() -> Vec<Choice> {
    let mut out = Vec::new();
    for order in 1..=3u8 {
        for stamps in order + 1..=8 {
            out.push(Choice::Fit { order, stamps });
        }
    }
    out.push(Choice::Adaptive { order: 3, stamps: estimator::MAX_STAMPS as u8 });
    out.extend([Choice::Count, Choice::FiniteDifference, Choice::InverseTime, Choice::Hostmot2]);
    for exp in 6..=20 {
        out.push(Choice::Kalman { jerk_psd: 10f64.powi(exp) });
    }
    out
}

/// Replays every candidate on `rec` (with a reference, `data`) and ranks them.
pub fn estimators(
    rec: &Recording,
    data: &Data,
    model: &Model,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<EstimatorsReport, LabError> {
    let all = candidates();
    let mut ranked = Vec::with_capacity(all.len());
    let mut scored = 0;
    for (k, choice) in all.iter().enumerate() {
        let (_, s) =
            replay_with(rec, Some(data), model, *choice, StoreMode::Recorded, &mut |_, _| {})?;
        progress(k + 1, all.len());
        let (Some(p), Some(v)) = (s.rms_position, s.rms_velocity) else {
            continue;
        };
        if !(p.is_finite() && v.is_finite()) {
            continue;
        }
        scored = s.scored;
        ranked.push(Ranked {
            estimator: choice.name(),
            setting: choice.setting(),
            rms_position: p,
            rms_velocity: v,
            rank_position: 0,
            rank_velocity: 0,
            score: 0.0,
            daemon_runs: choice.daemon_runs(),
            choice: Some(*choice),
        });
    }
    if ranked.is_empty() {
        return Err(LabError::Config(
            "no estimator could be scored: the recording has no reference cycles".into(),
        ));
    }
    rank(&mut ranked);
    let best = ranked[0].clone();
    let daemon_best = ranked.iter().find(|r| r.daemon_runs).cloned();
    let config = match daemon_best.as_ref().and_then(|r| r.choice) {
        Some(Choice::Fit { order, stamps }) => {
            let mut s = String::new();
            if !best.daemon_runs {
                s += &format!(
                    "# the best overall, {} ({}), is not what the daemon runs; this is the best fit it runs\n",
                    best.estimator, best.setting
                );
            }
            s + &format!(
                // `adaptive = false`: the daemon's default is the adaptive fit, not this one.
                "[estimator]\nadaptive = false\norder = {order}\nstamps = {stamps}\nclock_hz = {:?}\n",
                rec.meta.clock_hz
            )
        }
        _ => String::new(),
    };
    Ok(EstimatorsReport {
        best: match best.choice {
            Some(c) => c.to_string(),
            None => best.estimator.to_string(),
        },
        ranked,
        config,
        model: model.effects().iter().map(|e| e.name().to_string()).collect(),
        scored,
    })
}

/// Ranks by position and by velocity error, and orders by the combined score.
fn rank(r: &mut [Ranked]) {
    let best_p = r.iter().map(|x| x.rms_position).fold(f64::MAX, f64::min);
    let best_v = r.iter().map(|x| x.rms_velocity).fold(f64::MAX, f64::min);
    let tiny = f64::MIN_POSITIVE;
    for x in r.iter_mut() {
        x.score = x.rms_position / best_p.max(tiny) + x.rms_velocity / best_v.max(tiny);
    }
    let mut order: Vec<usize> = (0..r.len()).collect();
    order.sort_by(|a, b| r[*a].rms_position.total_cmp(&r[*b].rms_position));
    for (k, i) in order.iter().enumerate() {
        r[*i].rank_position = k + 1;
    }
    order.sort_by(|a, b| r[*a].rms_velocity.total_cmp(&r[*b].rms_velocity));
    for (k, i) in order.iter().enumerate() {
        r[*i].rank_velocity = k + 1;
    }
    r.sort_by(|a, b| a.score.total_cmp(&b.score));
}

impl EstimatorsReport {
    /// The ranking as a Markdown table, then the configuration.
    pub fn text(&self) -> String {
        let mut s = String::from(
            "| rank | estimator | setting | position RMS [counts] | velocity RMS [counts/s] | rank pos | rank vel | daemon |\n|---|---|---|---|---|---|---|---|\n",
        );
        for (k, r) in self.ranked.iter().enumerate() {
            s += &format!(
                "| {} | {} | {} | {:.5} | {:.3} | {} | {} | {} |\n",
                k + 1,
                r.estimator,
                r.setting,
                r.rms_position,
                r.rms_velocity,
                r.rank_position,
                r.rank_velocity,
                if r.daemon_runs { "yes" } else { "" }
            );
        }
        s += &format!("\nbest: {}\n", self.best);
        if !self.config.is_empty() {
            s += &format!("\nfor the daemon (stampd.toml):\n{}", self.config);
        }
        s
    }
}
