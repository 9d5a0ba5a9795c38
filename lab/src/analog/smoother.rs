//! The forward Kalman filter, the backward filter and their combination (seed §3.3).

use nalgebra::{Matrix2, RowVector2, Vector2};

use super::plant::Discrete;

/// The smoothed states and what the filters saw.
#[derive(Debug, Clone, Default)]
pub struct Smoothed {
    /// Smoothed position, lines.
    pub position: Vec<f64>,
    /// Smoothed velocity, lines/s.
    pub velocity: Vec<f64>,
    /// Smoothed position standard deviation, lines.
    pub position_sd: Vec<f64>,
    /// Forward filter's innovation `z(k) − C x⁻(k)`, lines.
    pub innovation: Vec<f64>,
    /// Smoothed process disturbance: velocity `x(k+1) − Φ x(k) − Ψ i(k)`, over `ts`,
    /// lines/s² (one fewer than the samples).
    pub disturbance: Vec<f64>,
}

/// Runs the smoother on measurements `z` (rough position, lines) with input `current` (A, the
/// same length), measurement variance `r` (lines²).
pub fn smooth(d: &Discrete, z: &[f64], current: &[f64], r: f64) -> Smoothed {
    let n = z.len();
    if n < 2 {
        return Smoothed::default();
    }
    let p0 = Matrix2::new(r, 0.0, 0.0, initial_velocity_variance(z, d.ts));
    let filter = Filter { d, z, current, r, c: RowVector2::new(1.0, 0.0), p0 };
    let (xf, pf, innovation) = filter.forward();
    let (xb, pb) = filter.backward();
    let mut s = Smoothed { innovation, ..Smoothed::default() };
    let mut xs = Vec::with_capacity(n);
    for k in 0..n {
        let sum = pf[k] + pb[k];
        let ks = pf[k] * sum.try_inverse().unwrap_or_else(Matrix2::zeros);
        let x = xf[k] + ks * (xb[k] - xf[k]);
        let p = pf[k] - ks * pf[k];
        s.position.push(x[0]);
        s.velocity.push(x[1]);
        s.position_sd.push(p[(0, 0)].max(0.0).sqrt());
        xs.push(x);
    }
    s.disturbance =
        (0..n - 1).map(|k| (xs[k + 1] - d.phi * xs[k] - d.psi * current[k])[1] / d.ts).collect();
    s
}

/// Mean of the first ten rough velocities (eq. 4-14) with the position.
fn start(z: &[f64], ts: f64, from_end: bool) -> Vector2<f64> {
    let m = z.len().min(11);
    let (p, dz) = if from_end {
        let tail = &z[z.len() - m..];
        (z[z.len() - 1], tail[m - 1] - tail[0])
    } else {
        (z[0], z[m - 1] - z[0])
    };
    Vector2::new(p, dz / ((m - 1) as f64 * ts))
}

/// A velocity variance that covers the rough first differences (the seed's √V is in other units).
fn initial_velocity_variance(z: &[f64], ts: f64) -> f64 {
    let v = start(z, ts, false)[1];
    (v * v).max(1.0) * 4.0
}

type Filtered = (Vec<Vector2<f64>>, Vec<Matrix2<f64>>);

fn update(
    x: Vector2<f64>,
    p: Matrix2<f64>,
    z: f64,
    r: f64,
    c: RowVector2<f64>,
) -> (Vector2<f64>, Matrix2<f64>, f64) {
    let s = (c * p * c.transpose())[0] + r;
    let k = p * c.transpose() / s;
    let nu = z - (c * x)[0];
    let pn = p - k * s * k.transpose();
    (x + k * nu, (pn + pn.transpose()) * 0.5, nu)
}

/// What both filters run on: the plant, the measurements `z` with their variance `r` and
/// measurement row `c`, the input `current`, and the initial covariance `p0`.
struct Filter<'a> {
    d: &'a Discrete,
    z: &'a [f64],
    current: &'a [f64],
    r: f64,
    c: RowVector2<f64>,
    p0: Matrix2<f64>,
}

impl Filter<'_> {
    /// Eqs. 3-31 to 3-35: the posterior at each sample and the innovations.
    fn forward(&self) -> (Vec<Vector2<f64>>, Vec<Matrix2<f64>>, Vec<f64>) {
        let Filter { d, z, current, r, c, p0 } = *self;
        let n = z.len();
        let (mut xs, mut ps, mut nus) =
            (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        let (mut x, mut p) = (start(z, d.ts, false), p0);
        for k in 0..n {
            let (xu, pu, nu) = update(x, p, z[k], r, c);
            xs.push(xu);
            ps.push(pu);
            nus.push(nu);
            x = d.phi * xu + d.psi * current[k];
            p = d.phi * pu * d.phi.transpose() + d.w;
        }
        (xs, ps, nus)
    }

    /// Eqs. 3-36 to 3-40, run from the end: the backward filter's estimate at each sample from the
    /// samples after it only (its prior), so that the combination counts each measurement once.
    fn backward(&self) -> Filtered {
        let Filter { d, z, current, r, c, p0 } = *self;
        let n = z.len();
        let inv = d.phi.try_inverse().unwrap_or_else(Matrix2::identity);
        let w_back = inv * d.w * inv.transpose();
        let mut xs = vec![Vector2::zeros(); n];
        let mut ps = vec![Matrix2::zeros(); n];
        // The last sample has no later data: a wide prior.
        let (mut x, mut p) = (start(z, d.ts, true), p0 * 1e6);
        for k in (0..n).rev() {
            xs[k] = x;
            ps[k] = p;
            let (xu, pu, _) = update(x, p, z[k], r, c);
            if k > 0 {
                x = inv * (xu - d.psi * current[k - 1]);
                p = inv * pu * inv.transpose() + w_back;
            }
        }
        (xs, ps)
    }
}
