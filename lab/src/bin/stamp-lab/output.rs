//! What the commands print: text or JSON on stdout.

use anyhow::Result;

/// Writes `text` to stdout; a closed pipe (`stamp-lab ... | head`) is not an error.
pub fn emit(text: &str) -> Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

/// Writes `v` as pretty JSON.
pub fn print_json(v: &impl serde::Serialize) -> Result<()> {
    emit(&(serde_json::to_string_pretty(v)? + "\n"))
}

/// `--json`: what a command prints.
#[derive(clap::Args)]
pub struct Format {
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl Format {
    /// Prints `v`: as JSON with `--json`, else as `text` makes it.
    pub fn print<T: serde::Serialize>(&self, v: &T, text: impl FnOnce(&T) -> String) -> Result<()> {
        if self.json {
            print_json(v)
        } else {
            emit(&text(v))
        }
    }
}
