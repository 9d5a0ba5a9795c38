//! Fitting the driven load ([`DrivenLoad`]) to a residual: Levenberg–Marquardt with a
//! forward-difference Jacobian over the equation's terms (stiffness, damping and friction
//! in logarithms, so that they stay positive and a negligible term can fall by decades),
//! from start values of the quasi-static fits (a soft shaft from the twist's acceleration
//! and velocity parts; play held by friction and play crossed on inertia from the gap of
//! each side), on at most [`FIT_S`] seconds of the recording; then the variant named from
//! which terms matter.

use nalgebra::{DMatrix, DVector};

use crate::data::{Data, Edges};
use std::sync::{Arc, Mutex};

use crate::driven_load::{twist_at, twist_lanes, Motor, MotorPath};
use crate::model::DrivenLoad;

/// Longest stretch of the recording the fit runs over, s (the result is evaluated on all).
pub const FIT_S: f64 = 2.0;
/// The start values are scouted on the first part of that stretch, s.
const SCOUT_S: f64 = 1.0;
/// Coulomb's tanh scale as a fraction of the largest reference velocity (not fitted: it
/// only shapes the moment of sticking).
const COULOMB_VELOCITY: f64 = 2e-3;
/// Starts scouted (the best of them by their cost before any step).
const SCOUTED: usize = 6;
/// Iterations for each start, then for the best one.
const SCOUT: usize = 6;
const REFINE: usize = 60;
/// Most integration steps per servo cycle a fit's trial may take: rates (1/s) up to 256 × the
/// servo rate; a trial that needs more is refused, so that none costs more than that.
const MAX_SUBSTEPS: usize = 512;
/// A step that gains less than this fraction of the sum of squares ends the fit.
const CONVERGED: f64 = 1e-6;
/// Number of fitted parameters: ln stiffness, ln damping, ln viscous, ln coulomb, gap,
/// torque, start twist and its rate.
const P: usize = 8;

/// A fitted driven load and what it leaves.
#[derive(Clone, Debug)]
pub struct LoadFit {
    /// The parameters.
    pub load: DrivenLoad,
    /// The residual less the predicted twist (its mean removed), at every transition.
    pub left: Vec<f64>,
    /// Which variant of play or twist the fitted terms make it.
    pub variant: Variant,
}

/// The physical variant the fitted terms describe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Play, the load held by friction: it stops while the motor crosses the gap.
    Hysteresis,
    /// Play, the load coasting on its inertia across the gap: contact follows the torque.
    Backlash,
    /// Play with a load that both coasts and is slowed by friction inside the gap.
    MixedPlay,
    /// Play whose fitted friction lies where a coasting load's fit can put it too: backlash
    /// and the mixed play are not told apart ([`UNDECIDED_PLAY`]).
    BacklashOrMixedPlay,
    /// A soft shaft twisting under the driving torque: inertia and friction both matter.
    Torsion,
    /// A soft shaft twisting while it accelerates the load's inertia (friction negligible).
    InertialTorsion,
    /// A soft shaft twisting under the load's friction (inertia negligible).
    ViscousTorsion,
}

impl Variant {
    /// The play variants, by [`Variant::name`].
    pub const PLAY_NAMES: [&'static str; 4] =
        ["hysteresis", "backlash", "mixed_play", "backlash_or_mixed_play"];

    /// The name (the library's effect of that variant where it has one).
    pub fn name(self) -> &'static str {
        match self {
            Variant::Hysteresis => "hysteresis",
            Variant::Backlash => "backlash",
            Variant::MixedPlay => "mixed_play",
            Variant::BacklashOrMixedPlay => "backlash_or_mixed_play",
            Variant::Torsion => "torsion",
            Variant::InertialTorsion => "inertial_torsion",
            Variant::ViscousTorsion => "viscous_torsion",
        }
    }

    /// The physical sentence.
    pub fn sentence(self) -> &'static str {
        match self {
            Variant::Hysteresis => {
                "There is play between the encoder and the reference and the load is held by \
                 friction: when the motor reverses, the load stops while the motor crosses the \
                 gap (hysteresis, a dead zone); the load's equation of motion gives the crossing \
                 as it happens."
            }
            Variant::Backlash => {
                "There is play between the encoder and the reference and the load coasts on its \
                 inertia: when the torque reverses the motor leaves the load, crosses the gap and \
                 strikes the other side, and the shaft rings after the impact (backlash with its \
                 crossing transients)."
            }
            Variant::MixedPlay => {
                "There is play between the encoder and the reference and the load both coasts on \
                 its inertia and is slowed by friction inside the gap, so it sits neither on the \
                 torque's side nor on the motion's (the mixed play)."
            }
            Variant::BacklashOrMixedPlay => {
                "There is play between the encoder and the reference, crossed on the load's \
                 inertia; whether friction also slows the load inside the gap (the mixed play) \
                 or not (backlash) this recording does not tell: the fitted friction torque is \
                 5-20 % of the inertia's, and fits of loads whose friction is 1-2 % of it put it \
                 there too (the motor's path between channel-1 transitions is interpolated, and \
                 the fit reads what that leaves as a little friction). Backlash or mixed play."
            }
            Variant::Torsion => {
                "The shaft between the encoder and the reference twists under the driving torque: \
                 the load's inertia and friction both load it, and it rings at its own resonance \
                 after every change of torque."
            }
            Variant::InertialTorsion => {
                "The shaft between the encoder and the reference twists while it accelerates the \
                 load's inertia, and rings at its resonance after every change of acceleration."
            }
            Variant::ViscousTorsion => {
                "The shaft between the encoder and the reference twists under the load's \
                 friction, growing with the velocity (the encoder on the driving side leads)."
            }
        }
    }
}

/// The stretch and scales a fit works with.
#[derive(Clone)]
struct Problem<'a> {
    motor: Motor<'a>,
    /// Transitions fitted (times, s) and their residuals.
    t: &'a [f64],
    y: &'a [f64],
    dt: f64,
    coulomb_velocity: f64,
    /// The motor's path for the last few step sizes, by substeps and number of transitions
    /// (every stretch fitted starts at the first transition).
    paths: Arc<Mutex<Vec<KeptPath>>>,
}

/// A kept motor path: substeps per cycle, transitions, the path.
type KeptPath = (usize, usize, Arc<MotorPath>);

/// Most motor samples a kept path holds (16 bytes each): beyond, the curve is evaluated as
/// the load is integrated.
const PATH_SAMPLES: usize = 1 << 22;
/// Paths kept (the current step size, a trial's, the one before).
const PATHS_KEPT: usize = 3;

impl Problem<'_> {
    fn load(&self, q: &[f64; P]) -> DrivenLoad {
        DrivenLoad {
            stiffness: q[0].exp(),
            damping: q[1].exp(),
            viscous: q[2].exp(),
            coulomb: q[3].exp(),
            coulomb_velocity: self.coulomb_velocity,
            torque: q[5],
            gap: q[4].abs(),
            start_twist: q[6],
            start_rate: q[7],
        }
    }

    /// The motor's path for `substeps` steps per cycle (kept: every parameter set walks
    /// it), `None` when it would be too long to keep.
    fn path(&self, substeps: usize) -> Option<Arc<MotorPath>> {
        let mut paths = self.paths.lock().ok()?;
        let n = self.t.len();
        if let Some((_, _, p)) = paths.iter().find(|(m, k, _)| *m == substeps && *k == n) {
            return Some(p.clone());
        }
        let p = Arc::new(MotorPath::new(&self.motor, self.t, self.dt, substeps, PATH_SAMPLES)?);
        if paths.len() >= PATHS_KEPT {
            paths.remove(0);
        }
        paths.push((substeps, n, p.clone()));
        Some(p)
    }

    /// Residual less twist, mean removed; `None` when unstable.
    fn errors(&self, q: &[f64; P], substeps: usize) -> Option<DVector<f64>> {
        let p = self.load(q);
        let tw = match self.path(substeps).and_then(|path| path.twist_at(&p, self.t)) {
            Some(replayed) => replayed?,
            None => twist_at(&self.motor, &p, self.t, self.dt, substeps)?,
        };
        self.less(&tw)
    }

    /// [`Problem::errors`] of each of `qs` (their loads integrated side by side: the same
    /// errors as one by one, to the bit).
    fn errors_lanes(&self, qs: &[[f64; P]], substeps: usize) -> Vec<Option<DVector<f64>>> {
        let p: Vec<DrivenLoad> = qs.iter().map(|q| self.load(q)).collect();
        let tw = match self.path(substeps).and_then(|path| path.twist_lanes(&p, self.t)) {
            Some(replayed) => replayed,
            None => twist_lanes(&self.motor, &p, self.t, self.dt, substeps),
        };
        tw.into_iter().map(|tw| self.less(&tw?)).collect()
    }

    /// The residual less the twist `tw`, mean removed; `None` when not finite.
    fn less(&self, tw: &[(f64, f64)]) -> Option<DVector<f64>> {
        let e: Vec<f64> = self.y.iter().zip(tw).map(|(y, (d, _))| y - d).collect();
        let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
        let v = DVector::from_iterator(e.len(), e.into_iter().map(|x| x - mean));
        v.iter().all(|x| x.is_finite()).then_some(v)
    }

    /// Integration steps per cycle for `q`; `None` beyond [`MAX_SUBSTEPS`] (a rate the fit
    /// does not follow: the step is refused, so that no trial costs more than that).
    fn substeps(&self, q: &[f64; P]) -> Option<usize> {
        Some(self.load(q).substeps(self.dt)).filter(|m| *m <= MAX_SUBSTEPS)
    }

    /// The forward-difference Jacobian's columns at `q` (errors `e`), each a simulation of
    /// its own: computed on up to [`P`] scoped threads, one per core the machine has, each
    /// thread's columns integrated side by side (each column the same as alone, so the fit
    /// does not depend on the number of cores).
    fn jacobian(
        &self,
        q: &[f64; P],
        e: &DVector<f64>,
        m: usize,
        scale: &[f64; P],
    ) -> Vec<Option<DVector<f64>>> {
        let step = |k: usize| 1e-6 * q[k].abs().max(scale[k]);
        // The columns `ks`, their simulations side by side.
        let columns = |ks: &[usize]| {
            let qs: Vec<[f64; P]> = ks
                .iter()
                .map(|&k| {
                    let mut qk = *q;
                    qk[k] += step(k);
                    qk
                })
                .collect();
            let es = self.errors_lanes(&qs, m);
            ks.iter()
                .zip(es)
                .map(|(&k, ek)| (k, ek.map(|ek| (ek - e) / step(k))))
                .collect::<Vec<_>>()
        };
        let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, P);
        if workers == 1 {
            let all: Vec<usize> = (0..P).collect();
            return columns(&all).into_iter().map(|(_, c)| c).collect();
        }
        let columns = &columns;
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..workers)
                .map(|w| {
                    scope.spawn(move || {
                        let ks: Vec<usize> = (w..P).step_by(workers).collect();
                        columns(&ks)
                    })
                })
                .collect();
            let mut out: Vec<Option<DVector<f64>>> = vec![None; P];
            for h in handles {
                // A worker's panic is the fit's: re-raised here, not read as a failed column.
                let columns = h.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
                for (k, c) in columns {
                    out[k] = c;
                }
            }
            out
        })
    }

    /// Levenberg–Marquardt from `q` for `iterations`; the parameters and their sum of
    /// squares.
    fn solve(
        &self,
        mut q: [f64; P],
        iterations: usize,
        scale: &[f64; P],
    ) -> Option<([f64; P], f64)> {
        let mut m = self.substeps(&q)?;
        let mut e = self.errors(&q, m)?;
        let mut sse = e.norm_squared();
        let mut lambda = 1e-3;
        for _ in 0..iterations {
            let n = e.len();
            let mut j = DMatrix::<f64>::zeros(n, P);
            for (k, column) in self.jacobian(&q, &e, m, scale).into_iter().enumerate() {
                j.set_column(k, &column?);
            }
            let jtj = j.transpose() * &j;
            let g = j.transpose() * &e;
            let mut improved = false;
            for _ in 0..8 {
                let mut a = jtj.clone();
                for k in 0..P {
                    a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
                }
                let Some(delta) = a.lu().solve(&(-&g)) else {
                    lambda *= 10.0;
                    continue;
                };
                let mut qn = q;
                for k in 0..P {
                    // Logarithms move by at most a decade per step.
                    let d = if k < 4 { delta[k].clamp(-2.3, 2.3) } else { delta[k] };
                    qn[k] += d;
                }
                let trial = self.substeps(&qn).and_then(|mn| Some((mn, self.errors(&qn, mn)?)));
                if let Some((mn, en)) = trial {
                    let s = en.norm_squared();
                    if s < sse {
                        let gain = (sse - s) / sse.max(f64::MIN_POSITIVE);
                        (q, e, sse, m) = (qn, en, s, mn);
                        lambda = (lambda / 3.0).max(1e-9);
                        improved = true;
                        if gain < CONVERGED {
                            return Some((q, sse));
                        }
                        break;
                    }
                }
                lambda *= 10.0;
            }
            if !improved {
                break;
            }
        }
        Some((q, sse))
    }
}

/// The fit's parameters of `p` (the inverse of [`Problem::load`]; a term at 0 is a
/// negligible one, far down in its logarithm).
fn parameters(p: &DrivenLoad) -> [f64; P] {
    let ln = |x: f64| x.max(1e-30).ln();
    let (k, c, v, f) = (ln(p.stiffness), ln(p.damping), ln(p.viscous), ln(p.coulomb));
    [k, c, v, f, p.gap, p.torque, p.start_twist, p.start_rate]
}

/// Least-squares coefficients of `y` on the columns (with a constant), the constant dropped.
fn linear(y: &[f64], cols: &[&[f64]]) -> Option<Vec<f64>> {
    let n = y.len();
    let k = cols.len() + 1;
    let x = DMatrix::from_fn(n, k, |i, c| if c == 0 { 1.0 } else { cols[c - 1][i] });
    let b = (x.transpose() * &x).lu().solve(&(x.transpose() * DVector::from_column_slice(y)))?;
    Some(b.iter().skip(1).copied().collect())
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// The start values: a soft shaft (from the quasi-static twist's acceleration and velocity
/// parts), and play held by friction and play crossed on inertia (the gap from each side's
/// quasi-static fit) on a coarse grid of shafts, [`STIFFNESS_GRID`], each with the load
/// in the middle of the gap at the first transition and against the driving side (the
/// motor already pushing it: the sign of the first accelerations).
fn starts(d: &Edges, y: &[f64], dt: f64) -> Vec<[f64; P]> {
    let a_rms = rms(&d.acceleration).max(1.0);
    let v_rms = rms(&d.velocity).max(1.0);
    // A resonance a tenth of the servo rate: stiff against the motion, resolved by the cycle.
    let stiff = (std::f64::consts::TAU * 0.1 / dt).powi(2);
    let tiny = |x: f64| (1e-3 * x).ln();
    let mut out = Vec::new();
    if let Some(b) = linear(y, &[&d.acceleration, &d.velocity]) {
        let k = if b[0] > 0.0 { (1.0 / b[0]).min(stiff) } else { stiff };
        let visc = (b[1] * k).max(1e-3);
        out.push([k.ln(), (0.05 * k.sqrt()).ln(), visc.ln(), tiny(a_rms), 0.0, 0.0, 0.0, 0.0]);
    }
    let gap = |side: &[f64]| linear(y, &[side]).map(|b| b[0].abs()).unwrap_or(0.0);
    let pushed: f64 = d.acceleration.iter().take(START_TRANSITIONS).sum::<f64>().signum();
    for k in STIFFNESS_GRID.map(|f| f * stiff) {
        let w = k.sqrt();
        let slow = tiny(a_rms / v_rms);
        for (g, coulomb) in [(gap(&d.motion_side), (2.0 * a_rms).ln()), (gap(&d.side), tiny(a_rms))]
        {
            for twist in [0.0, 0.5 * g * pushed] {
                out.push([k.ln(), w.ln(), slow, coulomb, g, 0.0, twist, 0.0]);
            }
        }
    }
    out
}

/// The play starts' shafts, times the stiffness of a resonance at a tenth of the servo rate
/// (a stiff coupling's resonance is often far above the motion; the impacts make the cost
/// rough in the stiffness, so the fit starts from each).
const STIFFNESS_GRID: [f64; 3] = [1.0, 3.0, 10.0];
/// The first transitions whose accelerations say which side the motor pushes the load on.
const START_TRANSITIONS: usize = 5;

/// Fits the driven load to `y` (the residual at every transition of `data`), the motor's
/// path the Hermite curve through channel 1's transitions.
pub fn fit(data: &Data, y: &[f64]) -> Option<LoadFit> {
    let d = &data.edges;
    fit_on(data, y, Motor::new(&d.t, &d.position), None)
}

/// [`fit`] with the motor's path `motor` (from the first transition on), and `from` (a
/// load fitted before) among the starts.
pub(crate) fn fit_on(
    data: &Data,
    y: &[f64],
    motor: Motor<'_>,
    from: Option<&DrivenLoad>,
) -> Option<LoadFit> {
    let d = &data.edges;
    let dt = 1.0 / data.meta.servo_hz;
    let (problem, scale) = setup(data, y, motor)?;
    let t0 = d.t.first().copied()?;
    let n_scout = d.t.iter().take_while(|t| **t - t0 <= SCOUT_S).count().max(20);
    let scout = Problem { t: &d.t[..n_scout], y: &y[..n_scout], ..problem.clone() };
    // Every start is simulated once on the scout's stretch; the best few are scouted.
    let mut screened: Vec<([f64; P], f64)> = starts(d, problem.y, dt)
        .into_iter()
        .chain(from.map(parameters))
        .filter_map(|q| {
            let m = scout.substeps(&q)?;
            Some((q, scout.errors(&q, m)?.norm_squared()))
        })
        .collect();
    screened.sort_by(|a, b| a.1.total_cmp(&b.1));
    let best = screened
        .into_iter()
        .take(SCOUTED)
        .filter_map(|(q, _)| scout.solve(q, SCOUT, &scale))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let (q, sse) = problem.solve(best.0, REFINE, &scale)?;
    finish(data, y, problem, &q, sse)
}

/// The fit refined from `from` alone (no scouting: a start known to be near, such as the
/// load identified from the recording's equations), on the curve through channel 1's
/// transitions as [`fit`].
pub(crate) fn refine_from(data: &Data, y: &[f64], from: &DrivenLoad) -> Option<LoadFit> {
    let d = &data.edges;
    let (problem, scale) = setup(data, y, Motor::new(&d.t, &d.position))?;
    let (q, sse) = problem.solve(parameters(from), REFINE, &scale)?;
    finish(data, y, problem, &q, sse)
}

/// The fit's problem on the first [`FIT_S`] seconds of `y` and the parameters' scales;
/// `None` on fewer than 20 transitions.
fn setup<'a>(data: &'a Data, y: &'a [f64], motor: Motor<'a>) -> Option<(Problem<'a>, [f64; P])> {
    let d = &data.edges;
    let v_peak = d.velocity.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
    let t0 = d.t.first().copied()?;
    let n_fit = d.t.iter().take_while(|t| **t - t0 <= FIT_S).count();
    if n_fit < 20 {
        return None;
    }
    let problem = Problem {
        motor,
        t: &d.t[..n_fit],
        y: &y[..n_fit],
        dt: 1.0 / data.meta.servo_hz,
        coulomb_velocity: COULOMB_VELOCITY * v_peak,
        paths: Arc::default(),
    };
    let scale = [
        1.0,
        1.0,
        1.0,
        1.0,
        0.1,
        rms(&d.acceleration).max(1.0) * 1e-3,
        0.1,
        rms(&d.velocity).max(1.0) * 1e-3,
    ];
    Some((problem, scale))
}

/// The fitted load at `q` (sum of squares `sse` on the fit's stretch): which terms matter,
/// what it leaves on all of `y`, its variant.
fn finish(data: &Data, y: &[f64], problem: Problem<'_>, q: &[f64; P], sse: f64) -> Option<LoadFit> {
    let d = &data.edges;
    let q = *q;
    let load = problem.load(&q);
    let m = load.substeps(problem.dt);
    // Which terms matter: what the fit leaves without each, the others kept.
    let without = |f: &dyn Fn(&mut [f64; P])| {
        let mut qk = q;
        f(&mut qk);
        problem.errors(&qk, m).map_or(f64::INFINITY, |e| e.norm_squared())
    };
    let matters = Matters {
        gap: without(&|q| q[4] = 0.0) > PLAY_MATTERS * sse,
        friction: without(&|q| {
            q[2] = -1e3;
            q[3] = -1e3;
        }) > FRICTION_MATTERS * sse,
    };
    let full = Problem { t: &d.t, y, ..problem };
    let left: Vec<f64> = full.errors(&q, m)?.iter().copied().collect();
    let variant = variant(d, &load, matters);
    Some(LoadFit { load, left, variant })
}

/// What `load` leaves of `y` (the residual at every transition of `data`, mean removed) on
/// the motor's path `motor`; `None` when it runs away.
pub(crate) fn left_on(
    data: &Data,
    y: &[f64],
    motor: &Motor<'_>,
    load: &DrivenLoad,
) -> Option<Vec<f64>> {
    let d = &data.edges;
    let dt = 1.0 / data.meta.servo_hz;
    let tw = twist_at(motor, load, &d.t, dt, load.substeps(dt))?;
    let e: Vec<f64> = y.iter().zip(&tw).map(|(y, (x, _))| y - x).collect();
    let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
    Some(e.into_iter().map(|x| x - mean).collect())
}

/// Without the gap the fit must leave this many times its sum of squares for play to
/// matter.
const PLAY_MATTERS: f64 = 2.0;
/// Without the load's friction the fit must leave this many times its sum of squares for the friction to matter.
const FRICTION_MATTERS: f64 = 1.5;

/// The fitted friction torque over the inertia's (rms acceleration) between which play is
/// "backlash or mixed play": on loads whose friction is 1-2 % of the inertia's the fit puts
/// it at 0.1-6 % (measured: the hidden-effects backlash case, 6 runs at 0.1-1.6 %, and a
/// zero-mean sine at 6 %), on a load at 28 % and 41 % at 35 % and 47 % (the mixed play).
pub const UNDECIDED_PLAY: [f64; 2] = [0.05, 0.2];

/// Play's variant from the load's friction torque over its inertia's (`ratio`, friction
/// deceleration over the rms acceleration): a load that stops faster than the motor reverses
/// is held by friction (hysteresis), one whose friction is negligible coasts (backlash).
pub(crate) fn play_variant(ratio: f64) -> Variant {
    if ratio < UNDECIDED_PLAY[0] {
        Variant::Backlash
    } else if ratio < UNDECIDED_PLAY[1] {
        Variant::BacklashOrMixedPlay
    } else if ratio > 1.0 {
        Variant::Hysteresis
    } else {
        Variant::MixedPlay
    }
}

/// Which terms of the fitted load matter.
#[derive(Clone, Copy, Debug)]
struct Matters {
    gap: bool,
    friction: bool,
}

/// The variant from which terms matter: with play (a gap beyond a twentieth of a count
/// that the fit needs), how fast the load's friction stops it against the motion's
/// accelerations (a load that stops faster than the motor reverses is held by friction);
/// without, whether the fit needs the friction and its torque is a tenth of the inertia's
/// or more (and whether it dwarfs it).
fn variant(d: &Edges, p: &DrivenLoad, matters: Matters) -> Variant {
    let a_rms = rms(&d.acceleration).max(f64::MIN_POSITIVE);
    let friction = p.coulomb + p.viscous * rms(&d.velocity);
    let ratio = friction / a_rms;
    if p.gap > 0.05 && matters.gap {
        play_variant(if matters.friction { ratio } else { 0.0 })
    } else if !matters.friction || ratio < 0.1 {
        Variant::InertialTorsion
    } else if ratio > 10.0 {
        Variant::ViscousTorsion
    } else {
        Variant::Torsion
    }
}
