//! A minimal [`Plant`] for tests and defaults: a fixed list of edges, or constant velocities.

use crate::plant::{Edge, Plant};
use crate::register_map::CHANNELS;

/// A [`ScriptedPlant`] script that cannot be played.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScriptError {
    /// An edge's time is not finite, negative, or earlier than the edge before it.
    #[error("scripted edge {index}: time {time_s} s is not finite, negative or out of order")]
    EdgeTime {
        /// Position of the edge in the list.
        index: usize,
        /// Its time.
        time_s: f64,
    },
    /// An edge names a channel other than 0 or 1.
    #[error("scripted edge {index}: channel {channel} does not exist (0 or 1)")]
    EdgeChannel {
        /// Position of the edge in the list.
        index: usize,
        /// Its channel.
        channel: u8,
    },
    /// A velocity is not finite.
    #[error("constant velocity of channel {channel} is not finite: {velocity}")]
    Velocity {
        /// Channel index.
        channel: usize,
        /// The velocity given, counts/s.
        velocity: f64,
    },
}

#[derive(Clone, Debug)]
enum Script {
    Edges { edges: Vec<Edge>, next: usize },
    Velocity { counts_per_s: [f64; CHANNELS], emitted: [u64; CHANNELS] },
}

/// A plant that ignores the DAC and plays a script: either a given list of edges, or each
/// channel turning at a constant velocity from count 0 at time 0.
///
/// At constant velocity `v` counts/s, a channel's position is `v·t` and, by the recording
/// convention (count `c` is the cell centred on `c`), its `k`-th transition (k = 0, 1, ...)
/// is at `t = (k + 0.5) / |v|` into count `±(k + 1)`.
#[derive(Clone, Debug)]
pub struct ScriptedPlant {
    script: Script,
    time_s: f64,
    counts: [i64; CHANNELS],
}

impl ScriptedPlant {
    /// A plant that emits exactly `edges` (in non-decreasing time order, channels 0 or 1).
    pub fn from_edges(edges: Vec<Edge>) -> Result<Self, ScriptError> {
        let mut previous = 0.0;
        for (index, e) in edges.iter().enumerate() {
            if !(e.time_s.is_finite() && e.time_s >= previous) {
                return Err(ScriptError::EdgeTime { index, time_s: e.time_s });
            }
            if usize::from(e.channel) >= CHANNELS {
                return Err(ScriptError::EdgeChannel { index, channel: e.channel });
            }
            previous = e.time_s;
        }
        let script = Script::Edges { edges, next: 0 };
        Ok(ScriptedPlant { script, time_s: 0.0, counts: [0; CHANNELS] })
    }

    /// A plant whose channels turn at constant velocities, counts/s (negative: down).
    pub fn constant_velocity(counts_per_s: [f64; CHANNELS]) -> Result<Self, ScriptError> {
        for (channel, &velocity) in counts_per_s.iter().enumerate() {
            if !velocity.is_finite() {
                return Err(ScriptError::Velocity { channel, velocity });
            }
        }
        let script = Script::Velocity { counts_per_s, emitted: [0; CHANNELS] };
        Ok(ScriptedPlant { script, time_s: 0.0, counts: [0; CHANNELS] })
    }

    fn emit(&mut self, edge: Edge, sink: &mut dyn FnMut(Edge)) {
        self.counts[usize::from(edge.channel)] = edge.count;
        sink(edge);
    }

    fn advance_edges(&mut self, t_end_s: f64, sink: &mut dyn FnMut(Edge)) {
        loop {
            let Script::Edges { edges, next } = &mut self.script else {
                return;
            };
            let Some(&edge) = edges.get(*next).filter(|e| e.time_s <= t_end_s) else {
                return;
            };
            *next += 1;
            self.emit(edge, sink);
        }
    }

    fn advance_velocity(&mut self, t_end_s: f64, sink: &mut dyn FnMut(Edge)) {
        loop {
            let Script::Velocity { counts_per_s, emitted } = &mut self.script else {
                return;
            };
            let next_time = |ch: usize| {
                let speed = counts_per_s[ch].abs();
                if speed > 0.0 {
                    (emitted[ch] as f64 + 0.5) / speed
                } else {
                    f64::INFINITY
                }
            };
            let (t0, t1) = (next_time(0), next_time(1));
            let ch = if t1 < t0 { 1 } else { 0 };
            let time_s = t0.min(t1);
            if time_s > t_end_s {
                return;
            }
            emitted[ch] += 1;
            let magnitude = emitted[ch] as i64;
            let count = if counts_per_s[ch] < 0.0 { -magnitude } else { magnitude };
            self.emit(Edge { channel: ch as u8, time_s, count }, sink);
        }
    }
}

impl Plant for ScriptedPlant {
    fn advance(&mut self, t_end_s: f64, _dac_volts: f64, sink: &mut dyn FnMut(Edge)) {
        if t_end_s <= self.time_s {
            return;
        }
        match self.script {
            Script::Edges { .. } => self.advance_edges(t_end_s, sink),
            Script::Velocity { .. } => self.advance_velocity(t_end_s, sink),
        }
        self.time_s = t_end_s;
    }

    fn time_s(&self) -> f64 {
        self.time_s
    }

    fn truth_counts(&self) -> [f64; CHANNELS] {
        match &self.script {
            Script::Velocity { counts_per_s, .. } => counts_per_s.map(|v| v * self.time_s),
            Script::Edges { .. } => self.counts.map(|c| c as f64),
        }
    }

    fn counts(&self) -> [i64; CHANNELS] {
        self.counts
    }
}
