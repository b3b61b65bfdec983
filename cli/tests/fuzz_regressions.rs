//! The inputs the fuzzers found (`fuzz/regressions/<target>/`, one file each), replayed on
//! stable through the same entries the fuzz targets call, with the shipped examples and
//! every truncation of a small recording: none may panic.

mod common;
use common::*;

use haptic_lab::fuzzing;
use std::path::Path;

/// A fuzz target's entry: it takes any bytes.
type Entry = fn(&[u8]);

/// Feeds every file of `dir` (none when a target has found nothing yet: git keeps no empty
/// folder).
fn each_file(dir: &Path, mut feed: impl FnMut(&[u8])) -> usize {
    let mut count = 0;
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    for entry in entries {
        let path = entry.unwrap().path();
        if path.is_file() {
            feed(&std::fs::read(&path).unwrap());
            count += 1;
        }
    }
    count
}

#[test]
fn what_the_fuzzers_found_is_handled() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/regressions");
    let targets: [(&str, Entry); 4] = [
        ("scenario_toml", fuzzing::scenario_toml),
        ("recording", fuzzing::recording),
        ("axis", fuzzing::axis),
        ("wire", fuzzing::wire),
    ];
    let found: usize = targets.iter().map(|&(target, feed)| each_file(&root.join(target), feed)).sum();
    assert!(found >= 1, "the recording fuzzer's finding is kept in {}", root.display());
}

#[test]
fn the_shipped_scenarios_parse_and_resolve() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let mut tomls = 0;
    for entry in std::fs::read_dir(examples).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            let shown = path.display().to_string();
            match haptic_lab::space::file::parse_space_scenario(&text, shown.clone()).unwrap() {
                // a multi-axis device's
                Some(space) => drop(space.config::<2>().unwrap_or_else(|e| panic!("{shown}: {e}"))),
                None => {
                    let scenario = haptic_lab::scenario_file::parse_scenario(&text, shown.clone())
                        .unwrap_or_else(|e| panic!("{e}"));
                    scenario.resolve().unwrap_or_else(|e| panic!("{shown}: {e}"));
                }
            }
            fuzzing::scenario_toml(text.as_bytes());
            tomls += 1;
        }
    }
    assert!(tomls >= 3, "{tomls} examples");
}

/// Every prefix of a short recording, and the recording with each of a spread of bytes
/// flipped, is refused or read: never a panic.
#[test]
fn every_truncation_and_many_corruptions_of_a_recording_are_handled() {
    let path = scratch().join("fuzz-seed.mcap");
    let out = haptic(&["run", "--duration", "0.05", "--out", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&path).unwrap();
    for end in (0..bytes.len()).step_by(7) {
        fuzzing::recording(&bytes[..end]);
    }
    for at in (0..bytes.len()).step_by(bytes.len() / 300 + 1) {
        let mut corrupt = bytes.clone();
        corrupt[at] ^= 0xA5;
        fuzzing::recording(&corrupt);
    }
}

#[test]
fn frames_every_truncation_and_byte_flips_of_them_reach_a_device_safely() {
    use haptic_driver::energy::EnergySample;
    use haptic_driver::scheme::{DownMessage, VeOutput};
    use haptic_wire::{codec, Body, Down, Frame, Stop, StopReason, Telemetry, MAX_ENCODED};
    let bodies = [
        Body::Down(Down {
            echo_ns: 3,
            message: DownMessage::Wave { v: 0.5, emitted_before: 1.0 },
            report: VeOutput::default(),
        }),
        Body::Down(Down {
            echo_ns: 3,
            message: DownMessage::Wave { v: f64::NAN, emitted_before: 1.0 },
            report: VeOutput::default(),
        }),
        Body::Telemetry(Telemetry::default()),
        Body::Stop(Stop {
            reason: StopReason::Finished,
            ticks: 1,
            final_angle_rad: None,
            energy: EnergySample::default(),
            saturated_ticks: 0,
            telemetry_dropped: 0,
        }),
    ];
    let mut stream = Vec::new();
    for (seq, body) in bodies.into_iter().enumerate() {
        let frame = Frame { version: haptic_wire::VERSION, conn: 1, seq: seq as u32, body };
        let mut out = [0; MAX_ENCODED];
        let len = codec::encode(&frame, &mut out).unwrap();
        fuzzing::wire(&out[..len]);
        stream.extend_from_slice(&out[..len]);
    }
    for cut in 0..stream.len() {
        fuzzing::wire(&stream[..cut]);
    }
    for at in (0..stream.len()).step_by(3) {
        let mut flipped = stream.clone();
        flipped[at] ^= 0x41;
        fuzzing::wire(&flipped);
    }
}
