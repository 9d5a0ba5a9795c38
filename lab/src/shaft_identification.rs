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
//! and the shaft per unit of the motor's inertia. A shaft without play only: play's dead
//! zone is not linear in the gap.

use nalgebra::{DMatrix, DVector};

use crate::data::Data;
use crate::motor_model::MotorModel;
use crate::shaft_smoother::LoadModel;

/// What the recording says of the two bodies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShaftIdentification {
    /// The motor's equation (no play: `gap` 0).
    pub motor: MotorModel,
    /// The load's equation.
    pub load: LoadModel,
    /// Channel 1's position less the load's (channel 2 in channel-1 counts) where the shaft
    /// is relaxed, counts: add it to channel 2's positions to put the load on channel 1's
    /// origin.
    pub twist_zero: f64,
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

/// The motor's and the load's equations from `data`'s recording `rec` (its channel-2
/// transitions); `None` without a command, channel 2 or enough transitions, or when the
/// equations do not give a spring (a stiffness or load term that is not positive).
pub fn identify(rec: &recording::Recording, data: &Data) -> Option<ShaftIdentification> {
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
    // Integral equations over windows of WINDOW transitions: the velocity change is the
    // integral of the acceleration (no differentiation beyond the end velocities; the held
    // command integrated exactly).
    let (mut motor_y, mut load_y) = (Vec::new(), Vec::new());
    let mut mc: Vec<Vec<f64>> = vec![Vec::new(); 6];
    let mut lc: Vec<Vec<f64>> = vec![Vec::new(); 5];
    let mut i = 0;
    while i + WINDOW < n {
        let j = i + WINDOW;
        let (Some(a), Some(b)) = (vel[i], vel[j]) else {
            i += 1;
            continue;
        };
        if (i..=j).any(|k| !twist[k].is_finite() || vel[k].is_none()) {
            i += 1;
            continue;
        }
        let trapezoid = |f: &dyn Fn(usize) -> f64| {
            (i..j).map(|k| 0.5 * (f(k) + f(k + 1)) * (e.t[k + 1] - e.t[k])).sum::<f64>()
        };
        let v = |k: usize| vel[k].unwrap_or_default();
        let int_tw = trapezoid(&|k| twist[k]);
        let int_tanh_m = trapezoid(&|k| (v(k)[0] / c).tanh());
        let int_tanh_l = trapezoid(&|k| (v(k)[1] / c).tanh());
        let int_u = command_integral(e.t[j]) - command_integral(e.t[i]);
        let span = e.t[j] - e.t[i];
        let dx_m = e.position[j] - e.position[i];
        let dx_l = dx_m - (twist[j] - twist[i]);
        let dtw = twist[j] - twist[i];
        motor_y.push(b[0] - a[0]);
        for (col, x) in mc.iter_mut().zip([int_u, -dx_m, -int_tanh_m, -int_tw, span, -dtw]) {
            col.push(x);
        }
        load_y.push(b[1] - a[1]);
        for (col, x) in lc.iter_mut().zip([int_tw, span, dtw, -dx_l, -int_tanh_l]) {
            col.push(x);
        }
        i = j;
    }
    let m = regress(&motor_y, &mc)?;
    let l = regress(&load_y, &lc)?;
    let (stiffness, damping) = (m[3], m[5]);
    if !(stiffness > 0.0 && l[0] > 0.0) {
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
            gap: 0.0,
        },
        load: LoadModel { inertia_ratio: l[0] / stiffness, viscous: l[3], coulomb: l[4] },
        twist_zero: -l[1] / l[0],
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
