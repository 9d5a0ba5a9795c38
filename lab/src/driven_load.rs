//! The driven load simulated over a recording: channel 1's transitions are the motor's
//! motion (a cubic Hermite curve through their times and positions, its slope the motor's
//! velocity), the load follows through [`DrivenLoad`]'s equation, and the twist at any
//! instant is the residual the load predicts.

use crate::data::Edges;
use crate::load_step::{self, step_lanes, Lanes, LANES};
use crate::model::{hermite, DrivenLoad, LoadState, MotorAt};

/// The motor's motion through channel 1's transitions: a cubic Hermite curve, its slopes
/// the three-point derivative of neighbouring transitions (so that a reversal between two
/// crossings of one edge bulges beyond it, as the motor did).
#[derive(Clone)]
pub(crate) struct Motor<'a> {
    t: &'a [f64],
    x: &'a [f64],
    slope: Vec<f64>,
}

impl<'a> Motor<'a> {
    /// The motor through `t` (s, increasing) and `x` (counts).
    pub(crate) fn new(t: &'a [f64], x: &'a [f64]) -> Self {
        let n = t.len();
        let secant = |i: usize| {
            let dt = t[i + 1] - t[i];
            if dt > 0.0 {
                (x[i + 1] - x[i]) / dt
            } else {
                0.0
            }
        };
        let slope = (0..n)
            .map(|i| match (i, n) {
                (_, 0 | 1) => 0.0,
                (0, _) => secant(0),
                (i, n) if i == n - 1 => secant(n - 2),
                (i, _) => {
                    let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                    if h0 + h1 > 0.0 {
                        (h1 * secant(i - 1) + h0 * secant(i)) / (h0 + h1)
                    } else {
                        0.0
                    }
                }
            })
            .collect();
        Motor { t, x, slope }
    }

    /// The motor through `t` (s, increasing) at `x` (counts) with the velocities `slope`
    /// (counts/s, one per point): a path known densely (a smoother's), not transitions.
    pub(crate) fn through(t: &'a [f64], x: &'a [f64], slope: Vec<f64>) -> Self {
        Motor { t, x, slope }
    }

    /// The motor at `tau`, with `cursor` the interval last used (calls in time order).
    #[inline]
    pub(crate) fn at(&self, tau: f64, cursor: &mut usize) -> MotorAt {
        let (t, x) = (self.t, self.x);
        let n = t.len();
        if n == 0 {
            return MotorAt::default();
        }
        if tau <= t[0] {
            return MotorAt { position: x[0], velocity: 0.0 };
        }
        if tau >= t[n - 1] {
            return MotorAt { position: x[n - 1], velocity: 0.0 };
        }
        while *cursor + 2 < n && t[*cursor + 1] <= tau {
            *cursor += 1;
        }
        let i = *cursor;
        let h = t[i + 1] - t[i];
        if h <= 0.0 {
            return MotorAt { position: x[i + 1], velocity: self.slope[i + 1] };
        }
        let s = (tau - t[i]) / h;
        let at = |k: usize| MotorAt { position: x[k], velocity: self.slope[k] };
        hermite(s, h, at(i), at(i + 1))
    }
}

/// The twist (motor minus load, counts) and its rate (counts/s) at each of `queries` (s,
/// increasing), the load started at the motor's first transition and integrated with
/// `substeps` RK4 steps per `dt` seconds. `None` when the load runs away (an unstable
/// parameter set).
pub(crate) fn twist_at(
    motor: &Motor<'_>,
    p: &DrivenLoad,
    queries: &[f64],
    dt: f64,
    substeps: usize,
) -> Option<Vec<(f64, f64)>> {
    let Some(&first) = motor.t.first() else {
        return Some(vec![(0.0, 0.0); queries.len()]);
    };
    let mut live = Live { motor, cursor: 0 };
    integrate(&mut live, p, first, queries, dt / substeps.max(1) as f64)
}

/// The motor's samples [`twist_at`] takes, in its order, for one set of queries, step and
/// cycle: every parameter set of a fit walks the same instants, so a fit evaluates the
/// Hermite curve once per step size and replays it ([`MotorPath::twist_at`]), with the same
/// results to the bit.
#[derive(Clone, Debug)]
pub(crate) struct MotorPath {
    samples: Vec<MotorAt>,
    first: f64,
    h: f64,
    /// The [`signature`] of the queries it was made for.
    queries: (usize, u64, u64),
}

/// The number of `queries` and the bits of their first and last instant: what a
/// [`MotorPath`] checks that it is replayed for.
fn signature(queries: &[f64]) -> (usize, u64, u64) {
    let bits = |t: Option<&f64>| t.map_or(u64::MAX, |t| t.to_bits());
    (queries.len(), bits(queries.first()), bits(queries.last()))
}

impl MotorPath {
    /// The samples of `motor` for `queries` with `substeps` steps per `dt`; `None` when
    /// there would be more than `limit` (the caller then integrates without a path).
    pub(crate) fn new(
        motor: &Motor<'_>,
        queries: &[f64],
        dt: f64,
        substeps: usize,
        limit: usize,
    ) -> Option<Self> {
        let first = *motor.t.first()?;
        let last = queries.last().copied().unwrap_or(first);
        let h = dt / substeps.max(1) as f64;
        let expected =
            2.0 * ((last - first).max(0.0) / h).ceil() + 2.0 * queries.len() as f64 + 4.0;
        if expected.is_nan() || expected > limit as f64 {
            return None;
        }
        let mut rec = Recorder {
            live: Live { motor, cursor: 0 },
            samples: Vec::with_capacity(expected as usize),
        };
        // The spring does not matter: the path is the motor's alone.
        integrate(&mut rec, &DrivenLoad::NONE, first, queries, h)?;
        Some(MotorPath { samples: rec.samples, first, h, queries: signature(queries) })
    }

    /// [`twist_at`] of `p` on this path's queries (`Some(None)`: unstable). `None` for other
    /// queries than the path's, or when the integration walked other instants than the ones
    /// kept: the caller then integrates on the live curve.
    pub(crate) fn twist_at(
        &self,
        p: &DrivenLoad,
        queries: &[f64],
    ) -> Option<Option<Vec<(f64, f64)>>> {
        if signature(queries) != self.queries {
            return None;
        }
        let mut replay = Replay { samples: &self.samples, next: 0 };
        match integrate(&mut replay, p, self.first, queries, self.h) {
            Some(tw) => (replay.next == self.samples.len()).then_some(Some(tw)),
            // Unstable within the kept instants; past them the replay was off the path.
            None => (replay.next <= self.samples.len()).then_some(None),
        }
    }
}

impl MotorPath {
    /// [`MotorPath::twist_at`] of every load of `p` at once (one walk of the samples per
    /// [`LANES`] loads; each result the same as alone, to the bit). `None` as there.
    pub(crate) fn twist_lanes(&self, p: &[DrivenLoad], queries: &[f64]) -> Option<Vec<Twists>> {
        if signature(queries) != self.queries {
            return None;
        }
        let mut out = Vec::with_capacity(p.len());
        for chunk in p.chunks(LANES) {
            let mut replay = Replay { samples: &self.samples, next: 0 };
            let tw = integrate_lanes(&mut replay, chunk, self.first, queries, self.h);
            let walked = if tw.iter().any(Option::is_some) {
                replay.next == self.samples.len()
            } else {
                replay.next <= self.samples.len()
            };
            if !walked {
                return None;
            }
            out.extend(tw);
        }
        Some(out)
    }
}

/// [`twist_at`] of every load of `p` at once, on the live curve (see
/// [`MotorPath::twist_lanes`]).
pub(crate) fn twist_lanes(
    motor: &Motor<'_>,
    p: &[DrivenLoad],
    queries: &[f64],
    dt: f64,
    substeps: usize,
) -> Vec<Twists> {
    let Some(&first) = motor.t.first() else {
        return p.iter().map(|_| Some(vec![(0.0, 0.0); queries.len()])).collect();
    };
    let h = dt / substeps.max(1) as f64;
    p.chunks(LANES)
        .flat_map(|chunk| {
            let mut live = Live { motor, cursor: 0 };
            integrate_lanes(&mut live, chunk, first, queries, h)
        })
        .collect()
}

/// One load's twist and rate at every query, `None` when it ran away.
pub(crate) type Twists = Option<Vec<(f64, f64)>>;

/// Where [`integrate`] gets the motor: `main` along the run, `side` for the partial step
/// onto a query (from the run's place, without moving it).
trait Source {
    fn main(&mut self, tau: f64) -> MotorAt;
    fn side(&mut self, tau: [f64; 2]) -> [MotorAt; 2];
}

/// The Hermite curve itself.
struct Live<'m, 'a> {
    motor: &'m Motor<'a>,
    cursor: usize,
}

impl Source for Live<'_, '_> {
    #[inline]
    fn main(&mut self, tau: f64) -> MotorAt {
        self.motor.at(tau, &mut self.cursor)
    }

    #[inline]
    fn side(&mut self, tau: [f64; 2]) -> [MotorAt; 2] {
        let mut c = self.cursor;
        [self.motor.at(tau[0], &mut c), self.motor.at(tau[1], &mut c)]
    }
}

/// The curve, its samples kept in order.
struct Recorder<'m, 'a> {
    live: Live<'m, 'a>,
    samples: Vec<MotorAt>,
}

impl Source for Recorder<'_, '_> {
    fn main(&mut self, tau: f64) -> MotorAt {
        let m = self.live.main(tau);
        self.samples.push(m);
        m
    }

    fn side(&mut self, tau: [f64; 2]) -> [MotorAt; 2] {
        let m = self.live.side(tau);
        self.samples.extend(m);
        m
    }
}

/// Kept samples, replayed in order.
struct Replay<'s> {
    samples: &'s [MotorAt],
    next: usize,
}

impl Replay<'_> {
    #[inline]
    fn take(&mut self) -> MotorAt {
        let m = self.samples.get(self.next).copied().unwrap_or_default();
        self.next += 1;
        m
    }
}

impl Source for Replay<'_> {
    #[inline]
    fn main(&mut self, _: f64) -> MotorAt {
        self.take()
    }

    #[inline]
    fn side(&mut self, _: [f64; 2]) -> [MotorAt; 2] {
        [self.take(), self.take()]
    }
}

/// The load of `p` from the motor at `first` (s) through `queries`, steps of `h` seconds:
/// whole steps up to each query, then one partial step onto it (kept aside).
fn integrate<S: Source>(
    src: &mut S,
    p: &DrivenLoad,
    first: f64,
    queries: &[f64],
    h: f64,
) -> Option<Vec<(f64, f64)>> {
    let mut out = Vec::with_capacity(queries.len());
    // From the first transition: before it the motor's path within its count is unknown.
    let mut tau = first;
    let mut m0 = src.main(tau);
    let mut s = p.start(m0);
    let limit = 1e12;
    for &q in queries {
        while tau + h <= q {
            let mh = src.main(tau + 0.5 * h);
            let m1 = src.main(tau + h);
            load_step::step(p, &mut s, [m0, mh, m1], h);
            tau += h;
            m0 = m1;
            if !(s.position.abs() < limit && s.velocity.abs() < limit) {
                return None;
            }
        }
        let part = q - tau;
        let mut at = s;
        let mq = if part > 0.0 {
            let [mh, mq] = src.side([tau + 0.5 * part, q]);
            load_step::step(p, &mut at, [m0, mh, mq], part);
            mq
        } else {
            m0
        };
        out.push(twist(&at, mq));
    }
    Some(out)
}

fn twist(s: &LoadState, m: MotorAt) -> (f64, f64) {
    s.twist(m)
}

/// [`integrate`] of every load of `p` on one walk of the motor's samples (up to [`LANES`]
/// per pass): the same twist as each alone, to the bit; `None` for a load that runs away.
fn integrate_lanes<S: Source>(
    src: &mut S,
    p: &[DrivenLoad],
    first: f64,
    queries: &[f64],
    h: f64,
) -> Vec<Twists> {
    let n = p.len().min(LANES);
    let mut out: Vec<Twists> = (0..n).map(|_| Some(Vec::with_capacity(queries.len()))).collect();
    let mut tau = first;
    let mut m0 = src.main(tau);
    let mut s = Lanes::default();
    for (l, p) in p.iter().take(n).enumerate() {
        let start = p.start(m0);
        (s.x[l], s.v[l]) = (start.position, start.velocity);
    }
    let limit = 1e12;
    let mut live = n;
    for &q in queries {
        while tau + h <= q {
            let mh = src.main(tau + 0.5 * h);
            let m1 = src.main(tau + h);
            step_lanes(&p[..n], &mut s, [m0, mh, m1], h);
            tau += h;
            m0 = m1;
            for (l, o) in out.iter_mut().enumerate() {
                if o.is_some() && !(s.x[l].abs() < limit && s.v[l].abs() < limit) {
                    *o = None;
                    live -= 1;
                }
            }
            if live == 0 {
                return out;
            }
        }
        let part = q - tau;
        let mut at = s;
        let mq = if part > 0.0 {
            let [mh, mq] = src.side([tau + 0.5 * part, q]);
            step_lanes(&p[..n], &mut at, [m0, mh, mq], part);
            mq
        } else {
            m0
        };
        for (l, o) in out.iter_mut().enumerate() {
            if let Some(o) = o {
                o.push(twist(&LoadState { position: at.x[l], velocity: at.v[l] }, mq));
            }
        }
    }
    out
}

/// The twist the driven load `p` predicts at every transition of `d` (counts), the servo
/// cycle `dt` seconds; `None` when the parameters make it run away.
pub(crate) fn predicted(d: &Edges, p: &DrivenLoad, dt: f64) -> Option<Vec<f64>> {
    let motor = Motor::new(&d.t, &d.position);
    let n = p.substeps(dt);
    twist_at(&motor, p, &d.t, dt, n).map(|v| v.into_iter().map(|(x, _)| x).collect())
}

/// What the lab's driven-load tests share: a load with every term of its equation, and a
/// motor path that wobbles at irregular samples.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;

    /// A load with play, friction, a constant torque and a start twist.
    pub(crate) const LOAD: DrivenLoad = DrivenLoad {
        stiffness: 4e5,
        damping: 30.0,
        viscous: 2.0,
        coulomb: 500.0,
        coulomb_velocity: 3.0,
        torque: 10.0,
        gap: 0.7,
        start_twist: 0.2,
        start_rate: -5.0,
    };

    /// 700 irregular sample times, s, and the motor's positions at them, counts: a sine
    /// with a faster ripple (the motor's curve is `Motor::new(&t, &x)`).
    pub(crate) fn wobbly_motor() -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..700).map(|k| k as f64 * 7.3e-4 + 1e-4 * (k as f64).sin()).collect();
        let x = t.iter().map(|t| 100.0 * (3.0 * t).sin() + (40.0 * t).cos()).collect();
        (t, x)
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{wobbly_motor, LOAD};
    use super::*;

    /// The Hermite curve passes through the points with the secant's slope on a line.
    #[test]
    fn the_motor_curve_passes_through_the_transitions() {
        let t = [0.0, 1.0, 2.5, 3.0];
        let x: Vec<f64> = t.iter().map(|t| 2.0 * t + 1.0).collect();
        let m = Motor::new(&t, &x);
        let mut c = 0;
        for tau in [0.5, 1.0, 2.0, 2.9] {
            let at = m.at(tau, &mut c);
            assert!((at.position - (2.0 * tau + 1.0)).abs() < 1e-12, "{tau}: {at:?}");
            assert!((at.velocity - 2.0).abs() < 1e-12, "{tau}: {at:?}");
        }
    }

    /// The kept path replays the curve's samples: the same twist to the bit, for any load,
    /// queries between and on the cycle's steps.
    #[test]
    fn a_kept_path_gives_the_live_curves_twist_exactly() {
        let (t, x) = wobbly_motor();
        let m = Motor::new(&t, &x);
        let p = LOAD;
        let queries = &t[3..];
        let live = twist_at(&m, &p, queries, 1e-3, 7).unwrap();
        let path = MotorPath::new(&m, queries, 1e-3, 7, 1 << 20).unwrap();
        assert_eq!(path.twist_at(&p, queries), Some(Some(live)));
        assert!(MotorPath::new(&m, queries, 1e-3, 7, 100).is_none(), "beyond the limit");
        // Other queries than the path's are not replayed on it.
        assert_eq!(path.twist_at(&p, &t[4..]), None);
        assert_eq!(path.twist_at(&p, &queries[..queries.len() - 1]), None);
    }

    /// Loads integrated side by side give each one's twist alone, to the bit, on the kept
    /// path and on the live curve; one that runs away is `None` and does not stop the others.
    #[test]
    fn loads_side_by_side_give_each_ones_twist_exactly() {
        let (t, x) = wobbly_motor();
        let m = Motor::new(&t, &x);
        let base = LOAD;
        let runaway = DrivenLoad { damping: -3e3, ..base };
        let loads: Vec<DrivenLoad> = (0..11)
            .map(|k| match k {
                4 => runaway,
                k => DrivenLoad { stiffness: base.stiffness * (1.0 + 0.1 * k as f64), ..base },
            })
            .collect();
        let queries = &t[3..];
        let alone: Vec<_> = loads.iter().map(|p| twist_at(&m, p, queries, 1e-3, 7)).collect();
        assert!(alone[4].is_none() && alone.iter().filter(|a| a.is_some()).count() == 10);
        assert_eq!(twist_lanes(&m, &loads, queries, 1e-3, 7), alone);
        let path = MotorPath::new(&m, queries, 1e-3, 7, 1 << 20).unwrap();
        assert_eq!(path.twist_lanes(&loads, queries), Some(alone));
        assert_eq!(path.twist_lanes(&loads, &t[4..]), None);
    }

    /// A rigid shaft (very stiff, damped, no gap) leaves no twist.
    #[test]
    fn a_stiff_damped_shaft_follows_the_motor() {
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-3).collect();
        let x: Vec<f64> = t.iter().map(|t| 100.0 * (3.0 * t).sin()).collect();
        let p = DrivenLoad { stiffness: 1e6, damping: 2e3, ..DrivenLoad::NONE };
        let m = Motor::new(&t, &x);
        let out = twist_at(&m, &p, &t[1000..], 1e-3, p.substeps(1e-3)).unwrap();
        // Quasi-static twist = acceleration / stiffness: at most 900 / 1e6 counts.
        assert!(out.iter().all(|(d, _)| d.abs() < 2e-3), "{:?}", &out[..5]);
    }
}
