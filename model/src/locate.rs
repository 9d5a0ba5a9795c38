//! Where a key is in a TOML text: errors found after parsing (a value out of range, a
//! resolution that does not match) name the line they come from.

/// The 1-based line where dotted `key` is set (under its table header), or where its table
/// starts; 0 when it is not in the file.
pub(crate) fn line_of(text: &str, key: &str) -> usize {
    let (table, leaf) = match key.rsplit_once('.') {
        Some((t, l)) => (Some(t), l),
        None => (None, key),
    };
    let mut in_table = table.is_none();
    let mut header = 0;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') {
            let name = l.trim_matches(|c| c == '[' || c == ']').trim();
            in_table = table == Some(name);
            if in_table {
                header = i + 1;
            }
            continue;
        }
        let name = l.split('=').next().unwrap_or("").trim();
        if in_table && name == leaf {
            return i + 1;
        }
    }
    header
}

/// The 1-based line of byte offset `at` in `text` (a parser's error span).
pub(crate) fn line_at(text: &str, at: usize) -> usize {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    text.as_bytes()[..at].iter().filter(|b| **b == b'\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_of_finds_keys_under_their_table() {
        let text = "format = \"x\"\ncounts_per_rev = 4\n[delay]\nseconds = 1.0\n[backlash]\n";
        assert_eq!(line_of(text, "counts_per_rev"), 2);
        assert_eq!(line_of(text, "delay.seconds"), 4);
        assert_eq!(line_of(text, "backlash.gap"), 5);
        assert_eq!(line_of(text, "torsion.counts_per_volt"), 0);
    }

    #[test]
    fn line_at_counts_lines_up_to_an_offset() {
        let text = "a = 1\nb = é\nc = 3";
        assert_eq!(line_at(text, 0), 1);
        assert_eq!(line_at(text, 6), 2);
        assert_eq!(line_at(text, 9), 2, "inside the two-byte é");
        assert_eq!(line_at(text, 1000), 3);
    }
}
