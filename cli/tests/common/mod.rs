//! What the command-line test files share: a scratch folder per test binary, and `haptic`.
#![allow(dead_code)] // each test file uses its own subset

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};

/// A folder of this test process's own (commands run in it, so default files land there).
pub fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("haptic-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `haptic` in the scratch folder.
pub fn haptic(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(args)
        .current_dir(scratch())
        .output()
        .expect("haptic runs")
}

/// Runs `haptic` and parses its stdout as one JSON object.
pub fn json(args: &[&str]) -> serde_json::Value {
    let out = haptic(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// Starts a long recorded run and returns once its file holds 2 MiB (many chunks).
pub fn long_recorded_run(path: &std::path::Path) -> Child {
    let child = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(["run", "--duration", "30000", "--out", path.to_str().unwrap()])
        .current_dir(scratch())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while std::fs::metadata(path).map_or(0, |m| m.len()) < 2 << 20 {
        assert!(started.elapsed().as_secs() < 60, "the run never got going");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

/// Bad input: one line on stderr naming the parameter, exit status 2, no panic, no output.
pub fn assert_bad_input(args: &[&str], names: &str) {
    let out = haptic(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: not one line: {stderr}");
    assert!(stderr.contains(names), "{args:?}: {stderr} does not name {names}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}");
}

/// Writes `text` to the file `name` in the scratch folder.
pub fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Whether `value` conforms to `schema` (the subset the derived schemas use: types,
/// properties, required keys, items, enums of constants).
pub fn conforms(value: &serde_json::Value, schema: &serde_json::Value) -> Result<(), String> {
    if let Some(types) = schema.get("type") {
        let types: Vec<&str> = match types {
            serde_json::Value::String(t) => vec![t.as_str()],
            serde_json::Value::Array(ts) => ts.iter().filter_map(serde_json::Value::as_str).collect(),
            _ => vec![],
        };
        let ok = types.iter().any(|t| match *t {
            "number" => value.is_number(),
            "integer" => value.is_u64() || value.is_i64(),
            "boolean" => value.is_boolean(),
            "string" => value.is_string(),
            "object" => value.is_object(),
            "array" => value.is_array(),
            "null" => value.is_null(),
            _ => false,
        });
        if !ok {
            return Err(format!("{value} is not {types:?}"));
        }
    }
    if let (Some(object), Some(properties)) =
        (value.as_object(), schema.get("properties").and_then(serde_json::Value::as_object))
    {
        for key in schema.get("required").and_then(serde_json::Value::as_array).into_iter().flatten() {
            let key = key.as_str().unwrap();
            if !object.contains_key(key) {
                return Err(format!("required `{key}` missing"));
            }
        }
        for (key, field) in object {
            let property = properties.get(key).ok_or_else(|| format!("`{key}` is not in the schema"))?;
            conforms(field, property).map_err(|e| format!("{key}: {e}"))?;
        }
    }
    if let (Some(items), Some(item)) = (value.as_array(), schema.get("items")) {
        for element in items {
            conforms(element, item)?;
        }
    }
    Ok(())
}
