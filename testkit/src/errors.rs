//! An error with its sources, as one line.

/// `error` and each of its sources, joined by `": "`: what a binary prints with anyhow's
/// `{:#}`, for tests of a library's errors.
///
/// ```
/// let e = std::io::Error::other("disk full");
/// assert_eq!(testkit::error_chain(&e), "disk full");
/// ```
pub fn error_chain(error: &(dyn std::error::Error + 'static)) -> String {
    let mut out = error.to_string();
    let mut next = error.source();
    while let Some(source) = next {
        out.push_str(": ");
        out.push_str(&source.to_string());
        next = source.source();
    }
    out
}
