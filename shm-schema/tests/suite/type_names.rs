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

/// What each versioned name stands for: the type's size and alignment, and a fingerprint of
/// its definition in `src/` (the fields' names, types and order; comments and spacing do not
/// count). A change of layout without a new version fails here: bump the version in
/// `#[type_name]` (old clients are then refused), then record the new row.
const LAYOUTS: &[(&str, usize, usize, u64)] = &[
    ("stampd::EstimateSample::v3", 176, 8, 0x49d44664af8a6039),
    ("stampd::SampleQuality::v1", 24, 8, 0x81eca39210114fe5),
    ("stampd::RawSnapshot::v1", 272, 8, 0x7058e25a680888ae),
    ("stampd::RawChannel::v1", 104, 8, 0x4128f83ad9900f27),
    ("stampd::RawStampPair::v1", 16, 8, 0xa663d43dba251378),
    // v3's `_reserved_record: u32` (always written 0) became `relay_lost: u32`: same size,
    // offset and type, so v3 readers and writers of either definition still agree (an old
    // reader skips it, an old writer's 0 reads as no loss); the fingerprint was re-recorded
    // without a new version for that reason only.
    ("stampd::Stats::v3", 744, 8, 0xb0b4eb9e798d4c72),
    ("stampd::Command::v1", 32, 8, 0xf013e6ad90eacfc7),
    ("stampd::Units::v1", 40, 8, 0x6d7c1c1c12e2d964),
];

/// Size and alignment by versioned name.
fn size_align(name: &str) -> (usize, usize) {
    fn of<T: ZeroCopySend>(n: &str) -> Option<(usize, usize)> {
        (self::name::<T>() == n).then_some((std::mem::size_of::<T>(), std::mem::align_of::<T>()))
    }
    of::<EstimateSample>(name)
        .or_else(|| of::<SampleQuality>(name))
        .or_else(|| of::<RawSnapshot>(name))
        .or_else(|| of::<RawChannel>(name))
        .or_else(|| of::<RawStampPair>(name))
        .or_else(|| of::<Stats>(name))
        .or_else(|| of::<Command>(name))
        .or_else(|| of::<Units>(name))
        .unwrap_or_else(|| panic!("no type is named {name}: bump LAYOUTS with the version"))
}

/// The definitions after each `#[type_name("…")]` in `src/`, by name: the attributes and
/// the struct up to its closing brace, without comments, white space folded.
fn definitions() -> Vec<(String, String)> {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir(&src).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let code: Vec<&str> = text
            .lines()
            .map(|l| l.split("//").next().unwrap().trim())
            .filter(|l| !l.is_empty())
            .collect();
        for (i, line) in code.iter().enumerate() {
            let Some(rest) = line.strip_prefix("#[type_name(\"") else {
                continue;
            };
            let name = rest.split('"').next().unwrap().to_string();
            let end = i + code[i..].iter().position(|l| *l == "}").unwrap();
            out.push((name, code[i..=end].join(" ")));
        }
    }
    out
}

/// FNV-1a, 64 bits: stable across Rust versions, unlike `DefaultHasher`.
fn fnv1a(text: &str) -> u64 {
    text.bytes()
        .fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

#[test]
fn a_layout_change_needs_a_new_version() {
    let defs = definitions();
    let mut found: Vec<&str> = defs.iter().map(|(n, _)| n.as_str()).collect();
    let mut listed: Vec<&str> = LAYOUTS.iter().map(|row| row.0).collect();
    found.sort_unstable();
    listed.sort_unstable();
    assert_eq!(found, listed, "every versioned type has its row in LAYOUTS");
    let mut wrong = Vec::new();
    for (name, def) in &defs {
        let (size, align) = size_align(name);
        let row = (name.as_str(), size, align, fnv1a(def));
        if !LAYOUTS.contains(&row) {
            wrong.push(format!("    ({:?}, {}, {}, {:#018x}),", row.0, row.1, row.2, row.3));
        }
    }
    assert!(
        wrong.is_empty(),
        "these types changed without a new version: bump the version in #[type_name], then \
         record in LAYOUTS:\n{}",
        wrong.join("\n")
    );
}
