//! The verdict judges the controller, not the wall: every run is judged against its
//! single-rate reference, what the environment prescribes is not held against the scheme,
//! and passivity is judged with a tolerance derived from the encoder's count.
//!
//! Every test here holds the real-time lock, the virtual-time ones too: a real-time run
//! judged on keeping every deadline must not share the two cores with ten minutes of
//! simulation.

mod common;
use common::*;

/// `haptic run ARGS --no-record --json`.
fn run(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--no-record", "--json"]);
    json(&all)
}

fn prescribed(s: &serde_json::Value) -> Vec<&str> {
    s["prescribed"].as_array().map_or_else(Vec::new, |v| v.iter().filter_map(|x| x.as_str()).collect())
}

#[test]
fn a_detent_knob_turned_is_stable_and_one_rendered_at_the_motors_limit_is_not() {
    let _quiet = real_time();
    // the README's knob: 24 detents turned at 0.5 rad/s; its stick and slip wobbles 33 mrad
    // about the line (the reference's 14 mrad), passively
    let knob = run(&["--ve", "detents", "--detents", "24", "--scenario", "free-space"]);
    assert_eq!(knob["verdict"], "stable", "{knob}");
    assert_eq!(prescribed(&knob), ["oscillating"], "{knob}");
    assert_eq!(
        (knob["reference"].as_str(), knob["reference_verdict"].as_str()),
        (Some("single-rate"), Some("oscillating"))
    );
    assert_eq!(knob["passive"], true, "{knob}");
    // b = 10 drives the motor to its limit, which the reference never reaches, and hands out energy
    let harsh = run(&["--ve", "detents", "--detents", "24", "--scenario", "free-space", "--b", "10"]);
    assert_eq!(harsh["verdict"], "saturated", "{harsh}");
    assert_eq!(harsh["passive"], false, "{harsh}");
}

#[test]
fn a_push_through_a_friction_field_is_stable_and_the_undamped_conventional_scheme_is_not() {
    let _quiet = real_time();
    let push = run(&["--ve", "friction"]);
    assert_eq!(push["verdict"], "stable", "{push}");
    assert_eq!(prescribed(&push), ["runaway"], "{push}");
    let conventional = run(&["--ve", "friction", "--scheme", "conventional"]);
    assert_eq!(conventional["stable"], false, "{conventional}");
    assert_eq!(conventional["passive"], false, "{conventional}");
    // the turned knob and the friction field at 60 s: the hand turns them 30 rad, as it does
    // their references
    for ve in ["detents", "friction"] {
        let long = run(&["--ve", ve, "--scenario", "free-space", "--duration", "60"]);
        assert_eq!(long["verdict"], "stable", "{ve}: {long}");
        assert!(prescribed(&long).contains(&"runaway"), "{ve}: {long}");
    }
}

#[test]
fn a_spring_pulled_to_saturation_is_stable_and_the_undamped_conventional_scheme_is_not() {
    let _quiet = real_time();
    let pull = run(&["--ve", "spring", "--scenario", "free-space"]);
    assert_eq!(pull["verdict"], "stable", "{pull}");
    assert!(prescribed(&pull).contains(&"saturated"), "{pull}");
    assert!(pull["saturated_fraction"].as_f64().unwrap() > 0.5, "{pull}");
    let conventional = run(&["--ve", "spring", "--scenario", "free-space", "--scheme", "conventional"]);
    assert_eq!(conventional["verdict"], "saturated", "{conventional}");
    assert_eq!(conventional["passive"], false, "{conventional}");
}

#[test]
fn a_single_rate_run_is_its_own_reference_to_the_last_bit() {
    let _quiet = real_time();
    // the reference of a single-rate run is the same run: a closed form, zero error
    for ve in ["wall", "spring", "detents"] {
        let s = run(&["--ve", ve, "--scheme", "single-rate"]);
        for key in [
            "hand_force_error_rms_nm",
            "hand_force_error_peak_nm",
            "position_error_rms_rad",
            "device_energy_error_j",
        ] {
            assert_eq!(s[key].as_f64(), Some(0.0), "{ve}: {key}: {s}");
        }
        assert_eq!(s["compared_steps"], 5000, "{ve}: {s}");
    }
    // the paper's wave wall: felt 37 of the reference's 98 N·m/rad
    let wave = run(&[]);
    let ratio = wave["felt_stiffness_ratio"].as_f64().unwrap();
    assert!(
        (ratio
            - wave["felt_stiffness_nm_per_rad"].as_f64().unwrap()
                / wave["reference_felt_stiffness_nm_per_rad"].as_f64().unwrap())
        .abs()
            < 1e-12
    );
    assert!(ratio > 0.3 && ratio < 0.45, "{wave}");
    assert!(wave["hand_force_error_rms_nm"].as_f64().unwrap() > 0.0, "{wave}");
}

#[test]
fn one_count_of_encoder_noise_is_flagged_as_generating_energy_in_ten_minutes() {
    let _quiet = real_time();
    let best = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/best-wall.toml");
    let text = std::fs::read_to_string(&best).unwrap();
    let noisy = temp_file(
        "noisy-best-wall.toml",
        &text.replace("encoder_noise_counts = 0.0", "encoder_noise_counts = 1.0"),
    );
    assert_ne!(text, std::fs::read_to_string(&noisy).unwrap(), "the example sets encoder_noise_counts");
    let s = run(&["--config", noisy.to_str().unwrap(), "--duration", "600"]);
    let (generated, tolerance) =
        (s["generated_energy_j"].as_f64().unwrap(), s["passivity_tolerance_j"].as_f64().unwrap());
    // about 21 mJ handed out, against one count (0.16 mrad) at the 2 N·m peak: 0.3 mJ
    assert!(generated > 0.015 && tolerance < 1e-3, "{s}");
    assert_eq!(s["passive"], false, "{s}");
    assert_eq!(s["verdict"], "stable", "the 0.1-J bound of the verdict is not crossed: {s}");
    let clean = run(&["--config", best.to_str().unwrap(), "--duration", "600"]);
    assert_eq!(
        (clean["passive"].as_bool(), clean["generated_energy_j"].as_f64()),
        (Some(true), Some(0.0)),
        "{clean}"
    );
}

#[test]
fn a_real_time_run_is_judged_against_the_virtual_time_reference() {
    let _one_at_a_time = real_time();
    // the detent knob turned in real time: its wobble is the reference's too, excused as in
    // virtual time (without the reference the wall's criteria call it oscillating)
    let knob = ["--ve", "detents", "--detents", "24", "--scenario", "free-space", "--duration", "5"];
    let virtual_time = run(&knob);
    assert_eq!(virtual_time["verdict"], "stable", "{virtual_time}");
    let real_time_args: Vec<&str> = knob.iter().copied().chain(["--realtime"]).collect();
    // the fidelity figures say how far real time is from virtual time's reference: about as
    // far as the virtual-time run (a late step adds little)
    let error = |v: &serde_json::Value| v["hand_force_error_rms_nm"].as_f64().unwrap();
    let judged = |s: &serde_json::Value| -> Result<(), String> {
        if s["verdict"] != "stable" {
            Err(format!("verdict {}", s["verdict"]))
        } else if error(s) >= 1.5 * error(&virtual_time) + 0.01 {
            Err(format!("hand force error {} against {}", error(s), error(&virtual_time)))
        } else {
            Ok(())
        }
    };
    // a step read a period late has a velocity several times the true one, and the wave's
    // damping then saturates the motor for a few steps, as on any device: a run that missed
    // deadlines and fails is run again (this VM misses 5–270 of 5 000 in a run now and then,
    // idle; before, the test asked for a run with none, and six in a row missed some on CI)
    let (s, ()) = judged_on_time(|| (run(&real_time_args), ()), judged);
    // the reference is the scenario's, whatever the machine did
    assert_eq!(s["reference"], virtual_time["reference"], "{s}");
    assert_eq!(s["reference_verdict"], "oscillating", "{s}");
}

#[test]
fn a_live_run_has_no_reference_and_says_so() {
    let _one_at_a_time = real_time();
    let live = ["--realtime", "--live", "127.0.0.1:0", "--duration", "0.5"];
    let s = run(&live);
    assert_eq!(s["reference"], "none", "{s}");
    assert!(s.get("hand_force_error_rms_nm").is_none(), "{s}");
    assert!(s["passivity_tolerance_j"].as_f64().unwrap() > 0.0, "{s}");
    let args: Vec<&str> = ["run"].into_iter().chain(live).chain(["--no-record"]).collect();
    let out = haptic(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("judged against     passivity and boundedness alone (no reference: a live run"),
        "{text}"
    );
}

/// A run without a reference (here one with an injected fault) is judged on passivity and
/// boundedness alone: the turned knob's wobble, which the wall's criteria call
/// `oscillating`, is reported and not judged; the knob rendered at b = 10 still hands out
/// energy, and is `active`.
#[test]
fn a_run_without_a_reference_is_judged_on_passivity_and_boundedness_alone() {
    let _quiet = real_time();
    let knob = ["run", "--ve", "detents", "--detents", "24", "--scenario", "free-space", "--no-record"];
    let faulted = |extra: &[&str]| {
        let out = haptic(&[&knob[..], &["--inject-fault", "motor@4.9"], extra].concat());
        assert_eq!(out.status.code(), Some(1), "the fault ends it: {}", String::from_utf8_lossy(&out.stderr));
        out.stdout
    };
    let s: serde_json::Value = serde_json::from_slice(&faulted(&["--json"])).unwrap();
    assert_eq!((s["reference"].as_str(), s["verdict"].as_str()), (Some("none"), Some("stable")), "{s}");
    let unjudged: Vec<&str> = s["unjudged"].as_array().unwrap().iter().filter_map(|v| v.as_str()).collect();
    assert!(unjudged.contains(&"oscillating"), "{s}");
    assert_eq!(s["passive"], true, "{s}");
    let text = String::from_utf8(faulted(&[])).unwrap();
    assert!(
        text.contains("passivity and boundedness alone (no reference: the run ended early); oscillating"),
        "{text}"
    );
    assert!(text.contains("not judged without one"), "{text}");
    let harsh: serde_json::Value = serde_json::from_slice(&faulted(&["--b", "10", "--json"])).unwrap();
    assert_eq!(
        (harsh["stable"].as_bool(), harsh["verdict"].as_str()),
        (Some(false), Some("active")),
        "{harsh}"
    );
}
