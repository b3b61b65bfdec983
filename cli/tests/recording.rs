//! `haptic run` records; `inspect`, `export` and `plot` read it back; bad files are refused.

mod common;
use common::*;

use haptic_lab::scenario::Scenario;
use haptic_lab::simulate::simulate;
use haptic_logger::read::Recording;
use std::path::{Path, PathBuf};
use std::process::Command;

fn record(name: &str, extra: &[&str]) -> (PathBuf, serde_json::Value) {
    let path = scratch().join(name);
    let mut args = vec!["run", "--json", "--out", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = haptic(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    (path, serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn a_recorded_run_reads_back_as_the_run() {
    let (path, summary) = record("paper.mcap", &["--duration", "2"]);
    let recording = Recording::open(&path).unwrap();
    // the same scenario in memory, for comparison
    let scenario = Scenario { duration_s: 2.0, ..Scenario::default() };
    let experiment = simulate(&scenario.resolve().unwrap()).unwrap();
    let handles: Vec<_> = recording.topic("/handle").collect();
    assert_eq!(handles.len(), experiment.recording.ticks.len() + 1, "every step and the final measurement");
    for (message, tick) in handles.iter().zip(&experiment.recording.ticks) {
        assert_eq!(message.value["angle_rad"].as_f64().unwrap().to_bits(), tick.angle_rad.to_bits());
        assert_eq!(message.value["torque_nm"].as_f64().unwrap().to_bits(), tick.torque_nm.to_bits());
    }
    let counts: std::collections::BTreeMap<_, _> =
        recording.channels().into_iter().map(|c| (c.topic, c.messages)).collect();
    assert_eq!(counts["/ve"], experiment.recording.ve.len() as u64);
    assert_eq!(counts["/wave"], 2000);
    assert_eq!(counts["/energy"], 2001);
    // purely visual channels at the display rate: 60 Hz over 2 s
    assert!((119..=121).contains(&counts["/tf"]), "{counts:?}");
    let audit = recording.energy_audit();
    assert!(audit.matches, "{audit:?}");
    assert_eq!(audit.device_energy_final_j, summary["device_energy_final_j"].as_f64().unwrap());
    assert_eq!(audit.device_energy_min_j, summary["device_energy_min_j"].as_f64().unwrap());
    let figures = &recording.metadata()["summary"];
    for key in [
        "torque_ripple_sd_nm",
        "ripple_frequency_hz",
        "saturated_fraction",
        "felt_stiffness_nm_per_rad",
        "device_energy_true_min_j",
    ] {
        assert_eq!(figures[key], summary[key].to_string(), "{key}");
    }
    assert_eq!(figures["basis"], "true");
    let run = &recording.metadata()["run"];
    assert_eq!(run["b"], "1.5");
    assert_eq!(run["wall.stiffness_nm_per_rad"], "100.0");
    let events: Vec<_> =
        recording.topic("/events").filter_map(|m| m.value["message"].as_str().map(str::to_owned)).collect();
    for expected in ["run start: scheme wave", "contact begin", "classified stable"] {
        assert!(events.iter().any(|e| e == expected), "{expected} missing from {events:?}");
    }
}

/// A recording judged again from its telemetry gets the run's own figures and verdict: one
/// summary sink and one classification for live runs and recordings.
#[test]
fn a_recording_is_judged_as_its_run_was() {
    let best = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/best-wall.toml");
    let cases: [(&str, &[&str]); 6] = [
        ("judged-wave.mcap", &["--duration", "3"]),
        ("judged-best.mcap", &["--duration", "3", "--config", best]),
        ("judged-first.mcap", &["--duration", "12", "--downsample", "first"]),
        ("judged-conventional.mcap", &["--duration", "3", "--scheme", "conventional"]),
        ("judged-saturated.mcap", &["--duration", "2", "--b", "10"]),
        (
            "judged-free.mcap",
            &["--duration", "3", "--scenario", "free-space", "--scheme", "conventional", "--damping", "2"],
        ),
    ];
    let mut verdicts = Vec::new();
    for (name, extra) in cases {
        let (path, mut run) = record(name, extra);
        let report = json(&["inspect", path.to_str().unwrap(), "--json"]);
        assert_eq!(report["judged_agrees"], true, "{name}: {report}");
        let mut judged = report["judged"].clone();
        // what only the live run knows: its wall-clock time and the link's losses
        for key in ["wall_seconds", "lost_up", "lost_down", "recording_dropped", "motor_enabled_at_end"] {
            judged[key] = serde_json::Value::Null;
            run[key] = serde_json::Value::Null;
        }
        assert_eq!(judged, run, "{name}");
        verdicts.push(run["verdict"].as_str().unwrap().to_owned());
    }
    assert_eq!(verdicts, ["stable", "stable", "through-wall", "oscillating", "saturated", "stable"]);
}

/// With drift compensation `/ve` carries the tank and the corrections, bit for bit as the run
/// computed them, and every path the shipped Foxglove layout plots is a field the recording
/// has.
#[test]
fn a_compensated_run_records_its_tank_and_the_layout_plots_only_recorded_fields() {
    let extra = ["--duration", "2", "--velocity", "lowpass:20", "--drift-compensation", "tank:0.15:0.02"];
    let (path, summary) = record("compensated.mcap", &extra);
    assert_eq!(summary["velocity"], "lowpass:20");
    assert_eq!(summary["drift_compensation"], "tank:0.15:0.02");
    let recording = Recording::open(&path).unwrap();
    let scenario = Scenario {
        duration_s: 2.0,
        velocity: "lowpass:20".parse().unwrap(),
        drift_compensation: "tank:0.15:0.02".parse().unwrap(),
        ..Scenario::default()
    };
    let experiment = simulate(&scenario.resolve().unwrap()).unwrap();
    let ves: Vec<_> = recording.topic("/ve").collect();
    assert_eq!(ves.len(), experiment.recording.ve.len());
    let mut corrected = 0;
    for (message, sample) in ves.iter().zip(&experiment.recording.ve) {
        let field = |key: &str| message.value[key].as_f64().unwrap().to_bits();
        assert_eq!(field("tank_j"), sample.ve.tank_j.unwrap().to_bits());
        assert_eq!(field("correction_rad"), sample.ve.correction_rad.to_bits());
        assert_eq!(field("stored_j"), sample.ve.stored_j.to_bits());
        corrected += usize::from(sample.ve.correction_rad != 0.0);
    }
    assert!(corrected > 10, "{corrected} corrections");
    let handles: Vec<_> = recording.topic("/handle").collect();
    for (message, tick) in handles.iter().zip(&experiment.recording.ticks) {
        assert_eq!(
            message.value["velocity_rad_s"].as_f64().unwrap().to_bits(),
            tick.velocity_rad_s.to_bits()
        );
    }
    // every plotted path, `/topic.field`, is a number in the messages of its topic (the
    // panels of the schemes' own state: `each_schemes_own_state_is_recorded_and_plotted`)
    let layout = layout();
    let mut plotted = 0;
    for (panel, config) in layout["configById"].as_object().unwrap() {
        if panel.starts_with("Plot!scheme") {
            continue;
        }
        for path in config["paths"].as_array().into_iter().flatten() {
            let value = path["value"].as_str().unwrap();
            let (topic, field) = value.split_once('.').unwrap();
            let first = recording.topic(topic).next().unwrap_or_else(|| panic!("{panel}: no {topic}"));
            assert!(first.value[field].is_number(), "{panel}: {value} is not in {topic}: {}", first.value);
            plotted += 1;
        }
    }
    assert!(plotted >= 15, "{plotted} paths");
}

/// The shipped Foxglove layout.
fn layout() -> serde_json::Value {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../foxglove/haptic-layout.json");
    serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

/// The `/energy` fields each scheme records of its own state.
const SCHEME_FIELDS: [(&str, [&str; 2]); 5] = [
    ("tdpa", ["tdpa_observer_j", "tdpa_damping_nms_per_rad"]),
    ("eba", ["eba_consumable_j", "eba_predicted_j"]),
    ("pspm", ["pspm_reservoir_j", "pspm_set_position_rad"]),
    ("wave-filter-bank", ["bank_local_stored_j", "bank_engaged"]),
    ("model-mediated", ["model_reservoir_j", "model_shortfall_rad"]),
];

/// Each scheme's own state is on `/energy` at every step, and only its own; the layout's
/// scheme panels plot them (and nothing else); the run's summary and `inspect` report them.
#[test]
fn each_schemes_own_state_is_recorded_and_plotted() {
    let layout = layout();
    let mut plotted: Vec<String> = layout["configById"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(panel, _)| panel.starts_with("Plot!scheme"))
        .flat_map(|(_, config)| config["paths"].as_array().unwrap().iter())
        .map(|p| p["value"].as_str().unwrap().strip_prefix("/energy.").unwrap().to_owned())
        .collect();
    plotted.sort();
    let mut recorded: Vec<String> = SCHEME_FIELDS.iter().flat_map(|(_, f)| f.map(str::to_owned)).collect();
    recorded.sort();
    assert_eq!(plotted, recorded, "the scheme panels plot exactly the recorded fields");
    for (scheme, _) in SCHEME_FIELDS {
        let (path, summary) =
            record(&format!("{scheme}-state.mcap"), &["--scheme", scheme, "--duration", "1"]);
        assert_eq!(summary["scheme_state"]["scheme"], scheme, "{summary}");
        let recording = Recording::open(&path).unwrap();
        let energies: Vec<_> = recording.topic("/energy").collect();
        assert_eq!(energies.len(), 1001);
        // every step (the last message is the run's end, one period later)
        for m in &energies[..1000] {
            for (other, names) in SCHEME_FIELDS {
                for name in names {
                    assert_eq!(m.value[name].is_number(), other == scheme, "{scheme}: {name} in {}", m.value);
                }
            }
        }
        let text = String::from_utf8(haptic(&["inspect", path.to_str().unwrap()]).stdout).unwrap();
        assert!(text.contains("the scheme's own state: "), "{text}");
    }
    let (path, _) = record("wave-state.mcap", &["--duration", "1"]);
    let recording = Recording::open(&path).unwrap();
    let energy = recording.topic("/energy").next().unwrap();
    assert!(
        SCHEME_FIELDS.iter().all(|(_, f)| f.iter().all(|n| energy.value.get(n).is_none())),
        "{}",
        energy.value
    );
}

/// The passivity observer `tdpa` records is the sum its own recording gives, step by step:
/// `W_k + f_k·ẋ_k·T` with `W_k = Σ f_{j−1}·(θ_j − θ_{j−1})`, from `/handle`'s angle, torque
/// (`f = −τ`: a run that never saturates) and velocity, over a run in which the controller
/// acts.
#[test]
fn the_recorded_passivity_observer_is_the_sum_of_the_recorded_steps() {
    let config = scratch().join("tdpa-observer.toml");
    let intent = r#"{ kind = "sinusoid", offset_nm = 0.1, amplitude_nm = 0.1, frequency_hz = 1.0 }"#;
    std::fs::write(&config, format!("scheme = \"tdpa\"\ninitial_angle_rad = 1.55\nintent = {intent}\n"))
        .unwrap();
    let args = [
        "--config",
        config.to_str().unwrap(),
        "--stiffness",
        "30",
        "--max-pc-damping",
        "1",
        "--duration",
        "2",
    ];
    let (path, summary) = record("tdpa-observer.mcap", &args);
    assert_eq!(summary["saturated_fraction"], 0.0, "{summary}");
    let recording = Recording::open(&path).unwrap();
    let handles: Vec<_> = recording.topic("/handle").collect();
    let energies: Vec<_> = recording.topic("/energy").collect();
    let number = |v: &serde_json::Value, key: &str| v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"));
    let (mut measured_j, mut last, mut acting) = (0.0, None, 0);
    for (handle, energy) in handles.iter().zip(&energies).take(2000) {
        let (angle, force) = (number(&handle.value, "angle_rad"), -number(&handle.value, "torque_nm"));
        if let Some((angle_before, force_before)) = last {
            measured_j += force_before * (angle - angle_before);
        }
        last = Some((angle, force));
        let observed_j = measured_j + force * number(&handle.value, "velocity_rad_s") * 1e-3;
        let recorded_j = number(&energy.value, "tdpa_observer_j");
        assert!(
            (observed_j - recorded_j).abs() <= 1e-12 + 1e-9 * recorded_j.abs(),
            "at {}: {observed_j} summed, {recorded_j} recorded",
            handle.log_time_ns
        );
        acting += usize::from(number(&energy.value, "tdpa_damping_nms_per_rad") > 0.0);
    }
    assert!(acting > 200, "the controller acted in {acting} steps");
    assert!(summary["scheme_state"]["observer_min_j"].as_f64().unwrap() < 0.0, "a deficit waited: {summary}");
}

#[test]
fn an_unstable_run_says_so_in_its_events() {
    let (path, _) = record("conventional.mcap", &["--scheme", "conventional", "--duration", "2"]);
    let recording = Recording::open(&path).unwrap();
    let events: Vec<_> =
        recording.topic("/events").filter_map(|m| m.value["message"].as_str().map(str::to_owned)).collect();
    assert!(events.iter().any(|e| e.starts_with("instability detected")), "{events:?}");
    assert!(recording.topic("/wave").next().is_none(), "no waves in the conventional scheme");
}

#[test]
fn inspect_export_and_plot_read_a_recording() {
    let (path, summary) = record("tools.mcap", &["--duration", "1"]);
    let file = path.to_str().unwrap();
    let out = haptic(&["inspect", file, "--json"]);
    assert!(out.status.success());
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["energy_audit"]["matches"], true);
    assert_eq!(report["energy_audit"]["device_energy_final_j"], summary["device_energy_final_j"]);
    assert_eq!(report["attachments"][0]["name"], "scenario.toml");
    let text = String::from_utf8(haptic(&["inspect", file]).stdout).unwrap();
    assert!(text.contains("matches the run's report"), "{text}");

    let csv = scratch().join("csv");
    assert!(haptic(&["export", file, "--csv", csv.to_str().unwrap()]).status.success());
    let handle = std::fs::read_to_string(csv.join("handle.csv")).unwrap();
    let header = handle.lines().next().unwrap();
    assert!(header.starts_with("log_time_ns,timestamp.sec,timestamp.nsec,angle_rad"), "{header}");
    assert_eq!(handle.lines().count(), 1 + 1001);
    assert!(std::fs::read_to_string(csv.join("scene.csv")).unwrap().contains("entities.1.cubes.0.size.x"));

    for figure in ["fig.png", "fig.svg"] {
        let output = scratch().join(figure);
        let out = haptic(&["plot", file, "-o", output.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let bytes = std::fs::read(&output).unwrap();
        if figure.ends_with("png") {
            assert!(bytes.starts_with(b"\x89PNG"));
        } else {
            assert!(String::from_utf8_lossy(&bytes).contains("penetration"));
        }
    }
}

/// A CSV export without its absolute times (the runs started at different wall-clock times).
fn without_times(csv: &str) -> Vec<Vec<String>> {
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let keep: Vec<bool> = rows[0]
        .iter()
        .map(|c| !(*c == "log_time_ns" || c.ends_with("timestamp.sec") || c.ends_with("timestamp.nsec")))
        .collect();
    rows.iter()
        .map(|row| row.iter().zip(&keep).filter(|(_, k)| **k).map(|(c, _)| (*c).to_owned()).collect())
        .collect()
}

/// The same run recorded in JSON and in protobuf is read back by every reader the same:
/// `inspect` (its re-judging and energy audit), `export`, `plot`.
#[test]
fn every_reader_takes_both_encodings_to_the_same_result() {
    let best = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/best-wall.toml");
    for (name, extra) in
        [("wave", &["--duration", "3"][..]), ("best", &["--duration", "3", "--config", best][..])]
    {
        let mut reports = Vec::new();
        let mut exports = Vec::new();
        let mut figures = Vec::new();
        for encoding in ["json", "protobuf"] {
            let mut args = extra.to_vec();
            args.extend(["--encoding", encoding]);
            let (path, mut run) = record(&format!("encoded-{name}.{encoding}.mcap"), &args);
            let file = path.to_str().unwrap();
            let recording = Recording::open(&path).unwrap();
            assert!(recording.channels().iter().all(|c| c.message_encoding == encoding), "{name} {encoding}");
            let mut report = json(&["inspect", file, "--json"]);
            assert_eq!(report["judged_agrees"], true, "{name} {encoding}: {report}");
            assert_eq!(report["energy_audit"]["matches"], true, "{name} {encoding}");
            for key in ["wall_seconds", "lost_up", "lost_down", "recording_dropped", "motor_enabled_at_end"] {
                report["judged"][key] = serde_json::Value::Null;
                run[key] = serde_json::Value::Null;
            }
            report["metadata"]["summary"]["wall_seconds"] = serde_json::Value::Null;
            assert_eq!(report["judged"], run, "{name} {encoding}");
            reports.push((
                report["judged"].clone(),
                report["energy_audit"].clone(),
                report["metadata"]["summary"].clone(),
            ));
            let csv = scratch().join(format!("encoded-{name}-{encoding}"));
            assert!(haptic(&["export", file, "--csv", csv.to_str().unwrap()]).status.success());
            exports.push(["handle", "ve", "wave", "energy", "tf", "scene", "events"].map(|topic| {
                without_times(&std::fs::read_to_string(csv.join(format!("{topic}.csv"))).unwrap())
            }));
            let figure = scratch().join(format!("encoded-{name}-{encoding}.svg"));
            assert!(haptic(&["plot", file, "-o", figure.to_str().unwrap()]).status.success());
            figures.push(std::fs::read_to_string(&figure).unwrap());
        }
        assert_eq!(reports[0], reports[1], "{name}");
        assert_eq!(exports[0], exports[1], "{name}");
        assert!(exports[0][0].len() > 3000, "{name}: every step exported");
        assert_eq!(figures[0], figures[1], "{name}");
    }
    assert_bad_input(&["run", "--duration", "1", "--encoding", "cbor", "--out", "x.mcap"], "--encoding");
}

/// The texts of an SVG figure, one a line.
fn svg_texts(path: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap();
    svg.split("<text")
        .skip(1)
        .filter_map(|t| Some(t.split_once('>')?.1.split('<').next()?.trim().to_owned()))
        .collect()
}

#[test]
fn fig6_draws_only_the_recorded_channels_with_units_on_every_axis() {
    let mut texts = Vec::new();
    for (name, extra) in [
        ("fig6-wave", &["--duration", "1"][..]),
        ("fig6-conventional", &["--duration", "1", "--scheme", "conventional", "--damping", "2"]),
    ] {
        let (path, _) = record(&format!("{name}.mcap"), extra);
        let figure = scratch().join(format!("{name}.svg"));
        let out = haptic(&["plot", path.to_str().unwrap(), "-o", figure.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        texts.push(svg_texts(&figure));
    }
    let (wave, conventional) = (&texts[0], &texts[1]);
    let has = |texts: &[String], what: &str| texts.iter().any(|t| t.contains(what));
    assert!(has(wave, "wave variables") && has(wave, "u, v (√W)"), "{wave:?}");
    assert!(!has(conventional, "wave variables"), "a conventional run records no waves: {conventional:?}");
    // the title names each scheme's own parameter, with its unit
    assert!(has(wave, "b = 1.5 N·m·s/rad") && has(wave, "K = 100"), "{wave:?}");
    assert!(has(conventional, "damper B = 2") && !has(conventional, "b = 1.5"), "{conventional:?}");
    for texts in [wave, conventional] {
        // the paper's run puts about 0.1 J into the device: shown in mJ, as 100, not 100000
        assert!(has(texts, "energy (mJ)") && has(texts, "penetration (mrad)") && has(texts, "torque (N·m)"));
        assert!(has(texts, "scenario paper-wall"), "the caption states the scenario: {texts:?}");
        assert!(texts.iter().all(|t| t.parse::<f64>().map_or(true, |v| v.abs() < 1000.0)), "{texts:?}");
    }
}

/// Every reader command refuses `file` with one line and exit status 2.
fn assert_refused(file: &Path, what: &str) {
    let file = file.to_str().unwrap();
    let csv = scratch().join("refused-csv");
    let figure = scratch().join("refused.png");
    for args in [
        vec!["inspect", file],
        vec!["export", file, "--csv", csv.to_str().unwrap()],
        vec!["plot", file, "-o", figure.to_str().unwrap()],
    ] {
        let out = haptic(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what} {args:?}: {stderr}");
        assert_one_error(&stderr, &format!("{what} {args:?}"));
        assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    }
}

#[test]
fn truncated_corrupt_empty_and_foreign_files_are_refused() {
    let (path, _) = record("victim.mcap", &["--duration", "1"]);
    let bytes = std::fs::read(&path).unwrap();
    let dir = scratch();
    for cut in [0, 4, 8, 100, bytes.len() / 3, bytes.len() / 2, bytes.len() - 30, bytes.len() - 1] {
        let truncated = dir.join(format!("truncated-{cut}.mcap"));
        std::fs::write(&truncated, &bytes[..cut]).unwrap();
        assert_refused(&truncated, &format!("truncated at {cut}"));
        if cut >= 8 {
            // An MCAP file cut short (a writer killed) is named so, with what to do about it.
            let out = haptic(&["inspect", truncated.to_str().unwrap()]);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(
                stderr.contains("ends before its footer") && stderr.contains("mcap recover"),
                "{cut}: {stderr}"
            );
        }
    }
    let mut flipped = bytes.clone();
    let middle = flipped.len() / 2;
    flipped[middle] ^= 0xff;
    let corrupt = dir.join("corrupt.mcap");
    std::fs::write(&corrupt, &flipped).unwrap();
    assert_refused(&corrupt, "one flipped byte");
    let random: Vec<u8> = (0..4096_u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    let noise = dir.join("random.mcap");
    std::fs::write(&noise, random).unwrap();
    assert_refused(&noise, "random bytes");
    assert_refused(&dir.join("does-not-exist.mcap"), "missing");
    assert_refused(&dir, "a folder");
}

#[test]
fn a_figure_must_be_png_or_svg() {
    let (path, _) = record("fig.mcap", &["--duration", "1"]);
    let out = haptic(&["plot", path.to_str().unwrap(), "-o", "figure.jpg"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn no_record_writes_nothing_and_a_bad_out_path_is_bad_input() {
    assert!(haptic(&["run", "--duration", "1", "--no-record"]).status.success());
    // a path for a recording that is not made is refused, not ignored
    let out = haptic(&["run", "--duration", "1", "--no-record", "--out", "never.mcap"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("--out names the recording, and --no-record makes none"));
    assert!(!scratch().join("never.mcap").exists());
    let out = haptic(&["run", "--duration", "1", "--out", "/nonexistent-dir/run.mcap"]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}

#[cfg(unix)]
fn interrupt(signal: &str, expected_code: i32) {
    let path = scratch().join(format!("interrupted-{signal}.mcap"));
    let child = long_recorded_run(&path);
    let status = Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(expected_code), "{signal}");
    // the readable report says so too, not only the JSON
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(report.contains("\nINTERRUPTED        before its end"), "{signal}: {report}");
    let recording = Recording::open(&path).expect("a finalized recording");
    let summary = &recording.metadata()["summary"];
    assert_eq!(summary["interrupted"], "true");
    let events: Vec<_> =
        recording.topic("/events").filter_map(|m| m.value["message"].as_str().map(str::to_owned)).collect();
    assert!(events.iter().any(|e| e.starts_with("run interrupted")), "{events:?}");
    assert!(recording.energy_audit().matches);
    // and so does `inspect`, with the reason it has no reference
    let inspected = haptic(&["inspect", path.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(text.contains("judged from the recording (up to its interruption)"), "{signal}: {text}");
    assert!(text.contains("no reference (the run ended early)"), "{signal}: {text}");
}

#[cfg(unix)]
#[test]
fn sigint_stops_the_run_and_leaves_a_valid_file() {
    interrupt("-INT", 130);
}

#[cfg(unix)]
#[test]
fn sigterm_stops_the_run_and_leaves_a_valid_file() {
    interrupt("-TERM", 143);
}

/// A killed process cannot finalize anything, but every chunk it completed is on disk and
/// readable (what `mcap recover` salvages).
#[cfg(unix)]
#[test]
fn a_killed_run_leaves_its_completed_chunks_readable() {
    let path = scratch().join("killed.mcap");
    let mut child = long_recorded_run(&path);
    child.kill().unwrap();
    child.wait().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert!(Recording::from_bytes("killed.mcap", &bytes).is_err(), "not finalized, so refused whole");
    let reader =
        mcap::read::LinearReader::new_with_options(&bytes, mcap::read::Options::IgnoreEndMagic.into())
            .unwrap();
    let mut messages = 0;
    for record in reader {
        let Ok(record) = record else { break };
        if let mcap::records::Record::Chunk { header, data } = record {
            let chunk = mcap::read::ChunkReader::new(header, &data).expect("a complete chunk decompresses");
            messages += chunk.filter(|r| matches!(r, Ok(mcap::records::Record::Message { .. }))).count();
        }
    }
    assert!(messages > 10_000, "only {messages} messages salvaged from {} bytes", bytes.len());
}

#[test]
fn a_fault_exits_1_and_leaves_a_recording_that_says_so() {
    for (fault, expected) in [
        ("encoder@1", "encoder not responding"),
        ("motor@0.5", "motor driver fault"),
        ("nan-ve@1", "the VE answered a non-finite value"),
    ] {
        let path = scratch().join(format!("fault-{fault}.mcap"));
        let out = haptic(&["run", "--inject-fault", fault, "--out", path.to_str().unwrap(), "--json"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{fault}: {stderr}");
        assert_one_error(&stderr, fault);
        assert!(stderr.contains(expected) && stderr.contains("motor disabled"), "{fault}: {stderr}");
        // the figures up to the fault, the fault, and the motor as the handle reports it
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the summary, as JSON");
        assert!(summary["fault"].as_str().is_some_and(|f| f.contains(expected)), "{fault}: {summary}");
        assert_eq!(summary["motor_enabled_at_end"], false, "{fault}: {summary}");
        assert!(summary["sim_seconds"].as_f64().unwrap() < 1.1, "{fault}: {summary}");
        let recording = Recording::open(&path).expect("finalized");
        let errors: Vec<_> = recording
            .topic("/events")
            .filter(|m| m.value["level"] == 4)
            .filter_map(|m| m.value["message"].as_str().map(str::to_owned))
            .collect();
        assert!(
            errors.iter().any(|e| e.starts_with("fault: ") && e.contains(expected)),
            "{fault}: {errors:?}"
        );
        // judged up to the fault: every step the run took, none invented after it
        let report = json(&["inspect", path.to_str().unwrap(), "--json"]);
        let steps = recording.topic("/handle").count() as f64;
        assert_eq!(report["judged"]["sim_seconds"].as_f64(), Some(steps * 1e-3), "{fault}: {report}");
        assert_eq!(report["judged"]["verdict"], summary["verdict"], "{fault}: {report}");
        assert_eq!(
            report["metadata"]["summary"]["fault"], summary["fault"],
            "{fault}: the summary is recorded"
        );
        let text = String::from_utf8(haptic(&["inspect", path.to_str().unwrap()]).stdout).unwrap();
        assert!(text.contains("judged from the recording (up to the fault)"), "{fault}: {text}");
        assert!(text.contains("matches the run's report"), "{fault}: the audit: {text}");
    }
    let out = haptic(&["run", "--inject-fault", "gremlin@1", "--no-record"]);
    assert_eq!(out.status.code(), Some(2));
}
