//! `meta.toml`: what the numbers of a recording mean.

use std::fmt;
use std::str::FromStr;

/// The `format` string of this version of the format.
pub const FORMAT: &str = "stampd-recording/1";

/// Contents of `meta.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct Meta {
    /// Device stamp clock in Hz (MicroGiant: 20 MHz). Converts `t` ticks to seconds.
    pub clock_hz: f64,
    /// Servo (cycle) rate in Hz.
    pub servo_hz: f64,
    /// Channel 1: the channel being estimated.
    pub ch1: Channel1Meta,
    /// Channel 2: an optional reference encoder on the same shaft.
    pub ch2: Option<Channel2Meta>,
    /// Who wrote the recording.
    pub source: SourceMeta,
}

/// `[ch1]` of `meta.toml`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel1Meta {
    /// Quadrature counts per revolution (4 per line).
    pub counts_per_rev: u32,
    /// Transitions not stored between two stored ones (0: every transition is stored).
    pub skip: u32,
}

/// `[ch2]` of `meta.toml`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel2Meta {
    /// Quadrature counts per revolution (4 per line).
    pub counts_per_rev: u32,
    /// `false` when the device kept only some transitions of this channel.
    pub all_edges: bool,
}

/// `[source]` of `meta.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceMeta {
    /// Which kind of program wrote the recording.
    pub kind: SourceKind,
    /// Every other key of `[source]`, free for the writer to use (must not contain `kind`).
    pub extra: toml::Table,
}

/// `source.kind`: which kind of program wrote the recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SourceKind {
    /// The simulator (`hw-sim record`), `"hw-sim"`.
    HwSim,
    /// The daemon (`stampctl log`), `"stampd"`.
    Stampd,
    /// Anything else, `"external"`. Also what a reader assumes when `kind` is absent.
    External,
}

impl SourceKind {
    /// The string written in `meta.toml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::HwSim => "hw-sim",
            Self::Stampd => "stampd",
            Self::External => "external",
        }
    }
}

impl fmt::Display for SourceKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A `source.kind` string that is none of `"hw-sim"`, `"stampd"`, `"external"`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown source kind {0:?}, expected \"hw-sim\", \"stampd\" or \"external\"")]
pub struct UnknownSourceKind(pub String);

impl FromStr for SourceKind {
    type Err = UnknownSourceKind;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "hw-sim" => Ok(Self::HwSim),
            "stampd" => Ok(Self::Stampd),
            "external" => Ok(Self::External),
            other => Err(UnknownSourceKind(other.to_string())),
        }
    }
}

impl SourceMeta {
    /// A source of `kind` with no extra keys.
    pub fn new(kind: SourceKind) -> Self {
        Self { kind, extra: toml::Table::new() }
    }
}

impl Channel1Meta {
    /// Largest count difference allowed between consecutive stored edges: `skip + 1`.
    pub fn max_jump(&self) -> u64 {
        u64::from(self.skip) + 1
    }
}

/// A value that `meta.toml` may not hold: (dotted key, what is wrong).
pub(crate) type MetaFault = (&'static str, String);

impl Meta {
    /// A meta with channel 1 only and no extra source keys.
    pub fn new(clock_hz: f64, servo_hz: f64, ch1: Channel1Meta, kind: SourceKind) -> Self {
        Self { clock_hz, servo_hz, ch1, ch2: None, source: SourceMeta::new(kind) }
    }

    /// The checks both reader and writer apply beyond types.
    pub(crate) fn check(&self) -> Result<(), MetaFault> {
        check_rate("clock_hz", self.clock_hz)?;
        check_rate("servo_hz", self.servo_hz)?;
        check_cpr("ch1.counts_per_rev", self.ch1.counts_per_rev)?;
        if let Some(ch2) = &self.ch2 {
            check_cpr("ch2.counts_per_rev", ch2.counts_per_rev)?;
        }
        if self.source.extra.contains_key("kind") {
            return Err(("source.kind", "`kind` belongs in SourceMeta::kind, not in extra".into()));
        }
        Ok(())
    }

    /// The `meta.toml` text for this meta (call [`Meta::check`] first).
    pub(crate) fn to_toml(&self) -> Result<String, toml::ser::Error> {
        let mut out = format!(
            "format = \"{FORMAT}\"\nclock_hz = {}\nservo_hz = {}\n\n[ch1]\ncounts_per_rev = {}\nskip = {}\n",
            toml::Value::Float(self.clock_hz),
            toml::Value::Float(self.servo_hz),
            self.ch1.counts_per_rev,
            self.ch1.skip,
        );
        if let Some(ch2) = &self.ch2 {
            out.push_str(&format!(
                "\n[ch2]\ncounts_per_rev = {}\nall_edges = {}\n",
                ch2.counts_per_rev, ch2.all_edges
            ));
        }
        let mut source = toml::Table::new();
        source.insert("kind".into(), self.source.kind.as_str().into());
        source.extend(self.source.extra.clone());
        let mut root = toml::Table::new();
        root.insert("source".into(), toml::Value::Table(source));
        out.push('\n');
        out.push_str(&toml::to_string(&root)?);
        Ok(out)
    }
}

fn check_rate(key: &'static str, hz: f64) -> Result<(), MetaFault> {
    if hz.is_finite() && hz > 0.0 {
        Ok(())
    } else {
        Err((key, format!("{hz} is not a positive, finite frequency in Hz")))
    }
}

fn check_cpr(key: &'static str, cpr: u32) -> Result<(), MetaFault> {
    if cpr > 0 {
        Ok(())
    } else {
        Err((key, "counts per revolution must be at least 1".into()))
    }
}
