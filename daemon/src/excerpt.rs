//! Short quotes of bad input in error messages: a parser that quotes the offending line
//! would put a whole 1 GiB line on stderr, so every message that carries text from an
//! input file goes through [`shorten`].

/// Longest quoted line, characters.
pub const MAX_LINE_CHARS: usize = 160;
/// Most lines of a quoted message.
pub const MAX_LINES: usize = 12;

/// `message` with each line cut to [`MAX_LINE_CHARS`] characters and at most
/// [`MAX_LINES`] lines, each cut marked with `…`.
pub fn shorten(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(MAX_LINES * (MAX_LINE_CHARS + 8)));
    for (i, line) in message.lines().enumerate() {
        if i == MAX_LINES {
            out.push_str("\n…");
            break;
        }
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&cut(line, MAX_LINE_CHARS));
    }
    out
}

/// `text` cut to at most `max` characters, with `…` when cut.
pub fn cut(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((at, _)) => format!("{}…", &text[..at]),
        None => text.to_string(),
    }
}

/// An error from a parser of input files, kept typed as the source of a daemon error but
/// shown [`shorten`]ed: its message may quote a line of the file.
#[derive(Debug)]
pub struct Excerpt<E>(pub E);

impl<E: std::fmt::Display> std::fmt::Display for Excerpt<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&shorten(self.0.to_string().trim_end()))
    }
}

impl<E: std::error::Error + 'static> std::error::Error for Excerpt<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_and_many_lines_are_cut() {
        let long = "é".repeat(10_000);
        let s = shorten(&format!("head\n{long}\ntail"));
        assert!(s.starts_with("head\n"), "{s}");
        assert_eq!(s.lines().nth(1).unwrap().chars().count(), MAX_LINE_CHARS + 1);
        assert!(s.ends_with("…\ntail"), "{s}");
        let many = "x\n".repeat(100);
        assert_eq!(shorten(&many).lines().count(), MAX_LINES + 1);
        assert_eq!(shorten("short"), "short");
    }

    #[test]
    fn an_excerpt_shows_its_error_shortened() {
        let long = std::io::Error::other("x".repeat(1000));
        let shown = Excerpt(long).to_string();
        assert_eq!(shown.chars().count(), MAX_LINE_CHARS + 1, "{shown}");
    }
}
