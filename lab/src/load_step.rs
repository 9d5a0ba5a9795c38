//! One RK4 step of the driven load's equation ([`DrivenLoad`]), as the fits take it: the
//! arithmetic of [`LoadState::step`] operation for operation (the same results to the bit),
//! with up to [`LANES`] loads on the same motor samples stepped side by side, stage by stage,
//! so that their independent chains overlap in the processor (a Jacobian's columns: one
//! parameter set each). The acceleration is the model's own ([`DrivenLoad::acceleration`],
//! which skips Coulomb's tanh where it is ±1).

use crate::model::{DrivenLoad, LoadState, MotorAt};

/// The load's acceleration with the motor at `m`, the load at `x`, `v`.
#[inline]
fn at(p: &DrivenLoad, m: MotorAt, x: f64, v: f64) -> f64 {
    p.acceleration(m.position - x, m.velocity - v, v)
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

    /// The loads of a grid (play closed on either side and open, friction on and off, the
    /// load sticking and sliding) stepped alone and side by side give `LoadState::step`'s
    /// results to the bit.
    #[test]
    fn the_steps_are_the_models_to_the_bit() {
        // The start twist and rate are the run's start, not the step's.
        let base = crate::driven_load::fixtures::LOAD;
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
