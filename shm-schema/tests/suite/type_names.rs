//! The iceoryx2 type names are explicit and versioned: a client with another layout is
//! refused when it opens a service instead of misreading the samples.

use shm_schema::{
    Command, EstimateSample, RawChannel, RawSnapshot, RawStampPair, SampleQuality, Stats, Units,
    ZeroCopySend,
};

fn name<T: ZeroCopySend>() -> &'static str {
    // SAFETY: the C header declares the same layouts (checked by the c_layout test).
    unsafe { <T as ZeroCopySend>::type_name() }
}

#[test]
fn every_type_has_its_versioned_name() {
    assert_eq!(name::<EstimateSample>(), "stampd::EstimateSample::v3");
    assert_eq!(name::<SampleQuality>(), "stampd::SampleQuality::v1");
    assert_eq!(name::<RawSnapshot>(), "stampd::RawSnapshot::v1");
    assert_eq!(name::<RawChannel>(), "stampd::RawChannel::v1");
    assert_eq!(name::<RawStampPair>(), "stampd::RawStampPair::v1");
    assert_eq!(name::<Stats>(), "stampd::Stats::v3");
    assert_eq!(name::<Command>(), "stampd::Command::v1");
    assert_eq!(name::<Units>(), "stampd::Units::v1");
}
