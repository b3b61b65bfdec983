//! What the fuzz targets (`fuzz/`) feed, one entry per parser of outside input: the TOML
//! scenario, a recording's bytes, and a sweep axis. Each entry must return whatever the
//! bytes are; a panic is the bug the fuzzer looks for. The inputs it found are replayed by
//! the regression tests on stable (`cli/tests/fuzz_regressions.rs`).

/// A scenario file: parsed, and if it parses, validated and built as a run would be.
pub fn scenario_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(scenario) = crate::args::parse_scenario(text, "fuzz.toml".into()) {
        let _ = scenario.resolve();
    }
}

/// A recording: opened, inspected, audited, and judged again, as `haptic inspect` does.
pub fn recording(data: &[u8]) {
    if let Ok(recording) = haptic_logger::read::Recording::from_bytes("fuzz.mcap", data) {
        let _ = recording.inspect();
        let _ = crate::judge::judge(&recording);
    }
}

/// A sweep axis, `X` or `LO:HI:COUNT`, by each of its parsers.
pub fn axis(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = crate::axis::parse("b", text);
    let _ = crate::axis::parse_log("frequencies", text);
    let _ = crate::axis::parse_integers("n", text);
}
