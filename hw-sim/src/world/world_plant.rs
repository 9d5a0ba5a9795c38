//! [`World`]: the motor, shaft and encoders behind the device, as a [`Plant`].

use crate::plant::{Edge, Plant};

use super::channel::{Channel, Pending};
use super::config::{EncodersConfig, PlantConfig, PlantKind};
use super::dynamics::{Dynamics, State};
use super::encoder::Mount;
use super::error::WorldError;
use super::profile::Profile;
use super::trajectory::{crossing_time, Cubic, Polished, Trajectory};

/// A transition as the world emitted it, with the true position of its encoder at the
/// emitted time (that channel's counts, effects excluded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeTruth {
    /// The transition handed to the device.
    pub edge: Edge,
    /// True position of the channel's disk at `edge.time_s`, counts.
    pub x_true: f64,
}

/// The shortest integration step, s: two ticks of the 20 MHz stamp clock. It bounds the
/// steps one servo cycle takes (a 1 ms cycle: 10^4 at most).
pub const MIN_STEP_S: f64 = 100e-9;

/// Queued transitions of a channel that trigger a hand-over before the end of `advance`.
const FLUSH_BATCH: usize = 1024;

#[derive(Clone, Debug)]
enum Motion {
    Profile(Profile),
    Dynamics { model: Dynamics, state: State },
}

/// The simulated physical world: a prescribed motion or motor-and-shaft dynamics, read by
/// one or two encoders with optional imperfections; every transition exactly timed.
///
/// Deterministic: the same configuration, seed and calls give bit-identical edges.
#[derive(Clone, Debug)]
pub struct World {
    t: f64,
    step: f64,
    motion: Motion,
    channels: Vec<Channel>,
    last_emitted: f64,
    horizon: f64,
    log: Option<Vec<EdgeTruth>>,
}

impl World {
    /// Builds the world of `plant` read by `encoders`; `seed` seeds every random effect
    /// that has no seed of its own. Errors name the offending scenario key.
    pub fn new(
        plant: &PlantConfig,
        encoders: &EncodersConfig,
        seed: u64,
    ) -> Result<Self, WorldError> {
        if !(plant.step.is_finite() && (MIN_STEP_S..=0.01).contains(&plant.step)) {
            return Err(WorldError::invalid(
                "plant.step",
                format!("must be in [{MIN_STEP_S:e}, 0.01] s"),
            ));
        }
        let motion = build_motion(plant)?;
        let theta0 = match &motion {
            Motion::Profile(p) => p.eval(0.0).0,
            Motion::Dynamics { .. } => 0.0,
        };
        let mut channels = vec![Channel::new(&encoders.ch1, "encoders.ch1", mix(seed, 1), theta0)?];
        if let Some(ch2) = &encoders.ch2 {
            if ch2.analog.is_some() {
                return Err(WorldError::invalid(
                    "encoders.ch2.analog",
                    "the device has two ADC inputs, read by one sin/cos pair: only channel 1 \
                     may have an analog output",
                ));
            }
            channels.push(Channel::new(ch2, "encoders.ch2", mix(seed, 2), theta0)?);
        }
        let horizon = channels.iter().map(Channel::jitter_reach).fold(0.0, f64::max);
        Ok(Self {
            t: 0.0,
            step: plant.step,
            motion,
            channels,
            last_emitted: 0.0,
            horizon,
            log: None,
        })
    }

    /// Starts (or stops) keeping an [`EdgeTruth`] of every emitted transition, collected by
    /// [`World::take_edge_truths`].
    pub fn keep_edge_truths(&mut self, on: bool) {
        self.log = on.then(|| Vec::with_capacity(1 << 16));
    }

    /// Moves the kept edge truths, oldest first, to the end of `out`.
    pub fn take_edge_truths(&mut self, out: &mut Vec<EdgeTruth>) {
        if let Some(log) = &mut self.log {
            out.append(log);
        }
    }

    /// Truth of the analog channel: the true line phase of channel 1's analog output at the
    /// current time, lines, unwrapped (see [`Analog`](super::Analog)); `None` without one.
    pub fn analog_line_truth(&self) -> Option<f64> {
        let ch = self.channels.first()?;
        ch.analog.as_ref().map(|a| a.line_truth(ch.x))
    }

    /// Pieces of motion, on any channel, faster than the counter follows
    /// ([`MAX_EDGE_RATE_HZ`](super::MAX_EDGE_RATE_HZ)): their transitions were lost and the
    /// count jumped. The checks refuse a scenario that would do this within an hour.
    pub fn overspeed(&self) -> u64 {
        self.channels.iter().map(|c| c.overspeed).sum()
    }

    /// Number of encoder channels (1 or 2).
    pub fn channel_count(&self) -> usize {
        self.channels.len()
    }

    /// Motor angle, motor velocity, load angle, load velocity (rad, rad/s) at the current
    /// time; for a profile both ends follow it.
    pub fn shaft_state(&self) -> [f64; 4] {
        match &self.motion {
            Motion::Profile(p) => {
                let (x, v, _) = p.eval(self.t);
                [x, v, x, v]
            }
            Motion::Dynamics { state, .. } => *state,
        }
    }

    /// One integration step; `handed` is the time up to which the device has been told
    /// everything (no new transition may come before it).
    fn step_once(&mut self, ta: f64, tb: f64, u: f64, handed: f64) {
        let floor = if self.last_emitted > handed { self.last_emitted } else { handed };
        match &mut self.motion {
            Motion::Profile(p) => step_profile(p, &mut self.channels, ta, tb, floor),
            Motion::Dynamics { model, state } => {
                let next = model.rk4(state, u, tb - ta);
                let inv_h = 1.0 / (tb - ta);
                for ch in &mut self.channels {
                    step_cubic(ch, state, &next, ta, tb, inv_h, floor);
                }
                *state = next;
            }
        }
        self.t = tb;
    }

    /// Emits queued transitions up to `limit`, merged across channels in time order.
    fn flush(&mut self, limit: f64, sink: &mut dyn FnMut(Edge)) {
        loop {
            let head = |ch: Option<&Channel>| {
                ch.and_then(|c| c.pending.front()).map_or(f64::INFINITY, |p| p.time_s)
            };
            let (t0, t1) = (head(self.channels.first()), head(self.channels.get(1)));
            // Ties go to channel 1, as a stable merge would.
            let (i, t) = if t1 < t0 { (1, t1) } else { (0, t0) };
            if t > limit {
                break;
            }
            let other = if i == 0 { t1 } else { t0 };
            // Emit the run of this channel that comes before the other's next transition.
            let bound = if other < limit { other } else { limit };
            let strict = i == 1 && other <= limit;
            while let Some(&p) = self.channels[i].pending.front() {
                if p.time_s > bound || (strict && p.time_s == bound) {
                    break;
                }
                self.channels[i].pending.pop_front();
                self.emit(i, p, sink);
            }
        }
    }

    #[inline]
    fn emit(&mut self, i: usize, p: Pending, sink: &mut dyn FnMut(Edge)) {
        self.channels[i].emitted_count = p.count;
        self.last_emitted = p.time_s;
        let edge = Edge { channel: i as u8, time_s: p.time_s, count: p.count };
        if let Some(log) = &mut self.log {
            log.push(EdgeTruth { edge, x_true: p.x_true });
        }
        sink(edge);
    }
}

impl Plant for World {
    fn advance(&mut self, t_end_s: f64, dac_volts: f64, sink: &mut dyn FnMut(Edge)) {
        let t0 = self.t;
        if t_end_s.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
            return;
        }
        // Equal steps that land exactly on t_end.
        let n = ((t_end_s - t0) / self.step).ceil().max(1.0);
        let h = (t_end_s - t0) / n;
        let n = n as u64;
        for i in 0..n {
            let ta = self.t;
            let tb = if i + 1 == n { t_end_s } else { t0 + (i + 1) as f64 * h };
            self.step_once(ta, tb, dac_volts, t0);
            // Hand over in batches: merging long runs is cheaper than every step.
            if self.channels.iter().any(|c| c.pending.len() >= FLUSH_BATCH) {
                self.flush(tb - self.horizon, sink);
            }
        }
        self.flush(t_end_s, sink);
    }

    fn time_s(&self) -> f64 {
        self.t
    }

    fn truth_counts(&self) -> [f64; 2] {
        let mut out = [0.0; 2];
        for (o, ch) in out.iter_mut().zip(&self.channels) {
            *o = ch.x;
        }
        out
    }

    fn counts(&self) -> [i64; 2] {
        let mut out = [0; 2];
        for (o, ch) in out.iter_mut().zip(&self.channels) {
            *o = ch.emitted_count;
        }
        out
    }

    fn sample_adc(&mut self) -> Option<[u16; 2]> {
        let ch = self.channels.first_mut()?;
        let x = ch.x;
        ch.analog.as_mut().map(|a| a.sample(x))
    }
}

fn build_motion(plant: &PlantConfig) -> Result<Motion, WorldError> {
    match plant.kind {
        PlantKind::Profile => {
            let cfg = plant.profile.as_ref().ok_or_else(|| {
                WorldError::invalid("plant.profile", "missing (needed with kind = \"profile\")")
            })?;
            for (name, set) in [
                ("motor", plant.motor.is_some()),
                ("load", plant.load.is_some()),
                ("shaft", plant.shaft.is_some()),
            ] {
                if set {
                    return Err(WorldError::invalid(
                        format!("plant.{name}"),
                        "only used with kind = \"dynamics\"",
                    ));
                }
            }
            let p = Profile::new(cfg)?;
            if p.max_frequency() * plant.step > 0.05 {
                return Err(WorldError::invalid(
                    "plant.step",
                    format!(
                        "must be at most 1/20 of the shortest period in plant.profile ({:.3e} s)",
                        0.05 / p.max_frequency()
                    ),
                ));
            }
            Ok(Motion::Profile(p))
        }
        PlantKind::Dynamics => {
            if plant.profile.is_some() {
                return Err(WorldError::invalid(
                    "plant.profile",
                    "only used with kind = \"profile\"",
                ));
            }
            let motor = plant.motor.ok_or_else(|| {
                WorldError::invalid("plant.motor", "missing (needed with kind = \"dynamics\")")
            })?;
            if !plant.initial_velocity.is_finite() {
                return Err(WorldError::invalid("plant.initial_velocity", "must be finite"));
            }
            let model = Dynamics::new(motor, plant.load, plant.shaft, plant.step)?;
            let w = plant.initial_velocity;
            Ok(Motion::Dynamics { model, state: [0.0, w, 0.0, w] })
        }
    }
}

/// A channel's view of a prescribed profile: analytic position and velocity in counts.
struct ProfilePath<'a> {
    profile: &'a Profile,
    k: f64,
    offset: f64,
}

impl Trajectory for ProfilePath<'_> {
    #[inline]
    fn eval(&self, t: f64) -> (f64, f64) {
        let (x, v, _) = self.profile.eval(t);
        (self.k * x + self.offset, self.k * v)
    }
}

/// Velocity and acceleration of a profile, so its turning points are crossings of zero.
struct Velocity<'a>(&'a Profile);

impl Trajectory for Velocity<'_> {
    #[inline]
    fn eval(&self, t: f64) -> (f64, f64) {
        let (_, v, a) = self.0.eval(t);
        (v, a)
    }
}

fn step_profile(p: &Profile, channels: &mut [Channel], ta: f64, tb: f64, floor: f64) {
    let mut start = ta;
    // Acceleration may jump at segment ends: split there.
    while let Some(b) = p.break_in(start, tb) {
        profile_interval(p, channels, start, b, floor);
        start = b;
    }
    profile_interval(p, channels, start, tb, floor);
}

/// One interval on which the profile is smooth and its acceleration changes sign at most once.
fn profile_interval(p: &Profile, channels: &mut [Channel], ta: f64, tb: f64, floor: f64) {
    let mut cuts = [0.0; 4];
    let mut n = 0;
    cuts[n] = ta;
    n += 1;
    let (_, va, aa) = p.eval(ta);
    let (_, vb, ab) = p.eval(tb);
    if aa * ab < 0.0 {
        let tm = acceleration_zero(p, ta, tb, aa);
        let (_, vm, _) = p.eval(tm);
        for (lo, hi, vlo, vhi) in [(ta, tm, va, vm), (tm, tb, vm, vb)] {
            if vlo * vhi < 0.0 {
                cuts[n] = crossing_time(&Velocity(p), 0.0, lo, hi, vlo, vhi);
                n += 1;
            }
        }
    } else if va * vb < 0.0 {
        cuts[n] = crossing_time(&Velocity(p), 0.0, ta, tb, va, vb);
        n += 1;
    }
    cuts[n] = tb;
    n += 1;
    // Angle and velocity at every cut, shared by the channels.
    let mut at = [(0.0, 0.0); 4];
    for (a, &t) in at.iter_mut().zip(&cuts[..n]) {
        let (x, v, _) = p.eval(t);
        *a = (x, v);
    }
    for ch in channels.iter_mut() {
        let path = ProfilePath { profile: p, k: ch.counts_per_rad, offset: ch.offset };
        for i in 0..n - 1 {
            let (t0, t1) = (cuts[i], cuts[i + 1]);
            let x0 = ch.x;
            let (x1, v0, v1) = (
                ch.to_counts(at[i + 1].0),
                ch.counts_per_rad * at[i].1,
                ch.counts_per_rad * at[i + 1].1,
            );
            let polished =
                Polished { cubic: Cubic::hermite(t0, t1 - t0, x0, v0, x1, v1), exact: &path };
            ch.cross(&polished, t0, t1, x1, floor);
        }
    }
}

/// The time in `(ta, tb)` where the acceleration, `aa` at `ta`, changes sign (bisection).
fn acceleration_zero(p: &Profile, mut ta: f64, mut tb: f64, aa: f64) -> f64 {
    let positive = aa > 0.0;
    for _ in 0..60 {
        let tm = 0.5 * (ta + tb);
        if tm <= ta || tm >= tb {
            break;
        }
        if (p.eval(tm).2 > 0.0) == positive {
            ta = tm;
        } else {
            tb = tm;
        }
    }
    0.5 * (ta + tb)
}

fn step_cubic(ch: &mut Channel, s0: &State, s1: &State, ta: f64, tb: f64, inv_h: f64, floor: f64) {
    let (i, j) = match ch.mount {
        Mount::Motor => (0, 1),
        Mount::Load => (2, 3),
    };
    let h = tb - ta;
    let k = ch.counts_per_rad;
    let x1 = ch.to_counts(s1[i]);
    let cubic = Cubic::hermite_inv(ta, inv_h, ch.x, k * s0[j], x1, k * s1[j]);
    let (turns, n) = cubic.turning_points(h);
    let mut lo = ta;
    for &tt in &turns[..n] {
        let xt = cubic.eval(tt).0;
        ch.cross(&cubic, lo, tt, xt, floor);
        lo = tt;
    }
    ch.cross(&cubic, lo, tb, x1, floor);
}

/// A per-channel seed from the scenario seed (splitmix64 finaliser).
fn mix(seed: u64, salt: u64) -> u64 {
    let mut z = seed ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
