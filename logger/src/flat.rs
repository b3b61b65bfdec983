//! Flattening JSON into dotted paths: CSV columns and MCAP metadata both need it.

use serde_json::Value;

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
