//! Joint least-squares fits of effects to the ideal model's residual.
//!
//! Every effect except the line table and the clock is linear in a few columns computed from
//! the operating data (the *dense* columns below); their normal equations are accumulated
//! once per data subset (a [`Gram`]) and every subset of effects is then a small solve. The
//! line table is fitted by backfitting: bin means of what the dense effects leave, projected
//! orthogonal to the constant and to the specific effects in the fit (eccentricity,
//! quadrature), so the table only takes what they do not explain.

use nalgebra::{DMatrix, DVector};

use crate::data::{Data, Edges};
use crate::model::{
    self, Backlash, Delay, Drift, Eccentricity, Hysteresis, InertialTorsion, LineErrors, Model,
    QuadraturePhase, Scale, Torsion, ViscousTorsion,
};
use crate::Effect;

/// Number of dense columns.
pub(crate) const COLS: usize = 15;
const CONSTANT: usize = 0;
const ECC: [usize; 2] = [1, 2];
const QUAD: [usize; 3] = [3, 4, 5];
const DELAY: usize = 6;
const TORSION_U: usize = 7;
const TORSION_A: usize = 8;
const BACKLASH: usize = 9;
const TORSION_V: usize = 10;
const MOTION_SIDE: usize = 11;
const POSITION: usize = 12;
const TIME: usize = 13;
const VELOCITY_TIME: usize = 14;

/// The dense columns of `effect` (none for the line table and the clock).
pub(crate) fn columns_of(effect: Effect, has_command: bool) -> Vec<usize> {
    match effect {
        Effect::Eccentricity => ECC.to_vec(),
        Effect::QuadraturePhase => QUAD.to_vec(),
        Effect::Delay => vec![DELAY],
        // Twist follows the shaft torque: the command (or, without one, the load's
        // acceleration) and the load's viscous friction, which also takes the damping's lag.
        Effect::Torsion if has_command => vec![TORSION_U, TORSION_V],
        Effect::Torsion => vec![TORSION_A, TORSION_V],
        Effect::Backlash => vec![BACKLASH],
        Effect::Hysteresis => vec![MOTION_SIDE],
        Effect::InertialTorsion => vec![TORSION_A],
        Effect::ViscousTorsion => vec![TORSION_V],
        Effect::Scale => vec![POSITION],
        Effect::Drift => vec![TIME, VELOCITY_TIME],
        // The table is backfitted; the clock is in the freeze times; the driven load is a
        // simulation (`driven_load_fit`).
        Effect::LineErrors | Effect::ClockDrift | Effect::DrivenLoad => Vec::new(),
    }
}

/// The fitted delay, s, in `beta`.
pub(crate) fn delay_of(beta: &[f64; COLS]) -> f64 {
    beta[DELAY]
}

/// Whether two effects cannot be fitted together: they share a column, or one is the delay
/// (`-v`) and the other holds the velocity column (`v`).
pub(crate) fn collinear(a: Effect, b: Effect, has_command: bool) -> bool {
    let (ca, cb) = (columns_of(a, has_command), columns_of(b, has_command));
    let velocity = |e: Effect, c: &[usize]| e == Effect::Delay || c.contains(&TORSION_V);
    ca.iter().any(|c| cb.contains(c)) || (velocity(a, &ca) && velocity(b, &cb))
}

/// The dense columns of a set of effects, with the constant.
pub(crate) fn columns(effects: &[Effect], has_command: bool) -> Vec<usize> {
    let mut c = vec![CONSTANT];
    for e in effects {
        c.extend(columns_of(*e, has_command));
    }
    c.sort_unstable();
    c.dedup();
    c
}

/// The dense columns of transition `i`.
#[inline]
fn row(d: &Edges, i: usize) -> [f64; COLS] {
    let m = d.edge[i].rem_euclid(4);
    [
        1.0,
        d.sin[i],
        d.cos[i],
        f64::from(u8::from(m == 0)),
        f64::from(u8::from(m == 1)),
        f64::from(u8::from(m == 2)),
        -d.velocity[i],
        d.command[i],
        d.acceleration[i],
        d.side[i],
        d.velocity[i],
        d.motion_side[i],
        d.reference[i],
        d.t[i],
        -d.velocity[i] * d.t[i],
    ]
}

/// Normal equations of the dense columns and a target, over a subset of transitions.
#[derive(Clone, Debug)]
pub(crate) struct Gram {
    m: [[f64; COLS + 1]; COLS + 1],
}

impl Gram {
    /// Accumulates the transitions `i` with `take(i)`, target `y[i]`.
    pub fn new(d: &Edges, y: &[f64], take: impl Fn(usize) -> bool) -> Gram {
        let mut m = [[0.0; COLS + 1]; COLS + 1];
        for i in (0..d.len()).filter(|i| take(*i)) {
            let r = row(d, i);
            let mut x = [0.0; COLS + 1];
            x[..COLS].copy_from_slice(&r);
            x[COLS] = y[i];
            for a in 0..=COLS {
                let xa = x[a];
                if xa == 0.0 {
                    continue;
                }
                for b in a..=COLS {
                    m[a][b] += xa * x[b];
                }
            }
        }
        // Mirror the upper triangle.
        for a in 1..=COLS {
            let (upper, lower) = m.split_at_mut(a);
            for (b, row) in upper.iter().enumerate() {
                lower[0][b] = row[a];
            }
        }
        Gram { m }
    }

    /// Least-squares coefficients of `cols` (zero elsewhere); `None` when degenerate.
    pub fn solve(&self, cols: &[usize]) -> Option<[f64; COLS]> {
        let k = cols.len();
        let scale: Vec<f64> = cols.iter().map(|c| self.m[*c][*c].sqrt()).collect();
        let mut a = DMatrix::<f64>::zeros(k, k);
        let mut b = DVector::<f64>::zeros(k);
        for i in 0..k {
            if scale[i] <= 0.0 {
                a[(i, i)] = 1.0;
                continue;
            }
            for j in 0..k {
                if scale[j] > 0.0 {
                    a[(i, j)] = self.m[cols[i]][cols[j]] / (scale[i] * scale[j]);
                }
            }
            // A tiny ridge settles exactly collinear columns (a play side that never changes).
            a[(i, i)] += 1e-9;
            b[i] = self.m[cols[i]][COLS] / scale[i];
        }
        let x = a.cholesky()?.solve(&b);
        let mut beta = [0.0; COLS];
        for i in 0..k {
            if scale[i] > 0.0 {
                beta[cols[i]] = x[i] / scale[i];
            }
        }
        beta.iter().all(|v| v.is_finite()).then_some(beta)
    }

    /// Sum of squared residuals of the target after `beta`.
    pub fn sse(&self, beta: &[f64; COLS]) -> f64 {
        let t = COLS;
        let mut s = self.m[t][t];
        for i in 0..COLS {
            if beta[i] == 0.0 {
                continue;
            }
            s -= 2.0 * beta[i] * self.m[i][t];
            for j in 0..COLS {
                s += beta[i] * beta[j] * self.m[i][j];
            }
        }
        s.max(0.0)
    }
}

/// The dense prediction of `beta` at transition `i`.
#[inline]
pub(crate) fn dense(d: &Edges, i: usize, beta: &[f64; COLS]) -> f64 {
    let r = row(d, i);
    r.iter().zip(beta).map(|(x, b)| x * b).sum()
}

/// A line table: per-bin means of `y` over the transitions with `take(i)`, projected
/// orthogonal to the constant and to the specific effects in `effects`.
pub(crate) fn table(
    d: &Edges,
    cpr: u32,
    y: impl Fn(usize) -> f64,
    take: impl Fn(usize) -> bool,
    effects: &[Effect],
) -> Vec<f64> {
    let n = cpr as usize;
    let mut sum = vec![0.0; n];
    let mut count = vec![0usize; n];
    for i in (0..d.len()).filter(|i| take(*i)) {
        let k = d.edge[i].rem_euclid(i64::from(cpr)) as usize;
        sum[k] += y(i);
        count[k] += 1;
    }
    let mut t: Vec<f64> =
        sum.iter().zip(&count).map(|(s, c)| if *c > 0 { s / *c as f64 } else { 0.0 }).collect();
    project(&mut t, cpr, effects);
    t
}

/// Removes from a table its mean and the patterns of the specific effects in `effects`.
fn project(t: &mut [f64], cpr: u32, effects: &[Effect]) {
    let n = t.len() as f64;
    let mean = t.iter().sum::<f64>() / n;
    t.iter_mut().for_each(|v| *v -= mean);
    if effects.contains(&Effect::QuadraturePhase) {
        for class in 0..4 {
            let idx: Vec<usize> = (class..t.len()).step_by(4).collect();
            if idx.is_empty() {
                continue;
            }
            let m = idx.iter().map(|k| t[*k]).sum::<f64>() / idx.len() as f64;
            idx.iter().for_each(|k| t[*k] -= m);
        }
    }
    if effects.contains(&Effect::Eccentricity) {
        for f in [f64::sin, f64::cos] {
            let basis: Vec<f64> = (0..t.len()).map(|k| f(model::angle(k as i64, cpr))).collect();
            let norm: f64 = basis.iter().map(|b| b * b).sum();
            if norm > 0.0 {
                let c = t.iter().zip(&basis).map(|(v, b)| v * b).sum::<f64>() / norm;
                t.iter_mut().zip(&basis).for_each(|(v, b)| *v -= c * b);
            }
        }
    }
}

/// The result of a joint fit: dense coefficients and the line table, if fitted.
#[derive(Clone, Debug)]
pub(crate) struct Fitted {
    pub beta: [f64; COLS],
    pub table: Option<Vec<f64>>,
}

/// Backfitting rounds for a joint fit with a line table.
const BACKFIT_ROUNDS: usize = 6;

/// Fits `effects` jointly to `y` (the residual minus whatever is held fixed) over the
/// transitions with `take(i)`.
pub(crate) fn fit(
    data: &Data,
    y: &[f64],
    effects: &[Effect],
    take: &dyn Fn(usize) -> bool,
) -> Option<Fitted> {
    let d = &data.edges;
    let cols = columns(effects, data.has_command);
    if !effects.contains(&Effect::LineErrors) {
        let beta = Gram::new(d, y, take).solve(&cols)?;
        return Some(Fitted { beta, table: None });
    }
    let cpr = data.counts_per_rev;
    let k = |i: usize| d.edge[i].rem_euclid(i64::from(cpr)) as usize;
    let mut t = vec![0.0; cpr as usize];
    let mut beta = [0.0; COLS];
    for _ in 0..BACKFIT_ROUNDS {
        let y1: Vec<f64> = (0..d.len()).map(|i| y[i] - t[k(i)]).collect();
        beta = Gram::new(d, &y1, take).solve(&cols)?;
        t = table(d, cpr, |i| y[i] - dense(d, i, &beta), take, effects);
    }
    Some(Fitted { beta, table: Some(t) })
}

/// Writes the fitted parameters of `effects` into `model` (other effects untouched).
pub(crate) fn apply(model: &mut Model, f: &Fitted, effects: &[Effect], data: &Data) {
    let (cpr, data_lag) = (data.counts_per_rev, data.side_lag_s);
    let mut constant = f.beta[CONSTANT];
    let mut used = [false; COLS];
    for e in effects {
        // A column two effects share (torsion's velocity term and viscous_torsion's) was
        // fitted once: it belongs to the first that holds it, the later one gets zero.
        let mut b = f.beta;
        let mine = columns_of(*e, data.has_command);
        for c in 0..COLS {
            if used[c] || !mine.contains(&c) {
                b[c] = 0.0;
            }
        }
        for c in mine {
            used[c] = true;
        }
        match e {
            Effect::Eccentricity => {
                let (a, c) = (b[ECC[0]], b[ECC[1]]);
                model.eccentricity =
                    Some(Eccentricity { amplitude: a.hypot(c), phase: c.atan2(a) });
            }
            Effect::QuadraturePhase => {
                let q = [b[QUAD[0]], b[QUAD[1]], b[QUAD[2]], 0.0];
                let mean = q.iter().sum::<f64>() / 4.0;
                constant += mean;
                model.quadrature_phase = Some(QuadraturePhase { offsets: q.map(|v| v - mean) });
            }
            Effect::LineErrors => {
                model.line_errors = f.table.clone().map(|offsets| LineErrors { offsets });
            }
            Effect::Delay => model.delay = Some(Delay { seconds: b[DELAY] }),
            Effect::Torsion => {
                model.torsion = Some(Torsion {
                    counts_per_volt: b[TORSION_U],
                    counts_per_acceleration: b[TORSION_A],
                    counts_per_velocity: b[TORSION_V],
                })
            }
            Effect::Backlash => {
                model.backlash = Some(Backlash { gap: 2.0 * b[BACKLASH], lag_s: data_lag })
            }
            Effect::Hysteresis => model.hysteresis = Some(Hysteresis { gap: 2.0 * b[MOTION_SIDE] }),
            Effect::InertialTorsion => {
                model.inertial_torsion =
                    Some(InertialTorsion { counts_per_acceleration: b[TORSION_A] })
            }
            Effect::ViscousTorsion => {
                model.viscous_torsion = Some(ViscousTorsion { counts_per_velocity: b[TORSION_V] })
            }
            Effect::Scale => model.scale = Some(Scale { error: b[POSITION] }),
            Effect::Drift => {
                model.drift = Some(Drift { offset_per_s: b[TIME], delay_per_s: b[VELOCITY_TIME] })
            }
            Effect::ClockDrift | Effect::DrivenLoad => {}
        }
    }
    model.reference_offset = constant;
    model.counts_per_rev = Some(cpr);
}

/// The ideal model's residual at every transition.
pub(crate) fn ideal_residual(d: &Edges) -> Vec<f64> {
    (0..d.len()).map(|i| d.residual(i)).collect()
}

/// Refits `effects` (the model's and any added) jointly on all transitions, keeping the
/// clock drift given, and returns the new model.
pub fn fit_model(data: &Data, effects: &[Effect], clock_ppm: Option<f64>) -> Option<Model> {
    let y = ideal_residual(&data.edges);
    let f = fit(data, &y, effects, &|_| true)?;
    let mut m = Model::default();
    apply(&mut m, &f, effects, data);
    m.clock_drift = clock_ppm.map(|ppm| model::ClockDrift { ppm });
    Some(m)
}
