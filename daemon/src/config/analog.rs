//! `[analog]`: the analog sin/cos encoder, and its checks.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use microgiant::ADC_MAX;

use super::Config;

/// `[analog]`: an analog sin/cos encoder on the estimated channel, read by ADC inputs 1
/// (`a`) and 2 (`b`) and interpolated between its lines each cycle (the second seed thesis).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalogSection {
    /// Run the interpolator (and read the ADCs each cycle).
    pub enabled: bool,
    /// ADC code of each signal's zero, `[a, b]`.
    pub center: [f64; 2],
    /// Amplitude of each signal, ADC codes.
    pub amplitude: [f64; 2],
    /// The counter's value mod 4 while `(a, b)` is in the first quadrant, 0 to 3.
    pub first_quadrant_count: u8,
    /// Smallest normalised radius taken as a signal (below: flagged, no angle).
    pub min_radius: f64,
    /// A channel whose code stands still this many cycles is dead (0: only when it stands
    /// still while the counter moves two counts).
    pub stuck_samples: u32,
    /// Largest deviation of the normalised radius from 1, fraction (above: flagged).
    pub max_radius_error: f64,
    /// Largest distance, lines, between the analog position and the counter's quarter line
    /// (above 0.125, below 0.5).
    pub max_disagreement: f64,
    /// Calibration table from `stamp-lab calibrate-analog` (`[analog_calibration]`,
    /// `lab/ANALOG.md`); none: the rough position, flagged uncalibrated.
    pub calibration: Option<PathBuf>,
}

impl Default for AnalogSection {
    fn default() -> Self {
        let d = estimator::AnalogConfig::default();
        AnalogSection {
            enabled: false,
            center: d.center,
            amplitude: d.amplitude,
            first_quadrant_count: d.first_quadrant_count,
            min_radius: d.min_radius,
            stuck_samples: d.stuck_samples,
            max_radius_error: d.max_radius_error,
            max_disagreement: d.max_disagreement,
            calibration: None,
        }
    }
}

impl AnalogSection {
    /// The interpolator's configuration.
    pub fn interpolator_config(&self) -> estimator::AnalogConfig {
        estimator::AnalogConfig {
            center: self.center,
            amplitude: self.amplitude,
            first_quadrant_count: self.first_quadrant_count,
            adc_max: ADC_MAX,
            min_radius: self.min_radius,
            stuck_samples: self.stuck_samples,
            max_radius_error: self.max_radius_error,
            max_disagreement: self.max_disagreement,
        }
    }
}

impl Config {
    pub(super) fn check_analog(&self) -> Result<(), (&'static str, String)> {
        let a = &self.analog;
        if !a.enabled {
            return Ok(());
        }
        if !a.center.iter().all(|c| c.is_finite() && (0.0..=f64::from(ADC_MAX)).contains(c)) {
            return Err(("analog.center", format!("must lie in 0..={ADC_MAX} (ADC codes)")));
        }
        if !a.amplitude.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(("analog.amplitude", "must be positive (ADC codes)".into()));
        }
        if a.first_quadrant_count > 3 {
            return Err((
                "analog.first_quadrant_count",
                format!("{} is not 0, 1, 2 or 3", a.first_quadrant_count),
            ));
        }
        if !(a.min_radius.is_finite() && (0.0..1.0).contains(&a.min_radius)) {
            return Err((
                "analog.min_radius",
                "must be at least 0 and below 1 (fraction of the amplitude)".into(),
            ));
        }
        if !(a.max_radius_error.is_finite() && a.max_radius_error > 0.0) {
            return Err((
                "analog.max_radius_error",
                "must be positive (fraction of the amplitude)".into(),
            ));
        }
        if !(a.max_disagreement.is_finite()
            && a.max_disagreement > 0.125
            && a.max_disagreement < 0.5)
        {
            return Err((
                "analog.max_disagreement",
                "must lie between 0.125 and 0.5 lines (exclusive)".into(),
            ));
        }
        let (cpr, key) = self.estimated_counts_per_rev();
        if cpr % 4 != 0 {
            return Err((
                key,
                format!("{cpr} counts per revolution is not 4 per line (needed by [analog])"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn analog_key(a: AnalogSection) -> Option<&'static str> {
        let c = Config { analog: a, ..Config::default() };
        c.check_analog().err().map(|(key, _)| key)
    }

    #[test]
    fn a_disabled_section_is_not_checked() {
        let a = AnalogSection { amplitude: [-1.0, 0.0], ..AnalogSection::default() };
        assert_eq!(analog_key(a), None);
    }

    #[test]
    fn an_enabled_section_names_its_bad_key() {
        let on = AnalogSection { enabled: true, ..AnalogSection::default() };
        assert_eq!(analog_key(on.clone()), None);
        let cases = [
            (AnalogSection { center: [5000.0, 2048.0], ..on.clone() }, "analog.center"),
            (AnalogSection { amplitude: [0.0, 1000.0], ..on.clone() }, "analog.amplitude"),
            (
                AnalogSection { first_quadrant_count: 4, ..on.clone() },
                "analog.first_quadrant_count",
            ),
        ];
        for (a, key) in cases {
            assert_eq!(analog_key(a), Some(key));
        }
    }

    #[test]
    fn the_interpolator_gets_the_sections_values_and_the_devices_adc_limit() {
        let a = AnalogSection {
            center: [2000.0, 2100.0],
            first_quadrant_count: 2,
            ..AnalogSection::default()
        };
        let c = a.interpolator_config();
        assert_eq!(c.center, [2000.0, 2100.0]);
        assert_eq!(c.first_quadrant_count, 2);
        assert_eq!(c.adc_max, ADC_MAX);
    }

    /// The estimator depends on no crate of ours, so its default ADC limit and centre are
    /// copies of the device's: check the copies.
    #[test]
    fn the_estimators_default_adc_limit_and_centre_are_the_devices() {
        let default = estimator::AnalogConfig::default();
        assert_eq!(default.adc_max, ADC_MAX);
        assert_eq!(default.center, [f64::from(microgiant::ADC_MID); 2]);
    }
}
