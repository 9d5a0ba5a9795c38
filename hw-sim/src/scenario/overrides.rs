//! `--set KEY=VALUE`: overriding any scenario key by its dotted path.

use toml::{Table, Value};

/// Applies one `KEY=VALUE` override to `table`, creating missing tables on the way.
///
/// `KEY` is a dotted path (`encoders.ch1.eccentricity.amplitude`, with numeric segments
/// indexing arrays: `plant.profile.sine.0.frequency`). `VALUE` is a TOML value (`0.2`,
/// `true`, `"text"`, `[1, 2]`, `{ a = 1 }`); anything that does not parse as one is taken as
/// a bare string (`plant.kind=profile`). Whether the key exists is checked afterwards, when
/// the scenario is read from the table.
pub(crate) fn apply(table: &mut Table, arg: &str) -> Result<(), String> {
    let (key, raw) = arg.split_once('=').ok_or_else(|| "expected KEY=VALUE".to_string())?;
    let key = key.trim();
    let segments: Vec<&str> = key.split('.').collect();
    if key.is_empty() || segments.iter().any(|s| s.is_empty()) {
        return Err(format!("`{key}` is not a dotted key path"));
    }
    let value = parse_value(raw.trim());
    let (last, parents) = segments.split_last().ok_or_else(|| "empty key".to_string())?;
    let mut node = TableOrArray::Table(table);
    for (i, seg) in parents.iter().enumerate() {
        let here = segments[..=i].join(".");
        node = node.child(seg, &here)?;
    }
    node.set(last, value, key)
}

fn parse_value(raw: &str) -> Value {
    match format!("v = {raw}").parse::<Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| Value::String(raw.to_string())),
        Err(_) => Value::String(raw.to_string()),
    }
}

enum TableOrArray<'a> {
    Table(&'a mut Table),
    Array(&'a mut Vec<Value>),
}

impl<'a> TableOrArray<'a> {
    fn child(self, seg: &str, here: &str) -> Result<TableOrArray<'a>, String> {
        let slot = match self {
            TableOrArray::Table(t) => {
                t.entry(seg.to_string()).or_insert_with(|| Value::Table(Table::new()))
            }
            TableOrArray::Array(a) => index(a, seg, here)?,
        };
        match slot {
            Value::Table(t) => Ok(TableOrArray::Table(t)),
            Value::Array(a) => Ok(TableOrArray::Array(a)),
            other => Err(format!("`{here}` is a {}, not a table", other.type_str())),
        }
    }

    fn set(self, seg: &str, value: Value, key: &str) -> Result<(), String> {
        match self {
            TableOrArray::Table(t) => {
                t.insert(seg.to_string(), value);
            }
            TableOrArray::Array(a) => *index(a, seg, key)? = value,
        }
        Ok(())
    }
}

fn index<'a>(a: &'a mut [Value], seg: &str, here: &str) -> Result<&'a mut Value, String> {
    let len = a.len();
    let i: usize = seg
        .parse()
        .map_err(|_| format!("`{here}`: `{seg}` indexes an array and must be a number"))?;
    a.get_mut(i).ok_or_else(|| format!("`{here}`: index {i} is out of range (the array has {len})"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_keys_and_creates_tables() {
        let mut t: Table = "a = 1\n[b]\nc = [ { d = 1 } ]".parse().unwrap();
        apply(&mut t, "x.y.z=0.5").unwrap();
        apply(&mut t, "b.c.0.d=2").unwrap();
        apply(&mut t, "kind=profile").unwrap();
        assert_eq!(t["x"]["y"]["z"].as_float(), Some(0.5));
        assert_eq!(t["b"]["c"][0]["d"].as_integer(), Some(2));
        assert_eq!(t["kind"].as_str(), Some("profile"));
    }

    #[test]
    fn bad_paths_are_named() {
        let mut t: Table = "a = 1\nb = [1]".parse().unwrap();
        assert!(apply(&mut t, "a.b=1").unwrap_err().contains("`a`"));
        assert!(apply(&mut t, "b.3=1").unwrap_err().contains("out of range"));
        assert!(apply(&mut t, "novalue").unwrap_err().contains("KEY=VALUE"));
        assert!(apply(&mut t, "a..b=1").is_err());
    }
}
