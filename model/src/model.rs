//! The model file: effects and their parameters (`lab/MODEL.md` documents every key).
//!
//! Every effect predicts a *residual*: the measured channel-1 transition position minus the
//! reference position at the same time, in channel-1 counts. The estimator corrections are
//! the negated predictions.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{read_text, write_text};
use crate::locate::{line_at, line_of};
use crate::plausible::{check, Limits};
use crate::{CorrectionTerms, DrivenLoad, Effect, ModelError};

/// The `format` string of model files.
pub const MODEL_FORMAT: &str = "stamp-lab-model/1";

fn format_default() -> String {
    MODEL_FORMAT.to_string()
}

/// A model of the encoder and the shaft. `Model::default()` is the ideal model: a perfect
/// encoder on a rigid shaft.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Always [`MODEL_FORMAT`].
    #[serde(default = "format_default")]
    pub format: String,
    /// Channel-1 counts per revolution the model was fitted for (absent: any).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub counts_per_rev: Option<u32>,
    /// Constant offset of the reference found by the last fit, counts (the counters'
    /// arbitrary alignment: refitted on every recording, never corrected for).
    #[serde(default)]
    pub reference_offset: f64,
    /// `[eccentricity]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity: Option<Eccentricity>,
    /// `[quadrature_phase]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quadrature_phase: Option<QuadraturePhase>,
    /// `[line_errors]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line_errors: Option<LineErrors>,
    /// `[delay]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<Delay>,
    /// `[torsion]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsion: Option<Torsion>,
    /// `[backlash]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash: Option<Backlash>,
    /// `[clock_drift]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clock_drift: Option<ClockDrift>,
    /// `[hysteresis]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<Hysteresis>,
    /// `[inertial_torsion]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertial_torsion: Option<InertialTorsion>,
    /// `[viscous_torsion]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_torsion: Option<ViscousTorsion>,
    /// `[scale]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<Scale>,
    /// `[drift]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift: Option<Drift>,
    /// `[driven_load]`: simulated from the motor's motion, not a per-transition term (its
    /// residual is the twist of [`DrivenLoad`]'s state; `stamp-lab` applies it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driven_load: Option<DrivenLoad>,
}

/// Residual `gap / 2 · motion_side`, `motion_side` ±1 the sign of the last reference
/// velocity beyond 5 % of its largest: play whose side follows the motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hysteresis {
    /// Counts (negative when the encoder trails the reference in the direction of motion).
    pub gap: f64,
}

/// Residual `counts_per_acceleration · a`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertialTorsion {
    /// Counts per count/s² of the reference's acceleration.
    pub counts_per_acceleration: f64,
}

/// Residual `counts_per_velocity · v`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscousTorsion {
    /// Counts per count/s of the reference's velocity.
    pub counts_per_velocity: f64,
}

/// Residual `error · x`, `x` the reference position in channel-1 counts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scale {
    /// Fraction (1e-3: channel 1 reads 0.1 % more than the reference), |error| < 0.5.
    pub error: f64,
}

/// Residual `offset_per_s · t - v · t · delay_per_s`, `t` seconds from the start of the
/// recording.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drift {
    /// Counts per second.
    #[serde(default)]
    pub offset_per_s: f64,
    /// Seconds of delay per second.
    #[serde(default)]
    pub delay_per_s: f64,
}

/// The operating condition at one transition, as the dynamic residual needs it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Conditions {
    /// Reference velocity, counts/s.
    pub velocity: f64,
    /// Command, V.
    pub command: f64,
    /// Reference acceleration, counts/s².
    pub acceleration: f64,
    /// Side of the play that follows the torque, ±1.
    pub side: f64,
    /// Side of the play that follows the motion, ±1.
    pub motion_side: f64,
    /// Reference position, channel-1 counts.
    pub position: f64,
    /// Seconds from the start of the recording.
    pub t: f64,
}

/// Residual `amplitude · sin(2π (e - 0.5) / counts_per_rev + phase)` at edge `e`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Eccentricity {
    /// Counts, ≥ 0.
    pub amplitude: f64,
    /// Radians, at channel-1 count 0.
    pub phase: f64,
}

/// Residual `offsets[e mod 4]` at edge `e` (the edge into count `e` when counting up).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadraturePhase {
    /// Counts; they sum to zero.
    pub offsets: [f64; 4],
}

/// Residual `offsets[e mod counts_per_rev]` at edge `e`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineErrors {
    /// Counts, one per transition over a revolution; they sum to zero.
    pub offsets: Vec<f64>,
}

/// Residual `-velocity · seconds`: the stamps lag the reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Delay {
    /// Seconds (positive: the stamps are late).
    pub seconds: f64,
}

/// Residual `counts_per_volt · u + counts_per_acceleration · a + counts_per_velocity · v`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Torsion {
    /// Counts per volt of command.
    #[serde(default)]
    pub counts_per_volt: f64,
    /// Counts per count/s² of the reference's acceleration.
    #[serde(default)]
    pub counts_per_acceleration: f64,
    /// Counts per count/s of the reference's velocity (twist from the load's viscous
    /// friction and the shaft's damping).
    #[serde(default)]
    pub counts_per_velocity: f64,
}

/// Residual `gap / 2 · side`, `side` ±1 the sign of the command `lag_s` earlier (or, without
/// one, of the velocity): the time the motor takes to cross the gap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Backlash {
    /// Counts (negative when the encoder trails the reference on the driving side).
    pub gap: f64,
    /// Seconds from a change of sign of the drive to the change of side, ≥ 0.
    #[serde(default)]
    pub lag_s: f64,
}

/// The stamp clock runs `ppm` parts per million fast.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClockDrift {
    /// Parts per million, positive when the clock runs fast.
    pub ppm: f64,
}

impl Default for Model {
    fn default() -> Self {
        Model {
            format: format_default(),
            counts_per_rev: None,
            reference_offset: 0.0,
            eccentricity: None,
            quadrature_phase: None,
            line_errors: None,
            delay: None,
            torsion: None,
            backlash: None,
            clock_drift: None,
            hysteresis: None,
            inertial_torsion: None,
            viscous_torsion: None,
            scale: None,
            drift: None,
            driven_load: None,
        }
    }
}

impl Model {
    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let text = read_text(path)?;
        Model::parse(&text, path)
    }

    /// Parses and checks model TOML `text`; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Model, ModelError> {
        let model = Model::from_toml(text, path)?;
        let own = model.counts_per_rev;
        model.checked(text, path, Limits::new(own, None))
    }

    /// The model in `text`, its values not yet checked.
    fn from_toml(text: &str, path: &Path) -> Result<Model, ModelError> {
        toml::from_str(text).map_err(|e| ModelError::Parse {
            path: path.to_path_buf(),
            line: e.span().map_or(0, |s| line_at(text, s.start)),
            message: crate::error::excerpt(e.message().trim_end()),
        })
    }

    /// The model if every value is within `limits`; else the first that is not, located.
    fn checked(self, text: &str, path: &Path, limits: Limits) -> Result<Model, ModelError> {
        check(&self, &limits).map_err(|(key, reason)| ModelError::Invalid {
            path: path.to_path_buf(),
            line: line_of(text, &key),
            key,
            reason,
        })?;
        Ok(self)
    }

    /// Writes the model file.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        write_text(path, &self.to_toml())
    }

    /// The model as TOML text.
    pub fn to_toml(&self) -> String {
        let mut s = String::from("# stamp-lab model: see lab/MODEL.md for every key\n");
        s.push_str(&toml::to_string(self).unwrap_or_default());
        s
    }

    /// The effects the model holds.
    pub fn effects(&self) -> Vec<Effect> {
        Effect::ALL.into_iter().filter(|e| self.has(*e)).collect()
    }

    /// Whether the model holds `effect`.
    pub fn has(&self, effect: Effect) -> bool {
        match effect {
            Effect::Eccentricity => self.eccentricity.is_some(),
            Effect::QuadraturePhase => self.quadrature_phase.is_some(),
            Effect::LineErrors => self.line_errors.is_some(),
            Effect::Delay => self.delay.is_some(),
            Effect::Torsion => self.torsion.is_some(),
            Effect::Backlash => self.backlash.is_some(),
            Effect::ClockDrift => self.clock_drift.is_some(),
            Effect::Hysteresis => self.hysteresis.is_some(),
            Effect::InertialTorsion => self.inertial_torsion.is_some(),
            Effect::ViscousTorsion => self.viscous_torsion.is_some(),
            Effect::Scale => self.scale.is_some(),
            Effect::Drift => self.drift.is_some(),
            Effect::DrivenLoad => self.driven_load.is_some(),
        }
    }

    /// The parameters of `effect` as JSON (`null` when absent).
    pub fn params_json(&self, effect: Effect) -> serde_json::Value {
        let v = match effect {
            Effect::Eccentricity => serde_json::to_value(self.eccentricity),
            Effect::QuadraturePhase => serde_json::to_value(self.quadrature_phase),
            Effect::LineErrors => serde_json::to_value(&self.line_errors),
            Effect::Delay => serde_json::to_value(self.delay),
            Effect::Torsion => serde_json::to_value(self.torsion),
            Effect::Backlash => serde_json::to_value(self.backlash),
            Effect::ClockDrift => serde_json::to_value(self.clock_drift),
            Effect::Hysteresis => serde_json::to_value(self.hysteresis),
            Effect::InertialTorsion => serde_json::to_value(self.inertial_torsion),
            Effect::ViscousTorsion => serde_json::to_value(self.viscous_torsion),
            Effect::Scale => serde_json::to_value(self.scale),
            Effect::Drift => serde_json::to_value(self.drift),
            Effect::DrivenLoad => serde_json::to_value(self.driven_load),
        };
        v.unwrap_or(serde_json::Value::Null)
    }

    /// Reads and checks a model file for an encoder of `counts_per_rev` counts per
    /// revolution sampled at `servo_hz`; `encoder` names where that resolution comes from,
    /// for the error ("the recording", "the estimated encoder (ch1.counts_per_rev)"). The
    /// one loader of the daemon and stamp-lab: every parameter must lie in its plausible
    /// range for this encoder and rate (the crate's front page lists them), and every error
    /// names the file, the line and the key.
    pub fn load_for(
        path: &Path,
        counts_per_rev: u32,
        servo_hz: f64,
        encoder: &str,
    ) -> Result<Model, ModelError> {
        let text = read_text(path)?;
        let model = Model::from_toml(&text, path)?;
        let limits = Limits::new(Some(counts_per_rev), Some(servo_hz));
        let model = model.checked(&text, path, limits)?;
        model.check_resolution(counts_per_rev, encoder).map_err(|(key, reason)| {
            ModelError::Invalid {
                path: path.to_path_buf(),
                line: line_of(&text, key),
                key: key.to_string(),
                reason,
            }
        })?;
        Ok(model)
    }

    /// Checks the model against a recording's channel-1 resolution.
    pub fn check_counts_per_rev(&self, counts_per_rev: u32) -> Result<(), ModelError> {
        self.check_resolution(counts_per_rev, "the recording").map_err(|(key, reason)| {
            ModelError::Invalid { path: PathBuf::new(), line: 0, key: key.to_string(), reason }
        })
    }

    /// The key and the reason when the model is not for `counts_per_rev` counts.
    fn check_resolution(
        &self,
        counts_per_rev: u32,
        encoder: &str,
    ) -> Result<(), (&'static str, String)> {
        if let Some(c) = self.counts_per_rev.filter(|c| *c != counts_per_rev) {
            return Err((
                "counts_per_rev",
                format!(
                    "the model is for {c} counts per revolution, {encoder} has {counts_per_rev}"
                ),
            ));
        }
        if let Some(t) =
            self.line_errors.as_ref().filter(|t| t.offsets.len() != counts_per_rev as usize)
        {
            return Err((
                "line_errors.offsets",
                format!(
                    "has {} entries, {encoder} has {counts_per_rev} counts per revolution",
                    t.offsets.len()
                ),
            ));
        }
        Ok(())
    }

    /// The static residual at edge `e` (between counts `e - 1` and `e`): eccentricity,
    /// quadrature and line errors, without the reference offset.
    pub fn edge_residual(&self, edge: i64, counts_per_rev: u32) -> f64 {
        let cpr = i64::from(counts_per_rev.max(1));
        let mut r = 0.0;
        if let Some(e) = &self.eccentricity {
            let theta = angle(edge, counts_per_rev);
            r += e.amplitude * (theta + e.phase).sin();
        }
        if let Some(q) = &self.quadrature_phase {
            r += q.offsets[edge.rem_euclid(4) as usize];
        }
        if let Some(t) = &self.line_errors {
            if let Some(v) = t.offsets.get(edge.rem_euclid(cpr) as usize) {
                r += v;
            }
        }
        r
    }

    /// The residual that depends on the operating condition at one transition: delay,
    /// torsion and play.
    pub fn dynamic_residual(
        &self,
        velocity: f64,
        command: f64,
        acceleration: f64,
        side: f64,
    ) -> f64 {
        let mut r = 0.0;
        if let Some(d) = &self.delay {
            r -= velocity * d.seconds;
        }
        if let Some(t) = &self.torsion {
            r += t.counts_per_volt * command
                + t.counts_per_acceleration * acceleration
                + t.counts_per_velocity * velocity;
        }
        if let Some(b) = &self.backlash {
            r += 0.5 * b.gap * side;
        }
        r
    }

    /// The whole residual that depends on the operating condition at one transition: that of
    /// [`dynamic_residual`](Self::dynamic_residual) and of the play that follows the motion,
    /// the torsion variants, the scale and the drift.
    pub fn conditional_residual(&self, c: &Conditions) -> f64 {
        let mut r = self.dynamic_residual(c.velocity, c.command, c.acceleration, c.side);
        if let Some(h) = &self.hysteresis {
            r += 0.5 * h.gap * c.motion_side;
        }
        if let Some(t) = &self.inertial_torsion {
            r += t.counts_per_acceleration * c.acceleration;
        }
        if let Some(t) = &self.viscous_torsion {
            r += t.counts_per_velocity * c.velocity;
        }
        if let Some(s) = &self.scale {
            r += s.error * c.position;
        }
        if let Some(d) = &self.drift {
            r += d.offset_per_s * c.t - c.velocity * c.t * d.delay_per_s;
        }
        r
    }

    /// The corrections for channel 1 of `counts_per_rev` counts, for the estimator: every
    /// prediction negated (the reference offset is not corrected: it is the counters'
    /// alignment).
    pub fn correction_terms(&self, counts_per_rev: u32) -> Result<CorrectionTerms, ModelError> {
        self.check_counts_per_rev(counts_per_rev)?;
        if counts_per_rev == 0 || counts_per_rev > crate::MAX_COUNTS_PER_REV {
            return Err(ModelError::Invalid {
                path: PathBuf::new(),
                line: 0,
                key: "counts_per_rev".into(),
                reason: format!(
                    "{counts_per_rev} counts per revolution is outside 1..={}",
                    crate::MAX_COUNTS_PER_REV
                ),
            });
        }
        Ok(CorrectionTerms {
            counts_per_rev,
            edges: (0..i64::from(counts_per_rev))
                .map(|e| -self.edge_residual(e, counts_per_rev))
                .collect(),
            // A twist proportional to the velocity is corrected as a (negative) delay: the
            // estimate moves by velocity × (delay - counts_per_velocity).
            delay_s: self.delay.map_or(0.0, |d| d.seconds)
                - self.torsion.map_or(0.0, |t| t.counts_per_velocity)
                - self.viscous_torsion.map_or(0.0, |t| t.counts_per_velocity),
            per_volt: self.torsion.map_or(0.0, |t| -t.counts_per_volt),
            per_acceleration: -self.torsion.map_or(0.0, |t| t.counts_per_acceleration)
                - self.inertial_torsion.map_or(0.0, |t| t.counts_per_acceleration),
            half_gap: self.backlash.map_or(0.0, |b| -0.5 * b.gap),
            half_gap_motion: self.hysteresis.map_or(0.0, |h| -0.5 * h.gap),
            scale: self.scale.map_or(0.0, |s| -s.error),
            drift_ppm: self.clock_drift.map_or(0.0, |d| d.ppm),
            drift_offset_per_s: self.drift.map_or(0.0, |d| d.offset_per_s),
            drift_delay_per_s: self.drift.map_or(0.0, |d| d.delay_per_s),
        })
    }

    /// The model without `effect`.
    pub fn without(&self, effect: Effect) -> Model {
        let mut m = self.clone();
        match effect {
            Effect::Eccentricity => m.eccentricity = None,
            Effect::QuadraturePhase => m.quadrature_phase = None,
            Effect::LineErrors => m.line_errors = None,
            Effect::Delay => m.delay = None,
            Effect::Torsion => m.torsion = None,
            Effect::Backlash => m.backlash = None,
            Effect::ClockDrift => m.clock_drift = None,
            Effect::Hysteresis => m.hysteresis = None,
            Effect::InertialTorsion => m.inertial_torsion = None,
            Effect::ViscousTorsion => m.viscous_torsion = None,
            Effect::Scale => m.scale = None,
            Effect::Drift => m.drift = None,
            Effect::DrivenLoad => m.driven_load = None,
        }
        m
    }
}

/// The angle of edge `e` over a revolution, radians: `2π (e - 0.5) / counts_per_rev`.
pub fn angle(edge: i64, counts_per_rev: u32) -> f64 {
    let cpr = i64::from(counts_per_rev.max(1));
    let k = edge.rem_euclid(cpr) as f64;
    std::f64::consts::TAU * (k - 0.5) / cpr as f64
}
