//! The driven load: the load's angle simulated from the motor's measured motion through the
//! two-inertia shaft's equation of motion, the one model of play and twist with their
//! transients (the motor crossing the gap, the shaft's ring).
//!
//! Channel 1 sits on the motor and is the kinematic input, so the load's reaction on the
//! motor needs no model. Per unit of load inertia, in channel-1 counts and seconds, with
//! `d = θm − θl` the twist:
//!
//! ```text
//! θl'' = stiffness · dz(d, gap) + damping · d' [in contact] − viscous · θl'
//!        − coulomb · tanh(θl' / coulomb_velocity) + torque
//! ```
//!
//! `dz` is the dead zone of the play (`d ∓ gap/2` beyond `±gap/2`, zero inside). Its special
//! cases are the library's quasi-static variants: no gap is the twist (with the shaft's
//! ring); a stiff spring and a friction-held load is hysteresis (the load stops while the
//! motor crosses the gap); a load that coasts on its inertia is backlash with its crossing
//! transients; both are the mixed play. The residual it predicts is the twist `d`.

use serde::{Deserialize, Serialize};

/// `[driven_load]`: the load's equation of motion, every term per unit of load inertia.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrivenLoad {
    /// Shaft stiffness over load inertia, 1/s² (the square of the load's natural angular
    /// frequency on the shaft with the motor held).
    pub stiffness: f64,
    /// Shaft damping over load inertia while the play is closed, 1/s.
    #[serde(default)]
    pub damping: f64,
    /// Load viscous friction over load inertia, 1/s.
    #[serde(default)]
    pub viscous: f64,
    /// Load Coulomb friction over load inertia, counts/s².
    #[serde(default)]
    pub coulomb: f64,
    /// Velocity over which the Coulomb friction changes sign (tanh), counts/s, > 0.
    pub coulomb_velocity: f64,
    /// Constant external torque over load inertia, counts/s².
    #[serde(default)]
    pub torque: f64,
    /// Total play, counts, ≥ 0.
    #[serde(default)]
    pub gap: f64,
    /// Twist (motor minus load) at the start of the run, counts.
    #[serde(default)]
    pub start_twist: f64,
    /// Rate of the twist at the start of the run, counts/s (a shaft already ringing).
    #[serde(default)]
    pub start_rate: f64,
}

/// The motor's angle and velocity at one instant, counts and counts/s.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MotorAt {
    /// Angle, counts.
    pub position: f64,
    /// Velocity, counts/s.
    pub velocity: f64,
}

/// The load's angle and velocity, counts and counts/s: the state of [`DrivenLoad`]'s
/// equation. Copy, allocation-free.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LoadState {
    /// Angle, counts.
    pub position: f64,
    /// Velocity, counts/s.
    pub velocity: f64,
}

/// Largest `rate · step` of the integration (RK4 is stable to 2.78; accurate well below).
const RATE_STEP: f64 = 0.5;

impl DrivenLoad {
    /// No shaft, friction, torque or gap, at rest with no twist: the start of a load that
    /// sets only what it has (`DrivenLoad { stiffness: 2500.0, ..DrivenLoad::NONE }`).
    pub const NONE: DrivenLoad = DrivenLoad {
        stiffness: 0.0,
        damping: 0.0,
        viscous: 0.0,
        coulomb: 0.0,
        coulomb_velocity: 1.0,
        torque: 0.0,
        gap: 0.0,
        start_twist: 0.0,
        start_rate: 0.0,
    };

    /// The load's acceleration at twist `d`, twist rate `dd` and load velocity `v`.
    #[inline]
    pub fn acceleration(&self, d: f64, dd: f64, v: f64) -> f64 {
        let half = 0.5 * self.gap;
        let shaft = if d > half {
            self.stiffness * (d - half) + self.damping * dd
        } else if d < -half {
            self.stiffness * (d + half) + self.damping * dd
        } else {
            0.0
        };
        let coulomb = if self.coulomb == 0.0 {
            0.0
        } else {
            self.coulomb * saturated_tanh(v / self.coulomb_velocity)
        };
        shaft - self.viscous * v - coulomb + self.torque
    }

    /// The fastest rate of the equation, 1/s: the natural frequency, the damping and the
    /// friction's slope near standstill.
    pub fn rate(&self) -> f64 {
        let friction = self.viscous.abs() + self.coulomb.abs() / self.coulomb_velocity.abs();
        self.stiffness.abs().sqrt().max(self.damping.abs()).max(friction)
    }

    /// Integration steps per interval `dt` for a stable, accurate RK4, at least 1.
    pub fn substeps(&self, dt: f64) -> usize {
        let n = (dt * self.rate() / RATE_STEP).ceil();
        if n.is_finite() && n >= 1.0 {
            (n as usize).min(1 << 16)
        } else {
            1
        }
    }

    /// The load at the start of the run: the motor `m` less the start twist and its rate.
    pub fn start(&self, m: MotorAt) -> LoadState {
        LoadState {
            position: m.position - self.start_twist,
            velocity: m.velocity - self.start_rate,
        }
    }
}

impl LoadState {
    /// One RK4 step of length `h`, the motor at the step's start, middle and end given.
    #[inline]
    pub fn step(&mut self, p: &DrivenLoad, m: [MotorAt; 3], h: f64) {
        let f = |m: MotorAt, x: f64, v: f64| p.acceleration(m.position - x, m.velocity - v, v);
        let (x, v) = (self.position, self.velocity);
        let a1 = f(m[0], x, v);
        let (x2, v2) = (x + 0.5 * h * v, v + 0.5 * h * a1);
        let a2 = f(m[1], x2, v2);
        let (x3, v3) = (x + 0.5 * h * v2, v + 0.5 * h * a2);
        let a3 = f(m[1], x3, v3);
        let (x4, v4) = (x + h * v3, v + h * a3);
        let a4 = f(m[2], x4, v4);
        self.position = x + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
        self.velocity = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }

    /// The twist `motor − load`, counts, and its rate, counts/s, against the motor `m`.
    pub fn twist(&self, m: MotorAt) -> (f64, f64) {
        (m.position - self.position, m.velocity - self.velocity)
    }
}

/// The driven load followed cycle by cycle from the motor's estimates, as a servo loop can:
/// each cycle the load is integrated from the last estimate to this one (the motor's path
/// between them a cubic Hermite curve of the two positions and velocities), and the twist
/// and its rate are what the motor's estimate differs from the load's. Copy,
/// allocation-free, bounded work per cycle ([`DrivenLoad::substeps`] RK4 steps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadFollower {
    load: DrivenLoad,
    state: LoadState,
    last: Option<MotorAt>,
    substeps: usize,
    dt: f64,
}

impl LoadFollower {
    /// A follower of `load` for cycles of `dt` seconds; the load starts at the first
    /// [`update`](Self::update).
    pub fn new(load: DrivenLoad, dt: f64) -> Self {
        LoadFollower {
            load,
            state: LoadState::default(),
            last: None,
            substeps: load.substeps(dt),
            dt,
        }
    }

    /// Restarts at the next update (after a reconnect or lost transitions).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The twist (counts) and its rate (counts/s) with the motor at `m` now, one cycle after
    /// the previous update.
    pub fn update(&mut self, m: MotorAt) -> (f64, f64) {
        let Some(prev) = self.last else {
            self.state = self.load.start(m);
            self.last = Some(m);
            return self.state.twist(m);
        };
        let n = self.substeps.max(1);
        let h = self.dt / n as f64;
        let at = |s: f64| hermite(s, self.dt, prev, m);
        let mut m0 = prev;
        for k in 0..n {
            let s0 = k as f64 / n as f64;
            let mh = at(s0 + 0.5 / n as f64);
            let m1 = if k + 1 == n { m } else { at((k + 1) as f64 / n as f64) };
            self.state.step(&self.load, [m0, mh, m1], h);
            m0 = m1;
        }
        if !(self.state.position.is_finite() && self.state.velocity.is_finite()) {
            self.state = self.load.start(m);
        }
        self.last = Some(m);
        self.state.twist(m)
    }
}

/// The cubic Hermite curve from `a` to `b` (positions and velocities) over `dt` seconds,
/// at fraction `s` (0..1) of the interval.
#[inline]
pub fn hermite(s: f64, dt: f64, a: MotorAt, b: MotorAt) -> MotorAt {
    let (s2, s3) = (s * s, s * s * s);
    let position = (2.0 * s3 - 3.0 * s2 + 1.0) * a.position
        + (s3 - 2.0 * s2 + s) * dt * a.velocity
        + (-2.0 * s3 + 3.0 * s2) * b.position
        + (s3 - s2) * dt * b.velocity;
    let velocity = (6.0 * s2 - 6.0 * s) * (a.position - b.position) / dt
        + (3.0 * s2 - 4.0 * s + 1.0) * a.velocity
        + (3.0 * s2 - 2.0 * s) * b.velocity;
    MotorAt { position, velocity }
}

/// `x.tanh()`, without the call where it is ±1 in `f64` (|x| ≥ [`SATURATED`]): the same
/// value, and most of a moving load's steps then skip libm's tanh.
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

/// Where tanh is ±1 in `f64` (from 19.1 on, where the difference from 1 is below half an
/// ulp; libm's own cut is 22).
const SATURATED: f64 = 22.0;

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

    fn spring() -> DrivenLoad {
        DrivenLoad { stiffness: 2500.0, start_twist: 1.0, ..DrivenLoad::NONE }
    }

    /// A motor held still with the shaft twisted: the load rings at sqrt(stiffness) rad/s.
    #[test]
    fn a_twisted_shaft_rings_at_its_natural_frequency() {
        let p = spring();
        let m = MotorAt::default();
        let mut s = p.start(m);
        let h = 1e-4;
        let n = 10_000;
        for _ in 0..n {
            s.step(&p, [m; 3], h);
        }
        let t = h * n as f64;
        let expected = -(50.0 * t).cos();
        assert!((s.position - expected).abs() < 1e-6, "{} vs {expected}", s.position);
    }

    /// Inside the gap nothing acts on a frictionless load: it coasts.
    #[test]
    fn inside_the_gap_the_load_coasts() {
        let mut p = spring();
        p.gap = 4.0;
        p.start_twist = 0.0;
        let m = MotorAt::default();
        let mut s = LoadState { position: 0.0, velocity: 10.0 };
        for _ in 0..100 {
            s.step(&p, [m; 3], 1e-3);
        }
        assert!((s.position - 1.0).abs() < 1e-12 && s.velocity == 10.0, "{s:?}");
        assert_eq!(p.acceleration(1.9, 5.0, 0.0), 0.0);
        assert!((p.acceleration(3.0, 0.0, 0.0) - 2500.0).abs() < 1e-9);
    }

    /// Followed cycle by cycle, a viscous load dragged at constant velocity through a stiff
    /// shaft with a gap of 2 counts sits on the driving side: twist 1 + viscous·v/stiffness.
    #[test]
    fn the_follower_keeps_a_driven_load_on_its_side_of_the_gap() {
        let mut p = spring();
        p.stiffness = 1e6;
        p.damping = 1e3;
        p.gap = 2.0;
        p.viscous = 10.0;
        p.start_twist = 0.0;
        let mut f = LoadFollower::new(p, 1e-3);
        let mut out = (0.0, 0.0);
        for k in 0..2000 {
            let m = MotorAt { position: 100.0 * k as f64 * 1e-3, velocity: 100.0 };
            out = f.update(m);
        }
        assert!((out.0 - 1.001).abs() < 1e-6 && out.1.abs() < 1e-6, "{out:?}");
    }

    #[test]
    fn substeps_resolve_the_fastest_rate() {
        let mut p = spring();
        p.coulomb = 1e4;
        p.coulomb_velocity = 1.0;
        assert_eq!(p.rate(), 1e4);
        assert_eq!(p.substeps(1e-3), 20);
        assert_eq!(spring().substeps(1e-3), 1);
    }
}
