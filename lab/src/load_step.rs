//! One RK4 step of the driven load's equation ([`DrivenLoad`]), as the fits take it: the
//! arithmetic of [`LoadState::step`] operation for operation (the same results to the bit),
//! with two savings. Coulomb's tanh is not called where it is ±1 in `f64` (|argument| ≥ 22,
//! where libm's tanh returns ±1 exactly: beyond 19.1 the difference from 1 is below half an
//! ulp), which is most of a moving load's steps; and up to [`LANES`] loads on the same motor
//! samples are stepped side by side, stage by stage, so that their independent chains
//! overlap in the processor (a Jacobian's columns: one parameter set each).

use crate::model::{DrivenLoad, LoadState, MotorAt};

/// [`DrivenLoad::acceleration`], to the bit.
#[inline]
fn acceleration(p: &DrivenLoad, d: f64, dd: f64, v: f64) -> f64 {
    let half = 0.5 * p.gap;
    let shaft = if d > half {
        p.stiffness * (d - half) + p.damping * dd
    } else if d < -half {
        p.stiffness * (d + half) + p.damping * dd
    } else {
        0.0
    };
    let coulomb =
        if p.coulomb == 0.0 { 0.0 } else { p.coulomb * saturated_tanh(v / p.coulomb_velocity) };
    shaft - p.viscous * v - coulomb + p.torque
}

/// `x.tanh()`, without the call where it is ±1.
#[inline]
fn saturated_tanh(x: f64) -> f64 {
    if x >= SATURATED {
        1.0
    } else if x <= -SATURATED {
        -1.0
    } else {
        x.tanh()
    }
}

/// Where tanh is ±1 in `f64` (from 19.1 on; libm's own cut is 22).
const SATURATED: f64 = 22.0;

/// The load's acceleration with the motor at `m`, the load at `x`, `v`.
#[inline]
fn at(p: &DrivenLoad, m: MotorAt, x: f64, v: f64) -> f64 {
    acceleration(p, m.position - x, m.velocity - v, v)
}

/// [`LoadState::step`]: one RK4 step of length `h`, the motor at the step's start, middle
/// and end given.
#[inline]
pub(crate) fn step(p: &DrivenLoad, s: &mut LoadState, m: [MotorAt; 3], h: f64) {
    let (x, v) = (s.position, s.velocity);
    let a1 = at(p, m[0], x, v);
    let (x2, v2) = (x + 0.5 * h * v, v + 0.5 * h * a1);
    let a2 = at(p, m[1], x2, v2);
    let (x3, v3) = (x + 0.5 * h * v2, v + 0.5 * h * a2);
    let a3 = at(p, m[1], x3, v3);
    let (x4, v4) = (x + h * v3, v + h * a3);
    let a4 = at(p, m[2], x4, v4);
    s.position = x + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
    s.velocity = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
}

/// Loads stepped side by side by [`step_lanes`]: at most this many.
pub(crate) const LANES: usize = 8;

/// The states of up to [`LANES`] loads: angles and velocities.
#[derive(Clone, Copy, Default)]
pub(crate) struct Lanes {
    pub x: [f64; LANES],
    pub v: [f64; LANES],
}

/// [`step`] of each load of `p` (the first [`LANES`]) on the same motor samples, stage by
/// stage across the loads: each load's results are [`step`]'s, to the bit.
#[inline]
pub(crate) fn step_lanes(p: &[DrivenLoad], s: &mut Lanes, m: [MotorAt; 3], h: f64) {
    let n = p.len().min(LANES);
    let (x, v) = (s.x, s.v);
    let zero = [0.0; LANES];
    let (mut a1, mut a2, mut a3, mut a4) = (zero, zero, zero, zero);
    let (mut x2, mut v2, mut x3, mut v3, mut x4, mut v4) = (zero, zero, zero, zero, zero, zero);
    for l in 0..n {
        a1[l] = at(&p[l], m[0], x[l], v[l]);
    }
    for l in 0..n {
        (x2[l], v2[l]) = (x[l] + 0.5 * h * v[l], v[l] + 0.5 * h * a1[l]);
        a2[l] = at(&p[l], m[1], x2[l], v2[l]);
    }
    for l in 0..n {
        (x3[l], v3[l]) = (x[l] + 0.5 * h * v2[l], v[l] + 0.5 * h * a2[l]);
        a3[l] = at(&p[l], m[1], x3[l], v3[l]);
    }
    for l in 0..n {
        (x4[l], v4[l]) = (x[l] + h * v3[l], v[l] + h * a3[l]);
        a4[l] = at(&p[l], m[2], x4[l], v4[l]);
    }
    for l in 0..n {
        s.x[l] = x[l] + h / 6.0 * (v[l] + 2.0 * v2[l] + 2.0 * v3[l] + v4[l]);
        s.v[l] = v[l] + h / 6.0 * (a1[l] + 2.0 * a2[l] + 2.0 * a3[l] + a4[l]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// tanh is ±1 exactly where the call is skipped, and not below 19.
    #[test]
    fn tanh_is_one_where_it_is_not_called() {
        for k in 0..20_000 {
            let x = SATURATED + k as f64 * 1e-3;
            assert_eq!(x.tanh(), 1.0, "{x}");
            assert_eq!((-x).tanh(), -1.0, "{x}");
        }
        assert!(19.0f64.tanh() < 1.0);
        assert!(saturated_tanh(f64::NAN).is_nan());
    }

    /// The loads of a grid (play closed on either side and open, friction on and off, the
    /// load sticking and sliding) stepped alone and side by side give `LoadState::step`'s
    /// results to the bit.
    #[test]
    fn the_steps_are_the_models_to_the_bit() {
        let base = DrivenLoad {
            stiffness: 4e5,
            damping: 30.0,
            viscous: 2.0,
            coulomb: 500.0,
            coulomb_velocity: 3.0,
            torque: 10.0,
            gap: 0.7,
            start_twist: 0.0,
            start_rate: 0.0,
        };
        let loads: Vec<DrivenLoad> = (0..LANES)
            .map(|k| DrivenLoad {
                coulomb: if k == 3 { 0.0 } else { base.coulomb * (1.0 + k as f64) },
                gap: base.gap * (k % 3) as f64,
                ..base
            })
            .collect();
        let m =
            |k: f64| MotorAt { position: 0.3 * (7.0 * k).sin(), velocity: 80.0 * (3.0 * k).cos() };
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let ms = [m(t), m(t + 5e-4), m(t + 1e-3)];
            let start =
                LoadState { position: 0.5 * (5.0 * t).cos(), velocity: 70.0 * (11.0 * t).sin() };
            let mut lanes = Lanes { x: [start.position; LANES], v: [start.velocity; LANES] };
            step_lanes(&loads, &mut lanes, ms, 1e-4);
            for (l, p) in loads.iter().enumerate() {
                let (mut model, mut lab) = (start, start);
                model.step(p, ms, 1e-4);
                step(p, &mut lab, ms, 1e-4);
                assert_eq!(lab, model, "{k} {l}");
                assert_eq!(LoadState { position: lanes.x[l], velocity: lanes.v[l] }, model);
            }
        }
    }
}
