//! The motor's and the load's equations ([`MotorModel`], [`LoadModel`]) identified from the
//! recording alone: the command, channel 1's transitions (the motor) and channel 2's (the
//! load), no truth. Equation error in integral form, linear least squares: at every
//! channel-1 transition the load's position and velocity come from a local quadratic through
//! channel 2's transitions (dense: the reference has many more lines), the twist (motor less
//! load) from channel 1's position less the load's, its rate from a local quadratic through
//! neighbouring twists; then over windows of [`WINDOW`] transitions the velocity change of
//! each body is the integral of its equation,
//!
//! ```text
//! motor:  Δv_m = gain·∫u − viscous·Δx_m − coulomb·∫tanh(v_m/c) − stiffness·∫(twist − zero) − damping·Δtwist
//! load:   Δv_l = ratio·(stiffness·∫(twist − zero) + damping·Δtwist) − viscous_l·Δx_l − coulomb_l·∫tanh(v_l/c)
//! ```
//!
//! each linear in its unknowns, the held command integrated exactly (differentiated
//! accelerations miss the motor's response to every step of the command, and a light
//! motor's inertia is only that: with them the gain and the shaft per unit of its inertia
//! came out 3.2x too low). The load's equation gives the twist's zero (the offset between
//! the encoders' origins) and the ratio of the inertias; the motor's the gain, its friction
//! and the shaft per unit of the motor's inertia. Play's dead zone is not linear in its
//! edges: they are searched, the rest solved linearly for each pair ([`identify`]); the
//! load's friction against its inertia then names the play's variant
//! ([`ShaftIdentification::play_variant`]).

use nalgebra::{DMatrix, DVector};

use crate::data::Data;
use crate::driven_load_fit::{play_variant, Variant};
use crate::motor_model::MotorModel;
use crate::shaft_smoother::LoadModel;

/// What the recording says of the two bodies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShaftIdentification {
    /// The motor's equation (`gap` 0: no play found).
    pub motor: MotorModel,
    /// The load's equation.
    pub load: LoadModel,
    /// Channel 1's position less the load's (channel 2 in channel-1 counts) where the shaft
    /// is relaxed, counts: add it to channel 2's positions to put the load on channel 1's
    /// origin.
    pub twist_zero: f64,
}

impl ShaftIdentification {
    /// The play's variant from the identified load (`None` without play): its friction
    /// deceleration (Coulomb plus viscous at the rms velocity) over the rms acceleration of
    /// `data`'s reference decides whether the load stops when the motor reverses
    /// (hysteresis) or coasts across the gap (backlash), as for the driven load's fit.
    pub fn play_variant(&self, data: &Data) -> Option<Variant> {
        if self.motor.gap <= 0.0 {
            return None;
        }
        let (e, rms) = (&data.edges, crate::noise::rms);
        // A negative term is no friction (it would push the load along its motion): it
        // counts as none, as a fitted term below zero would not name a variant either.
        let friction = self.load.coulomb.max(0.0) + self.load.viscous.max(0.0) * rms(&e.velocity);
        Some(play_variant(friction / rms(&e.acceleration).max(f64::MIN_POSITIVE)))
    }
}

/// Half-width of the window of channel-2 transitions fitted around each channel-1
/// transition, s.
const LOAD_WINDOW_S: f64 = 1e-3;
/// Fewest channel-2 transitions in that window.
const LOAD_POINTS: usize = 6;
/// Channel-1 transitions on each side of one in its twist's quadratic.
const TWIST_NEIGHBOURS: usize = 2;
/// Coulomb's tanh scale as a fraction of the largest reference velocity.
const COULOMB_VELOCITY: f64 = 2e-3;
/// Channel-1 transitions per window of the integral equations.
const WINDOW: usize = 8;

/// A local quadratic's value, slope and curvature at `t0` through `(t, x)` (least squares);
/// `None` when too few points or degenerate.
fn quadratic(t: &[f64], x: &[f64], t0: f64) -> Option<[f64; 3]> {
    let n = t.len();
    if n < 3 {
        return None;
    }
    let a = DMatrix::from_fn(n, 3, |i, c| (t[i] - t0).powi(c as i32));
    let b = DVector::from_column_slice(x);
    let s = (a.transpose() * &a).lu().solve(&(a.transpose() * b))?;
    Some([s[0], s[1], 2.0 * s[2]])
}

/// The load at `t` where channel 2 is silent around it (too few transitions for a
/// quadratic): when its transitions before and after the silence are at most one reference
/// count (`step`) apart, the load stood (or turned) within that count the whole time, and
/// its position and velocity are the line between them. A friction-held load stands while
/// the motor crosses the play: without these samples the crossings, the one place where play
/// and a spring preloaded by Coulomb friction differ, were not in the equations.
fn standing(lt: &[f64], lx: &[f64], t: f64, step: f64) -> Option<[f64; 3]> {
    let next = lt.partition_point(|s| *s <= t);
    let prev = next.checked_sub(1)?;
    let (t0, t1, x0, x1) = (lt[prev], *lt.get(next)?, lx[prev], lx[next]);
    // At most one reference count across the silence, as where the diagnosis holds the
    // reference unresolved (more is lost transitions, not a standstill).
    if (x1 - x0).abs() > crate::reference_silence::COUNTS * step || t1 - t0 < 2.0 * LOAD_WINDOW_S {
        return None;
    }
    let v = (x1 - x0) / (t1 - t0);
    Some([x0 + v * (t - t0), v, 0.0])
}

/// Least-squares coefficients of `y` on the columns; `None` when singular, too short, or
/// not finite.
fn regress(y: &[f64], cols: &[Vec<f64>]) -> Option<Vec<f64>> {
    let (n, k) = (y.len(), cols.len());
    // A NaN or infinity (a command cell of `inf`, a degenerate local quadratic) would make
    // the SVD panic or not return.
    if n <= k || !y.iter().chain(cols.iter().flatten()).all(|v| v.is_finite()) {
        return None;
    }
    // Columns scaled to unit rms, so that the normal equations are well conditioned.
    let scale: Vec<f64> = cols
        .iter()
        .map(|c| (c.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt().max(1e-300))
        .collect();
    let a = DMatrix::from_fn(n, k, |i, c| cols[c][i] / scale[c]);
    let b = DVector::from_column_slice(y);
    let s = a.svd(true, true).solve(&b, 1e-12).ok()?;
    Some(s.iter().zip(&scale).map(|(v, s)| v / s).collect())
}

/// What every window's equations share, whatever the coupling: the velocity changes and
/// the integrals of the terms that do not depend on the play's edges.
struct Window {
    /// The first and last transition.
    i: usize,
    j: usize,
    dv_m: f64,
    dv_l: f64,
    int_u: f64,
    dx_m: f64,
    dx_l: f64,
    int_tanh_m: f64,
    int_tanh_l: f64,
    span: f64,
    int_tw: f64,
    dtw: f64,
    /// Inside a standstill of the load ([`standing`]): static friction, up to any force
    /// below its Coulomb level, holds it there, which the load's equation (friction as
    /// `tanh(v / c)`, nothing at rest) cannot say; only the motor's equation takes it.
    stood: bool,
}

/// The samples the equations integrate: at every channel-1 transition its time, the twist
/// and the twist's rate (NaN where unknown), and the windows.
struct Equations<'a> {
    t: &'a [f64],
    twist: Vec<f64>,
    rate: Vec<f64>,
    windows: Vec<Window>,
    /// Whether the load stood at each transition ([`standing`]).
    stood: Vec<bool>,
}

/// The play's edges `(lower, upper)` and the cost of its equations.
type Play = ((f64, f64), f64);

/// One fitted coupling: the motor's and the load's coefficients and the product of their
/// equations' squared errors, each relative to its velocity changes' sum of squares.
struct Solved {
    motor: Vec<f64>,
    load: Vec<f64>,
    cost: f64,
}

/// The play's equations must leave at most this fraction of the cost of a shaft without
/// play for the play to be kept. Measured (`hidden_effects`, cost with play over without):
/// backlash 5e-5 (motion 0) and 2.4e-3 (motion 1) on 3 seeds; hysteresis 0.49-0.88 on seed
/// 7 (both motions) and seed 8, motion 1, 0.903 and 0.917 on seeds 8 and 9, motion 0 (a
/// friction-held load's play is nearly a Coulomb friction to a shaft without play,
/// [`crate::shaft_play::widest`], and the gap's crossings, where they differ, are not in the
/// moving bodies' equations: channel 2 is silent while the load stands; with the standstills,
/// [`standstills_keep`], 0.49 and 0.45 at the edges found); the command twist, which has no
/// play, 1.056.
const PLAY_GAIN: f64 = 0.9;
/// Costs within this fraction of the least fit alike ([`crate::shaft_play::widest`];
/// measured: on the hysteresis recording a gap 25 % short fits 0.6 % better than the true
/// edges).
const ALIKE: f64 = 0.01;
/// A gap narrower than this (counts) is not play.
const MIN_GAP: f64 = 0.05;

impl Equations<'_> {
    /// The trapezoid of `f` over window `w`'s transitions.
    fn integral(&self, w: &Window, f: &dyn Fn(usize) -> f64) -> f64 {
        (w.i..w.j).map(|k| 0.5 * (f(k) + f(k + 1)) * (self.t[k + 1] - self.t[k])).sum()
    }

    /// The play's edges for which the equations leave least, with that cost (searched over
    /// a grid of the twist's quantiles and equal steps, [`crate::shaft_play`]), and the
    /// equations of a shaft without play.
    fn search_play(&self) -> (Option<Play>, Option<Solved>) {
        let rigid = self.without_play();
        let mut sorted: Vec<f64> = self.twist.iter().copied().filter(|x| x.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        // No finite twist (channel 2 too sparse near every channel-1 transition): no grid,
        // so no play is searched for.
        let last = sorted.len().checked_sub(1);
        let quantile = |q: f64| last.and_then(|l| sorted.get((l as f64 * q) as usize)).copied();
        // The twist's quantiles (where a stiff contact holds it) and equal steps (where the
        // motor crosses the gap, seldom sampled).
        let n_grid = crate::shaft_play::GRID;
        let fraction = |k: usize| 0.002 + 0.996 * k as f64 / (n_grid - 1) as f64;
        let mut grid: Vec<f64> = (0..n_grid).filter_map(|k| quantile(fraction(k))).collect();
        if let (Some(from), Some(to)) = (quantile(0.002), quantile(0.998)) {
            grid.extend((0..n_grid).map(|k| from + (to - from) * k as f64 / (n_grid - 1) as f64));
        }
        grid.sort_by(f64::total_cmp);
        let mut cost = |lo: f64, hi: f64| {
            self.with_play(lo, hi).filter(|s| s.motor[3] > 0.0 && s.load[0] > 0.0).map(|s| s.cost)
        };
        let centre = rigid.as_ref().map(|s| -s.load[1] / s.load[0]);
        let play = crate::shaft_play::search(&grid, centre, &mut cost).and_then(|best| {
            let ends = (*grid.first()?, *grid.last()?);
            Some(crate::shaft_play::widest(best, ends, ALIKE, &mut cost))
        });
        (play, rigid)
    }

    /// A shaft without play: the twist's zero free (the `span` columns).
    fn without_play(&self) -> Option<Solved> {
        let w = &self.windows;
        let col = |f: &dyn Fn(&Window) -> f64| w.iter().map(f).collect::<Vec<f64>>();
        let motor = [
            col(&|w| w.int_u),
            col(&|w| -w.dx_m),
            col(&|w| -w.int_tanh_m),
            col(&|w| -w.int_tw),
            col(&|w| w.span),
            col(&|w| -w.dtw),
        ];
        let load = [
            col(&|w| w.int_tw),
            col(&|w| w.span),
            col(&|w| w.dtw),
            col(&|w| -w.dx_l),
            col(&|w| -w.int_tanh_l),
        ];
        solve(w, &motor, &load)
    }

    /// Play between the twists `lower` and `upper` (channel 1 less channel 2): the spring
    /// acts on the twist beyond them, the damping only while the play is closed.
    fn with_play(&self, lower: f64, upper: f64) -> Option<Solved> {
        let beyond = |k: usize| self.twist[k] - self.twist[k].clamp(lower, upper);
        let closed = |k: usize| if beyond(k) != 0.0 { self.rate[k] } else { 0.0 };
        let (int_dz, int_cd): (Vec<f64>, Vec<f64>) = self
            .windows
            .iter()
            .map(|w| (self.integral(w, &beyond), self.integral(w, &closed)))
            .unzip();
        let w = &self.windows;
        let col = |f: &dyn Fn(&Window) -> f64| w.iter().map(f).collect::<Vec<f64>>();
        let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<f64>>();
        let motor = [
            col(&|w| w.int_u),
            col(&|w| -w.dx_m),
            col(&|w| -w.int_tanh_m),
            neg(&int_dz),
            neg(&int_cd),
        ];
        let load = [int_dz, int_cd, col(&|w| -w.dx_l), col(&|w| -w.int_tanh_l)];
        solve(w, &motor, &load)
    }
}

/// Both bodies' regressions over the windows `w` with the columns `motor` and `load`.
fn solve(w: &[Window], motor: &[Vec<f64>], load: &[Vec<f64>]) -> Option<Solved> {
    let dv_m: Vec<f64> = w.iter().map(|w| w.dv_m).collect();
    let moving = |v: &[f64]| -> Vec<f64> {
        v.iter().zip(w).filter(|(_, w)| !w.stood).map(|(x, _)| *x).collect()
    };
    let dv_l = moving(&w.iter().map(|w| w.dv_l).collect::<Vec<f64>>());
    let load: Vec<Vec<f64>> = load.iter().map(|c| moving(c)).collect();
    let m = regress(&dv_m, motor)?;
    let l = regress(&dv_l, &load)?;
    // The product: each equation's relative gain counts alike (a friction-held load's own
    // equation is met about as well without play as with it; the motor's halves).
    let cost = relative_sse(&dv_m, motor, &m) * relative_sse(&dv_l, &load, &l);
    Some(Solved { motor: m, load: l, cost })
}

/// What the coefficients `b` leave of `y`'s sum of squares, as a fraction of it.
fn relative_sse(y: &[f64], cols: &[Vec<f64>], b: &[f64]) -> f64 {
    let (mut sse, mut sst) = (0.0, 0.0);
    for (i, y) in y.iter().enumerate() {
        let fit: f64 = cols.iter().zip(b).map(|(c, b)| c[i] * b).sum();
        sse += (y - fit).powi(2);
        sst += y * y;
    }
    sse / sst.max(f64::MIN_POSITIVE)
}

/// Whether play with the edges and cost `best` is kept against the equations of a shaft
/// without play `rigid`: it must leave at most [`PLAY_GAIN`] of their cost (without them there
/// is nothing to say it explains more).
///
/// A friction-held load's play fits about as well as a spring preloaded by Coulomb friction
/// where both bodies move (0.903 and 0.917 on hysteresis seeds 8 and 9, motion 0): they
/// differ where the load stands while the motor crosses the gap, and there channel 2 is
/// silent. So where the equations of the moving bodies do not keep it, those with the
/// standstills decide: the load stood within one reference count, the motor's equation
/// alone (the spring acts or not) and the load's where it moves. They only decide: where
/// the load stands its velocity is known only as its mean over the silence, and static
/// friction holds it against the spring (up to its Coulomb level) before it breaks away,
/// which moves the edges in (0.006 counts a side on hysteresis motion 1) and a rate term
/// off (the motor's damping -240 for about 400; the driven load's fit started from it
/// lost its way, replay velocity 37.0 -> 67.7 counts/s). The edges and every parameter
/// come from the equations of the moving bodies.
fn kept(best: &Play, rigid: &Option<Solved>) -> bool {
    rigid.as_ref().is_some_and(|r| best.1 <= PLAY_GAIN * r.cost)
}

/// Whether the load's standstills keep play with the `edges` the moving bodies' equations
/// found: [`kept`] on the equations with the standstills, at those edges against a shaft
/// without play. No search of its own: the edges kept are those, and a search on these
/// equations only costs (it was the identification's second search, 1.3 s of the 2.4 s of
/// `the_play_of_a_load_that_stands_is_identified_from_its_standstills`) what at the edges
/// found decides alike: play leaves 0.49 and 0.45 of the rigid cost there on hysteresis
/// seeds 8 and 9, motion 0 (0.214 and 0.193 at the searched best), far under [`PLAY_GAIN`].
/// It keeps play no more often than that search did (its least cost is at most the cost
/// at these edges).
fn standstills_keep(rec: &recording::Recording, data: &Data, (lo, hi): (f64, f64)) -> bool {
    let Some((with, _)) = equations(rec, data, true) else { return false };
    // Only a window that touches a standstill changes the equations: without one they are
    // the moving bodies' over other windows, which must not decide.
    if !with.windows.iter().any(|w| w.stood) {
        return false;
    }
    let play = with.with_play(lo, hi).filter(|s| s.motor[3] > 0.0 && s.load[0] > 0.0);
    play.is_some_and(|s| kept(&((lo, hi), s.cost), &with.without_play()))
}

/// The equations' samples and windows from `data`'s recording `rec`; `None` as [`identify`].
/// With `standstills`, the load is also taken where it stands ([`standing`]; those
/// windows give the motor's equation only).
fn equations<'a>(
    rec: &recording::Recording,
    data: &'a Data,
    standstills: bool,
) -> Option<(Equations<'a>, f64)> {
    let clock = rec.meta.clock_hz;
    let t0 = *data.cycles.tick.first()?;
    let (lt, lx): (Vec<f64>, Vec<f64>) = rec
        .edge_positions(2)
        .iter()
        .filter_map(|p| {
            let x = p.position? * data.reference_step;
            Some(((p.t as f64 - t0 as f64) / clock, x))
        })
        .unzip();
    let e = &data.edges;
    let n = e.t.len();
    if !data.has_command || lt.len() < LOAD_POINTS || n < 2 * TWIST_NEIGHBOURS + 10 {
        return None;
    }
    // The load at every channel-1 transition.
    let mut load = vec![None; n];
    let mut stood = vec![false; n];
    let (mut lo, mut hi) = (0, 0);
    for (i, &t) in e.t.iter().enumerate() {
        while lo < lt.len() && lt[lo] < t - LOAD_WINDOW_S {
            lo += 1;
        }
        while hi < lt.len() && lt[hi] <= t + LOAD_WINDOW_S {
            hi += 1;
        }
        if hi - lo >= LOAD_POINTS {
            load[i] = quadratic(&lt[lo..hi], &lx[lo..hi], t);
        } else if standstills {
            load[i] = standing(&lt, &lx, t, data.reference_step.abs());
            stood[i] = load[i].is_some();
        }
    }
    let twist: Vec<f64> =
        (0..n).map(|i| load[i].map_or(f64::NAN, |l| e.position[i] - l[0])).collect();
    let v_peak = e.velocity.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
    let c = COULOMB_VELOCITY * v_peak;
    // The motor's and the load's velocities at every transition whose load and twist
    // neighbourhood are known (the twist's rate from a local quadratic).
    let mut vel: Vec<Option<[f64; 3]>> = vec![None; n];
    for i in TWIST_NEIGHBOURS..n - TWIST_NEIGHBOURS {
        let Some([_, vl, _]) = load[i] else { continue };
        let range = i - TWIST_NEIGHBOURS..=i + TWIST_NEIGHBOURS;
        if twist[range.clone()].iter().any(|x| !x.is_finite()) {
            continue;
        }
        if let Some([_, twd, _]) = quadratic(&e.t[range.clone()], &twist[range], e.t[i]) {
            vel[i] = Some([vl + twd, vl, twd]);
        }
    }
    // The command's integral from the first freeze (held per cycle).
    let start: Vec<f64> =
        data.cycles.tick.iter().map(|k| (*k as f64 - t0 as f64) / clock).collect();
    let mut cumulative = vec![0.0; start.len()];
    for k in 1..start.len() {
        cumulative[k] = cumulative[k - 1] + data.cycles.command[k - 1] * (start[k] - start[k - 1]);
    }
    let command_integral = |t: f64| {
        let k = start.partition_point(|s| *s <= t).saturating_sub(1);
        cumulative[k] + data.cycles.command[k] * (t - start[k])
    };
    let rate: Vec<f64> = vel.iter().map(|v| v.map_or(f64::NAN, |v| v[2])).collect();
    let mut eq = Equations { t: &e.t, twist, rate, windows: Vec::new(), stood };
    // Integral equations over windows of WINDOW transitions: the velocity change is the
    // integral of the acceleration (no differentiation beyond the end velocities; the held
    // command integrated exactly).
    let mut i = 0;
    while i + WINDOW < n {
        let j = i + WINDOW;
        let (Some(a), Some(b)) = (vel[i], vel[j]) else {
            i += 1;
            continue;
        };
        if (i..=j).any(|k| !eq.twist[k].is_finite() || vel[k].is_none()) {
            i += 1;
            continue;
        }
        let v = |k: usize| vel[k].unwrap_or_default();
        let mut w = Window {
            i,
            j,
            dv_m: b[0] - a[0],
            dv_l: b[1] - a[1],
            int_u: command_integral(e.t[j]) - command_integral(e.t[i]),
            dx_m: e.position[j] - e.position[i],
            dx_l: 0.0,
            int_tanh_m: 0.0,
            int_tanh_l: 0.0,
            span: e.t[j] - e.t[i],
            int_tw: 0.0,
            dtw: eq.twist[j] - eq.twist[i],
            stood: eq.stood[i..=j].contains(&true),
        };
        w.dx_l = w.dx_m - w.dtw;
        w.int_tw = eq.integral(&w, &|k| eq.twist[k]);
        w.int_tanh_m = eq.integral(&w, &|k| (v(k)[0] / c).tanh());
        w.int_tanh_l = eq.integral(&w, &|k| (v(k)[1] / c).tanh());
        eq.windows.push(w);
        i = j;
    }
    Some((eq, c))
}

/// The motor's and the load's equations from `data`'s recording `rec` (its channel-2
/// transitions); `None` without a command, channel 2 or enough transitions, or when the
/// equations do not give a spring (a stiffness or load term that is not positive).
///
/// Play is searched for (the dead zone's edges over the twist's range, everything else
/// linear for each pair of edges) and kept when its equations leave at most 0.9 of what a
/// shaft without play leaves (where both bodies move or, failing that, with the load's
/// standstills, which tell play from a spring preloaded by Coulomb friction) and the gap is at least 0.05 counts (`lab/README.md`, "Play
/// identified from the recording alone").
pub fn identify(rec: &recording::Recording, data: &Data) -> Option<ShaftIdentification> {
    let (eq, c) = equations(rec, data, false)?;
    let (play, rigid) = eq.search_play();
    let edges = play
        .filter(|((lo, hi), _)| hi - lo >= MIN_GAP)
        .filter(|best| kept(best, &rigid) || standstills_keep(rec, data, best.0))
        .map(|(edges, _)| edges);
    let (m, stiffness, damping, load, twist_zero, gap) = match edges {
        Some((lo, hi)) => {
            let s = eq.with_play(lo, hi)?;
            let (k, d) = (s.motor[3], s.motor[4]);
            let load =
                LoadModel { inertia_ratio: s.load[0] / k, viscous: s.load[2], coulomb: s.load[3] };
            (s.motor, k, d, load, 0.5 * (lo + hi), hi - lo)
        }
        None => {
            let s = rigid?;
            let (k, d) = (s.motor[3], s.motor[5]);
            let load =
                LoadModel { inertia_ratio: s.load[0] / k, viscous: s.load[3], coulomb: s.load[4] };
            (s.motor, k, d, load, -s.load[1] / s.load[0], 0.0)
        }
    };
    if !(stiffness > 0.0 && load.inertia_ratio > 0.0) {
        return None;
    }
    Some(ShaftIdentification {
        motor: MotorModel {
            gain: m[0],
            viscous: m[1],
            coulomb: m[2],
            coulomb_velocity: c,
            stiffness,
            damping,
            gap,
        },
        load,
        twist_zero,
    })
}

/// The motor's and the load's paths at `queries` (s since the first freeze, increasing)
/// from their identified equations ([`identify`]) and the recording: the recorded command
/// drives both, channel 1's transitions correct the motor, channel 2's (moved onto channel
/// 1's origin by the twist's zero) the load ([`crate::smoothed_shaft`]).
pub fn smoothed_identified(
    rec: &recording::Recording,
    data: &Data,
    id: &ShaftIdentification,
    noise: crate::ShaftNoise,
    queries: &[f64],
) -> Vec<(f64, [crate::model::MotorAt; 2])> {
    let clock = rec.meta.clock_hz;
    let Some(&t0) = data.cycles.tick.first() else { return Vec::new() };
    let since = |tick: u64| (tick as f64 - t0 as f64) / clock;
    let (lt, lx): (Vec<f64>, Vec<f64>) = rec
        .edge_positions(2)
        .iter()
        .filter_map(|p| Some((since(p.t), p.position? * data.reference_step + id.twist_zero)))
        .unzip();
    let start: Vec<f64> = data.cycles.tick.iter().map(|k| since(*k)).collect();
    let command = crate::HeldCommand { start: &start, volts: &data.cycles.command };
    let e = &data.edges;
    let channels =
        [crate::Transitions { t: &e.t, x: &e.position }, crate::Transitions { t: &lt, x: &lx }];
    crate::smoothed_shaft(&id.motor, &id.load, &command, channels, noise, queries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regression_on_values_that_are_not_finite_is_none_not_a_panic() {
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|x| 2.0 * x).collect();
        let fit = regress(&y, std::slice::from_ref(&x)).unwrap();
        assert!((fit[0] - 2.0).abs() < 1e-12);
        let mut bad = x.clone();
        bad[7] = f64::NAN;
        assert_eq!(regress(&y, &[bad]), None);
        let mut inf = y.clone();
        inf[3] = f64::INFINITY;
        assert_eq!(regress(&inf, &[x]), None);
    }
}
