//! The daemon's user units as free keys of a recording's `[source]`: the rows stay in counts
//! (the recording contract), and a reader that wants millimetres finds the scale beside them.

use recording::SourceMeta;
use shm_schema::Units;

/// `[source]` key: the units' name (`"mm"`).
pub const UNITS_NAME_KEY: &str = "units_name";
/// `[source]` key: units per count.
pub const UNITS_PER_COUNT_KEY: &str = "units_per_count";
/// `[source]` key: the value at count 0, in units.
pub const UNITS_OFFSET_KEY: &str = "units_offset";

/// Notes `units` in `source`'s free keys (`value = units_offset + count * units_per_count`).
pub fn note_units(source: &mut SourceMeta, units: &Units) {
    let extra = &mut source.extra;
    extra.insert(UNITS_NAME_KEY.into(), units.name().into());
    extra.insert(UNITS_PER_COUNT_KEY.into(), units.per_count.into());
    extra.insert(UNITS_OFFSET_KEY.into(), units.offset.into());
}

/// The units noted by [`note_units`], or `None` when `source` has none (or they are not
/// valid units: a recording from another writer may use these keys otherwise).
pub fn noted_units(source: &SourceMeta) -> Option<Units> {
    let extra = &source.extra;
    let name = extra.get(UNITS_NAME_KEY)?.as_str()?;
    let per_count = extra.get(UNITS_PER_COUNT_KEY)?.as_float()?;
    let offset = extra.get(UNITS_OFFSET_KEY)?.as_float()?;
    Units::new(name, per_count, offset).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use recording::SourceKind;

    #[test]
    fn noted_units_read_back() {
        let mut source = SourceMeta::new(SourceKind::Stampd);
        assert_eq!(noted_units(&source), None);
        let mm = Units::new("mm", 0.25, 10.0).unwrap();
        note_units(&mut source, &mm);
        assert_eq!(noted_units(&source), Some(mm));
        assert_eq!(source.extra[UNITS_NAME_KEY].as_str(), Some("mm"));
    }
}
