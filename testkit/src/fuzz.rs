//! What the property tests share: how many cases, and values as TOML text.

/// Cases per property: `STAMPD_FUZZ_CASES` when set to a number, else `default` (the
/// crate's CI figure; `docs/fuzzing.md` has the longer runs).
pub fn fuzz_cases(default: u32) -> u32 {
    std::env::var("STAMPD_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// `x` as a TOML float literal, the non-finite ones included (`nan`, `inf`, `-inf`).
///
/// ```
/// assert_eq!(testkit::toml_float(f64::NEG_INFINITY), "-inf");
/// assert_eq!(testkit::toml_float(0.5), "5e-1");
/// ```
pub fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:e}")
    }
}
