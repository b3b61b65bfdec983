//! Errors as a user meets them: an error of the command line in clap's whole words (what is
//! missing, the possible values, a suggestion, the usage), and a reader that closes early
//! ending every command quietly.

mod common;
use common::*;
use std::process::{Command, Stdio};

#[test]
fn a_command_line_error_says_what_is_missing_or_what_would_do() {
    let cases: [(&[&str], &[&str]); 7] = [
        (&["export", "run.mcap"], &["--csv <DIR>", "Usage: haptic export"]),
        (&["plot", "run.mcap"], &["--output <FIG.png|FIG.svg>", "Usage: haptic plot"]),
        (&["analyze", "scattering"], &["--variables <VARIABLES>", "Usage: haptic analyze scattering"]),
        (&["sweep", "stability"], &["--out <FILE.csv>", "Usage: haptic sweep stability"]),
        (&["device"], &["--udp <ADDR>", "--serial <PATH|pty>", "Usage: haptic device"]),
        (&["run", "--scheme", "wavee"], &["possible values: wave, conventional, single-rate", "'wave'"]),
        (
            &["run", "--sheme", "wave"],
            &["unexpected argument '--sheme'", "a similar argument exists: '--scheme'"],
        ),
    ];
    for (args, says) in cases {
        let out = haptic(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_one_error(&stderr, &format!("{args:?}"));
        for words in says {
            assert!(stderr.contains(words), "{args:?} does not say {words:?}: {stderr}");
        }
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn an_io_error_names_the_file_and_what_was_tried_in_plain_words() {
    let recording = scratch().join("io-errors.mcap");
    let recording = recording.to_str().unwrap();
    assert!(haptic(&["run", "--duration", "0.2", "--out", recording]).status.success());
    let existing = temp_file("io-errors-existing.png", "");
    let existing = existing.to_str().unwrap();
    let config = temp_file("io-errors.toml", "scheme = \"wave\"\nn = 50\nbogus = 3\n");
    let cases: [(&[&str], &str); 6] = [
        (
            &["run", "--duration", "0.2", "--out", "/dev/full"],
            "/dev/full: writing the recording failed: No space left on device",
        ),
        (
            &["run", "--device", "pantograph", "--duration", "0.2", "--out", "/dev/full"],
            "/dev/full: writing the recording failed: No space left on device",
        ),
        (
            &["plot", recording, "-o", "no-such-folder/x.png"],
            "cannot create no-such-folder/x.png: No such file",
        ),
        (&["export", recording, "--csv", existing], "cannot create the folder "),
        (&["run", "--config", config.to_str().unwrap()], "line 3, column 1: unknown field `bogus`"),
        (&["inspect", "no-such-file.mcap"], "cannot read no-such-file.mcap: No such file"),
    ];
    for (args, says) in cases {
        let out = haptic(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_one_error(&stderr, &format!("{args:?}"));
        assert!(stderr.contains(says), "{args:?} does not say {says:?}: {stderr}");
        assert!(!stderr.contains("Error(") && !stderr.contains("Os {"), "{args:?}: a debug string: {stderr}");
        assert!(!stderr.contains("os error"), "{args:?}: a programmer's error code: {stderr}");
    }
}

#[test]
fn a_flag_that_cannot_take_effect_is_refused_with_the_reason() {
    let cases: [(&[&str], &str); 51] = [
        (&["run", "--seed", "3"], "--seed 3 seeds the encoder's noise and the link's losses, and this run has neither"),
        (&["run", "--device", "pantograph", "--seed", "3"], "this run has neither (--loss)"),
        (&["run", "--backend", "udp:127.0.0.1:9", "--seed", "3"], "give `haptic device` the seed"),
        (&["device", "--udp", "127.0.0.1:0", "--seed", "3"], "the link's losses are the host's"),
        (
            &["sweep", "shootout", "--losses", "0", "--seed", "3", "--out", "x.csv"],
            "this run has neither (--losses, or",
        ),
        (&["analyze", "impedance", "--seed", "3"], "--seed 3 seeds"),
        (&["sweep", "stability", "--seed", "3", "--out", "x.csv"], "--seed 3 seeds"),
        (&["run", "--ve", "friction", "--ve-integration", "explicit"], "--ve-integration says where an environment evaluates its spring, and friction has none"),
        (&["sweep", "stability", "--coupling", "300", "--out", "x.csv"], "--coupling (`coupling_nm_per_rad` in a file) applies to --scheme pspm, and the scheme is wave"),
        (&["analyze", "impedance", "--local-stiffness", "50"], "applies to --scheme wave-filter-bank, and the schemes are wave, conventional, single-rate"),
        (&["sweep", "shootout", "--schemes", "wave", "--damping", "3", "--out", "x.csv"], "--damping (the controller's damper) applies"),
        (&["analyze", "scattering", "--variables", "wave", "--n", "100", "--no-dense"], "n = 100 skips it already"),
        (&["run", "--ve-at", "udp:127.0.0.1:9", "--ve-cost-ms", "5"], "across --ve-at the VE's cost is its own"),
        (&["sweep", "zwidth", "--scheme", "conventional", "--b", "2", "--out", "x.csv"], "--b (the wave impedance) applies"),
        (&["analyze", "impedance", "--scheme", "wave", "--damping", "2"], "--damping (the controller's damper) applies"),
        (&["analyze", "impedance", "--amplitude-nm", "0"], "amplitude-nm = 0 is invalid"),
        (&["analyze", "impedance", "--ve", "spring"], "ve = spring: analyze impedance measures the rendering against the commanded wall"),
        (&["sweep", "zwidth", "--ve", "detents", "--out", "x.csv"], "ve = detents: sweep zwidth searches the wall's stiffness"),
        (&["sweep", "shootout", "--scenario", "push-release", "--out", "x.csv"], "--scenario: sweep shootout runs each condition twice"),
        (&["analyze", "impedance", "--frequencies", "1000"], "1000 Hz is at or above the control loop's Nyquist frequency, 500 Hz"),
        (&["analyze", "scattering", "--variables", "power", "--b", "2"], "--b is the wave impedance: it applies to --variables wave"),
        (&["analyze", "scattering", "--variables", "wave", "--downsample", "first"], "--downsample applies to --model implemented"),
        (
            &["sweep", "stability", "--scheme", "tdpa", "--b", "0.5:3:3", "--out", "x.csv"],
            "--b (the wave impedance) applies to --scheme wave and wave-filter-bank, and the scheme is tdpa",
        ),
        (&["sweep", "stability", "--damping", "2", "--out", "x.csv"], "--damping (the controller's damper) applies"),
        (&["sweep", "stability", "--scheme", "single-rate", "--n", "10:50:3", "--out", "x.csv"], "--n is a rate transition's"),
        (
            &["sweep", "rendering", "--scheme", "tdpa", "--compensations", "off,tank", "--out", "x.csv"],
            "a drift compensation is the wave VE's, and the scheme is tdpa",
        ),
        (&["run", "--backend", "udp:127.0.0.1:9", "--cpu", "1"], "--cpu is for a haptic loop here"),
        (&["run", "--backend", "udp:127.0.0.1:9", "--ve-cost-ms", "5"], "the loop runs on the device"),
        (&["run", "--scheme", "single-rate", "--n", "10"], "--n is a rate transition's, and --scheme single-rate has none"),
        (&["run", "--scheme", "single-rate", "--downsample", "first"], "--downsample is a rate transition's"),
        (&["run", "--scheme", "conventional", "--damping", "2", "--drift-compensation", "tank"], "--drift-compensation is the wave VE's"),
        (
            &["analyze", "impedance", "--scenario", "free-space"],
            "--scenario: analyze impedance drives the handle itself",
        ),
        (&["device", "--udp", "127.0.0.1:0", "--loss", "0.1"], "--loss is the host's"),
        (&["device", "--udp", "127.0.0.1:0", "--coupling", "300"], "--coupling is the host's"),
        (&["device", "--udp", "127.0.0.1:0", "--local-stiffness", "50"], "--local-stiffness is the host's"),
        (
            &["run", "--scheme", "conventional", "--b", "2"],
            "--b (the wave impedance) applies to --scheme wave and wave-filter-bank, and the scheme is conventional",
        ),
        (
            &["run", "--damping", "2"],
            "--damping (the controller's damper) applies to --scheme conventional, tdpa, eba and pspm, and the scheme is wave",
        ),
        (&["run", "--scheme", "single-rate", "--damping", "2"], "and the scheme is single-rate"),
        (&["run", "--cpu", "1", "--duration", "1"], "--cpu applies to a run in real time"),
        (&["run", "--device", "pantograph", "--rt-priority", "0"], "--rt-priority applies to a run in real time"),
        (&["run", "--link-timeout-ms", "100"], "--link-timeout-ms applies to a wire"),
        (&["run", "--device", "pantograph", "--telemetry-every", "2"], "--telemetry-every"),
        (&["run", "--ve-at", "udp:127.0.0.1:9", "--telemetry-every", "2"], "--telemetry-every applies to a device on a wire"),
        (&["run", "--no-record", "--encoding", "protobuf"], "--encoding is the recording's, and --no-record makes none"),
        (&["run", "--live-rate", "50"], "--live-rate is the live view's: give it with --live"),
        (&["device", "--udp", "127.0.0.1:0", "--b", "2"], "--b is the host's"),
        (
            &["device", "--udp", "127.0.0.1:0", "--detents", "24"],
            "--ve (or an environment's flag) is the host's",
        ),
        (
            &["run", "--inject-fault", "motor@9", "--duration", "1"],
            "fault time = 9 is invalid: must be before the run ends",
        ),
        (
            &["run", "--ve-cost-ms", "5", "--duration", "1"],
            "ve-cost-ms = 5 is invalid: must be 0 unless the run is in real time",
        ),
        (
            &["run", "--ve", "detents", "--stiffness", "50"],
            "--stiffness applies to --ve wall and --ve block, and the environment is detents",
        ),
        (
            &["sweep", "stability", "--ve", "spring", "--wall-damping", "1", "--out", "x.csv"],
            "--wall-damping applies to --ve wall",
        ),
    ];
    for (args, says) in cases {
        assert_bad_input(args, says);
    }
    // what does take effect still runs: the block's contact is the wall's; a scheme's own
    // flags with it
    for args in [
        &["run", "--ve", "block", "--stiffness", "50", "--duration", "0.2", "--no-record"][..],
        &["run", "--scheme", "tdpa", "--damping", "2", "--duration", "0.2", "--no-record"],
        &["run", "--scheme", "wave-filter-bank", "--b", "2", "--duration", "0.2", "--no-record"],
        &["run", "--duration", "0.2", "--out", "takes-effect.mcap", "--encoding", "protobuf"],
        &["run", "--loss", "0.1", "--seed", "3", "--duration", "0.2", "--no-record"],
        &["run", "--ve", "spring", "--ve-integration", "explicit", "--duration", "0.2", "--no-record"],
    ] {
        let out = haptic(args);
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn a_bad_or_misplaced_parameter_of_a_scheme_is_one_line_exit_2() {
    let config = temp_file("bad-coupling.toml", "scheme = \"pspm\"\ncoupling_nm_per_rad = -5.0\n");
    let config = config.to_str().unwrap();
    let misplaced = temp_file("misplaced-coupling.toml", "scheme = \"wave\"\ncoupling_nm_per_rad = 300.0\n");
    let misplaced = misplaced.to_str().unwrap();
    let cases: [(&[&str], &str); 11] = [
        (
            &["run", "--scheme", "wave-filter-bank", "--local-stiffness", "-5"],
            "local-stiffness = -5 is invalid",
        ),
        (
            &["run", "--scheme", "wave-filter-bank", "--local-damping", "NaN"],
            "local-damping = NaN is invalid",
        ),
        // a parameter of another scheme is refused, not ignored
        (
            &["run", "--local-stiffness", "300"],
            "--local-stiffness (`local_stiffness_nm_per_rad` in a file) applies to --scheme wave-filter-bank, and the scheme is wave",
        ),
        (
            &["run", "--scheme", "eba", "--coupling", "300"],
            "--coupling (`coupling_nm_per_rad` in a file) applies to --scheme pspm, and the scheme is eba",
        ),
        (
            &["run", "--scheme", "pspm", "--max-pc-damping", "3"],
            "--max-pc-damping (`max_pc_damping_nms_per_rad` in a file) applies to --scheme tdpa",
        ),
        (
            &["run", "--config", misplaced],
            "--coupling (`coupling_nm_per_rad` in a file) applies to --scheme pspm, and the scheme is wave",
        ),
        (
            &["run", "--scheme", "tdpa", "--max-pc-damping", "0"],
            "max-pc-damping = 0 is invalid: must be finite and > 0",
        ),
        (
            &["run", "--scheme", "eba", "--device-damping", "-1"],
            "device-damping = -1 is invalid: must be finite and >= 0",
        ),
        (&["run", "--scheme", "pspm", "--device-damping", "NaN"], "device-damping = NaN is invalid"),
        (&["run", "--scheme", "pspm", "--coupling", "0"], "coupling = 0 is invalid: must be finite and > 0"),
        (&["run", "--config", config], "coupling = -5 is invalid: must be finite and > 0"),
    ];
    for (args, says) in cases {
        assert_bad_input(args, says);
    }
}

/// Runs `haptic args` with its stdout a pipe whose reader has gone.
fn with_stdout_closed(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(args)
        .current_dir(scratch())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_reader_that_closes_early_ends_every_command_quietly() {
    let recording = scratch().join("closed-stdout.mcap");
    let recording = recording.to_str().unwrap();
    assert!(haptic(&["run", "--duration", "0.5", "--out", recording]).status.success());
    let csv = scratch().join("closed-stdout.csv");
    let csv = csv.to_str().unwrap();
    let out = scratch().join("closed-stdout-out");
    let out = out.to_str().unwrap();
    let figure = scratch().join("closed-stdout.png");
    let figure = figure.to_str().unwrap();
    let cases: [&[&str]; 21] = [
        &["analyze", "scattering", "--variables", "power", "--points", "50"],
        &["sweep", "stability", "--b", "1.5", "--n", "10:50:2", "--duration", "0.5", "--out", csv],
        &["run", "--duration", "0.5", "--no-record"],
        &["run", "--device", "pantograph", "--duration", "0.5", "--no-record"],
        &["run", "--device", "cartesian", "--duration", "0.5", "--no-record", "--json"],
        &["export", recording, "--csv", out],
        &["plot", recording, "-o", figure],
        &["analyze", "impedance", "--frequencies", "2", "--settle-s", "0.2", "--cycles", "1", "--json"],
        &[
            "sweep",
            "zwidth",
            "--b",
            "1.5",
            "--max-stiffness",
            "100",
            "--wall-damping",
            "0.5",
            "--duration",
            "0.3",
            "--out",
            csv,
            "--json",
        ],
        &[
            "sweep",
            "rendering",
            "--estimators",
            "backward",
            "--compensations",
            "off",
            "--duration",
            "0.3",
            "--out",
            csv,
        ],
        &[
            "sweep",
            "shootout",
            "--schemes",
            "wave",
            "--stiffnesses",
            "100",
            "--ratios",
            "50",
            "--delays-ms",
            "0",
            "--losses",
            "0",
            "--duration",
            "0.3",
            "--out",
            csv,
        ],
        &["run", "--duration", "0.5", "--no-record", "--json"],
        &["inspect", recording],
        &["inspect", recording, "--json"],
        &["analyze", "scattering", "--variables", "wave", "--points", "50", "--json"],
        &["analyze", "energy", "--trials", "5"],
        &["sweep", "stability", "--b", "1.5", "--n", "10:50:2", "--duration", "0.5", "--out", csv, "--json"],
        &["--help"],
        &["run", "--help"],
        &["completions", "bash"],
        &["man"],
    ];
    for args in cases {
        let (status, stderr) = with_stdout_closed(args);
        assert!(matches!(status, Some(0 | 141)), "{args:?}: exit {status:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

#[test]
fn a_bad_value_in_a_configuration_file_names_the_file_and_one_a_flag_overrides_does_not_stop_the_run() {
    let config = temp_file("bad-b.toml", "b = nan\n");
    let path = config.to_str().unwrap();
    let out = haptic(&["run", "--config", path, "--no-record"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_one_error(&stderr, "b = nan in a file");
    assert!(stderr.contains(&format!("{path}: b = NaN is invalid: must be finite and > 0")), "{stderr}");
    // the same mistake as a flag is the flag's, not the file's, with the file or without
    for flag in
        [&["run", "--b", "nan", "--no-record"][..], &["run", "--config", path, "--b", "nan", "--no-record"]]
    {
        let out = haptic(flag);
        let said = String::from_utf8_lossy(&out.stderr);
        assert!(said.starts_with("error: b = NaN is invalid"), "{flag:?}: {said}");
    }
    // and a flag that overrides the file's bad value leaves nothing to refuse
    let fixed = haptic(&["run", "--config", path, "--b", "2", "--duration", "0.1", "--no-record"]);
    assert!(fixed.status.success(), "{}", String::from_utf8_lossy(&fixed.stderr));
}
