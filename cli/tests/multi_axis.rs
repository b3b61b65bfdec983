//! `haptic run --device pantograph|cartesian`, as a user runs it: the summary's figures, the
//! flags that set the run, and the ones refused.

mod common;
use common::*;

fn felt_and_closed_form(report: &serde_json::Value) -> (f64, f64) {
    (report["felt_stiffness_n_per_m"].as_f64().unwrap(), report["closed_form_n_per_m"].as_f64().unwrap())
}

#[test]
fn the_pantograph_against_the_default_wall_feels_the_closed_form_and_stays_passive() {
    let r = json(&["run", "--device", "pantograph", "--no-record", "--json"]);
    assert_eq!(r["verdict"], "stable", "{r}");
    assert_eq!((r["axes"].as_u64(), r["ticks"].as_u64()), (Some(2), Some(5000)));
    let (felt, closed) = felt_and_closed_form(&r);
    assert!((closed - 2000.0 / 7.0).abs() < 1e-9, "{closed}");
    assert!((felt / closed - 1.0).abs() < 0.01, "felt {felt} vs {closed}");
    assert!(r["min_true_energy_j"].as_f64().unwrap() > -1e-6, "{r}");
    assert!(r["max_depth_m"].as_f64().unwrap() < 0.012, "{r}");
    assert_eq!((r["saturated_ticks"].as_u64(), r["stops"].as_u64()), (Some(0), Some(0)));
    // the readable summary says the same
    let out = haptic(&["run", "--device", "pantograph", "--no-record"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("verdict stable"), "{text}");
    assert!(text.contains(&format!("felt stiffness  {felt:.1} N/m")), "{text}");
}

#[test]
fn the_flags_set_the_device_the_environment_and_the_wave_loop() {
    let r = json(&[
        "run",
        "--device",
        "cartesian",
        "--ve",
        "sphere",
        "--b",
        "30",
        "--n",
        "20",
        "--stiffness",
        "3000",
        "--duration",
        "4",
        "--no-record",
        "--json",
    ]);
    let s = &r["scenario"];
    assert_eq!((s["device"].as_str(), s["ve"].as_str()), (Some("cartesian"), Some("sphere")));
    assert_eq!((s["b_ns_per_m"].as_f64(), s["n"].as_u64()), (Some(30.0), Some(20)));
    assert_eq!((r["axes"].as_u64(), r["ticks"].as_u64()), (Some(3), Some(4000)));
    let (felt, closed) = felt_and_closed_form(&r);
    assert!((closed - 1.0 / (1.0 / 3000.0 + 0.02 / 60.0)).abs() < 1e-9, "{closed}");
    assert!((felt / closed - 1.0).abs() < 0.01, "felt {felt} vs {closed}");
    assert_eq!(r["verdict"], "stable", "{r}");
    // the fixture on the pantograph: held across the line, free along it
    let r = json(&["run", "--device", "pantograph", "--ve", "fixture", "--no-record", "--json"]);
    let (felt, closed) = felt_and_closed_form(&r);
    assert!((felt / closed - 1.0).abs() < 0.01, "felt {felt} vs {closed}");
    assert!(r["sideways_n"].as_f64().unwrap() < 0.01 * r["push_n"].as_f64().unwrap(), "{r}");
}

/// A scenario file names its multi-axis device in `[device] kind`; the flags override it;
/// a one-axis file does not take `--device`, nor the other commands a multi-axis file.
#[test]
fn a_scenario_file_names_the_device_and_the_flags_override_it() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/pantograph-wall.toml");
    let r = json(&["run", "--config", file, "--duration", "5", "--no-record", "--json"]);
    assert_eq!((r["scenario"]["device"].as_str(), r["ticks"].as_u64()), (Some("pantograph"), Some(5000)));
    assert_eq!(r["verdict"], "stable", "{r}");
    let r =
        json(&["run", "--config", file, "--device", "cartesian", "--duration", "2", "--no-record", "--json"]);
    assert_eq!((r["scenario"]["device"].as_str(), r["axes"].as_u64()), (Some("cartesian"), Some(3)));
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/paper-wall.toml");
    assert_bad_input(
        &["run", "--config", paper, "--device", "pantograph", "--no-record"],
        "with a one-axis --config",
    );
    assert_bad_input(
        &["sweep", "shootout", "--config", file, "--out", "x.csv"],
        "describes a multi-axis device",
    );
    let typo = temp_file("typo.toml", "[device]\nkind = \"pantograph\"\n[ve]\nstiffnes = 1.0\n");
    assert_bad_input(
        &["run", "--config", typo.to_str().unwrap(), "--no-record"],
        "line 4, column 1: unknown field `stiffnes`",
    );
}

/// `--space joint`: the transform per joint, said in the summary; on the Cartesian device the
/// same figures as in task space (a constant Jacobian).
#[test]
fn the_transform_runs_per_joint_when_asked() {
    let args = |space| ["run", "--device", "cartesian", "--space", space, "--no-record", "--json"];
    let (task, joint) = (json(&args("task")), json(&args("joint")));
    assert_eq!(
        (task["scenario"]["space"].as_str(), joint["scenario"]["space"].as_str()),
        (Some("task"), Some("joint"))
    );
    let felt = |r: &serde_json::Value| r["felt_stiffness_n_per_m"].as_f64().unwrap();
    assert!((felt(&task) / felt(&joint) - 1.0).abs() < 1e-9, "{task} {joint}");
    let out = haptic(&["run", "--device", "pantograph", "--space", "joint", "--no-record"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("wave scheme in joint space"));
}

/// `--velocity` (or `velocity` in the file) sets every joint's estimator: on a pantograph with
/// 10 000-count encoders at `b = 30 N·s/m` the backward difference chatters, a 20 Hz low-pass
/// holds the wall with a tenth of the ripple; the summary says which ran.
#[test]
fn the_joints_velocity_estimator_is_chosen_by_flag_or_file() {
    let file =
        temp_file("coarse-pantograph.toml", "[device]\nkind = \"pantograph\"\ncounts_per_rev = 10000\n");
    let run = |velocity: &str| {
        let config = file.to_str().unwrap();
        json(&[
            "run",
            "--config",
            config,
            "--b",
            "30",
            "--velocity",
            velocity,
            "--duration",
            "20",
            "--no-record",
            "--json",
        ])
    };
    let (backward, lowpass) = (run("backward"), run("lowpass:20"));
    assert_eq!(lowpass["scenario"]["velocity"], "lowpass:20", "{lowpass}");
    assert_eq!(backward["verdict"], "chattering", "{backward}");
    assert_eq!(lowpass["verdict"], "stable", "{lowpass}");
    let ripple = |r: &serde_json::Value| r["force_ripple_sd_n"].as_f64().unwrap();
    assert!(ripple(&lowpass) < ripple(&backward) / 5.0, "{lowpass} {backward}");
    let in_file =
        temp_file("lowpass-pantograph.toml", "velocity = \"foaw:16\"\n[device]\nkind = \"pantograph\"\n");
    let r = json(&["run", "--config", in_file.to_str().unwrap(), "--duration", "1", "--no-record", "--json"]);
    assert_eq!(r["scenario"]["velocity"], "foaw:16", "{r}");
    let text = String::from_utf8(
        haptic(&[
            "run",
            "--device",
            "cartesian",
            "--velocity",
            "lowpass:40",
            "--duration",
            "1",
            "--no-record",
        ])
        .stdout,
    )
    .unwrap();
    assert!(text.contains("velocity lowpass:40"), "{text}");
    assert_bad_input(
        &["run", "--device", "pantograph", "--velocity", "lowpass:0", "--no-record"],
        "velocity cutoff = 0",
    );
}

/// Over a delayed, lossy link: the summary names it, and the closed form has the round trip.
#[test]
fn a_multi_axis_run_crosses_a_delayed_lossy_link() {
    let r = json(&[
        "run",
        "--device",
        "pantograph",
        "--delay-ms",
        "100",
        "--duration",
        "20",
        "--no-record",
        "--json",
    ]);
    // 1/(1/1000 + (0.05 + 0.2)/20)
    assert!((r["closed_form_n_per_m"].as_f64().unwrap() - 1.0 / 0.0135).abs() < 1e-9, "{r}");
    assert_eq!(r["verdict"], "stable", "{r}");
    let out = haptic(&[
        "run",
        "--device",
        "pantograph",
        "--loss",
        "0.2",
        "--seed",
        "3",
        "--duration",
        "3",
        "--no-record",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("link 0 ms each way, loss 0.2 (seed 3)"), "{text}");
}

/// The table of boxes takes its own flags: how many boxes, and the friction of its contacts.
#[test]
fn the_pantograph_pushes_boxes_on_a_table() {
    let r = json(&[
        "run",
        "--device",
        "pantograph",
        "--ve",
        "boxes",
        "--boxes",
        "1",
        "--surface-friction",
        "0.5",
        "--duration",
        "8",
        "--no-record",
        "--json",
    ]);
    assert_eq!(
        (r["scenario"]["boxes"].as_u64(), r["scenario"]["box_friction"].as_f64()),
        (Some(1), Some(0.5))
    );
    assert_eq!(r["verdict"], "stable", "{r}");
    assert!(r["push_n"].as_f64().unwrap() > 0.5, "{r}");
}

/// The example file pushes the row along the rapier3d floor with the Cartesian device.
#[test]
fn the_cartesian_device_pushes_boxes_along_a_floor() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/cartesian-boxes.toml");
    let r = json(&["run", "--config", file, "--duration", "8", "--no-record", "--json"]);
    assert_eq!(
        (r["scenario"]["device"].as_str(), r["scenario"]["ve"].as_str()),
        (Some("cartesian"), Some("boxes"))
    );
    assert_eq!(r["verdict"], "stable", "{r}");
    // the row on the rail holds the hand: without the boxes it would press with next to nothing
    assert!(r["push_n"].as_f64().unwrap() > 0.5, "{r}");
}

/// `--start-rad` (or `[device] start_rad`) starts the device at other joint angles; the run
/// refuses, in one line naming the angles, a start where the linkage cannot close, one near
/// a singular pose (the left arm stretched straight: its distal link along its proximal
/// one), and one with another number of joints than the device's.
#[test]
fn the_device_starts_where_it_is_told_unless_it_cannot() {
    let path = scratch().join("start.mcap");
    let file = path.to_str().unwrap();
    let out = haptic(&[
        "run",
        "--device",
        "pantograph",
        "--start-rad",
        "2.5,0.6",
        "--duration",
        "1",
        "--out",
        file,
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let recording = haptic_logger::read::Recording::open(&path).unwrap();
    let first = recording.topic("/axes/joints").next().unwrap();
    assert_eq!(first.value["true_angle_rad"], serde_json::json!([2.5, 0.6]));
    let home = haptic(&["run", "--device", "pantograph", "--duration", "1", "--no-record", "--json"]);
    let home: serde_json::Value = serde_json::from_slice(&home.stdout).unwrap();
    assert!(home["scenario"]["start_rad"].is_null(), "{home}");
    for (start, names) in [
        ("1.0,2.2", "cannot close at joint angles [1.0000, 2.2000] rad"),
        ("1.3,1.204745297343303", "joint angles [1.3000, 1.2047] rad are too near a singular pose"),
        ("2.5", "start_rad's count of angles = 1 is invalid: must be 2 joint angles on the pantograph"),
        ("2.5,nan", "start_rad = NaN"),
    ] {
        assert_bad_input(&["run", "--device", "pantograph", "--start-rad", start, "--no-record"], names);
    }
    assert_bad_input(
        &["run", "--device", "cartesian", "--start-rad", "0,0", "--no-record"],
        "3 joint angles on the Cartesian device",
    );
    assert_bad_input(
        &["run", "--start-rad", "0,0", "--no-record"],
        "--start-rad applies to the multi-axis devices",
    );
    // refused here, before a VE across the wire is asked (nothing listens at port 9)
    assert_bad_input(
        &[
            "run",
            "--device",
            "pantograph",
            "--start-rad",
            "1.0,2.2",
            "--ve-at",
            "udp:127.0.0.1:9",
            "--no-record",
        ],
        "cannot close at joint angles",
    );
    // a start from which the wall is out of reach: the device meets its stops, and the
    // verdict says so (not "stable" against a wall it never touched)
    let stuck = json(&[
        "run",
        "--device",
        "pantograph",
        "--start-rad",
        "1.9,1.2",
        "--duration",
        "5",
        "--no-record",
        "--json",
    ]);
    assert_eq!(stuck["verdict"], "out-of-reach", "{stuck}");
    assert!(stuck["stops"].as_u64().unwrap() > 40_000, "{stuck}");
}

/// Below the stable band (`n = 5` at `b = 10`, docs/multi-axis.md) the verdict says so.
#[test]
fn a_small_rate_ratio_is_judged_unstable() {
    let r = json(&["run", "--device", "pantograph", "--n", "5", "--duration", "20", "--no-record", "--json"]);
    assert_ne!(r["verdict"], "stable", "{r}");
    assert!(r["min_true_energy_j"].as_f64().unwrap() < -1e-3, "{r}");
}

#[test]
fn what_a_multi_axis_run_does_not_take_is_refused_in_one_line() {
    for (args, names) in [
        (&["--backend", "udp:127.0.0.1:9"][..], "--backend does not apply to --device pantograph"),
        (&["--scheme", "conventional"], "--scheme (other than wave)"),
        (&["--delay-ms", "-10"], "delay-ms = -10"),
        (&["--loss", "1"], "loss = 1"),
        (&["--ve", "detents"], "--ve detents is a 1-DOF environment"),
        (&["--detents", "4"], "--detents is a flag of a 1-DOF environment"),
        (&["--b", "-1"], "b = -1"),
        (&["--n", "0"], "n = 0"),
        (&["--stiffness", "NaN"], "stiffness = NaN"),
        (&["--duration", "0"], "duration = 0"),
        (&["--surface-friction", "-0.2"], "friction = -0.2"),
        (&["--ve", "fixture", "--surface-friction", "0.2"], "0 on the fixture"),
        (&["--slide", "0.1", "--duration", "3"], "duration = 3"),
        (&["--slide", "NaN"], "slide_m = NaN"),
        (&["--ve", "boxes", "--stiffness", "500"], "--stiffness applies to the wall, sphere and fixture"),
        (
            &["--ve", "boxes", "--drift-compensation", "tank"],
            "a drift compensation is invalid: must be off with boxes",
        ),
        (&["--ve", "boxes", "--boxes", "0"], "boxes = 0"),
        (&["--ve", "boxes", "--surface-friction", "-1"], "friction = -1"),
        (&["--ve", "boxes", "--boxes", "5"], "push_m (how far the hand pushes) = 0.035"),
        (
            &["--ve", "boxes", "--ve-integration", "explicit"],
            "ve_integration = \"explicit\" is invalid: must be implicit with boxes",
        ),
        (&["--delay-ms", "2000", "--period", "0.000001"], "at most a million control periods"),
    ] {
        let mut all = vec!["run", "--device", "pantograph", "--no-record"];
        all.extend_from_slice(args);
        assert_bad_input(&all, names);
    }
    // and a multi-axis environment or transform without a multi-axis device
    assert_bad_input(&["run", "--ve", "sphere", "--no-record"], "--device pantograph or --device cartesian");
    assert_bad_input(
        &["run", "--space", "joint", "--no-record"],
        "--space applies to the multi-axis devices",
    );
    assert_bad_input(&["run", "--slide", "0.04", "--no-record"], "--slide applies to the multi-axis devices");
    assert_bad_input(
        &["run", "--surface-friction", "0.3", "--no-record"],
        "--surface-friction applies to the multi-axis devices",
    );
    assert_bad_input(&["run", "--device", "pantograph", "--space", "both"], "[possible values: task, joint]");
    assert_bad_input(&["run", "--device", "phantom"], "[possible values: pantograph, cartesian]");
}

/// `--surface-friction` and `--slide`: the hand slides the end effector along a rough wall
/// and feels its friction, said in the summary and in `--json`.
#[test]
fn a_slide_along_a_rough_wall_reports_the_friction_the_hand_felt() {
    let args =
        ["run", "--device", "pantograph", "--surface-friction", "0.4", "--slide", "0.04", "--no-record"];
    let r = json(&[&args[..], &["--json"]].concat());
    assert_eq!(r["scenario"]["friction"].as_f64(), Some(0.4));
    let felt = r["slide"]["felt_friction"].as_f64().unwrap();
    assert!((felt - 0.4).abs() < 0.03, "felt {felt}: {r}");
    assert_eq!((r["verdict"].as_str(), r["slide"]["touching"].as_f64()), (Some("stable"), Some(1.0)));
    let out = haptic(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains(&format!("felt friction {felt:.3} (friction 0.4)")),
        "{text}"
    );
    // without a slide, no slide is reported
    let r = json(&["run", "--device", "pantograph", "--no-record", "--json"]);
    assert!(r["slide"].is_null(), "{r}");
    // the friction pays the drift compensation: the hand then feels the wall's own stiffness
    let out = haptic(&[&args[..], &["--drift-compensation", "tank", "--duration", "10"]].concat());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("drift compensation tank:0.15:0.02"), "{text}");
    let felt: f64 = text
        .split("felt stiffness")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|number| number.parse().ok())
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        (felt / 1000.0 - 1.0).abs() < 0.01
            && text.contains("(K = 1000 N/m, drift compensation tank:0.15:0.02;"),
        "{text}"
    );
}

/// A multi-axis recording carries its scenario, and `inspect` judges it again from its steps:
/// every figure the steps hold (the felt stiffness, the ripple, the slide's drag, the
/// verdict…) is the run's own, in JSON and in protobuf, in task space and per joint.
#[test]
fn inspect_judges_a_multi_axis_recording_again_to_the_runs_own_figures() {
    let dir = scratch();
    for (device, space, encoding) in [
        ("pantograph", "task", "json"),
        ("pantograph", "joint", "protobuf"),
        ("cartesian", "task", "protobuf"),
    ] {
        let out = dir.join(format!("{device}-{space}.mcap"));
        let out = out.to_str().unwrap();
        let ran = haptic(&[
            "run",
            "--device",
            device,
            "--space",
            space,
            "--surface-friction",
            "0.3",
            "--slide",
            "0.03",
            "--drift-compensation",
            "tank",
            "--encoding",
            encoding,
            "--out",
            out,
        ]);
        assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
        let r = json(&["inspect", out, "--json"]);
        let name = format!("{device}, {space}, {encoding}");
        assert_eq!(r["judged_agrees"].as_bool(), Some(true), "{name}: {}", r["judged"]);
        assert_eq!(r["judged_differs"], serde_json::json!([]), "{name}");
        let summary = &r["metadata"]["summary"];
        for key in ["felt_stiffness_n_per_m", "force_ripple_sd_n", "min_true_energy_j", "max_depth_m"] {
            let judged = r["judged"][key].as_f64().unwrap();
            assert_eq!(
                summary[key].as_str().map(|s| s.parse::<f64>().unwrap()),
                Some(judged),
                "{name}: {key}"
            );
        }
        let drag = r["judged"]["slide"]["drag_n"].as_f64().unwrap();
        assert_eq!(summary["slide.drag_n"].as_str().map(|s| s.parse::<f64>().unwrap()), Some(drag), "{name}");
        let text = haptic(&["inspect", out]);
        let text = String::from_utf8_lossy(&text.stdout);
        assert!(text.contains("every figure the steps hold is the run's own"), "{name}: {text}");
    }
}

/// `haptic sweep stability --device`: a map of the multi-axis runs, each point the run
/// `haptic run --device` makes of it; a multi-axis scenario file sweeps too; what does not
/// apply is refused in one line.
#[test]
fn a_multi_axis_stability_map_is_made_of_the_runs_it_names() {
    let dir = scratch();
    let csv = dir.join("axes-map.csv");
    let png = dir.join("axes-map.png");
    let (csv, png) = (csv.to_str().unwrap(), png.to_str().unwrap());
    let args =
        ["sweep", "stability", "--device", "pantograph", "--b", "10", "--n", "5:50:2", "--duration", "3"];
    let out = haptic(&[&args[..], &["--out", csv, "--plot", png]].concat());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("1 of 2 points stable"),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(png).unwrap().len() > 10_000);
    let table = std::fs::read_to_string(csv).unwrap();
    let rows: Vec<Vec<&str>> = table.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let column = |name| header.iter().position(|h| *h == name).unwrap();
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.len() == header.len()), "{table}");
    assert_eq!((rows[0][column("n")], rows[0][column("verdict")]), ("5", "generating"), "{table}");
    assert_eq!((rows[1][column("n")], rows[1][column("verdict")]), ("50", "stable"), "{table}");
    let run = json(&[
        "run",
        "--device",
        "pantograph",
        "--b",
        "10",
        "--n",
        "50",
        "--duration",
        "3",
        "--no-record",
        "--json",
    ]);
    let felt: f64 = rows[1][column("felt_stiffness_n_per_m")].parse().unwrap();
    assert_eq!(Some(felt), run["felt_stiffness_n_per_m"].as_f64(), "{table}");
    // a multi-axis scenario file, per joint
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/pantograph-wall.toml");
    let out = haptic(&[
        "sweep",
        "stability",
        "--config",
        file,
        "--space",
        "joint",
        "--n",
        "50",
        "--duration",
        "2",
        "--out",
        csv,
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read_to_string(csv).unwrap().contains("pantograph,wall,joint,0.001,50,10,"));
    assert_bad_input(
        &["sweep", "stability", "--space", "joint", "--out", csv],
        "--space applies to the multi-axis devices",
    );
    for sweep in ["stability", "zwidth"] {
        assert_bad_input(
            &["sweep", sweep, "--device", "pantograph", "--ve", "boxes", "--out", csv],
            "--ve boxes is not swept",
        );
    }
    assert_bad_input(
        &["sweep", "stability", "--device", "cartesian", "--watchdog", "10", "--out", csv],
        "--watchdog does not apply to --device cartesian",
    );
    assert_bad_input(
        &["sweep", "stability", "--device", "cartesian", "--n", "0", "--out", csv],
        "n: 0 is not an integer",
    );
    assert_bad_input(&["sweep", "stability", "--device", "cartesian", "--b", "-1", "--out", csv], "b = -1");
}

/// `haptic sweep rendering --device`: each point the run `haptic run --device` makes of it;
/// sliding along a rough wall, drift compensation stiffens what the hand feels (friction pays
/// for it); the figure drawn; what does not apply refused.
#[test]
fn a_multi_axis_rendering_sweep_is_made_of_the_runs_it_names() {
    let dir = scratch();
    let (csv, png) = (dir.join("axes-rendering.csv"), dir.join("axes-rendering.png"));
    let (csv, png) = (csv.to_str().unwrap(), png.to_str().unwrap());
    let sliding = temp_file(
        "sliding.toml",
        "[device]\nkind = \"pantograph\"\n[ve]\nfriction = 0.3\n[hand]\nslide_m = 0.04\n",
    );
    let sliding = sliding.to_str().unwrap();
    let out = haptic(&[
        "sweep",
        "rendering",
        "--config",
        sliding,
        "--estimators",
        "backward,lowpass:50",
        "--compensations",
        "off,tank",
        "--duration",
        "8",
        "--out",
        csv,
        "--plot",
        png,
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::metadata(png).unwrap().len() > 10_000);
    let table = std::fs::read_to_string(csv).unwrap();
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = table.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let column = |name| header.iter().position(|h| *h == name).unwrap();
    assert_eq!(rows.len(), 4, "{table}");
    assert!(rows.iter().all(|r| r.len() == header.len() && r[column("verdict")] == "stable"), "{table}");
    let felt = |k: usize| rows[k][column("felt_stiffness_n_per_m")].parse::<f64>().unwrap();
    let run = json(&["run", "--config", sliding, "--duration", "8", "--no-record", "--json"]);
    assert_eq!(Some(felt(0)), run["felt_stiffness_n_per_m"].as_f64(), "backward, off: {table}");
    // (measured: 285.2 without, 997.5 N/m with the tank, K = 1 000)
    assert!(felt(1) > 3.0 * felt(0), "the tank stiffens the wall: {table}");
    assert_bad_input(
        &["sweep", "rendering", "--space", "joint", "--out", csv],
        "--space applies to the multi-axis devices",
    );
    assert_bad_input(
        &["sweep", "rendering", "--device", "pantograph", "--ve", "boxes", "--out", csv],
        "--ve boxes is not swept",
    );
    assert_bad_input(
        &["sweep", "rendering", "--device", "pantograph", "--velocity", "foaw", "--out", csv],
        "takes --estimators and --compensations",
    );
}

/// `haptic sweep zwidth --device`: the implicit VE renders every wall searched stably, and the
/// stiffest the hand feels is bounded by the wave's drift, `2b/T_ve` (400 N/m at b = 10 and
/// n = 50); the explicit VE's limit is inside the search.
#[test]
fn a_multi_axis_z_width_is_searched_in_newtons_per_metre() {
    let csv = scratch().join("axes-zwidth.csv");
    let csv = csv.to_str().unwrap();
    let out = haptic(&[
        "sweep",
        "zwidth",
        "--device",
        "pantograph",
        "--wall-damping",
        "0",
        "--duration",
        "10",
        "--out",
        csv,
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let points: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (implicit, explicit) = (&points[0], &points[1]);
    assert_eq!(
        (implicit["ve_integration"].as_str(), implicit["at_search_limit"].as_bool()),
        (Some("implicit"), Some(true))
    );
    assert_eq!(implicit["max_stable_stiffness_n_per_m"].as_f64(), Some(1e5));
    let felt = implicit["max_felt_stiffness_n_per_m"].as_f64().unwrap();
    assert!(felt < 400.0 && felt > 390.0, "{felt}");
    let limit = explicit["max_stable_stiffness_n_per_m"].as_f64().unwrap();
    assert!(explicit["at_search_limit"] == false && (100.0..300.0).contains(&limit), "{explicit}");
    assert!(std::fs::read_to_string(csv).unwrap().starts_with("ve_integration,wall_damping_ns_per_m,"));
    assert_bad_input(
        &["sweep", "zwidth", "--device", "pantograph", "--scheme", "tdpa", "--out", csv],
        "--scheme (other than wave)",
    );
    assert_bad_input(
        &["sweep", "zwidth", "--space", "joint", "--out", csv],
        "--space applies to the multi-axis devices",
    );
}

/// A multi-axis scenario file's `[safety]` budgets hold: the explicit VE, which generates
/// energy, trips the wave channel's budget; the run stops with one line, its recording
/// finished up to the trip.
#[test]
fn a_multi_axis_run_beyond_its_safety_budget_trips_and_its_recording_is_kept() {
    let file = temp_file(
        "axes-budget.toml",
        "ve_integration = \"explicit\"\n[device]\nkind = \"pantograph\"\n[safety]\nchannel_budget_j = 0.002\n",
    );
    let out = scratch().join("axes-tripped.mcap");
    let (file, out) = (file.to_str().unwrap(), out.to_str().unwrap());
    let ran = haptic(&["run", "--config", file, "--out", out]);
    let stderr = String::from_utf8_lossy(&ran.stderr);
    assert_eq!(ran.status.code(), Some(1), "{stderr}");
    assert_one_error(&stderr, "a trip");
    assert!(stderr.contains("tripped: the VE returned") && stderr.contains("(budget 0.002 J)"), "{stderr}");
    let r = json(&["inspect", out, "--json"]);
    let steps = r["channels"].as_array().unwrap().iter().find(|c| c["topic"] == "/axes/joints").unwrap()
        ["messages"]
        .as_u64()
        .unwrap();
    assert!(steps > 0 && steps < 5_000, "{steps} steps recorded");
    // the default budget (50 J) stops it later (its wave energy grows without bound: no budget
    // lets it run to the end)
    let step = |stderr: &str| -> u64 {
        let after = stderr.split("run failed at step ").nth(1).unwrap_or_else(|| panic!("{stderr}"));
        after.split(':').next().unwrap().parse().unwrap()
    };
    let plain =
        temp_file("axes-explicit.toml", "ve_integration = \"explicit\"\n[device]\nkind = \"pantograph\"\n");
    let later = haptic(&["run", "--config", plain.to_str().unwrap(), "--no-record"]);
    let later = String::from_utf8_lossy(&later.stderr);
    assert!(later.contains("(budget 50 J)") && step(&later) > step(&stderr), "{later}\n{stderr}");
    // the summary of the steps before the trip, with the fault, as `--json` prints it
    let tripped = haptic(&["run", "--config", file, "--no-record", "--json"]);
    assert_eq!(tripped.status.code(), Some(1));
    let s: serde_json::Value = serde_json::from_slice(&tripped.stdout).expect("the summary");
    assert!(s["fault"].as_str().unwrap().contains("tripped: the VE returned"), "{s}");
    assert_eq!(s["ticks"].as_u64(), Some(step(&stderr)), "the steps before the trip: {s}");
}

/// Every path the multi-axis layout plots (`/topic.field` or `/topic.field[i]`) is a number in
/// the messages of its topic: all of them on the 3-DOF device, all but the third axis's on
/// the pantograph.
#[test]
fn the_multi_axis_layout_plots_what_the_recordings_hold() {
    let layout: serde_json::Value =
        serde_json::from_str(include_str!("../../foxglove/multi-axis-layout.json")).unwrap();
    for (device, axes, encoding) in
        [("cartesian", 3, "json"), ("pantograph", 2, "json"), ("pantograph", 2, "protobuf")]
    {
        let path = scratch().join(format!("layout-{device}.{encoding}.mcap"));
        let file = path.to_str().unwrap();
        let out =
            haptic(&["run", "--device", device, "--duration", "1", "--out", file, "--encoding", encoding]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let recording = haptic_logger::read::Recording::open(&path).unwrap();
        let mut plotted = 0;
        for (panel, config) in layout["configById"].as_object().unwrap() {
            for path in config["paths"].as_array().into_iter().flatten() {
                let value = path["value"].as_str().unwrap();
                let (topic, field) = value.split_once('.').unwrap();
                let message =
                    recording.topic(topic).next().unwrap_or_else(|| panic!("{panel}: no {topic}")).value;
                let found = match field.split_once('[') {
                    Some((name, index)) => {
                        let index: usize = index.trim_end_matches(']').parse().unwrap();
                        if index >= axes {
                            continue;
                        }
                        &message[name][index]
                    }
                    None => &message[field],
                };
                assert!(found.is_number(), "{device}, {panel}: {value} is not in {topic}: {message}");
                plotted += 1;
            }
        }
        assert!(plotted >= 15, "{device}: {plotted} paths");
    }
}

/// A multi-axis run recorded in protobuf holds what its JSON recording holds, message for
/// message (as every reader sees them: the values a JSON message has; a zero without its
/// sign), and `inspect` reads and audits both.
#[test]
fn a_multi_axis_recording_in_protobuf_reads_back_as_in_json() {
    let record = |encoding: &str| {
        let path = scratch().join(format!("encodings-cartesian.{encoding}.mcap"));
        let file = path.to_str().unwrap();
        let out = haptic(&[
            "run",
            "--device",
            "cartesian",
            "--ve",
            "sphere",
            "--duration",
            "1",
            "--out",
            file,
            "--encoding",
            encoding,
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let inspected = haptic(&["inspect", file]);
        let text = String::from_utf8_lossy(&inspected.stdout).into_owned();
        assert!(
            inspected.status.success() && text.contains("matches the run's report"),
            "{encoding}: {text}"
        );
        let recording = haptic_logger::read::Recording::open(&path).unwrap();
        let cells: Vec<(String, Vec<(String, String)>)> = recording
            .messages()
            .map(|m| {
                let cells = haptic_logger::flat::flatten(&m.value)
                    .into_iter()
                    .filter(|(key, _)| !(key.ends_with("timestamp.sec") || key.ends_with("timestamp.nsec")))
                    // a zero's sign: protobuf leaves a zero off the wire, and it reads back +0
                    .map(|(key, cell)| match cell.parse::<f64>() {
                        Ok(0.0) => (key, "0.0".to_owned()),
                        _ => (key, cell),
                    })
                    .collect();
                (m.topic.clone(), cells)
            })
            .collect();
        let channels: Vec<_> =
            recording.channels().into_iter().map(|c| (c.topic, c.schema, c.message_encoding)).collect();
        (cells, channels)
    };
    let ((json, json_channels), (protobuf, protobuf_channels)) = (record("json"), record("protobuf"));
    assert!(json.len() > 3000, "{} messages", json.len());
    assert_eq!(json.len(), protobuf.len());
    for (k, (a, b)) in json.iter().zip(&protobuf).enumerate() {
        assert_eq!(a, b, "message {k}");
    }
    let schemas =
        |c: &[(String, String, String)]| c.iter().map(|(t, s, _)| (t.clone(), s.clone())).collect::<Vec<_>>();
    assert_eq!(schemas(&json_channels), schemas(&protobuf_channels));
    assert!(protobuf_channels.iter().all(|(_, _, e)| e == "protobuf"), "{protobuf_channels:?}");
}

/// `haptic export` of a multi-axis recording writes one CSV per topic, each vector one column
/// per coordinate, every step a row, the values the recording's own.
#[test]
fn a_multi_axis_recording_is_exported_one_column_per_coordinate() {
    let path = scratch().join("export-cartesian.mcap");
    let file = path.to_str().unwrap();
    let out = haptic(&["run", "--device", "cartesian", "--ve", "sphere", "--duration", "1", "--out", file]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = scratch().join("export-cartesian");
    let out = haptic(&["export", file, "--csv", csv.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = |name: &str| std::fs::read_to_string(csv.join(name)).unwrap();
    let (task, joints, energy) = (read("axes_task.csv"), read("axes_joints.csv"), read("energy.csv"));
    for table in [&task, &joints, &energy] {
        assert_eq!(table.lines().count(), 1 + 1000, "a header and a row a step");
    }
    let header: Vec<&str> = task.lines().next().unwrap().split(',').collect();
    for column in ["position_m.0", "position_m.1", "position_m.2", "force_n.2", "u_l.2", "v_l.2"] {
        assert!(header.contains(&column), "{column} in {header:?}");
    }
    // the last row is the recording's last step, as the MCAP reader reads it
    let recording = haptic_logger::read::Recording::open(&path).unwrap();
    let last = recording.topic("/axes/task").last().unwrap();
    let row: Vec<&str> = task.lines().last().unwrap().split(',').collect();
    for k in 0..3 {
        let column = header.iter().position(|c| *c == format!("position_m.{k}")).unwrap();
        let exported: f64 = row[column].parse().unwrap();
        assert_eq!(exported, last.value["position_m"][k].as_f64().unwrap(), "position_m.{k}");
    }
    // pushed along the diagonal, into the sphere: every coordinate moved
    assert!(last.value["position_m"].as_array().unwrap().iter().all(|x| x.as_f64().unwrap() > 0.01));
}

/// `/axes/task` carries both ends of the wave channel: at each VE update `u_r` is the mean of
/// the period's `u_l` (the mean downsampler, no delay), and the hold shows the `v_r` the VE
/// answered from the next step on; in contact the wall reflects (`v_r` differs from `u_r`).
#[test]
fn a_multi_axis_recording_holds_both_ends_of_the_wave_channel() {
    let path = scratch().join("waves-pantograph.mcap");
    let file = path.to_str().unwrap();
    let out = haptic(&["run", "--device", "pantograph", "--duration", "2", "--out", file]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let recording = haptic_logger::read::Recording::open(&path).unwrap();
    let wave = |m: &haptic_logger::read::Decoded, key: &str| -> Vec<f64> {
        m.value[key].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let steps: Vec<[Vec<f64>; 4]> = recording
        .topic("/axes/task")
        .map(|m| ["u_l", "v_l", "u_r", "v_r"].map(|key| wave(&m, key)))
        .collect();
    assert_eq!(steps.len(), 2000);
    let n = 50;
    let mut reflected = 0;
    for k in 0..steps.len() {
        let [_, v_l, u_r, v_r] = &steps[k];
        if (k + 1) % n == 0 {
            for i in 0..2 {
                let mean = steps[k + 1 - n..=k].iter().map(|s| s[0][i]).sum::<f64>() / n as f64;
                assert!(
                    (u_r[i] - mean).abs() <= 1e-12 * (1.0 + mean.abs()),
                    "step {k}: {u_r:?} against {mean}"
                );
            }
        } else if k > 0 {
            assert_eq!(u_r, &steps[k - 1][2], "step {k}: u_r held between updates");
        }
        if k >= n {
            assert_eq!(v_l, &steps[k - 1][3], "step {k}: the hold shows the last answer");
        }
        reflected += usize::from(u_r != v_r);
    }
    assert!(reflected > 500, "{reflected} steps with v_r != u_r");
}

/// `haptic plot` of a multi-axis recording (either encoding) draws its own figure: the end
/// effector's position and the rendered force per task direction, the joint torques per
/// joint, the energies; the Cartesian device pushed along the diagonal moves its three
/// directions alike, and those curves are drawn once with the note that says so.
#[test]
fn a_multi_axis_recording_is_plotted_per_direction_and_per_joint() {
    for (device, encoding, joints) in [("pantograph", "json", 2), ("cartesian", "protobuf", 3)] {
        let path = scratch().join(format!("plot-{device}.mcap"));
        let file = path.to_str().unwrap();
        let out =
            haptic(&["run", "--device", device, "--duration", "1", "--out", file, "--encoding", encoding]);
        assert!(out.status.success(), "{device}: {}", String::from_utf8_lossy(&out.stderr));
        let png = scratch().join(format!("plot-{device}.png"));
        let out = haptic(&["plot", file, "-o", png.to_str().unwrap()]);
        assert!(out.status.success(), "{device}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"), "{device}");
        let svg = scratch().join(format!("plot-{device}.svg"));
        assert!(haptic(&["plot", file, "-o", svg.to_str().unwrap()]).status.success(), "{device}");
        let text = std::fs::read_to_string(&svg).unwrap();
        for words in [
            &format!("{device} in task space") as &str,
            "end effector from where it started",
            "force the motors render, in task space",
            "joint torques commanded",
            "energy put into the device and the VE",
            &format!("joint {}", joints - 1),
        ] {
            assert!(text.contains(words), "{device}: no {words:?} in the figure");
        }
        let merged = text.contains("curves that coincide at every point are drawn once");
        assert_eq!(merged, device == "cartesian", "{device}: the diagonal push's curves coincide");
    }
}
