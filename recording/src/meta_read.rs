//! Reading `meta.toml`, with errors that name the key and line.

use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::files::META_FILE;
use crate::meta::{Channel1Meta, Channel2Meta, Meta, SourceKind, SourceMeta, FORMAT};
use crate::RecordingError;

/// First pass: only `format`, so that a file of another format is reported as such before
/// anything else is checked.
#[derive(Deserialize)]
struct FormatOnly {
    format: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize)]
struct RawMeta {
    clock_hz: Option<Spanned<f64>>,
    servo_hz: Option<Spanned<f64>>,
    ch1: Option<RawCh1>,
    ch2: Option<RawCh2>,
    source: Option<RawSource>,
}

#[derive(Deserialize)]
struct RawCh1 {
    counts_per_rev: Option<Spanned<u32>>,
    skip: Option<Spanned<u32>>,
}

#[derive(Deserialize)]
struct RawCh2 {
    counts_per_rev: Option<Spanned<u32>>,
    all_edges: Option<bool>,
}

#[derive(Deserialize)]
struct RawSource {
    kind: Option<Spanned<String>>,
}

/// `[source]` as a plain table, for the free keys.
#[derive(Deserialize)]
struct SourceTable {
    source: Option<toml::Table>,
}

impl Meta {
    /// Reads `dir/meta.toml`.
    pub fn read(dir: &Path) -> Result<Meta, RecordingError> {
        let path = dir.join(META_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| RecordingError::read(&path, e))?;
        Meta::parse(&text, &path)
    }

    /// Parses the text of a `meta.toml`; `path` is used in errors only.
    pub fn parse(text: &str, path: &Path) -> Result<Meta, RecordingError> {
        let lines = LineFinder { text };
        let de = |e: toml::de::Error| {
            let line = e.span().map(|s| lines.line(&s));
            // The parser's message may quote the value: both are cut to excerpts.
            let mut message = crate::error::excerpt_of(e.message().trim().as_bytes(), 400);
            if let Some(text) = line.and_then(|l| lines.text_of(l)) {
                let text = crate::error::excerpt(text.as_bytes());
                message.push_str(&format!(", in `{text}`"));
            }
            RecordingError::MetaSyntax { path: path.to_path_buf(), line, message }
        };
        check_format(toml::from_str::<FormatOnly>(text).map_err(de)?, path, &lines)?;
        let raw: RawMeta = toml::from_str(text).map_err(de)?;
        let extra: SourceTable = toml::from_str(text).map_err(de)?;
        let meta = build(raw, extra, path, &lines)?;
        meta.check().map_err(|(key, message)| RecordingError::BadMetaValue {
            path: path.to_path_buf(),
            line: lines.key_line(key),
            key,
            message,
        })?;
        Ok(meta)
    }
}

fn check_format(f: FormatOnly, path: &Path, lines: &LineFinder<'_>) -> Result<(), RecordingError> {
    let Some(format) = f.format else {
        return Err(missing(path, "format"));
    };
    if format.get_ref().as_str() == Some(FORMAT) {
        return Ok(());
    }
    Err(RecordingError::BadFormat {
        path: path.to_path_buf(),
        line: Some(lines.line(&format.span())),
        found: format.get_ref().to_string(),
    })
}

fn build(
    raw: RawMeta,
    extra: SourceTable,
    path: &Path,
    lines: &LineFinder<'_>,
) -> Result<Meta, RecordingError> {
    let required =
        |v: Option<Spanned<f64>>, key| v.map(Spanned::into_inner).ok_or(missing(path, key));
    let ch1 = raw.ch1.ok_or(missing(path, "ch1.counts_per_rev"))?;
    let ch1 = Channel1Meta {
        counts_per_rev: ch1.counts_per_rev.ok_or(missing(path, "ch1.counts_per_rev"))?.into_inner(),
        skip: ch1.skip.map_or(0, Spanned::into_inner),
    };
    let ch2 = match raw.ch2 {
        None => None,
        Some(ch2) => Some(Channel2Meta {
            counts_per_rev: ch2
                .counts_per_rev
                .ok_or(missing(path, "ch2.counts_per_rev"))?
                .into_inner(),
            all_edges: ch2.all_edges.unwrap_or(true),
        }),
    };
    Ok(Meta {
        clock_hz: required(raw.clock_hz, "clock_hz")?,
        servo_hz: required(raw.servo_hz, "servo_hz")?,
        ch1,
        ch2,
        source: source(raw.source, extra, path, lines)?,
    })
}

fn source(
    raw: Option<RawSource>,
    extra: SourceTable,
    path: &Path,
    lines: &LineFinder<'_>,
) -> Result<SourceMeta, RecordingError> {
    let kind = match raw.and_then(|s| s.kind) {
        // The contract does not mark `kind` required; a recording that does not say who wrote
        // it is, by definition, from an external source.
        None => SourceKind::External,
        Some(kind) => kind.get_ref().parse().map_err(|e: crate::meta::UnknownSourceKind| {
            RecordingError::BadMetaValue {
                path: path.to_path_buf(),
                line: Some(lines.line(&kind.span())),
                key: "source.kind",
                message: e.to_string(),
            }
        })?,
    };
    let mut extra = extra.source.unwrap_or_default();
    extra.remove("kind");
    Ok(SourceMeta { kind, extra })
}

fn missing(path: &Path, key: &'static str) -> RecordingError {
    RecordingError::MissingKey { path: path.to_path_buf(), key }
}

/// Turns byte offsets (TOML spans) into 1-based lines.
struct LineFinder<'a> {
    text: &'a str,
}

impl LineFinder<'_> {
    fn line(&self, span: &Range<usize>) -> u64 {
        let end = span.start.min(self.text.len());
        1 + self.text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() as u64
    }

    /// The trimmed text of 1-based `line`, if not empty.
    fn text_of(&self, line: u64) -> Option<&str> {
        let text = self.text.lines().nth(usize::try_from(line).ok()?.checked_sub(1)?)?;
        Some(text.trim()).filter(|t| !t.is_empty())
    }

    /// Best-effort line of a dotted key for value errors found after parsing: the first line,
    /// inside the right table, that starts with the key's last part.
    fn key_line(&self, dotted: &str) -> Option<u64> {
        let (table, key) = dotted.rsplit_once('.').unwrap_or(("", dotted));
        let mut current = "";
        for (i, raw) in self.text.lines().enumerate() {
            let line = raw.trim();
            if let Some(name) = line.strip_prefix('[').and_then(|l| l.split(']').next()) {
                current = name.trim();
            } else if current == table
                && line.strip_prefix(key).is_some_and(|r| r.trim_start().starts_with('='))
            {
                return Some(i as u64 + 1);
            }
        }
        None
    }
}
