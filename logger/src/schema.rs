//! JSON schemas of the channels, derived from the message types and made Foxglove-safe.
//!
//! `schemars` output is adjusted in two ways Foxglove needs: every `$ref` is inlined (its
//! parser does not resolve them), and the draft's bookkeeping keys are dropped. Then
//! [`check_foxglove_rules`] enforces the rest of Foxglove's rules for JSON-schema channels
//! (object roots with properties, single-type properties, numeric `oneOf` only) on the result,
//! so a type that would break a channel fails a unit test instead of a user's replay.

use schemars::generate::SchemaSettings;
use schemars::JsonSchema;
use serde_json::Value;

/// The schema of `T`, titled `name`, as compact JSON bytes.
///
/// # Panics
/// If the derived schema breaks a Foxglove rule: that is a bug in a message type.
#[must_use]
pub fn schema_bytes<T: JsonSchema>(name: &str) -> Vec<u8> {
    let schema = schema_value::<T>(name);
    if let Err(problem) = check_foxglove_rules(&schema) {
        panic!("schema {name} breaks a Foxglove rule: {problem}");
    }
    serde_json::to_vec(&schema).unwrap_or_else(|e| unreachable!("a JSON value serializes: {e}"))
}

/// The schema of `T`, titled `name`.
#[must_use]
pub fn schema_value<T: JsonSchema>(name: &str) -> Value {
    let generator = SchemaSettings::draft07().with(|s| s.inline_subschemas = true).into_generator();
    let mut schema = generator.into_root_schema_for::<T>().to_value();
    if let Value::Object(map) = &mut schema {
        map.remove("$schema");
        map.remove("definitions");
        map.insert("title".into(), Value::String(name.into()));
    }
    schema
}

const PROPERTY_TYPES: [&str; 6] = ["boolean", "number", "integer", "string", "object", "array"];

/// Checks the rules Foxglove applies to a JSON-schema channel.
///
/// # Errors
/// The first rule broken, with the path to where.
pub fn check_foxglove_rules(schema: &Value) -> Result<(), String> {
    check_object(schema, "$")
}

fn check_object(schema: &Value, path: &str) -> Result<(), String> {
    if schema.get("type").and_then(Value::as_str) != Some("object") {
        return Err(format!("{path}: an object must say \"type\": \"object\""));
    }
    let Some(properties) = schema.get("properties").and_then(Value::as_object) else {
        return Err(format!("{path}: an object needs a \"properties\" map"));
    };
    for (name, property) in properties {
        check_property(property, &format!("{path}.{name}"))?;
    }
    Ok(())
}

fn check_property(property: &Value, path: &str) -> Result<(), String> {
    if property.get("$ref").is_some() {
        return Err(format!("{path}: $ref is not resolved by Foxglove"));
    }
    if let Some(one_of) = property.get("oneOf") {
        let numeric_consts = one_of.as_array().is_some_and(|alternatives| {
            alternatives.iter().all(|a| a.get("const").is_some_and(Value::is_number))
        });
        return if numeric_consts { Ok(()) } else { Err(format!("{path}: oneOf must list numeric consts")) };
    }
    let kind = match property.get("type") {
        Some(Value::String(kind)) => kind.as_str(),
        Some(other) => return Err(format!("{path}: type must be one string, not {other}")),
        None => return Err(format!("{path}: a property needs a type")),
    };
    if !PROPERTY_TYPES.contains(&kind) {
        return Err(format!("{path}: type {kind} is not one Foxglove knows"));
    }
    match kind {
        "object" => check_object(property, path),
        "array" => match property.get("items") {
            Some(items @ Value::Object(_)) if items.get("type").and_then(Value::as_str) == Some("object") => {
                check_object(items, &format!("{path}[]"))
            }
            Some(items @ Value::Object(_)) => check_property(items, &format!("{path}[]")),
            _ => Err(format!("{path}: array items must be one schema object")),
        },
        "string" => match property.get("contentEncoding").and_then(Value::as_str) {
            None | Some("base64") => Ok(()),
            Some(other) => Err(format!("{path}: contentEncoding {other} is not base64")),
        },
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_rules_catch_what_serde_and_schemars_produce_by_default() {
        let nullable = json!({"type": "object", "properties": {"x": {"type": ["number", "null"]}}});
        assert!(check_foxglove_rules(&nullable).unwrap_err().contains("$.x"));
        let reference = json!({"type": "object", "properties": {"t": {"$ref": "#/definitions/Time"}}});
        assert!(check_foxglove_rules(&reference).unwrap_err().contains("$ref"));
        let map =
            json!({"type": "object", "properties": {"m": {"type": "object", "additionalProperties": true}}});
        assert!(check_foxglove_rules(&map).unwrap_err().contains("properties"));
        let tagged = json!({"type": "object", "properties": {"k": {"oneOf": [{"const": "a"}]}}});
        assert!(check_foxglove_rules(&tagged).is_err());
        let untyped_items = json!({"type": "object", "properties": {"a": {"type": "array", "items": true}}});
        assert!(check_foxglove_rules(&untyped_items).is_err());
    }
}
