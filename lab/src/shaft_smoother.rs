//! The motor and the load together from their own dynamics: the recorded command drives
//! the motor's inertia, the shaft (a spring with damping and play) couples it to the load's,
//! and a fixed-interval smoother (extended Kalman filter forward, Rauch–Tung–Striebel
//! backward) corrects both paths with channel 1's transitions (the motor) and channel 2's
//! (the load), each within its time jitter. Between far-apart transitions of either channel
//! (a reversal, slow motion) the model carries the path.

use nalgebra::{Matrix4, Vector4};

use crate::model::MotorAt;
use crate::motor_model::{HeldCommand, MotorModel};

/// The load's equation, per unit of its inertia, in channel-1 counts and seconds.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LoadModel {
    /// The motor's inertia over the load's: the shaft's torque on the load, per unit of the
    /// load's inertia, is this times its acceleration of the motor.
    pub inertia_ratio: f64,
    /// Viscous friction, 1/s.
    pub viscous: f64,
    /// Coulomb friction, counts/s² (tanh over the motor's `coulomb_velocity`).
    pub coulomb: f64,
}

/// What the smoother is told about its inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Channel 1's and channel 2's time jitter, s (a transition's position is uncertain by
    /// this times its body's velocity, and by `position`).
    pub jitter: [f64; 2],
    /// A position uncertainty of every transition, counts.
    pub position: f64,
    /// The model's unexplained acceleration of each body: white, this spectral density,
    /// counts²/s³.
    pub acceleration: f64,
}

/// Transitions of one channel: times (s, increasing) and positions (channel-1 counts).
#[derive(Clone, Copy, Debug)]
pub struct Transitions<'a> {
    /// Times, s.
    pub t: &'a [f64],
    /// Positions, counts.
    pub x: &'a [f64],
}

type State = Vector4<f64>;
type Cov = Matrix4<f64>;

/// Longest integration step, s.
const MAX_STEP: f64 = 10e-6;

/// One node of the forward pass (an event: a transition, a query, a change of command).
struct Node {
    pred: (State, Cov),
    filt: (State, Cov),
    /// The transition onto the next node.
    phi: Cov,
    query: bool,
}

/// The two bodies' derivative at `s` = (motor x, v, load x, v) with command `u`.
fn derivative(m: &MotorModel, l: &LoadModel, s: &State, u: f64) -> State {
    let motor = MotorAt { position: s[0], velocity: s[1] };
    let load = MotorAt { position: s[2], velocity: s[3] };
    let coupling = m.coupling(motor, load);
    let am = m.free_acceleration(motor, u) - coupling;
    let friction = l.viscous * s[3]
        + if l.coulomb != 0.0 {
            l.coulomb * (s[3] / m.coulomb_velocity.max(f64::MIN_POSITIVE)).tanh()
        } else {
            0.0
        };
    let al = l.inertia_ratio * coupling - friction;
    Vector4::new(s[1], am, s[3], al)
}

fn rk4(m: &MotorModel, l: &LoadModel, s: &State, u: f64, h: f64) -> State {
    let k1 = derivative(m, l, s, u);
    let k2 = derivative(m, l, &(s + 0.5 * h * k1), u);
    let k3 = derivative(m, l, &(s + 0.5 * h * k2), u);
    let k4 = derivative(m, l, &(s + h * k3), u);
    s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
}

/// The linearised transition of a step `h` at `s`: exp(A h) to second order, A the
/// derivative's Jacobian (forward differences).
fn transition(m: &MotorModel, l: &LoadModel, s: &State, u: f64, h: f64) -> Cov {
    let f0 = derivative(m, l, s, u);
    let mut a = Cov::zeros();
    for k in 0..4 {
        let d = 1e-6 * s[k].abs().max(1.0);
        let mut sk = *s;
        sk[k] += d;
        a.set_column(k, &((derivative(m, l, &sk, u) - f0) / d));
    }
    Cov::identity() + a * h + a * a * (0.5 * h * h)
}

/// The white acceleration's covariance over a step `h`, density `q` on each body.
fn process(q: f64, h: f64) -> Cov {
    let (a, b, c) = (q * h * h * h / 3.0, q * h * h / 2.0, q * h);
    let mut out = Cov::zeros();
    for o in [0, 2] {
        out[(o, o)] = a;
        out[(o, o + 1)] = b;
        out[(o + 1, o)] = b;
        out[(o + 1, o + 1)] = c;
    }
    out
}

/// The motor's (and the load's) state at each of `queries` (s, increasing, inside channel
/// 1's transitions; others are skipped), smoothed over both channels' transitions.
pub fn smoothed(
    motor: &MotorModel,
    load: &LoadModel,
    command: &HeldCommand<'_>,
    [ch1, ch2]: [Transitions<'_>; 2],
    noise: Noise,
    queries: &[f64],
) -> Vec<(f64, [MotorAt; 2])> {
    let (Some(&first), Some(&last)) = (ch1.t.first(), ch1.t.last()) else {
        return Vec::new();
    };
    let secant = |c: &Transitions<'_>, k: usize| {
        let k = k.min(c.t.len().saturating_sub(2));
        match (c.t.get(k), c.t.get(k + 1)) {
            (Some(a), Some(b)) if b > a => (c.x[k + 1] - c.x[k]) / (b - a),
            _ => 0.0,
        }
    };
    let j2 = ch2.t.partition_point(|t| *t < first);
    let load0 = match (ch2.t.get(j2.saturating_sub(1)), ch2.x.get(j2.saturating_sub(1))) {
        (Some(_), Some(x)) => *x,
        _ => ch1.x[0],
    };
    let mut s = State::new(ch1.x[0], secant(&ch1, 0), load0, secant(&ch2, j2));
    // The start: near the first transitions, their velocities unknown.
    let mut p = Cov::from_diagonal(&Vector4::new(1e-2, 1e6, 1e-2, 1e6));
    let mut nodes = vec![Node { pred: (s, p), filt: (s, p), phi: Cov::identity(), query: false }];
    let (mut i1, mut i2) = (1, j2);
    let mut qi = queries.partition_point(|q| *q <= first);
    let mut tau = first;
    let mut phi_acc = Cov::identity();
    while tau < last {
        let next1 = ch1.t.get(i1).copied().unwrap_or(f64::INFINITY);
        let next2 = ch2.t.get(i2).copied().unwrap_or(f64::INFINITY);
        let next_q = queries.get(qi).copied().filter(|q| *q < last).unwrap_or(f64::INFINITY);
        let event = command.next(tau).min(next1).min(next2).min(next_q).min(last);
        let stop = (tau + MAX_STEP).min(event);
        let u = command.value(tau);
        let h = stop - tau;
        if h > 0.0 {
            let phi = transition(motor, load, &s, u, h);
            s = rk4(motor, load, &s, u, h);
            p = phi * p * phi.transpose() + process(noise.acceleration, h);
            phi_acc = phi * phi_acc;
        }
        tau = stop;
        if tau < event {
            continue;
        }
        // An event: a node.
        if let Some(n) = nodes.last_mut() {
            n.phi = phi_acc;
        }
        phi_acc = Cov::identity();
        let pred = (s, p);
        let query = tau == next_q;
        if query {
            qi += 1;
        }
        for (ch, next, i, o) in [(&ch1, next1, &mut i1, 0), (&ch2, next2, &mut i2, 2)] {
            if tau == next {
                let r = (noise.jitter[o / 2] * s[o + 1]).powi(2) + noise.position.powi(2);
                let sv = p[(o, o)] + r;
                let k: State = p.column(o) / sv;
                let e = ch.x[*i] - s[o];
                s += k * e;
                p -= k * p.row(o);
                *i += 1;
            }
        }
        nodes.push(Node { pred, filt: (s, p), phi: Cov::identity(), query });
    }
    let mut out = Vec::with_capacity(qi);
    let mut next: Option<State> = None;
    for k in (0..nodes.len()).rev() {
        let n = &nodes[k];
        let ms = match (next, nodes.get(k + 1)) {
            (Some(ms1), Some(after)) => {
                let (mp, pp) = &after.pred;
                // C = P_f Φᵀ P_pred⁻¹; Cᵀ solved from P_pred Cᵀ = Φ P_f (P symmetric).
                match pp.lu().solve(&(n.phi * n.filt.1)) {
                    Some(ct) => n.filt.0 + ct.transpose() * (ms1 - mp),
                    None => n.filt.0,
                }
            }
            _ => n.filt.0,
        };
        if n.query {
            out.push(ms);
        }
        next = Some(ms);
    }
    out.reverse();
    let kept: Vec<f64> = queries.iter().copied().filter(|q| *q > first && *q < last).collect();
    kept.into_iter()
        .zip(out)
        .map(|(q, s)| {
            (
                q,
                [
                    MotorAt { position: s[0], velocity: s[1] },
                    MotorAt { position: s[2], velocity: s[3] },
                ],
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A free motor under a constant command, its transitions 20 ms apart: between them the
    /// smoother follows the motor's parabola, not a curve through the transitions.
    #[test]
    fn a_free_motor_follows_its_parabola_between_far_transitions() {
        let motor = MotorModel { gain: 1000.0, ..MotorModel::default() };
        let truth = |t: f64| 3.0 + 20.0 * t + 500.0 * t * t;
        let t: Vec<f64> = (0..6).map(|k| 0.02 * k as f64).collect();
        let x: Vec<f64> = t.iter().map(|t| truth(*t)).collect();
        let command = HeldCommand { start: &[0.0], volts: &[1.0] };
        let load = [0.0, 1.0];
        let channels = [Transitions { t: &t, x: &x }, Transitions { t: &load, x: &[0.0, 0.0] }];
        let noise = Noise { jitter: [1e-9, 1e-9], position: 1e-9, acceleration: 1e-6 };
        let queries = [0.01, 0.035, 0.07];
        let got = smoothed(&motor, &LoadModel::default(), &command, channels, noise, &queries);
        assert_eq!(got.len(), 3);
        for (q, [m, _]) in got {
            assert!((m.position - truth(q)).abs() < 1e-6, "{q}: {m:?}");
            assert!((m.velocity - (20.0 + 1000.0 * q)).abs() < 1e-3, "{q}: {m:?}");
        }
    }
}
