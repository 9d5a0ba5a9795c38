//! How fast a world can make its encoders tick: an upper bound of the transition rate, derived
//! from the scenario before anything runs, with the key responsible. A world beyond what the
//! simulated counter follows would make every cycle generate an unbounded number of edges;
//! the checks refuse it by this bound, and [`MAX_EDGE_RATE_HZ`] caps the simulator itself.

use std::f64::consts::TAU;

use super::config::{EncodersConfig, PlantConfig, PlantKind};
use super::profile::ProfileConfig;

/// The fastest transition rate the simulated counter follows, per channel: one transition per
/// tick of the MicroGiant's 20 MHz stamp clock (two within one tick cannot be told apart).
/// Beyond it the simulator loses transitions as a real counter does: it hands the device one
/// transition carrying the count it jumped to, so the work per step stays bounded.
pub const MAX_EDGE_RATE_HZ: f64 = 20e6;

/// An upper bound of a world's transition rate, and the scenario key that makes it.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeRate {
    /// Transitions per second on the fastest channel, at most.
    pub per_second: f64,
    /// The largest contribution's key (e.g. `plant.profile.velocity`).
    pub key: String,
    /// The fastest channel's key (`encoders.ch1` or `encoders.ch2`).
    pub channel: &'static str,
}

/// The largest transition rate `plant` can give `encoders` within `horizon_s` seconds of
/// true time (a constant acceleration, or a motor without viscous friction, keeps speeding
/// up; the bound holds for that long). A dynamics world counts its initial velocity only
/// (the DAC's share is capped while it runs). `None` when a term is not finite (the world's own
/// checks refuse it).
pub fn max_edge_rate(
    plant: &PlantConfig,
    encoders: &EncodersConfig,
    horizon_s: f64,
) -> Option<EdgeRate> {
    let (speed, key) = speed_bound(plant, horizon_s)?;
    let mut best: Option<EdgeRate> = None;
    let channels = [("encoders.ch1", Some(&encoders.ch1)), ("encoders.ch2", encoders.ch2.as_ref())];
    for (channel, cfg) in channels {
        let Some(cfg) = cfg else { continue };
        let counts_per_rad = f64::from(cfg.counts_per_rev()) * cfg.ratio.abs() / TAU;
        let per_second = speed * counts_per_rad;
        if best.as_ref().is_none_or(|b| per_second > b.per_second) {
            best = Some(EdgeRate { per_second, key: key.clone(), channel });
        }
    }
    best.filter(|b| b.per_second.is_finite())
}

/// The largest shaft speed within `horizon_s`, rad/s, and the key of its largest term.
fn speed_bound(plant: &PlantConfig, horizon_s: f64) -> Option<(f64, String)> {
    let terms = match (plant.kind, &plant.profile, &plant.motor) {
        (PlantKind::Profile, Some(p), _) => profile_terms(p, horizon_s),
        (PlantKind::Dynamics, _, Some(_)) => dynamics_terms(plant),
        _ => Vec::new(),
    };
    let total: f64 = terms.iter().map(|(_, v)| v.abs()).sum();
    if !total.is_finite() {
        return None;
    }
    let key = terms
        .iter()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map_or_else(|| "plant".to_string(), |(k, _)| k.clone());
    Some((total, key))
}

/// Each term of a profile's speed bound: base velocity, ramp, segments, sines, chirp.
fn profile_terms(p: &ProfileConfig, horizon_s: f64) -> Vec<(String, f64)> {
    let key = |k: &str| format!("plant.profile.{k}");
    let mut terms =
        vec![(key("velocity"), p.velocity), (key("acceleration"), p.acceleration * horizon_s)];
    let mut v = 0.0_f64;
    let mut fastest = (key("segments"), 0.0_f64);
    for (i, s) in p.segments.iter().enumerate() {
        let v0 = s.v_start.unwrap_or(v);
        let v1 = s.v_end.unwrap_or(v0);
        for (name, value) in [("v_start", v0), ("v_end", v1)] {
            if value.abs() > fastest.1.abs() || value.is_nan() {
                fastest = (key(&format!("segments.{i}.{name}")), value);
            }
        }
        v = v1;
    }
    terms.push(fastest);
    for (i, s) in p.sine.iter().enumerate() {
        let omega = TAU * s.frequency;
        let speed = match (s.amplitude, s.velocity_amplitude) {
            (Some(a), _) => a * omega,
            (None, Some(va)) => va,
            (None, None) => 0.0,
        };
        terms.push((key(&format!("sine.{i}")), speed));
    }
    if let Some(c) = &p.chirp {
        let f = c.f_start.abs().max(c.f_end.abs());
        terms.push((key("chirp"), c.amplitude * TAU * f));
    }
    terms
}

/// A dynamics world's speed bound from the scenario alone: its initial velocity. What the
/// DAC adds depends on the controller, so it is bounded while running instead: beyond
/// [`MAX_EDGE_RATE_HZ`] the simulator jumps the count (see [`World::overspeed`]).
///
/// [`World::overspeed`]: super::World::overspeed
fn dynamics_terms(plant: &PlantConfig) -> Vec<(String, f64)> {
    vec![("plant.initial_velocity".to_string(), plant.initial_velocity)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{EncoderConfig, Mount};

    fn encoders(lines: u32) -> EncodersConfig {
        EncodersConfig {
            ch1: EncoderConfig::ideal(lines, Mount::Motor),
            ch2: Some(EncoderConfig::ideal(lines * 50, Mount::Motor)),
        }
    }

    #[test]
    fn a_profile_bound_sums_its_terms_and_names_the_largest() {
        let plant = PlantConfig::profile(crate::world::profile::cruise_with_ripple());
        let rate = max_edge_rate(&plant, &encoders(100), 1.0).unwrap();
        // 110 rad/s on the 5000-line reference: 20000 counts per revolution.
        assert!((rate.per_second - 110.0 * 20_000.0 / TAU).abs() < 1e-6);
        assert_eq!(rate.key, "plant.profile.velocity");
        assert_eq!(rate.channel, "encoders.ch2");
    }

    #[test]
    fn a_ramp_is_bounded_over_the_horizon() {
        let plant = PlantConfig::profile(ProfileConfig {
            velocity: 1.0,
            acceleration: 2.0,
            ..ProfileConfig::default()
        });
        let (speed, key) = speed_bound(&plant, 10.0).unwrap();
        assert_eq!(speed, 21.0);
        assert_eq!(key, "plant.profile.acceleration");
    }

    #[test]
    fn a_dynamics_world_is_bounded_by_its_initial_velocity() {
        let mut plant = PlantConfig::profile(ProfileConfig::default());
        plant.kind = PlantKind::Dynamics;
        plant.profile = None;
        plant.initial_velocity = -50.0;
        plant.motor = Some(crate::world::MotorConfig {
            amplifier_gain: 1.0,
            current_limit: None,
            torque_constant: 0.05,
            inertia: 1e-5,
            viscous: 0.0,
            coulomb: 0.0,
            coulomb_velocity: 0.01,
            cogging: None,
        });
        assert_eq!(speed_bound(&plant, 3600.0), Some((50.0, "plant.initial_velocity".to_string())));
    }
}
