//! The daemon's units in stampctl: set points given in them, values shown in them.

use shm_schema::Units;

use crate::setpoint::Profile;

/// `profile` given in `units` (mm, mm/s), in counts. Levels (`offset`) of an absolute
/// position profile are positions, so the units' offset applies; everything else is a
/// difference or a rate and only scales.
pub fn profile_in_counts(profile: Profile, units: &Units, absolute_position: bool) -> Profile {
    let offset = if absolute_position {
        units.counts(profile.offset)
    } else {
        profile.offset / units.per_count
    };
    Profile {
        offset,
        amplitude: profile.amplitude / units.per_count,
        slope: profile.slope / units.per_count,
        ..profile
    }
}

/// `counts` shown in `units`: `12.500 mm`, or nothing for plain counts.
pub fn position_text(units: &Units, counts: f64) -> Option<String> {
    (!units.is_counts()).then(|| format!("{:.4} {}", units.position(counts), units.name()))
}

/// A velocity of `counts_per_s` shown in `units`: `6.300 mm/s`, or nothing for plain counts.
pub fn velocity_text(units: &Units, counts_per_s: f64) -> Option<String> {
    (!units.is_counts()).then(|| format!("{:.4} {}/s", units.rate(counts_per_s), units.name()))
}

/// `units` as JSON.
pub fn json(units: &Units) -> serde_json::Value {
    serde_json::json!({
        "name": units.name(), "per_count": units.per_count, "offset": units.offset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setpoint::Shape;

    fn profile() -> Profile {
        Profile {
            shape: Shape::Step,
            offset: 12.0,
            amplitude: 5.0,
            slope: 2.0,
            frequency: 1.0,
            at: 0.2,
            velocity_mode: false,
        }
    }

    #[test]
    fn relative_set_points_scale_and_absolute_ones_also_shift() {
        let mm = Units::new("mm", 0.25, 10.0).unwrap();
        let relative = profile_in_counts(profile(), &mm, false);
        assert_eq!((relative.offset, relative.amplitude, relative.slope), (48.0, 20.0, 8.0));
        let absolute = profile_in_counts(profile(), &mm, true);
        assert_eq!(absolute.offset, 8.0); // 12 mm is (12 - 10) / 0.25 counts
        assert_eq!(absolute.amplitude, 20.0);
        assert_eq!((absolute.frequency, absolute.at), (1.0, 0.2));
    }

    #[test]
    fn counts_are_not_shown_twice() {
        assert_eq!(position_text(&Units::default(), 3.0), None);
        let deg = Units::new("deg", 0.9, 0.0).unwrap();
        assert_eq!(position_text(&deg, 10.0).as_deref(), Some("9.0000 deg"));
        assert_eq!(velocity_text(&Units::default(), 3.0), None);
        assert_eq!(velocity_text(&deg, 10.0).as_deref(), Some("9.0000 deg/s"));
    }
}
