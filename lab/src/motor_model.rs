//! The motor's angle between channel 1's transitions from its own dynamics: the recorded
//! command drives the motor's inertia against its friction and the coupling to the load,
//! and each stretch between two transitions is a two-point boundary problem (the
//! transitions give the positions; the stretch's start velocity is solved for so that the
//! modelled acceleration, integrated from the first, lands on the second).
//!
//! Everything is per unit of the motor's inertia and in channel 1's counts:
//! `a = gain·u − viscous·v − coulomb·tanh(v / coulomb_velocity) − coupling`, with the
//! coupling `stiffness·dz(x − x_load) + damping·(v − v_load)` outside the gap (none inside:
//! `dz` is the twist beyond half the gap).

use crate::model::MotorAt;

/// The motor's equation, per unit of its inertia, in channel-1 counts and seconds.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MotorModel {
    /// Acceleration per commanded volt, counts/s² per V (`Kt · amplifier gain / J`).
    pub gain: f64,
    /// Viscous friction, 1/s.
    pub viscous: f64,
    /// Coulomb friction, counts/s².
    pub coulomb: f64,
    /// Velocity over which Coulomb friction changes sign (tanh), counts/s.
    pub coulomb_velocity: f64,
    /// Shaft stiffness, 1/s² (0: no coupling torque).
    pub stiffness: f64,
    /// Shaft damping while the play is closed, 1/s.
    pub damping: f64,
    /// Total play of the coupling, counts.
    pub gap: f64,
}

/// The held command: `volts[k]` from `start[k]` (s, increasing) until the next start.
#[derive(Clone, Copy, Debug)]
pub struct HeldCommand<'a> {
    /// When each value is applied, s.
    pub start: &'a [f64],
    /// The values, V.
    pub volts: &'a [f64],
}

impl HeldCommand<'_> {
    /// The index of the value held at `tau` (0 before the first start).
    fn index(&self, tau: f64) -> usize {
        self.start.partition_point(|s| *s <= tau).saturating_sub(1)
    }

    /// The next start after `tau`, or infinity.
    fn next(&self, tau: f64) -> f64 {
        let k = self.start.partition_point(|s| *s <= tau);
        self.start.get(k).copied().unwrap_or(f64::INFINITY)
    }
}

/// Longest integration step, s.
const MAX_STEP: f64 = 10e-6;
/// Newton iterations on a stretch's start velocity, and the landing tolerance, counts.
const NEWTON: usize = 6;
const LANDED: f64 = 1e-10;

impl MotorModel {
    /// The acceleration at motor state `m`, command `u`, load `l`, counts/s².
    #[inline]
    fn acceleration(&self, m: MotorAt, u: f64, l: MotorAt) -> f64 {
        let friction = self.viscous * m.velocity
            + if self.coulomb != 0.0 {
                self.coulomb * (m.velocity / self.coulomb_velocity.max(f64::MIN_POSITIVE)).tanh()
            } else {
                0.0
            };
        let d = m.position - l.position;
        let half = 0.5 * self.gap;
        let spring = if d > half {
            d - half
        } else if d < -half {
            d + half
        } else {
            return self.gain * u - friction;
        };
        self.gain * u
            - friction
            - self.stiffness * spring
            - self.damping * (m.velocity - l.velocity)
    }

    /// One RK4 step of `h` from `tau` with `u` held.
    fn step(&self, m: MotorAt, u: f64, tau: f64, h: f64, load: &dyn Fn(f64) -> MotorAt) -> MotorAt {
        let f = |s: MotorAt, t: f64| (s.velocity, self.acceleration(s, u, load(t)));
        let add = |s: MotorAt, k: (f64, f64), c: f64| MotorAt {
            position: s.position + c * k.0,
            velocity: s.velocity + c * k.1,
        };
        let l1 = load(tau);
        let k1 = (m.velocity, self.acceleration(m, u, l1));
        let k2 = f(add(m, k1, 0.5 * h), tau + 0.5 * h);
        let k3 = f(add(m, k2, 0.5 * h), tau + 0.5 * h);
        let k4 = f(add(m, k3, h), tau + h);
        MotorAt {
            position: m.position + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
            velocity: m.velocity + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
        }
    }

    /// The motor from `m` at `t0` to `t1`, steps broken at the command's changes, its state
    /// at each of `queries` (increasing, within the stretch) pushed onto `out`; the end state.
    fn run(
        &self,
        mut m: MotorAt,
        [t0, t1]: [f64; 2],
        command: &HeldCommand<'_>,
        load: &dyn Fn(f64) -> MotorAt,
        queries: &[f64],
        mut out: Option<&mut Vec<MotorAt>>,
    ) -> MotorAt {
        let mut tau = t0;
        let mut q = queries.iter().peekable();
        while tau < t1 {
            let mut stop = command.next(tau).min(t1);
            if let Some(&&next) = q.peek() {
                stop = stop.min(next);
            }
            let u = command.volts.get(command.index(tau)).copied().unwrap_or(0.0);
            let n = ((stop - tau) / MAX_STEP).ceil().max(1.0);
            let h = (stop - tau) / n;
            for k in 0..n as usize {
                m = self.step(m, u, tau + k as f64 * h, h, load);
            }
            tau = stop;
            while let Some(&&next) = q.peek() {
                if next > tau {
                    break;
                }
                if let Some(o) = out.as_deref_mut() {
                    o.push(m);
                }
                q.next();
            }
        }
        m
    }

    /// The motor through the transitions `t` (s, increasing) at `x` (counts), driven by
    /// `command` against the load `load(tau)` (its angle and velocity, counts): its state at
    /// each of `queries` (s, increasing, within the transitions; others are skipped). Each
    /// stretch's start velocity is found by Newton's method from the secant's.
    pub fn path(
        &self,
        t: &[f64],
        x: &[f64],
        command: &HeldCommand<'_>,
        load: &dyn Fn(f64) -> MotorAt,
        queries: &[f64],
    ) -> Vec<(f64, MotorAt)> {
        let mut out = Vec::with_capacity(queries.len());
        let mut states = Vec::new();
        // The velocity the last stretch arrived with: the next one's first guess (of the
        // landings a reversal's stretch has, the one the motor's motion continues into).
        let mut arrived = None;
        let mut qi = queries.partition_point(|q| *q <= t.first().copied().unwrap_or(0.0));
        for i in 0..t.len().saturating_sub(1) {
            let (t0, t1) = (t[i], t[i + 1]);
            let h = t1 - t0;
            if h <= 0.0 {
                continue;
            }
            let end = queries[qi..].partition_point(|q| *q < t1) + qi;
            let guess = arrived.unwrap_or((x[i + 1] - x[i]) / h);
            let v0 = self.start_velocity([t0, t1], [x[i], x[i + 1]], guess, command, load);
            let m0 = MotorAt { position: x[i], velocity: v0 };
            states.clear();
            let m1 = self.run(m0, [t0, t1], command, load, &queries[qi..end], Some(&mut states));
            arrived = Some(m1.velocity);
            out.extend(queries[qi..end].iter().copied().zip(states.iter().copied()));
            qi = end;
        }
        out
    }

    /// The start velocity at `t0` that lands the motor from `x0` on `x1` at `t1`, Newton's
    /// method from `guess`.
    fn start_velocity(
        &self,
        [t0, t1]: [f64; 2],
        [x0, x1]: [f64; 2],
        guess: f64,
        command: &HeldCommand<'_>,
        load: &dyn Fn(f64) -> MotorAt,
    ) -> f64 {
        let land = |v: f64| {
            self.run(MotorAt { position: x0, velocity: v }, [t0, t1], command, load, &[], None)
                .position
                - x1
        };
        let mut v = guess;
        let mut miss = land(v);
        for _ in 0..NEWTON {
            if miss.abs() < LANDED {
                break;
            }
            let dv = 1e-3 * v.abs().max(1.0);
            let slope = (land(v + dv) - miss) / dv;
            if !(slope.is_finite() && slope.abs() > 1e-12) {
                break;
            }
            v -= miss / slope;
            miss = land(v);
        }
        v
    }
}

/// What the smoother ([`MotorModel::smoothed`]) is told about its inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// The transitions' time jitter, s (each transition's position is uncertain by this
    /// times the motor's velocity, and by [`Noise::position`]).
    pub jitter: f64,
    /// A position uncertainty of every transition, counts (a floor, so that a transition at
    /// standstill is not taken as exact).
    pub position: f64,
    /// The model's unexplained acceleration: white, this spectral density, counts²/s³.
    pub acceleration: f64,
}

/// A node of the smoother's forward pass: the predicted and filtered state and covariance,
/// and the step's transition matrix onto the next node.
#[derive(Clone, Copy)]
struct Node {
    pred: (MotorAt, [f64; 3]),
    filt: (MotorAt, [f64; 3]),
    phi: [f64; 4],
    query: bool,
}

/// Symmetric 2x2 as `[p00, p01, p11]`.
fn sym_prop(phi: [f64; 4], p: [f64; 3]) -> [f64; 3] {
    let [a, b, c, d] = phi;
    let [p00, p01, p11] = p;
    // F P
    let (f00, f01) = (a * p00 + b * p01, a * p01 + b * p11);
    let (f10, f11) = (c * p00 + d * p01, c * p01 + d * p11);
    [f00 * a + f01 * b, f00 * c + f01 * d, f10 * c + f11 * d]
}

impl MotorModel {
    /// The linearised transition of a step `h` at `m` (`[a, b, c, d]`: `x' = a x + b v`,
    /// `v' = c x + d v`), from the acceleration's partials.
    fn transition(&self, m: MotorAt, u: f64, l: MotorAt, h: f64) -> [f64; 4] {
        let (dx, dv) = (1e-6, 1e-6 * m.velocity.abs().max(1.0));
        let a0 = self.acceleration(m, u, l);
        let ax = (self.acceleration(MotorAt { position: m.position + dx, ..m }, u, l) - a0) / dx;
        let av = (self.acceleration(MotorAt { velocity: m.velocity + dv, ..m }, u, l) - a0) / dv;
        // exp([[0, 1], [ax, av]] h) to second order.
        let h2 = 0.5 * h * h;
        [1.0 + ax * h2, h + av * h2, ax * h + ax * av * h2, 1.0 + av * h + (ax + av * av) * h2]
    }

    /// The motor at each of `queries` (s, increasing, within the transitions; others are
    /// skipped) by a fixed-interval smoother (extended Kalman filter forward, Rauch–Tung–
    /// Striebel backward): the model driven by `command` against `load` predicts, every
    /// transition (`t`, `x`) corrects within its jitter. Where the motor is stiffly coupled to
    /// the load the model carries the path (the transitions cannot pin it without amplifying
    /// their jitter); where it moves free the transitions do.
    pub fn smoothed(
        &self,
        t: &[f64],
        x: &[f64],
        command: &HeldCommand<'_>,
        load: &dyn Fn(f64) -> MotorAt,
        noise: Noise,
        queries: &[f64],
    ) -> Vec<(f64, MotorAt)> {
        let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
            return Vec::new();
        };
        let v0 = if t.len() > 1 { (x[1] - x[0]) / (t[1] - t[0]).max(1e-9) } else { 0.0 };
        let mut m = MotorAt { position: x[0], velocity: v0 };
        let mut p = [noise.position.powi(2) + 1e-12, 0.0, v0 * v0 + 1e4];
        let mut nodes: Vec<Node> = Vec::new();
        let mut qtimes = Vec::new();
        let (mut ti, mut qi) = (1, queries.partition_point(|q| *q <= first));
        let mut tau = first;
        nodes.push(Node { pred: (m, p), filt: (m, p), phi: [1.0, 0.0, 0.0, 1.0], query: false });
        while tau < last {
            let next_t = t.get(ti).copied().unwrap_or(f64::INFINITY);
            let next_q = queries.get(qi).copied().filter(|q| *q < last).unwrap_or(f64::INFINITY);
            let stop = (tau + MAX_STEP).min(command.next(tau)).min(next_t).min(next_q).min(last);
            let h = stop - tau;
            let u = command.volts.get(command.index(tau)).copied().unwrap_or(0.0);
            if h > 0.0 {
                let phi = self.transition(m, u, load(tau), h);
                m = self.step(m, u, tau, h, load);
                let q = noise.acceleration;
                p = sym_prop(phi, p);
                p[0] += q * h * h * h / 3.0;
                p[1] += q * h * h / 2.0;
                p[2] += q * h;
                if let Some(n) = nodes.last_mut() {
                    n.phi = phi;
                }
            }
            tau = stop;
            let pred = (m, p);
            let query = tau == next_q;
            if query {
                qtimes.push(tau);
                qi += 1;
            }
            if tau == next_t {
                // Position measured: x[ti] within the jitter at the motor's velocity.
                let r = (noise.jitter * m.velocity).powi(2) + noise.position.powi(2);
                let s = p[0] + r;
                let (k0, k1) = (p[0] / s, p[1] / s);
                let e = x[ti] - m.position;
                m = MotorAt { position: m.position + k0 * e, velocity: m.velocity + k1 * e };
                p = [p[0] - k0 * p[0], p[1] - k0 * p[1], p[2] - k1 * p[1]];
                ti += 1;
            }
            nodes.push(Node { pred, filt: (m, p), phi: [1.0, 0.0, 0.0, 1.0], query });
        }
        // Backward: m_s = m_f + C (m_s' − m_pred'), C = P_f Φᵀ P_pred'⁻¹.
        let mut out = Vec::with_capacity(qtimes.len());
        let mut next: Option<MotorAt> = None;
        for k in (0..nodes.len()).rev() {
            let n = nodes[k];
            let ms = match next {
                None => n.filt.0,
                Some(ms1) => {
                    let (mp, pp) = nodes[k + 1].pred;
                    let [a, b, c, d] = n.phi;
                    let [f00, f01, f11] = n.filt.1;
                    // P_f Φᵀ
                    let (g00, g01) = (f00 * a + f01 * b, f00 * c + f01 * d);
                    let (g10, g11) = (f01 * a + f11 * b, f01 * c + f11 * d);
                    let det = pp[0] * pp[2] - pp[1] * pp[1];
                    if det.abs() < f64::MIN_POSITIVE {
                        n.filt.0
                    } else {
                        let (i00, i01, i11) = (pp[2] / det, -pp[1] / det, pp[0] / det);
                        let (c00, c01) = (g00 * i00 + g01 * i01, g00 * i01 + g01 * i11);
                        let (c10, c11) = (g10 * i00 + g11 * i01, g10 * i01 + g11 * i11);
                        let (ex, ev) = (ms1.position - mp.position, ms1.velocity - mp.velocity);
                        MotorAt {
                            position: n.filt.0.position + c00 * ex + c01 * ev,
                            velocity: n.filt.0.velocity + c10 * ex + c11 * ev,
                        }
                    }
                }
            };
            if n.query {
                out.push(ms);
            }
            next = Some(ms);
        }
        out.reverse();
        qtimes.into_iter().zip(out).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A free motor under a constant command lands on a parabola through the transitions.
    #[test]
    fn a_free_motor_follows_its_parabola_between_transitions() {
        let m = MotorModel { gain: 1000.0, ..MotorModel::default() };
        let truth = |t: f64| 3.0 + 20.0 * t + 500.0 * t * t;
        let t = [0.0, 0.01, 0.03];
        let x: Vec<f64> = t.iter().map(|t| truth(*t)).collect();
        let command = HeldCommand { start: &[0.0, 0.02], volts: &[1.0, 1.0] };
        let queries = [0.005, 0.02, 0.025];
        let got = m.path(&t, &x, &command, &|_| MotorAt::default(), &queries);
        assert_eq!(got.len(), 3);
        for (q, at) in got {
            assert!((at.position - truth(q)).abs() < 1e-9, "{q}: {at:?}");
            assert!((at.velocity - (20.0 + 1000.0 * q)).abs() < 1e-6, "{q}: {at:?}");
        }
    }
}
