//! `diagnose`: which effects missing from the model explain the residual, measured on data
//! they were not fitted on.
//!
//! The transitions are split into two folds: alternate revolutions when the recording covers
//! at least four, else alternate stretches of time. An effect is fitted (jointly with the
//! model's) on one fold and scored on the other, and the other way round; its `explained`
//! is the fraction of the held-out residual variance it removes. The line table can only
//! win where the specific effects (alone or in pairs) leave a part unexplained.

use serde::Serialize;

use crate::compare::residuals;
use crate::data::{Data, Edges, ReferenceKind};
use crate::diagnose_load::{Escalation, Seed};
use crate::fit::{self, columns, dense, Gram};
use crate::noise::{self, Place};
use crate::{freeze, Effect, Model};

/// Least held-out fraction of the residual variance an effect must explain to be reported.
pub const MIN_EXPLAINED: f64 = 0.02;
/// A pair must beat its best member by this much to be proposed as a pair.
const PAIR_MARGIN: f64 = 0.02;
/// The specific effects come first while they explain at least this fraction of what the
/// line table explains (at 0.9 they explain "nearly as much"; down to half, they still name
/// the main cause and the table follows for what they leave).
const NEARLY: f64 = 0.5;
/// Held-out improvement must exceed this many standard deviations of what fitting noise
/// gives (`sqrt(2 p)` residual variances for `p` parameters).
const SIGMA: f64 = 6.0;
/// Least RMS, counts, of what an effect explains, and of what is left for the load's
/// dynamics (a costly non-linear fit) to be tried: below a thousandth of a count no
/// estimator's output changes, and the round-off of an ideal recording can form patterns
/// a table fits. It decides what is worth proposing or fitting, never whether what is left
/// is at the noise floor, which is the floor's to say (`lab/README.md`, "Clearly above"):
/// an effect that gains beyond fitting noise but under it is named in the verdict
/// (`faint`), not proposed.
pub const MIN_RMS: f64 = 1e-3;
/// Among single effects explaining within this of the best, the one with the fewest
/// parameters is preferred.
const OCCAM: f64 = 0.03;
/// A single effect with more parameters wins over a simpler one within [`OCCAM`] only when
/// its extra parameters remove at least this fraction of what the simpler leaves.
const SIMPLER_REST: f64 = 0.25;
/// Fits closer than this are equal.
const TIE: f64 = 0.005;
/// Which of two equally good single effects is proposed first.
const PREFERENCE: [Effect; 10] = [
    Effect::Eccentricity,
    Effect::QuadraturePhase,
    Effect::Backlash,
    Effect::Hysteresis,
    Effect::Torsion,
    Effect::InertialTorsion,
    Effect::Delay,
    Effect::ViscousTorsion,
    Effect::Scale,
    Effect::Drift,
];

/// One proposed effect.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// The effect (in JSON its name).
    pub effect: Effect,
    /// Held-out fraction of the current residual variance it explains, 0 to 1 (for
    /// `line_errors` after specific effects ranked above it: what they leave).
    pub explained: f64,
    /// The residual RMS left after adding it and every candidate above it, counts (for
    /// `clock_drift`: the freeze-time RMS left, ticks).
    pub rms_after: f64,
    /// The fitted parameters, as in the model file.
    pub params: serde_json::Value,
    /// The likely physical cause.
    pub cause: String,
    /// With the plant reference (no channel 2): the other physical cause the same residual
    /// can have, which one encoder cannot tell apart unless the plant model is trusted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ambiguous_with: Option<String>,
    /// Present when the fitted parameters are physically implausible (a negative delay, an
    /// amplitude beyond the cell, a gap larger than the motion): what they would mean.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub implausible: Option<String>,
    /// Present when the recording's excitation cannot tell this effect from another
    /// variant of the same effect (play following the torque or the motion under a command
    /// that reverses both together): why, and which motion would.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub indistinguishable: Option<String>,
    /// For the driven load: the variant of play or twist its fitted terms make it
    /// ([`crate::Variant::name`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<&'static str>,
}

/// The diagnosis; its JSON is `stamp-lab diagnose --json`.
#[derive(Clone, Debug, Serialize)]
pub struct Diagnosis {
    /// Residual RMS under the model, counts.
    pub rms_before: f64,
    /// White part of the residual left by the proposed effects, counts: never above that
    /// residual's RMS ([`NOISE_FLOOR_METHOD`]).
    pub noise_floor: f64,
    /// How the noise floor was estimated.
    pub noise_floor_method: &'static str,
    /// How the folds were formed.
    pub folds: &'static str,
    /// Where the reference comes from ([`crate::ReferenceKind::name`]).
    pub reference: &'static str,
    /// Significant candidates, the preferred first.
    pub candidates: Vec<Candidate>,
    /// Effects tried but not proposed, each with what it would explain alone.
    pub insignificant: Vec<Candidate>,
    /// `explained` (the proposed effects bring the residual to the noise floor), `partly
    /// explained` (they leave it clearly above), `faint` (nothing proposed, the residual
    /// clearly above the floor, and an effect of the library explains most of it beyond
    /// fitting noise but under [`MIN_RMS`]), `unexplained` (no effect in the library
    /// explains it) or `clean` (the residual is at the noise floor already).
    pub outcome: &'static str,
    /// The residual RMS left after fitting every proposed effect jointly on all the data,
    /// counts.
    pub rms_left: f64,
    /// Where what is left lives (by angle, count mod 4, velocity, acceleration, direction,
    /// time), the largest first; empty when it is at the noise floor.
    pub left_structure: Vec<Place>,
    /// The verdict.
    pub verdict: String,
    /// Where the reference is not resolved: channel 2 silent across a transition for at
    /// least 2 ms, 3x longer than beside it (the body it measures stood or turned), so the
    /// reference is known there only within the count it stayed in; the residual within
    /// that count has no weight in the rms, the floor, the verdict and where it lives
    /// (`None`: resolved everywhere).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unresolved: Option<Unresolved>,
    /// The play identified from the recording alone beside the driven load's fit (only
    /// from [`crate::diagnose_recording`], where the driven load is proposed with play).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub identified: Option<crate::IdentifiedPlay>,
}

/// How [`Diagnosis::noise_floor`] is estimated.
pub const NOISE_FLOOR_METHOD: &str = "the smaller of median(|dr|)/(0.6745 sqrt 2) (the standard deviation of Gaussian noise with that median difference) over neighbouring transitions and over neighbouring transitions of the same count mod 4, of the residual the proposed effects leave, capped at that residual's rms";

/// The residual is "clearly above" the floor beyond this ratio.
const CLEARLY_ABOVE: f64 = 1.5;
/// Below this fraction of the residual variance explained, the best candidates are no
/// explanation: the library lacks the effect.
const CONFIDENT: f64 = 0.5;

struct Folds {
    fold: Vec<bool>,
    name: &'static str,
}

fn folds(d: &Edges, cpr: u32) -> Folds {
    let (lo, hi) = d.position.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
    let revs = (hi - lo) / f64::from(cpr);
    if revs >= 4.0 {
        let fold =
            d.position.iter().map(|p| (p / f64::from(cpr)).floor() as i64 % 2 == 0).collect();
        return Folds { fold, name: "alternate revolutions" };
    }
    let (t0, t1) = (d.t[0], d.t[d.len() - 1]);
    let w = ((t1 - t0) / 10.0).max(1e-9);
    let fold = d.t.iter().map(|t| (((t - t0) / w) as i64) % 2 == 0).collect();
    Folds { fold, name: "alternate tenths of the recording" }
}

/// Cross-validated scores of dense fits, from per-fold normal equations.
struct Scorer<'a> {
    data: &'a Data,
    y: Vec<f64>,
    folds: Folds,
    grams: [Gram; 2],
}

impl<'a> Scorer<'a> {
    fn new(data: &'a Data, y: Vec<f64>) -> Self {
        let d = &data.edges;
        let folds = folds(d, data.counts_per_rev);
        let grams = [Gram::new(d, &y, |i| folds.fold[i]), Gram::new(d, &y, |i| !folds.fold[i])];
        Scorer { data, y, folds, grams }
    }

    /// Held-out sum of squares of a dense set of effects.
    fn cv(&self, effects: &[Effect]) -> f64 {
        let cols = columns(effects, self.data.has_command);
        (0..2)
            .map(|f| match self.grams[f].solve(&cols) {
                Some(beta) => self.grams[1 - f].sse(&beta),
                None => self.grams[1 - f].sse(&[0.0; fit::COLS]),
            })
            .sum()
    }

    /// Held-out sum of squares of a dense set plus a line table.
    fn cv_table(&self, effects: &[Effect]) -> f64 {
        let d = &self.data.edges;
        let cpr = self.data.counts_per_rev;
        let cols = columns(effects, self.data.has_command);
        let mut with_table = effects.to_vec();
        with_table.push(Effect::LineErrors);
        let mut total = 0.0;
        for f in 0..2 {
            let in_fit = |i: usize| self.folds.fold[i] == (f == 0);
            let beta = self.grams[f].solve(&cols).unwrap_or([0.0; fit::COLS]);
            let t = fit::table(d, cpr, |i| self.y[i] - dense(d, i, &beta), in_fit, &with_table);
            total += (0..d.len())
                .filter(|i| !in_fit(*i))
                .map(|i| {
                    let e = self.y[i]
                        - dense(d, i, &beta)
                        - t[d.edge[i].rem_euclid(i64::from(cpr)) as usize];
                    e * e
                })
                .sum::<f64>();
        }
        total
    }
}

/// A scored set of effects.
#[derive(Clone, Debug)]
struct Score {
    effects: Vec<Effect>,
    explained: f64,
    significant: bool,
    /// It gains beyond fitting noise but explains under [`MIN_RMS`]: too faint to propose.
    faint: bool,
    /// Its fit is physically implausible (a delay fitted negative: a lead).
    implausible: bool,
}

/// The specific effects diagnose tries, alone and in pairs.
const SPECIFIC: [Effect; 10] = [
    Effect::Eccentricity,
    Effect::QuadraturePhase,
    Effect::Delay,
    Effect::Torsion,
    Effect::Backlash,
    Effect::Hysteresis,
    Effect::InertialTorsion,
    Effect::ViscousTorsion,
    Effect::Scale,
    Effect::Drift,
];

/// Scores of effect sets against the model's refitted effects (`base`).
struct Ranker<'a> {
    data: &'a Data,
    scorer: Scorer<'a>,
    base: Vec<Effect>,
    base_sse: f64,
    n: usize,
}

impl Ranker<'_> {
    fn with(&self, extra: &[Effect]) -> Vec<Effect> {
        let mut s = self.base.clone();
        s.extend_from_slice(extra);
        s
    }

    /// Held-out sum of squares of the base with `extra`, with or without a line table.
    fn cv(&self, extra: &[Effect], table: bool) -> f64 {
        if table {
            self.scorer.cv_table(&self.with(extra))
        } else {
            self.scorer.cv(&self.with(extra))
        }
    }

    fn parameters(&self, e: Effect) -> usize {
        parameters(e, self.data.counts_per_rev, self.data.has_command)
    }

    /// Whether going from `before` to `after` held-out sum of squares with `p` more
    /// parameters is significant: a fraction of the current residual, beyond what fitting
    /// noise gives, and of a size that matters.
    fn significant(&self, before: f64, after: f64, p: usize) -> bool {
        self.beyond_fitting_noise(before, after, p) && self.matters(before, after)
    }

    /// Whether going from `before` to `after` with `p` more parameters gains a fraction of
    /// the current residual beyond what fitting noise gives, whatever its size.
    fn beyond_fitting_noise(&self, before: f64, after: f64, p: usize) -> bool {
        let gain = before - after;
        let n = self.n.max(1) as f64;
        gain / self.base_sse >= MIN_EXPLAINED && gain > SIGMA * (2.0 * p as f64).sqrt() * after / n
    }

    /// Whether what going from `before` to `after` explains has an rms of [`MIN_RMS`].
    fn matters(&self, before: f64, after: f64) -> bool {
        before - after >= MIN_RMS * MIN_RMS * self.n.max(1) as f64
    }

    /// Whether going from `before` to `after` with `p` more parameters gains more than
    /// fitting noise gives, and of a size that matters (no least fraction).
    fn beyond_noise(&self, before: f64, after: f64, p: usize) -> bool {
        let gain = before - after;
        let n = self.n.max(1) as f64;
        gain > SIGMA * (2.0 * p as f64).sqrt() * after / n && gain >= MIN_RMS * MIN_RMS * n
    }

    fn score(&self, extra: &[Effect], sse: f64) -> Score {
        let p = extra.iter().map(|e| self.parameters(*e)).sum();
        let beyond = self.beyond_fitting_noise(self.base_sse, sse, p);
        let matters = self.matters(self.base_sse, sse);
        Score {
            effects: extra.to_vec(),
            explained: if self.base_sse > 0.0 { 1.0 - sse / self.base_sse } else { 0.0 },
            significant: beyond && matters,
            faint: beyond && !matters,
            implausible: extra.contains(&Effect::Delay) && self.lead(extra),
        }
    }

    /// Whether the base with `extra` fits a negative delay (on the first fold).
    fn lead(&self, extra: &[Effect]) -> bool {
        let cols = columns(&self.with(extra), self.data.has_command);
        self.scorer.grams[0].solve(&cols).is_some_and(|b| fit::delay_of(&b) < 0.0)
    }

    /// The best specific set: the simplest good single, or a pair that beats it and whose
    /// members both help.
    fn best_set(&self, specific: &[Effect], singles: &[Score]) -> Option<Score> {
        let solo = |e: Effect| solo(singles, e);
        let mut best = simplest_best(self, singles);
        for (a, ea) in specific.iter().enumerate() {
            for eb in &specific[a + 1..] {
                if fit::collinear(*ea, *eb, self.data.has_command) {
                    continue;
                }
                let pair = self.score(&[*ea, *eb], self.cv(&[*ea, *eb], false));
                let both_help = pair.explained - solo(*ea) >= PAIR_MARGIN
                    && pair.explained - solo(*eb) >= PAIR_MARGIN;
                let better =
                    best.as_ref().is_none_or(|b| pair.explained > b.explained + PAIR_MARGIN);
                if pair.significant && both_help && better {
                    best = Some(pair);
                }
            }
        }
        best
    }
}

/// What diagnose proposes, in order, each with what it explains beyond those before it;
/// and the specific effects a leading line table already holds.
#[derive(Default)]
struct Chosen {
    list: Vec<(Effect, f64)>,
    contained: Vec<Effect>,
}

fn solo(singles: &[Score], e: Effect) -> f64 {
    singles.iter().find(|s| s.effects == [e]).map(|s| s.explained).unwrap_or(0.0)
}

/// Orders the proposals: the table first only when the specific set explains less than
/// [`NEARLY`] of what it explains; otherwise the set, then the table for what it leaves;
/// then further single effects by what each adds.
fn choose(r: &Ranker<'_>, singles: &[Score], set: Option<Score>, table: Option<&Score>) -> Chosen {
    let mut members: Vec<Effect> = set.as_ref().map(|s| s.effects.clone()).unwrap_or_default();
    members.sort_by(|a, b| solo(singles, *b).total_cmp(&solo(singles, *a)));
    let set_explained = set.map(|s| s.explained).unwrap_or(0.0);
    let table_first = table.is_some_and(|t| t.significant && set_explained < NEARLY * t.explained);
    let mut out = Chosen::default();
    if let Some(t) = table.filter(|_| table_first) {
        out.list.push((Effect::LineErrors, t.explained));
    }
    let mut dense: Vec<Effect> = Vec::new();
    let mut last = if table_first { r.cv(&[], true) } else { r.base_sse };
    for e in members {
        dense.push(e);
        let now = r.cv(&dense, table_first);
        if table_first && !r.significant(last, now, r.parameters(e)) {
            // The table already holds it: say so with the table rather than list it.
            dense.pop();
            out.contained.push(e);
            continue;
        }
        out.list.push((e, (last - now) / r.base_sse));
        last = now;
    }
    if !table_first && table.is_some() && !dense.is_empty() {
        // What the table adds to the specific effects: only what they leave unexplained.
        let rest = r.cv(&dense, true);
        if r.significant(last, rest, r.parameters(Effect::LineErrors)) {
            out.list.push((Effect::LineErrors, (last - rest) / r.base_sse));
            last = rest;
        }
    }
    let has_table = out.list.iter().any(|c| c.0 == Effect::LineErrors);
    let mut others: Vec<(Effect, f64)> = Vec::new();
    for e in singles.iter().map(|s| s.effects[0]).filter(|e| !dense.contains(e)) {
        let mut set = dense.clone();
        set.push(e);
        let now = r.cv(&set, has_table);
        if r.significant(last, now, r.parameters(e)) {
            others.push((e, (last - now) / r.base_sse));
        }
    }
    others.sort_by(|a, b| b.1.total_cmp(&a.1));
    out.list.extend(others);
    out
}

/// The target the candidates are fitted to: the ideal residual, less a line table the
/// model already holds (kept fixed; the model's dense effects are refitted with each
/// candidate).
fn target(data: &Data, model: &Model) -> Vec<f64> {
    let d = &data.edges;
    let cpr = data.counts_per_rev;
    let without = model.without(Effect::LineErrors);
    (0..d.len())
        .map(|i| {
            let fixed = if model.line_errors.is_some() {
                model.edge_residual(d.edge[i], cpr) - without.edge_residual(d.edge[i], cpr)
            } else {
                0.0
            };
            d.residual(i) - fixed
        })
        .collect()
}

/// Diagnoses the recording's residual under `model`.
pub fn diagnose(data: &Data, model: &Model) -> Diagnosis {
    diagnose_seeded(data, model, None)
}

/// [`diagnose`], the driven load's fit given a second start where it finds play (`seed`,
/// [`Escalation::seed`]).
pub(crate) fn diagnose_seeded(data: &Data, model: &Model, seed: Option<Seed<'_>>) -> Diagnosis {
    let current = residuals(data, model);
    let n = current.len();
    let rms_before = crate::reference_silence::rms(&data.edges, &current);
    let base: Vec<Effect> = model
        .effects()
        .into_iter()
        .filter(|e| !matches!(e, Effect::LineErrors | Effect::ClockDrift))
        .collect();
    let scorer = Scorer::new(data, target(data, model));
    let base_sse = scorer.cv(&base);
    let r = Ranker { data, scorer, base, base_sse, n };
    let specific: Vec<Effect> = SPECIFIC.into_iter().filter(|e| !model.has(*e)).collect();
    let singles: Vec<Score> = specific.iter().map(|e| r.score(&[*e], r.cv(&[*e], false))).collect();
    let set = r.best_set(&specific, &singles);
    let table =
        model.line_errors.is_none().then(|| r.score(&[Effect::LineErrors], r.cv(&[], true)));
    let mut faint: Vec<(Effect, f64)> = singles
        .iter()
        .chain(table.as_ref())
        .filter(|s| s.faint)
        .map(|s| (s.effects[0], s.explained))
        .collect();
    faint.sort_by(|a, b| b.1.total_cmp(&a.1));
    let chosen = choose(&r, &singles, set, table.as_ref());
    let proposed = |e: Effect| chosen.list.iter().any(|c| c.0 == e);
    let mut cumulative = 0.0;
    let mut candidates: Vec<Candidate> = chosen
        .list
        .iter()
        .map(|(e, x)| {
            cumulative += x;
            let mut c = candidate(data, model, *e, *x, rms_before);
            c.rms_after = rms_before * (1.0 - cumulative.clamp(0.0, 1.0)).sqrt();
            if *e == Effect::LineErrors {
                for inner in &chosen.contained {
                    c.cause += &format!(
                        " The table contains {inner}, which alone explains {:.1} % (add {inner} first to name it).",
                        100.0 * solo(&singles, *inner)
                    );
                }
            }
            c
        })
        .collect();
    let mut insignificant: Vec<Candidate> = singles
        .iter()
        .filter(|s| !proposed(s.effects[0]))
        .map(|s| candidate(data, model, s.effects[0], s.explained, rms_before))
        .collect();
    if let Some(t) = table.filter(|_| !proposed(Effect::LineErrors)) {
        insignificant.push(candidate(data, model, Effect::LineErrors, t.explained, rms_before));
    }
    clock_candidate(data, model, &mut candidates, &mut insignificant);
    if data.reference == ReferenceKind::Plant {
        for c in candidates.iter_mut().chain(insignificant.iter_mut()) {
            c.ambiguous_with = ambiguity(c.effect).map(str::to_string);
        }
    }
    for c in candidates.iter_mut().chain(insignificant.iter_mut()) {
        c.implausible = implausible(data, c.effect, &c.params);
    }
    if let Some(first) = candidates.first_mut() {
        first.indistinguishable = play_twin(data, first, &singles);
    }
    let proposed: Vec<Effect> =
        candidates.iter().map(|c| c.effect).filter(|e| *e != Effect::ClockDrift).collect();
    let mut left = left_residual(data, model, &proposed).unwrap_or(current);
    let resolution = noise::resolution(data);
    let (mut rms_left, mut floor, mut above) = statistics(data, &left, resolution);
    // The load's dynamics are tried when the quasi-static candidates leave more than an
    // estimator can tell, clearly above the floor or (a shaft's smooth ring raises the
    // floor of neighbouring differences with it) naming play or twist.
    let load_named = proposed.first().is_some_and(|e| crate::LOAD_TERMS.contains(e));
    if rms_left >= MIN_RMS && (above || load_named) {
        let q = Escalation { data, model, proposed: &proposed, rms_before, rms_left, seed };
        if let Some(l) = q.escalate(&mut candidates, &mut insignificant) {
            left = l;
            (rms_left, floor, above) = statistics(data, &left, resolution);
        }
    }
    let heard = crate::reference_silence::heard(&data.edges, &left);
    let left_structure = match (&heard, above) {
        (_, false) => Vec::new(),
        (Some((e, v, _)), true) => noise::structure(e, v, data.counts_per_rev),
        (None, true) => noise::structure(&data.edges, &left, data.counts_per_rev),
    };
    let unresolved = heard.map(|(_, _, set_aside)| unresolved(data, &left, set_aside));
    let explained = 1.0 - (rms_left / rms_before.max(f64::MIN_POSITIVE)).powi(2);
    let (outcome, verdict) =
        verdict(&candidates, &faint, explained, above, rms_left, floor, &left_structure);
    Diagnosis {
        rms_before,
        noise_floor: floor,
        noise_floor_method: NOISE_FLOOR_METHOD,
        folds: r.scorer.folds.name,
        reference: data.reference.name(),
        candidates,
        insignificant,
        outcome,
        rms_left,
        left_structure,
        verdict,
        unresolved,
        identified: None,
    }
}

/// What is left's rms, noise floor, and whether it is clearly above the floor, where the
/// reference is resolved: at a transition where it is not ([`crate::Edges::slack`]), only
/// the part beyond the reference's unresolved count counts, and none when there is none
/// ([`crate::reference_silence::heard`]).
fn statistics(data: &Data, left: &[f64], resolution: f64) -> (f64, f64, bool) {
    let heard = crate::reference_silence::heard(&data.edges, left);
    let (e, v) = match &heard {
        Some((e, v, _)) => (e, v.as_slice()),
        None => (&data.edges, left),
    };
    let (rms, floor) = (noise::rms(v), noise::floor(e, v));
    (rms, floor, clearly_above(resolution, v, rms, floor))
}

/// The transitions whose reference is unresolved, of which `set_aside` lie within it, and
/// the rms of what is left there.
fn unresolved(data: &Data, left: &[f64], set_aside: usize) -> Unresolved {
    let d = &data.edges;
    let at: Vec<f64> =
        (0..left.len().min(d.len())).filter(|i| d.slack(*i).is_some()).map(|i| left[i]).collect();
    Unresolved {
        transitions: at.len(),
        fraction: at.len() as f64 / d.len().max(1) as f64,
        set_aside,
        rms: noise::rms(&at),
    }
}

/// Where the reference is interpolated across a long silence of channel 2 (`lab/README.md`,
/// "The reference where channel 2 is silent").
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Unresolved {
    /// Transitions whose reference is unresolved.
    pub transitions: usize,
    /// Their fraction of all transitions.
    pub fraction: f64,
    /// Of those, how many were set aside: what is left there lies within the reference's
    /// count, the rest (beyond it) was kept, only that part.
    pub set_aside: usize,
    /// The rms of what is left at those transitions, counts.
    pub rms: f64,
}

/// Whether `left` (of rms `rms_left`) is clearly above the noise `floor` estimated from it:
/// beyond [`CLEARLY_ABOVE`] times the floor, or times the recording's `resolution` where the
/// floor estimate falls below what the recording resolves ([`noise::resolution`]: the
/// reference's counts interpolated between freezes, a recording without jitter), by more
/// than the ratio's sampling spread over its transitions ([`noise::above`]: a one-sided
/// test, 5 % false alarms). No absolute size: a residual 4.7x the jitter is not explained
/// because it is under a thousandth of a count.
fn clearly_above(resolution: f64, left: &[f64], rms_left: f64, floor: f64) -> bool {
    noise::above(rms_left, floor.max(resolution), CLEARLY_ABOVE, left.len())
}

/// The residual left after fitting `effects` (and the model's) jointly on all transitions.
pub(crate) fn left_residual(data: &Data, model: &Model, effects: &[Effect]) -> Option<Vec<f64>> {
    let mut m = model.clone();
    for e in effects {
        m = crate::add(data, &m, *e).ok()?;
    }
    Some(residuals(data, &m))
}

/// The outcome and the verdict's sentences.
fn verdict(
    candidates: &[Candidate],
    faint: &[(Effect, f64)],
    explained: f64,
    above: bool,
    rms_left: f64,
    floor: f64,
    places: &[Place],
) -> (&'static str, String) {
    let left = format!("{rms_left:.5} counts rms are left against a noise floor of {floor:.5}");
    let lives = if places.is_empty() {
        " and show no structure by angle, count mod 4, velocity, acceleration, direction or time"
            .to_string()
    } else {
        format!(
            "; what is left lives in {}",
            places
                .iter()
                .map(|p| format!("{} ({:.0} %: {})", p.axis, 100.0 * p.fraction, p.detail))
                .collect::<Vec<_>>()
                .join("; ")
        )
    };
    let names = |only_plausible: bool| {
        candidates
            .iter()
            .filter(|c| !only_plausible || c.implausible.is_none())
            .map(|c| c.effect.name())
            .collect::<Vec<_>>()
            .join(" + ")
    };
    let Some(first) = candidates.first() else {
        if !above {
            return ("clean", "no significant missing effect".to_string());
        }
        // Effects that gain beyond fitting noise but explain under MIN_RMS: not proposed,
        // and not absent from the library either.
        let too_faint = format!(
            "{} would explain that much of it beyond fitting noise, but under the {MIN_RMS} counts rms an effect must explain to be proposed",
            faint
                .iter()
                .map(|(e, x)| format!("{e} ({:.1} %)", 100.0 * x))
                .collect::<Vec<_>>()
                .join(", ")
        );
        return match faint.first() {
            Some((_, x)) if *x >= CONFIDENT => {
                ("faint", format!("above the floor but faint: {left}{lives}; {}.", too_faint))
            }
            Some(_) => (
                "unexplained",
                format!(
                    "no effect in the library explains most of it: {left}{lives}; {}.",
                    too_faint
                ),
            ),
            None => {
                ("unexplained", format!("no effect in the library explains it: {left}{lives}."))
            }
        };
    };
    let mut s = format!(
        "{} explains {:.1} % of the residual: {}",
        first.effect,
        100.0 * first.explained,
        first.cause
    );
    if let Some(why) = &first.implausible {
        s = format!(
            "the best fit, {}, is implausible: {why} It explains {:.1} % of the residual, but not as the effect it names.",
            first.effect,
            100.0 * first.explained
        );
    }
    if let Some(a) = &first.ambiguous_with {
        s += &format!(
            " Ambiguous without a reference encoder: it can equally be {a}; only trusting the plant model tells them apart."
        );
    }
    if let Some(why) = &first.indistinguishable {
        s += &format!(" {why}");
    }
    let all_implausible = candidates.iter().all(|c| c.implausible.is_some());
    if !above && !all_implausible {
        return ("explained", s);
    }
    if explained < CONFIDENT || all_implausible {
        return (
            "unexplained",
            format!(
                "no effect in the library explains it: the best set ({}) explains only {:.1} %{}; {left}{lives}. {s}",
                names(false),
                100.0 * explained.max(0.0),
                if all_implausible { " with implausible parameters" } else { "" },
            ),
        );
    }
    (
        "partly explained",
        format!(
            "partly explained: {} explain {:.1} %; {left}{lives}. {s}",
            names(true),
            100.0 * explained,
        ),
    )
}

/// Why the parameters `p` of `effect` are physically implausible on this recording, if
/// they are: what they would mean.
fn implausible(data: &Data, effect: Effect, p: &serde_json::Value) -> Option<String> {
    let get = |k: &str| p.get(k).and_then(serde_json::Value::as_f64);
    let motion = {
        let r = &data.edges.reference;
        let (lo, hi) = r.iter().fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
        (hi - lo).max(0.0)
    };
    let beyond_cell = |v: &[f64]| v.iter().any(|x| x.abs() >= 0.5);
    let list = |k: &str| -> Vec<f64> {
        p.get(k)
            .and_then(serde_json::Value::as_array)
            .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect())
            .unwrap_or_default()
    };
    match effect {
        Effect::Delay => get("seconds").filter(|d| *d < 0.0).map(|d| {
            format!(
                "a delay of {:.2} µs is a lead: the stamps would come before the shaft reaches the angle, which no filter, cable or receiver does. A residual that grows with velocity in the direction of motion is more likely a twist from a viscous load (torsion, the encoder on the driving side) or play whose side follows the motion (hysteresis).",
                d * 1e6
            )
        }),
        Effect::QuadraturePhase if beyond_cell(&list("offsets")) => Some(
            "an offset of half a count or more would put transitions out of order, and the counter would miscount; the pattern in count mod 4 has another cause.".to_string(),
        ),
        Effect::LineErrors if beyond_cell(&list("offsets")) => Some(
            "a line offset of half a count or more would put transitions out of order, and the counter would miscount; the pattern over the angle has another cause.".to_string(),
        ),
        Effect::Eccentricity => get("amplitude")
            .filter(|a| *a >= f64::from(data.counts_per_rev) / std::f64::consts::TAU)
            .map(|a| {
                format!(
                    "an amplitude of {a:.1} counts would make the reading run backwards over part of each revolution; a disk that far off-centre could not be read."
                )
            }),
        Effect::Backlash => get("gap").filter(|g| g.abs() > motion).map(|g| {
            format!(
                "a gap of {:.2} counts is larger than the whole motion ({motion:.2} counts): the motor would never close the play, so there would be nothing to cross.",
                g.abs()
            )
        }),
        _ => None,
    }
}

/// The best significant single effect, preferring fewer parameters among those within
/// [`OCCAM`] of the best (a square-wave command makes play and twist look alike) unless what
/// the one with more parameters explains beyond it is itself significant.
fn simplest_best(r: &Ranker<'_>, singles: &[Score]) -> Option<Score> {
    let (cpr, has_command) = (r.data.counts_per_rev, r.data.has_command);
    let p = |s: &Score| parameters(s.effects[0], cpr, has_command);
    let best = singles.iter().filter(|s| s.significant).max_by(|a, b| {
        b.implausible.cmp(&a.implausible).then(a.explained.total_cmp(&b.explained))
    })?;
    let sse = |s: &Score| r.base_sse * (1.0 - s.explained);
    singles
        .iter()
        .filter(|s| s.significant && s.explained >= best.explained - OCCAM)
        .filter(|s| {
            // A simpler one stands in for the best only when the best's extra is noise.
            p(s) >= p(best)
                || !r.beyond_noise(sse(s), sse(best), p(best) - p(s))
                || sse(s) - sse(best) < SIMPLER_REST * sse(s)
                || (!s.implausible && best.implausible)
        })
        .min_by(|a, b| {
            // Equal fits (a square-wave command makes `u` and its sign the same column): the
            // more specific cause first.
            let tie = (a.explained - b.explained).abs() < TIE;
            let rank = |s: &Score| {
                PREFERENCE.iter().position(|e| *e == s.effects[0]).unwrap_or(PREFERENCE.len())
            };
            // A plausible fit first (a negative delay is a lead; the same column read as a
            // viscous twist is not), then fewer parameters.
            a.implausible.cmp(&b.implausible).then(p(a).cmp(&p(b))).then(if tie {
                rank(a).cmp(&rank(b))
            } else {
                b.explained.total_cmp(&a.explained)
            })
        })
        .cloned()
}

/// The two variants of play lie this close when the excitation cannot tell them apart.
const TWIN: f64 = OCCAM;

/// When `first` is play and the other variant of play explains within [`TWIN`] of it: the
/// sentence saying that this recording cannot tell them apart, and which motion would.
fn play_twin(data: &Data, first: &Candidate, singles: &[Score]) -> Option<String> {
    let other = match first.effect {
        Effect::Backlash => Effect::Hysteresis,
        Effect::Hysteresis => Effect::Backlash,
        _ => return None,
    };
    let twin = solo(singles, other);
    if twin < first.explained - TWIN {
        return None;
    }
    let d = &data.edges;
    let agree = (0..d.len()).filter(|i| d.side[*i] == d.motion_side[*i]).count() as f64
        / d.len().max(1) as f64;
    Some(format!(
        "This excitation cannot tell play whose contact follows the torque (backlash) from play whose side follows the motion (hysteresis): {other} explains {:.1} %, within {:.0} % of {}, because the torque and the motion change sign together (their sides agree on {:.1} % of the transitions: a zero-mean sine command on a friction-held load reverses both at once). A motion that reverses at other times than the torque tells them apart: a command with an offset, or a load whose inertia carries it on after the torque reverses.",
        100.0 * twin,
        100.0 * TWIN,
        first.effect,
        100.0 * agree
    ))
}

/// Parameters an effect adds.
fn parameters(e: Effect, cpr: u32, has_command: bool) -> usize {
    match e {
        Effect::LineErrors => cpr as usize,
        Effect::ClockDrift => 1,
        e => fit::columns_of(e, has_command).len(),
    }
}

/// A candidate with its parameters fitted jointly with the model's effects on all the data.
fn candidate(data: &Data, model: &Model, e: Effect, explained: f64, rms_before: f64) -> Candidate {
    let params =
        crate::add(data, model, e).map(|m| m.params_json(e)).unwrap_or(serde_json::Value::Null);
    Candidate {
        effect: e,
        explained: explained.clamp(0.0, 1.0),
        rms_after: rms_before * (1.0 - explained.clamp(0.0, 1.0)).sqrt(),
        params,
        cause: e.cause().to_string(),
        ambiguous_with: None,
        implausible: None,
        indistinguishable: None,
        variant: None,
    }
}

/// What else an encoder effect found against the plant reference can be: a torque or a
/// velocity the plant model lacks that moves the shaft with the same pattern.
fn ambiguity(effect: Effect) -> Option<&'static str> {
    match effect {
        Effect::Eccentricity => Some(
            "a once-per-revolution velocity ripple (a once-per-revolution torque ripple or an unbalanced load moving the shaft)",
        ),
        Effect::LineErrors => Some(
            "a torque periodic in the angle (cogging or torque ripple) moving the shaft with the same orders",
        ),
        Effect::Delay | Effect::Torsion => Some(
            "an error in the plant model (inertia, torque constant, friction) that shifts the smoothed motion",
        ),
        _ => None,
    }
}

fn clock_candidate(
    data: &Data,
    model: &Model,
    candidates: &mut Vec<Candidate>,
    insignificant: &mut Vec<Candidate>,
) {
    if model.clock_drift.is_some() {
        return;
    }
    let c = &data.cycles;
    let Some((explained, ppm)) =
        freeze::drift_candidate(c, data.meta.servo_hz, data.meta.clock_hz, 0.0)
    else {
        return;
    };
    let timing = freeze::timing(c, data.meta.servo_hz, data.meta.clock_hz, ppm);
    let cand = Candidate {
        effect: Effect::ClockDrift,
        explained: explained.clamp(0.0, 1.0),
        rms_after: timing.rms_ticks,
        params: serde_json::json!({ "ppm": ppm }),
        cause: Effect::ClockDrift.cause().to_string(),
        ambiguous_with: None,
        implausible: None,
        indistinguishable: None,
        variant: None,
    };
    // Rounding of the freeze times to whole ticks is no drift: ask for 0.05 ppm at least.
    if explained >= MIN_EXPLAINED && ppm.abs() >= 0.05 {
        let at = candidates
            .iter()
            .position(|x| x.explained < cand.explained)
            .unwrap_or(candidates.len());
        candidates.insert(at, cand);
    } else {
        insignificant.push(cand);
    }
}

impl Diagnosis {
    /// A human-readable summary.
    pub fn text(&self) -> String {
        let mut s = format!(
            "reference: {}\nresidual rms {:.5} counts (noise floor {:.5}); cross-validation over {}\n",
            self.reference, self.rms_before, self.noise_floor, self.folds
        );
        for (k, c) in self.candidates.iter().enumerate() {
            let name = match c.variant {
                Some(v) => format!("{} ({v})", c.effect),
                None => c.effect.to_string(),
            };
            s += &format!(
                "{}. {:<17} explains {:5.1} %  rms after {:.5}  {}\n   {}\n",
                k + 1,
                name,
                100.0 * c.explained,
                c.rms_after,
                short_params(&c.params),
                c.cause
            );
            if let Some(why) = &c.implausible {
                s += &format!("   IMPLAUSIBLE: {why}\n");
            }
            if let Some(why) = &c.indistinguishable {
                s += &format!("   INDISTINGUISHABLE: {why}\n");
            }
            if let Some(a) = &c.ambiguous_with {
                s += &format!(
                    "   ambiguous: without a reference encoder this can equally be {a}; only trusting the plant model tells them apart\n"
                );
            }
        }
        if !self.insignificant.is_empty() {
            s += "not proposed (alone they would explain):";
            for c in &self.insignificant {
                s += &format!(" {} ({:.1} %)", c.effect, 100.0 * c.explained);
            }
            s += "\n";
        }
        s += &format!("left after the proposed effects: {:.5} counts rms\n", self.rms_left);
        if let Some(u) = &self.unresolved {
            s += &format!(
                "reference unresolved at {} transitions ({:.1} %): channel 2 silent for at least \
                 {:.0} ms across them, {:.0}x longer than beside them (the body it measures stood or \
                 turned), known only within the count it stayed in; {} set aside (what is left \
                 there, {:.5} counts rms, lies within that count), {} kept beyond it\n",
                u.transitions,
                100.0 * u.fraction,
                1e3 * crate::reference_silence::SILENCE_S,
                crate::reference_silence::SLOWER,
                u.set_aside,
                u.rms,
                u.transitions - u.set_aside
            );
        }
        for p in &self.left_structure {
            s +=
                &format!("   lives in {:<16} {:4.0} %  {}\n", p.axis, 100.0 * p.fraction, p.detail);
        }
        if let Some(id) = &self.identified {
            s += &format!(
                "identified from the recording alone: gap {:.4} counts, stiffness {:.4e} 1/s², \
                 load friction {:.4e} counts/s² + {:.4} 1/s, inertia ratio {:.4}: {} ({})\n",
                id.gap,
                id.stiffness,
                id.load_coulomb,
                id.load_viscous,
                id.inertia_ratio,
                id.variant.unwrap_or("no play"),
                if id.agrees { "agrees with the fit" } else { "differs from the fit" }
            );
        }
        s += &format!("verdict ({}): {}\n", self.outcome, self.verdict);
        s
    }
}

fn short_params(p: &serde_json::Value) -> String {
    let mut s = p.to_string();
    if s.len() > 120 {
        s.truncate(117);
        s += "...";
    }
    s
}
