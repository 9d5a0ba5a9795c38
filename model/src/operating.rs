//! The operating condition the model's dynamic corrections need each cycle, from what the
//! loop knows at the freeze: the command of the previous cycle and the previous estimates.
//!
//! The one tracker for the daemon and `stamp-lab replay` (and `lab/MODEL.md`), so that the
//! daemon applies a model exactly as the offline tools score it:
//! - `command`: the volts applied in the previous cycle (held on the DAC up to this freeze);
//! - `acceleration`: the difference of the previous cycle's velocity estimate and the one
//!   4 ms before it, over those 4 ms;
//! - `side`: the sign of the last drive beyond 5 % of its largest value so far (the drive
//!   is the command once a non-zero command was applied, else the velocity estimate),
//!   held in between and taken `backlash.lag_s` earlier;
//! - `motion_side`: the sign of the last velocity estimate beyond 5 % of the largest so far
//!   (the side of play that follows the motion, `hysteresis`);
//! - `command_rate`: the command's change over the last cycle (the velocity's corrections
//!   are the position's rate);
//! - `jerk`: the change of that acceleration over the last 4 ms, over those 4 ms, through
//!   two first-order low-passes of 15 ms (the rate of the acceleration-driven twist's
//!   correction, which the velocity needs). Unsmoothed it made the velocity error 12×
//!   worse on the inertial-twist recording of `lab/tests`: the motor-side acceleration the
//!   encoder sees carries the shaft's resonance (17.8 Hz there, where the motor moves 4×
//!   the load, in antiphase), which the load's twist does not follow and which the
//!   difference amplifies by ω. Two 15 ms poles (cut-off ≈ 10 Hz) keep the motion's slow
//!   part: the velocity error fell 26.5 → 17.5 counts/s over the run, 22.0 → 9.0 after its
//!   start-up ring (the reference's own jerk gives 13.1 and 5.4; `lab/MODEL.md`).
//!
//! The daemon cannot know a run's largest drive in advance, so its tracker
//! ([`OperatingTracker::new`]) is causal: the 5 % threshold grows with the largest drive seen
//! so far, and the drive is the velocity until the first non-zero command. A replay knows the
//! whole recording: [`OperatingTracker::offline`] takes the drive and its largest value.
//! Both histories are rings allocated at start; [`OperatingTracker::observe`] and the
//! accessors allocate nothing.

use crate::SideTracker;

/// Window of the acceleration estimate, s (as `stamp-lab replay`).
const ACCELERATION_WINDOW_S: f64 = 0.004;
/// Window of the jerk's difference, s: the acceleration's change over this long.
const JERK_WINDOW_S: f64 = 0.004;
/// Time constant of each of the jerk's two low-passes, s.
const JERK_SMOOTHING_S: f64 = 0.015;
/// The longest history either ring holds, cycles (one second at 1 MHz).
const MAX_CYCLES: usize = 1 << 20;
/// A drive beyond this fraction of the largest one sets the side of the play.
const SIDE_FRACTION: f64 = 0.05;

/// A fixed-size history, newest last, allocated once.
#[derive(Clone, Debug, PartialEq)]
struct Ring {
    values: Box<[f64]>,
    pushed: usize,
}

impl Ring {
    /// Room for `len` values (at least one).
    fn new(len: usize) -> Self {
        Ring { values: vec![0.0; len.max(1)].into_boxed_slice(), pushed: 0 }
    }

    fn push(&mut self, v: f64) {
        let n = self.values.len();
        self.values[self.pushed % n] = v;
        self.pushed += 1;
    }

    /// The value pushed `back` pushes ago (0: the newest), 0 before any was.
    fn back(&self, back: usize) -> f64 {
        let n = self.values.len();
        if back >= self.pushed || back >= n {
            return 0.0;
        }
        self.values[(self.pushed - 1 - back) % n]
    }

    fn clear(&mut self) {
        self.pushed = 0;
    }
}

/// Which signal sets the side of the play.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// The velocity estimate until the first non-zero command, the command from then on.
    Auto,
    /// Always the command (a recording with a command column).
    Command,
    /// Always the velocity estimate (a recording without one).
    Velocity,
}

/// The operating condition, cycle by cycle: [`command`](Self::command),
/// [`acceleration`](Self::acceleration) and [`side`](Self::side) are what the estimator's
/// `Operating` holds.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatingTracker {
    servo_hz: f64,
    window: usize,
    lag: usize,
    jerk_window: usize,
    velocities: Ring,
    accelerations: Ring,
    /// The low-passes' gain per cycle, and their two states (the second is the jerk).
    jerk_gain: f64,
    jerk_stages: [f64; 2],
    sides: Ring,
    last_command: f64,
    previous_command: f64,
    commanded: bool,
    peak: f64,
    side: SideTracker,
    motion: SideTracker,
    motion_peak: f64,
    drive: Drive,
    /// `Some(t)`: a fixed side threshold `t` (offline); `None`: 5 % of the largest drive so far.
    threshold: Option<f64>,
}

impl OperatingTracker {
    /// The causal tracker for a loop at `servo_hz` and a play whose side lags the drive by
    /// `lag_s`.
    pub fn new(servo_hz: f64, lag_s: f64) -> Self {
        // Bounded even for absurd inputs (the loader refuses them): the rings are allocated.
        let window = ((ACCELERATION_WINDOW_S * servo_hz).round() as usize).clamp(1, MAX_CYCLES);
        let lag = ((lag_s * servo_hz).round().max(0.0) as usize).min(MAX_CYCLES);
        let jerk_window = ((JERK_WINDOW_S * servo_hz).round() as usize).clamp(1, MAX_CYCLES);
        OperatingTracker {
            servo_hz,
            window,
            lag,
            jerk_window,
            velocities: Ring::new(window + 1),
            accelerations: Ring::new(jerk_window + 1),
            jerk_gain: (1.0 / (JERK_SMOOTHING_S * servo_hz)).clamp(f64::MIN_POSITIVE, 1.0),
            jerk_stages: [0.0; 2],
            sides: Ring::new(lag + 1),
            last_command: 0.0,
            previous_command: 0.0,
            commanded: false,
            peak: 0.0,
            // Threshold 0: `observe` passes only drives beyond the growing threshold.
            side: SideTracker::new(0.0),
            motion: SideTracker::new(0.0),
            motion_peak: 0.0,
            drive: Drive::Auto,
            threshold: None,
        }
    }

    /// The tracker of a replay that knows the whole run: `drive` sets the side, which
    /// changes when it passes 5 % of `drive_peak` (its largest magnitude over the run).
    pub fn offline(servo_hz: f64, lag_s: f64, drive: Drive, drive_peak: f64) -> Self {
        let threshold = SIDE_FRACTION * drive_peak;
        OperatingTracker {
            drive,
            threshold: Some(threshold),
            side: SideTracker::new(threshold),
            ..OperatingTracker::new(servo_hz, lag_s)
        }
    }

    /// The command for this cycle's estimate: the volts applied in the previous cycle.
    #[inline]
    pub fn command(&self) -> f64 {
        self.last_command
    }

    /// The acceleration for this cycle's estimate, counts/s².
    #[inline]
    pub fn acceleration(&self) -> f64 {
        let w = self.window;
        let dv = self.velocities.back(0) - self.velocities.back(w);
        dv * self.servo_hz / w as f64
    }

    /// The jerk for this cycle's estimate, counts/s³: the change of
    /// [`acceleration`](Self::acceleration) over the last 4 ms, low-passed twice (15 ms);
    /// 0 until the tracker has that history.
    #[inline]
    pub fn jerk(&self) -> f64 {
        self.jerk_stages[1]
    }

    /// Feeds the jerk's low-passes with the newest acceleration difference.
    fn update_jerk(&mut self) {
        let w = self.jerk_window;
        // The first accelerations difference a velocity against the zeros before it.
        if self.velocities.pushed <= self.window + w {
            return;
        }
        let raw =
            (self.accelerations.back(0) - self.accelerations.back(w)) * self.servo_hz / w as f64;
        // A non-finite velocity would stay in the low-passes for ever: it is left out.
        if raw.is_finite() {
            let g = self.jerk_gain;
            self.jerk_stages[0] += g * (raw - self.jerk_stages[0]);
            self.jerk_stages[1] += g * (self.jerk_stages[0] - self.jerk_stages[1]);
        }
    }

    /// The side of the play for this cycle's estimate: +1, -1, or 0 before any drive.
    #[inline]
    pub fn side(&self) -> f64 {
        self.sides.back(self.lag)
    }

    /// Which way the shaft last moved (the velocity estimate's sign beyond 5 % of its
    /// largest so far): the side of play that follows the motion. +1, -1, or 0.
    #[inline]
    pub fn motion_side(&self) -> f64 {
        self.motion.side()
    }

    /// The command's change over the last cycle, V/s.
    #[inline]
    pub fn command_rate(&self) -> f64 {
        (self.last_command - self.previous_command) * self.servo_hz
    }

    /// Records this cycle: its velocity estimate and the volts applied.
    #[inline]
    pub fn observe(&mut self, velocity: f64, command: f64) {
        self.velocities.push(velocity);
        self.accelerations.push(self.acceleration());
        self.update_jerk();
        self.previous_command = self.last_command;
        self.last_command = command;
        if velocity.is_finite() {
            self.motion_peak = self.motion_peak.max(velocity.abs());
            if velocity.abs() > SIDE_FRACTION * self.motion_peak {
                self.motion.update(velocity);
            }
        }
        let drive = match self.drive {
            Drive::Auto => self.auto_drive(velocity, command),
            Drive::Command => command,
            Drive::Velocity => velocity,
        };
        if self.threshold.is_some() {
            self.side.update(drive);
        } else if drive.is_finite() {
            self.peak = self.peak.max(drive.abs());
            if drive.abs() > SIDE_FRACTION * self.peak {
                self.side.update(drive);
            }
        }
        self.sides.push(self.side.side());
    }

    /// The velocity until the first non-zero command, the command from then on.
    fn auto_drive(&mut self, velocity: f64, command: f64) -> f64 {
        if command != 0.0 && !self.commanded {
            // From now on the command drives the play: its scale is not the velocity's.
            self.commanded = true;
            self.peak = 0.0;
            self.side = SideTracker::new(0.0);
        }
        if self.commanded {
            command
        } else {
            velocity
        }
    }

    /// Forgets the history (after a reconnect the estimator starts over too).
    pub fn reset(&mut self) {
        self.velocities.clear();
        self.accelerations.clear();
        self.jerk_stages = [0.0; 2];
        self.sides.clear();
        self.last_command = 0.0;
        self.previous_command = 0.0;
        self.commanded = false;
        self.peak = 0.0;
        self.motion = SideTracker::new(0.0);
        self.motion_peak = 0.0;
        self.side = SideTracker::new(self.threshold.unwrap_or(0.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acceleration_is_the_velocity_change_over_four_ms() {
        let mut t = OperatingTracker::new(1000.0, 0.0);
        // 500 counts/s² : +0.5 counts/s per 1 ms cycle.
        for k in 0..10 {
            t.observe(100.0 + 0.5 * k as f64, 0.0);
        }
        assert!((t.acceleration() - 500.0).abs() < 1e-9);
        assert_eq!(t.command(), 0.0);
    }

    /// Under a constant jerk the low-passed jerk settles on it; reset forgets it, and a
    /// non-finite velocity does not stick in it.
    #[test]
    fn jerk_is_the_smoothed_rate_of_the_acceleration() {
        let mut t = OperatingTracker::new(1000.0, 0.0);
        // v = j t² / 2: a jerk j of 1e5 counts/s³.
        let v = |k: usize| 0.5 * 1e5 * (k as f64 * 1e-3).powi(2);
        // Two 4-cycle windows of velocities before the first difference of accelerations.
        for k in 0..8 {
            t.observe(v(k), 0.0);
            assert_eq!(t.jerk(), 0.0, "cycle {k}: not enough history");
        }
        for k in 8..400 {
            t.observe(v(k), 0.0);
        }
        assert!((t.jerk() - 1e5).abs() < 1e-6 * 1e5, "{}", t.jerk());
        t.observe(f64::NAN, 0.0);
        t.observe(v(401), 0.0);
        assert!(t.jerk().is_finite());
        t.reset();
        assert_eq!(t.jerk(), 0.0);
    }

    #[test]
    fn command_is_the_previous_cycles_and_drives_the_side() {
        let mut t = OperatingTracker::new(1000.0, 0.0);
        t.observe(50.0, 0.0);
        assert_eq!(t.side(), 1.0, "velocity drives before any command");
        t.observe(50.0, -2.0);
        assert_eq!(t.command(), -2.0);
        assert_eq!(t.side(), -1.0);
        // Below 5 % of the largest command the side holds.
        t.observe(50.0, 0.05);
        assert_eq!(t.side(), -1.0);
        t.observe(50.0, 0.5);
        assert_eq!(t.side(), 1.0);
    }

    #[test]
    fn the_side_lags_by_backlash_lag() {
        let mut t = OperatingTracker::new(1000.0, 0.003);
        t.observe(0.0, 1.0);
        for _ in 0..3 {
            t.observe(0.0, -1.0);
        }
        assert_eq!(t.side(), 1.0, "3 ms later: still the old side");
        t.observe(0.0, -1.0);
        assert_eq!(t.side(), -1.0);
        t.reset();
        assert_eq!((t.command(), t.acceleration(), t.side()), (0.0, 0.0, 0.0));
    }

    #[test]
    fn offline_tracker_uses_the_given_drive_and_threshold() {
        let mut t = OperatingTracker::offline(1000.0, 0.0, Drive::Command, 2.0);
        t.observe(50.0, 0.0);
        assert_eq!(t.side(), 0.0, "the velocity never drives it");
        t.observe(50.0, 0.05);
        assert_eq!(t.side(), 0.0, "below 5 % of the run's peak");
        t.observe(50.0, -0.2);
        assert_eq!(t.side(), -1.0);
        let mut v = OperatingTracker::offline(1000.0, 0.0, Drive::Velocity, 100.0);
        v.observe(6.0, -3.0);
        assert_eq!(v.side(), 1.0);
    }
}
