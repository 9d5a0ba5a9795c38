//! The motor's equation: the recorded command drives the motor's inertia against its
//! friction and the coupling to the load ([`crate::shaft_smoother`] integrates it with the
//! load's and corrects both with the transitions).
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

    /// The value held at `tau`, V (0 without values).
    pub(crate) fn value(&self, tau: f64) -> f64 {
        self.volts.get(self.index(tau)).copied().unwrap_or(0.0)
    }

    /// The next start after `tau`, or infinity.
    pub(crate) fn next(&self, tau: f64) -> f64 {
        let k = self.start.partition_point(|s| *s <= tau);
        self.start.get(k).copied().unwrap_or(f64::INFINITY)
    }
}

impl MotorModel {
    /// The command's acceleration less the motor's friction, counts/s².
    #[inline]
    pub(crate) fn free_acceleration(&self, m: MotorAt, u: f64) -> f64 {
        let coulomb = if self.coulomb != 0.0 {
            self.coulomb * (m.velocity / self.coulomb_velocity.max(f64::MIN_POSITIVE)).tanh()
        } else {
            0.0
        };
        self.gain * u - self.viscous * m.velocity - coulomb
    }

    /// The shaft's deceleration of the motor `m` against the load `l`, counts/s² (none
    /// inside the gap; damping only while it is closed).
    #[inline]
    pub(crate) fn coupling(&self, m: MotorAt, l: MotorAt) -> f64 {
        let d = m.position - l.position;
        let half = 0.5 * self.gap;
        let spring = if d > half {
            d - half
        } else if d < -half {
            d + half
        } else {
            return 0.0;
        };
        self.stiffness * spring + self.damping * (m.velocity - l.velocity)
    }
}
