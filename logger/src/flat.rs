//! Flattening JSON into dotted paths: CSV columns and MCAP metadata both need it.

use serde_json::Value;
use std::collections::BTreeMap;

/// The leaves of `value` as `(dotted.path, text)`, in document order: objects by key, arrays
/// by index (`entities.0.cubes.0.size.x`), strings unquoted, numbers in their shortest
/// round-trip form, `null` as an empty string.
///
/// ```
/// let cells = haptic_logger::flat::flatten(&serde_json::json!({"a": {"b": 1.5, "c": ["x"]}}));
/// assert_eq!(cells, [("a.b".to_owned(), "1.5".to_owned()), ("a.c.0".to_owned(), "x".to_owned())]);
/// ```
#[must_use]
pub fn flatten(value: &Value) -> Vec<(String, String)> {
    let mut out = Vec::new();
    walk("", value, &mut out);
    out
}

fn walk(prefix: &str, value: &Value, out: &mut Vec<(String, String)>) {
    let join = |key: &str| {
        if prefix.is_empty() {
            key.to_owned()
        } else {
            format!("{prefix}.{key}")
        }
    };
    match value {
        Value::Object(map) => map.iter().for_each(|(k, v)| walk(&join(k), v, out)),
        Value::Array(items) => {
            items.iter().enumerate().for_each(|(i, v)| walk(&join(&i.to_string()), v, out))
        }
        Value::String(s) => out.push((prefix.to_owned(), s.clone())),
        Value::Null => out.push((prefix.to_owned(), String::new())),
        other => out.push((prefix.to_owned(), other.to_string())),
    }
}

/// A CSV table of flattened rows: one column per path seen in any row, `leading` ones first
/// (present even without rows), the others in the order they first appear; a cell a row does
/// not have is empty. Fields with commas, quotes or newlines are quoted.
///
/// ```
/// use haptic_logger::flat::{flatten, to_csv};
/// let rows = [flatten(&serde_json::json!({"t": 1, "x": 0.5})), flatten(&serde_json::json!({"t": 2, "y": "a,b"}))];
/// assert_eq!(to_csv(&rows, &["t"]), "t,x,y\n1,0.5,\n2,,\"a,b\"\n");
/// ```
#[must_use]
pub fn to_csv(rows: &[Vec<(String, String)>], leading: &[&str]) -> String {
    let mut columns: Vec<String> = leading.iter().map(|&c| c.to_owned()).collect();
    for cells in rows {
        for (key, _) in cells {
            if !columns.contains(key) {
                columns.push(key.clone());
            }
        }
    }
    let mut text = columns.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(",");
    text.push('\n');
    for cells in rows {
        let cells: BTreeMap<&str, &str> = cells.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let line: Vec<String> = columns
            .iter()
            .map(|c| cells.get(c.as_str()).map_or_else(String::new, |v| csv_field(v)))
            .collect();
        text.push_str(&line.join(","));
        text.push('\n');
    }
    text
}

/// Quotes a CSV field when it needs it.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}
