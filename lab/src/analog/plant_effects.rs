//! The plant is a model too: the smoother's disturbance (what the plant leaves unexplained)
//! against candidate plant effects, cross-validated; `add` fits the chosen one into the plant.

use std::f64::consts::TAU;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::calibrate::{calibrate, Calibration};
use super::input::AnalogInput;
use super::plant::{Cogging, Plant, COULOMB_SMOOTHING};
use super::table::TableConfig;
use super::AnalogError;

/// A candidate must explain at least this fraction of the held-out disturbance variance.
pub const MIN_PLANT_EXPLAINED: f64 = 0.05;
/// Samples per cross-validation block (alternate blocks form the two folds).
const BLOCK: usize = 100;
/// Highest cogging order tried (periods per revolution).
const MAX_COGGING_ORDER: u32 = 64;

/// A missing plant effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantEffect {
    /// Coulomb friction: a torque against the direction of motion.
    Coulomb,
    /// A wrong viscous friction B_F.
    Viscous,
    /// A wrong torque constant or inertia (only K_T/J is observable).
    TorqueRatio,
    /// Cogging: a torque periodic in the shaft angle.
    Cogging,
}

impl PlantEffect {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PlantEffect::Coulomb => "coulomb",
            PlantEffect::Viscous => "viscous",
            PlantEffect::TorqueRatio => "torque_ratio",
            PlantEffect::Cogging => "cogging",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<PlantEffect> {
        [Self::Coulomb, Self::Viscous, Self::TorqueRatio, Self::Cogging]
            .into_iter()
            .find(|e| e.name() == s)
    }
}

/// One candidate's score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlantCandidate {
    /// The effect.
    pub effect: PlantEffect,
    /// Cogging order (periods per revolution), 0 for the others.
    pub order: u32,
    /// Fraction of the held-out disturbance variance it explains.
    pub explained: f64,
    /// Whether it passes [`MIN_PLANT_EXPLAINED`] (below the leader: on what the leader leaves).
    pub significant: bool,
    /// Below the leader: the fraction of what the leader leaves that it explains (jointly fitted).
    pub beyond_best: Option<f64>,
    /// What it means physically, with the fitted size.
    pub cause: String,
    /// What it cannot be told apart from, if anything.
    pub ambiguity: Option<String>,
}

/// The ranked candidates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlantDiagnosis {
    /// RMS of the smoother's disturbance, lines/s².
    pub disturbance_rms: f64,
    /// Lag-1 autocorrelation of the forward filter's innovations (white: near 0). For
    /// information: the rough position's own error ε(τa) colours them too.
    pub innovation_lag1: f64,
    /// Candidates, best first.
    pub candidates: Vec<PlantCandidate>,
    /// What the ranking cannot separate, if anything.
    pub note: Option<String>,
}

impl PlantDiagnosis {
    /// The leading significant candidate.
    pub fn best(&self) -> Option<&PlantCandidate> {
        self.candidates.first().filter(|c| c.significant)
    }

    /// A human-readable summary.
    pub fn text(&self) -> String {
        let mut s = format!(
            "smoother disturbance rms {:.3} lines/s²; innovation lag-1 autocorrelation {:.2}\n",
            self.disturbance_rms, self.innovation_lag1
        );
        match self.best() {
            Some(b) => s += &format!("missing plant effect: {} — {}\n", b.effect.name(), b.cause),
            None => s += "no significant missing plant effect\n",
        }
        if let Some(n) = &self.note {
            s += &format!("note: {n}\n");
        }
        for c in &self.candidates {
            let beyond = c
                .beyond_best
                .map(|b| format!(" (beyond the leader {:.1} %)", 100.0 * b))
                .unwrap_or_default();
            s += &format!(
                "  {:<13} order {:>2}  explained {:>6.1} %{beyond}{}  {}\n",
                c.effect.name(),
                c.order,
                100.0 * c.explained,
                if c.significant { " *" } else { "  " },
                c.cause
            );
            if let Some(a) = &c.ambiguity {
                s += &format!("      ambiguous: {a}\n");
            }
        }
        s
    }
}

/// The regression data: disturbance and candidate columns over the table's samples.
struct Design {
    y: Vec<f64>,
    v: Vec<f64>,
    p: Vec<f64>,
    i: Vec<f64>,
}

fn design(cal: &Calibration, cfg: &TableConfig) -> Design {
    let s = &cal.smoothed;
    let n = s.disturbance.len();
    let range = cfg.drop_ends.min(n / 4)..n - cfg.drop_ends.min(n / 4);
    Design {
        y: range.clone().map(|k| s.disturbance[k]).collect(),
        v: range.clone().map(|k| s.velocity[k]).collect(),
        p: range.clone().map(|k| s.position[k]).collect(),
        i: range.map(|k| cal.current[k]).collect(),
    }
}

fn columns(d: &Design, effect: PlantEffect, order: u32, lines: u32) -> Vec<Vec<f64>> {
    match effect {
        PlantEffect::Coulomb => {
            vec![d.v.iter().map(|v| -v / v.abs().max(COULOMB_SMOOTHING)).collect()]
        }
        PlantEffect::Viscous => vec![d.v.iter().map(|v| -v).collect()],
        PlantEffect::TorqueRatio => vec![d.i.clone()],
        PlantEffect::Cogging => {
            let th: Vec<f64> =
                d.p.iter().map(|p| f64::from(order) * TAU * p / f64::from(lines)).collect();
            vec![th.iter().map(|t| t.sin()).collect(), th.iter().map(|t| t.cos()).collect()]
        }
    }
}

/// Least squares of `y` on `cols` over the samples where `use_k` holds.
fn fit(y: &[f64], cols: &[Vec<f64>], use_k: &dyn Fn(usize) -> bool) -> Option<Vec<f64>> {
    let ks: Vec<usize> = (0..y.len()).filter(|k| use_k(*k)).collect();
    let a = DMatrix::from_fn(ks.len(), cols.len(), |r, c| cols[c][ks[r]]);
    let b = DVector::from_iterator(ks.len(), ks.iter().map(|k| y[*k]));
    let ata = a.transpose() * &a;
    let x = ata.cholesky()?.solve(&(a.transpose() * b));
    Some(x.iter().copied().collect())
}

fn predict(cols: &[Vec<f64>], x: &[f64], k: usize) -> f64 {
    cols.iter().zip(x).map(|(c, b)| c[k] * b).sum()
}

/// Held-out explained fraction (two folds of alternate blocks, each fitted on the other).
fn explained(y: &[f64], cols: &[Vec<f64>]) -> f64 {
    let fold = |k: usize| (k / BLOCK) % 2;
    let (mut sse, mut sst) = (0.0, 0.0);
    for f in 0..2 {
        let Some(x) = fit(y, cols, &|k| fold(k) != f) else {
            return 0.0;
        };
        for k in (0..y.len()).filter(|k| fold(*k) == f) {
            let e = y[k] - predict(cols, &x, k);
            sse += e * e;
            sst += y[k] * y[k];
        }
    }
    if sst > 0.0 {
        1.0 - sse / sst
    } else {
        0.0
    }
}

/// Ranks the missing plant effects from the smoother's disturbance under `plant`.
pub fn diagnose_plant(
    input: &AnalogInput,
    plant: &Plant,
    cfg: &TableConfig,
) -> Result<PlantDiagnosis, AnalogError> {
    let cal = calibrate(input, plant, cfg)?;
    let d = design(&cal, cfg);
    let lines = input.lines;
    let mut candidates = Vec::new();
    for effect in [PlantEffect::Coulomb, PlantEffect::Viscous, PlantEffect::TorqueRatio] {
        candidates.push(candidate(&d, plant, effect, 0, lines));
    }
    if let Some(c) = best_cogging(&d, plant, lines) {
        candidates.push(c);
    }
    candidates.sort_by(|a, b| b.explained.total_cmp(&a.explained));
    let note = score_beyond_best(&d, &mut candidates, lines);
    let rms = (d.y.iter().map(|y| y * y).sum::<f64>() / d.y.len().max(1) as f64).sqrt();
    let nu = &cal.smoothed.innovation;
    let (num, den) =
        (1..nu.len()).fold((0.0, 0.0), |(a, b), k| (a + nu[k] * nu[k - 1], b + nu[k] * nu[k]));
    Ok(PlantDiagnosis {
        disturbance_rms: rms,
        innovation_lag1: if den > 0.0 { num / den } else { 0.0 },
        candidates,
        note,
    })
}

/// Below the leading significant candidate, each other one is scored on what the leader
/// leaves (fitted jointly with it); one that explains nearly as much alone but adds nothing
/// is the same signature, and the note says so.
fn score_beyond_best(d: &Design, candidates: &mut [PlantCandidate], lines: u32) -> Option<String> {
    let best = candidates.first().filter(|c| c.significant)?.clone();
    let best_cols = columns(d, best.effect, best.order, lines);
    let mut same = Vec::new();
    for c in candidates.iter_mut().skip(1) {
        let mut cols = best_cols.clone();
        cols.extend(columns(d, c.effect, c.order, lines));
        let joint = explained(&d.y, &cols).max(best.explained);
        let beyond = (joint - best.explained) / (1.0 - best.explained).max(1e-12);
        c.beyond_best = Some(beyond);
        c.significant = beyond >= MIN_PLANT_EXPLAINED;
        if !c.significant && c.explained >= 0.5 * best.explained {
            same.push(c.effect.name());
        }
    }
    (!same.is_empty()).then(|| {
        format!(
            "{} alone also explain{} much of it (correlated with {} on this motion) but add{} nothing beyond it",
            same.join(", "),
            if same.len() == 1 { "s" } else { "" },
            best.effect.name(),
            if same.len() == 1 { "s" } else { "" }
        )
    })
}

/// Cogging orders whose period the motion covers at least twice, the best of them.
fn best_cogging(d: &Design, plant: &Plant, lines: u32) -> Option<PlantCandidate> {
    let (lo, hi) = d.p.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
    (1..=MAX_COGGING_ORDER)
        .filter(|m| hi - lo >= 2.0 * f64::from(lines) / f64::from(*m))
        .map(|m| candidate(d, plant, PlantEffect::Cogging, m, lines))
        .max_by(|a, b| a.explained.total_cmp(&b.explained))
}

fn candidate(
    d: &Design,
    plant: &Plant,
    effect: PlantEffect,
    order: u32,
    lines: u32,
) -> PlantCandidate {
    let cols = columns(d, effect, order, lines);
    let explained = explained(&d.y, &cols).max(0.0);
    let x = fit(&d.y, &cols, &|_| true).unwrap_or_else(|| vec![0.0; cols.len()]);
    let new = apply(plant, effect, order, &x, lines);
    let (cause, ambiguity) = describe(plant, &new, effect, order);
    PlantCandidate {
        effect,
        order,
        explained,
        significant: explained >= MIN_PLANT_EXPLAINED,
        beyond_best: None,
        cause,
        ambiguity,
    }
}

/// The plant with the fitted coefficients `x` (lines/s² per column) of `effect` added.
fn apply(plant: &Plant, effect: PlantEffect, order: u32, x: &[f64], lines: u32) -> Plant {
    // Acceleration in lines/s² per N·m of torque.
    let per_torque = f64::from(lines) / TAU / plant.j;
    let mut p = *plant;
    match effect {
        PlantEffect::Coulomb => p.coulomb = (p.coulomb + x[0] / per_torque).max(0.0),
        PlantEffect::Viscous => p.b_f = (p.b_f + x[0] * plant.j).max(0.0),
        PlantEffect::TorqueRatio => p.k_t *= 1.0 + x[0] / plant.gain(lines),
        PlantEffect::Cogging => {
            // Added to whatever cogging the plant has of the same order (sum of sinusoids).
            let old = if p.cogging.order == order { p.cogging } else { Cogging::default() };
            let (s, c) = (
                x[0] / per_torque + old.amplitude * old.phase.cos(),
                x[1] / per_torque + old.amplitude * old.phase.sin(),
            );
            p.cogging = Cogging { order, amplitude: s.hypot(c), phase: c.atan2(s) };
        }
    }
    p
}

fn describe(old: &Plant, new: &Plant, effect: PlantEffect, order: u32) -> (String, Option<String>) {
    match effect {
        PlantEffect::Coulomb => (
            format!("Coulomb friction of {:.3e} N·m against the motion", new.coulomb - old.coulomb),
            None,
        ),
        PlantEffect::Viscous => (
            format!("viscous friction B_F {:.3e} → {:.3e} N·m·s", old.b_f, new.b_f),
            Some("a wrong B_F and a wrong J scale the same term: only B_F/J is observable".into()),
        ),
        PlantEffect::TorqueRatio => (
            format!("the torque per inertia K_T/J is off by a factor {:.3}", new.k_t / old.k_t),
            Some("a wrong torque constant K_T and a wrong inertia J look the same: only K_T/J is observable from current and motion".into()),
        ),
        PlantEffect::Cogging => (
            format!(
                "a torque {} per revolution, {:.3e} N·m",
                if order == 1 { "once".to_string() } else { format!("{order} times") },
                new.cogging.amplitude
            ),
            Some(if order == 1 {
                "once per revolution: an eccentric disk gives the same velocity ripple as a torque ripple; without a reference encoder they cannot be told apart".into()
            } else {
                format!("an encoder error {order} times per revolution (disk or mounting) would show the same way")
            }),
        ),
    }
}

/// The plant with `effect` fitted from the smoother's disturbance (refitted three times,
/// since each fit changes what the smoother leaves).
pub fn add_plant(
    input: &AnalogInput,
    plant: &Plant,
    effect: PlantEffect,
    cfg: &TableConfig,
) -> Result<Plant, AnalogError> {
    let mut p = *plant;
    let mut order = plant.cogging.order;
    for _ in 0..3 {
        let cal = calibrate(input, &p, cfg)?;
        let d = design(&cal, cfg);
        if effect == PlantEffect::Cogging && (order == 0 || p.cogging.amplitude == 0.0) {
            order = best_cogging(&d, &p, input.lines).map(|c| c.order).ok_or_else(|| {
                AnalogError::Calibration(
                    "the motion covers too little of a revolution to fit cogging".into(),
                )
            })?;
        }
        let cols = columns(&d, effect, order, input.lines);
        let x = fit(&d.y, &cols, &|_| true).ok_or_else(|| {
            AnalogError::Calibration(format!("the data do not determine {}", effect.name()))
        })?;
        p = apply(&p, effect, order, &x, input.lines);
    }
    Ok(p)
}
