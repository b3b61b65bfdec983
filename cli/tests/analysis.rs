//! `haptic analyze` and `haptic sweep` as a user runs them.

mod common;
use common::*;

#[test]
fn scattering_reports_both_paths_and_the_verdict() {
    let wave =
        json(&["analyze", "scattering", "--variables", "wave", "--n", "50", "--points", "400", "--json"]);
    assert_eq!(wave["passive"], true);
    assert!((wave["block"]["sup_lambda_max"].as_f64().unwrap() - 1.0).abs() < 1e-9, "{wave}");
    assert!(wave["max_disagreement"].as_f64().unwrap() < 1e-9, "{wave}");
    let power =
        json(&["analyze", "scattering", "--variables", "power", "--n", "50", "--points", "400", "--json"]);
    assert_eq!(power["passive"], false);
    assert!(power["block"]["sup_lambda_max"].as_f64().unwrap() > 1.0);
    // the default range ends at π/T_ve, below the first pole π/((n−1)T)
    assert_eq!(power["block"]["pole_count"], 0, "{power}");
    let t = 1e-3;
    assert!((power["omega_max_rad_s"].as_f64().unwrap() - std::f64::consts::PI / (50.0 * t)).abs() < 1e-9);
    let big =
        json(&["analyze", "scattering", "--variables", "wave", "--n", "1000", "--points", "50", "--json"]);
    assert!(big["dense"].is_null(), "no dense path beyond n = 64 by default");
}

/// The grid artifact of old: up to π/T the power map has poles, and the largest grid value
/// only measured how close a grid point fell to one (the same 6.48e6 for every n, scaling
/// with the grid density squared). Now: unbounded, with the poles' locations, whatever the
/// grid; and on the default range a number that converges and grows with n (Fig. 2).
#[test]
fn scattering_on_power_variables_grows_with_n_and_does_not_depend_on_the_grid() {
    let sup = |n: &str, points: &str, extra: &[&str]| {
        let mut args =
            vec!["analyze", "scattering", "--variables", "power", "--n", n, "--points", points, "--json"];
        args.extend_from_slice(extra);
        json(&args)["block"].clone()
    };
    let (five, fifty) = (sup("5", "2000", &[]), sup("50", "2000", &[]));
    let (five, fifty) = (five["sup_lambda_max"].as_f64().unwrap(), fifty["sup_lambda_max"].as_f64().unwrap());
    assert!(fifty > 50.0 * five, "n = 5: {five}, n = 50: {fifty}");
    let coarse = sup("50", "100", &[])["sup_lambda_max"].as_f64().unwrap();
    assert!((coarse - fifty).abs() <= 1e-9 * fifty, "{coarse} vs {fifty}");
    for points in ["2000", "8000"] {
        let unbounded = sup("50", points, &["--omega-max", "3141.5926535897932"]);
        assert!(unbounded["sup_lambda_max"].is_null(), "{unbounded}");
        assert_eq!(unbounded["unbounded"], true);
        assert_eq!(unbounded["pole_count"], 625, "{unbounded}");
        let lowest = unbounded["lowest_poles_rad_s"][0].as_f64().unwrap();
        assert!((lowest - std::f64::consts::PI / 49e-3).abs() < 1e-9, "{unbounded}");
    }
}

/// Analysed as implemented, the scattering norm says what the time-domain audit says: the
/// mean rule on waves is passive, the first-sample rule gains n.
#[test]
fn scattering_of_the_rules_as_implemented_agrees_with_the_energy_audit() {
    let implemented = |rule: &str| {
        json(&[
            "analyze",
            "scattering",
            "--variables",
            "wave",
            "--model",
            "implemented",
            "--downsample",
            rule,
            "--n",
            "50",
            "--json",
        ])
    };
    let (mean, first) = (implemented("mean"), implemented("first"));
    assert_eq!(mean["passive"], true, "{mean}");
    assert!((mean["block"]["sup_lambda_max"].as_f64().unwrap() - 1.0).abs() < 1e-12, "{mean}");
    assert_eq!(first["passive"], false, "{first}");
    assert!((first["block"]["sup_lambda_max"].as_f64().unwrap() - 50.0).abs() < 1e-9, "{first}");
    // the paper's model of the same first-sample rule reads passive
    let paper = json(&["analyze", "scattering", "--variables", "wave", "--n", "50", "--json"]);
    assert_eq!(paper["passive"], true, "{paper}");
    let audit = json(&["analyze", "energy", "--downsample", "first", "--trials", "10", "--json"]);
    let wave_first =
        audit["audits"].as_array().unwrap().iter().find(|a| a["variables"] == "wave").unwrap().clone();
    assert_eq!(wave_first["passive"], false, "{wave_first}");
}

#[test]
fn scattering_writes_csv_and_fig2() {
    let csv = scratch().join("scattering.csv");
    let fig = scratch().join("fig2.png");
    let out = haptic(&[
        "analyze",
        "scattering",
        "--variables",
        "power",
        "--n",
        "10",
        "--points",
        "300",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        fig.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 301);
    assert!(text.starts_with("omega_rad_s,lambda_block,lambda_dense"));
    assert!(std::fs::read(&fig).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn the_energy_audit_finds_the_documented_verdicts() {
    let report = json(&["analyze", "energy", "--trials", "100", "--json"]);
    let verdict = |variables: &str, rule: &str| {
        report["audits"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["variables"] == variables && a["downsample"] == rule)
            .unwrap()["passive"]
            .clone()
    };
    assert_eq!(verdict("wave", "mean"), true);
    assert_eq!(verdict("wave", "first"), false);
    assert_eq!(verdict("power", "mean"), false);
    assert_eq!(verdict("power", "first"), false);
}

#[test]
fn a_stability_map_does_not_depend_on_the_thread_count() {
    let (one, two) = (scratch().join("map1.csv"), scratch().join("map2.csv"));
    for (path, threads) in [(&one, "1"), (&two, "2")] {
        let out = haptic(&[
            "sweep",
            "stability",
            "--b",
            "0.5:3:4",
            "--n",
            "10:50:4",
            "--duration",
            "2",
            "--threads",
            threads,
            "--out",
            path.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let text = std::fs::read_to_string(&one).unwrap();
    assert_eq!(text, std::fs::read_to_string(&two).unwrap());
    assert_eq!(text.lines().count(), 1 + 16);
}

#[test]
fn the_map_agrees_with_haptic_run_at_the_papers_point() {
    let wave = json(&[
        "sweep",
        "stability",
        "--b",
        "1.5",
        "--n",
        "50",
        "--out",
        scratch().join("w.csv").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(wave["points"][0]["summary"]["stable"], true);
    let conventional = json(&[
        "sweep",
        "stability",
        "--scheme",
        "conventional",
        "--damping",
        "0",
        "--n",
        "50",
        "--out",
        scratch().join("c.csv").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(conventional["points"][0]["summary"]["stable"], false);
    let run = json(&["run", "--no-record", "--json"]);
    assert_eq!(run, {
        let mut s = wave["points"][0]["summary"].clone();
        s["wall_seconds"] = run["wall_seconds"].clone();
        s
    });
    // the same with the rendering options, which the map's CSV names
    let csv = scratch().join("wb.csv");
    let options = ["--velocity", "lowpass:20", "--drift-compensation", "tank:0.15:0.02"];
    let mut args = vec!["sweep", "stability", "--b", "1.5", "--out", csv.to_str().unwrap(), "--json"];
    args.extend_from_slice(&options);
    let best = json(&args);
    let mut args = vec!["run", "--no-record", "--json"];
    args.extend_from_slice(&options);
    let run = json(&args);
    let summary = &best["points"][0]["summary"];
    assert_eq!(summary["felt_stiffness_nm_per_rad"], run["felt_stiffness_nm_per_rad"]);
    assert!(summary["felt_stiffness_nm_per_rad"].as_f64().unwrap() > 90.0, "{summary}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("velocity,drift_compensation,period_s"), "{text}");
    assert!(
        text.lines().nth(1).unwrap().starts_with("lowpass:20,tank:0.15:0.02,0.001,50,1.5,true,stable"),
        "{text}"
    );
}

#[test]
fn sweeps_over_t_and_b_and_draw_a_map() {
    let fig = scratch().join("map.png");
    let out = haptic(&[
        "sweep",
        "stability",
        "--period",
        "0.0005:0.002:3",
        "--b",
        "0.5:3:3",
        "--n",
        "50",
        "--duration",
        "2",
        "--out",
        scratch().join("tb.csv").to_str().unwrap(),
        "--plot",
        fig.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(&fig).unwrap().starts_with(b"\x89PNG"));
}

/// Z-width in what the hand feels, on both VE integrations: the wave scheme is stable up to
/// the search limit with the implicit spring but feels no stiffer than about 60 N·m/rad; the
/// single-rate reference feels what it is commanded; with an explicit spring the wave scheme
/// loses most of its range.
#[test]
fn zwidth_reports_commanded_and_felt_stiffness_on_both_integrations() {
    let csv = scratch().join("zwidth.csv");
    let fig = scratch().join("zwidth.svg");
    let out = haptic(&[
        "sweep",
        "zwidth",
        "--scheme",
        "wave,single-rate",
        "--wall-damping",
        "0.5:1:2",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        fig.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("scheme,ve_integration,velocity,drift_compensation,wall_damping,max_stable_stiffness,at_search_limit,max_felt_stiffness,commanded_at_max_felt")
    );
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_owned).collect()).collect();
    assert_eq!(rows.len(), 8, "2 schemes × 2 integrations × 2 dampings");
    let number = |row: &[String], column: usize| row[column].parse::<f64>().unwrap();
    for row in &rows {
        assert_eq!((row[2].as_str(), row[3].as_str()), ("backward", "off"), "{row:?}");
        let (k_max, felt, at) = (number(row, 5), number(row, 7), number(row, 8));
        assert!(at <= k_max * (1.0 + 1e-9) && felt > 0.0, "{row:?}");
        match (row[0].as_str(), row[1].as_str()) {
            ("wave", "implicit") => {
                assert_eq!(row[6], "true", "{row:?}");
                assert!(felt < 80.0, "stable to 1e4 commanded, felt {felt}: {row:?}");
            }
            ("wave", "explicit") => assert!(k_max < 100.0, "{row:?}"),
            ("single-rate", "explicit") => assert!((felt / at - 1.0).abs() < 0.2, "{row:?}"),
            _ => {}
        }
    }
    assert!(std::fs::read_to_string(&fig).unwrap().contains("<svg"));
    // with drift compensation and the low-passed velocity the wall is felt as commanded, up to
    // the encoder's resolution
    let best = haptic(&[
        "sweep",
        "zwidth",
        "--config",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/best-wall.toml"),
        "--ve-integration",
        "implicit",
        "--wall-damping",
        "0.5",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(best.status.success(), "{}", String::from_utf8_lossy(&best.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((row[2], row[3]), ("lowpass:20", "tank:0.15:0.02"), "{row:?}");
    assert!(row[7].parse::<f64>().unwrap() > 1000.0, "{row:?}");
}

/// The single-rate reference renders the commanded spring; the wave scheme a softer one at
/// low frequency, the stiffness it feels at rest.
#[test]
fn the_rendered_impedance_is_the_commanded_wall_at_single_rate_and_softer_with_waves() {
    let csv = scratch().join("impedance.csv");
    let fig = scratch().join("impedance.png");
    let report = json(&[
        "analyze",
        "impedance",
        "--scheme",
        "wave,single-rate",
        "--frequencies",
        "0.5:5:4",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        fig.to_str().unwrap(),
        "--json",
    ]);
    let points = report["points"].as_array().unwrap();
    assert_eq!(points.len(), 8);
    for p in points {
        let get = |key: &str| p[key].as_f64().unwrap();
        assert_eq!(p["in_contact"], true, "{p}");
        let (k, cmd, phase) =
            (get("stiffness_nm_per_rad"), get("commanded_magnitude_nms_per_rad"), get("phase_deg"));
        match p["scheme"].as_str().unwrap() {
            "single-rate" => {
                assert!((k - 100.0).abs() < 3.0, "{p}");
                assert!((get("magnitude_nms_per_rad") / cmd - 1.0).abs() < 0.03, "{p}");
                assert!((phase - get("commanded_phase_deg")).abs() < 2.0, "{p}");
            }
            _ if get("frequency_hz") < 1.0 => assert!((25.0..50.0).contains(&k), "{p}"),
            _ => assert!(k < 50.0, "{p}"),
        }
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 9);
    assert!(text.starts_with("scheme,frequency_hz,magnitude_nms_per_rad,phase_deg"));
    assert!(std::fs::read(&fig).unwrap().starts_with(b"\x89PNG"));
}

/// The rendering sweep: every estimator × compensation, the figures the run reports, and the
/// trade-off it exists to show (at K = 1 000: without compensation the wall is soft, with it
/// stiff; the backward difference then buzzes, the low-pass does not).
#[test]
fn the_rendering_sweep_shows_what_each_option_does() {
    let (csv, fig) = (scratch().join("rendering.csv"), scratch().join("rendering.png"));
    let args = [
        "sweep",
        "rendering",
        "--stiffness",
        "1000",
        "--estimators",
        "backward,lowpass:20",
        "--compensations",
        "off,tank:0.15:0.02",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        fig.to_str().unwrap(),
        "--json",
    ];
    let points = json(&args);
    let points = points.as_array().unwrap();
    assert_eq!(points.len(), 4);
    let at = |velocity: &str, drift: &str| {
        let p =
            points.iter().find(|p| p["velocity"] == velocity && p["drift_compensation"] == drift).unwrap();
        let s = &p["summary"];
        assert_eq!(s["verdict"], "stable", "{p}");
        (s["felt_stiffness_nm_per_rad"].as_f64().unwrap(), s["torque_ripple_sd_nm"].as_f64().unwrap())
    };
    let (soft, _) = at("backward", "off");
    let (stiff_buzzing, buzz) = at("backward", "tank:0.15:0.02");
    let (stiff_quiet, quiet) = at("lowpass:20", "tank:0.15:0.02");
    assert!(soft < 100.0 && stiff_buzzing > 500.0 && stiff_quiet > 500.0, "{points:?}");
    assert!(buzz > 0.03 && quiet < 0.01, "{buzz} {quiet}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("velocity,drift_compensation,b,summary.scheme"), "{text}");
    assert_eq!(text.lines().count(), 5);
    assert!(std::fs::read(&fig).unwrap().starts_with(b"\x89PNG"));
}

/// The shoot-out on a small grid: one row a scheme and condition, in the grid's order, the
/// Markdown table beside the CSV, and what the physics says: with 100 ms of delay the wave
/// scheme holds the wall and single rate (power variables through a delay) does not.
#[test]
fn the_shootout_runs_every_scheme_on_every_condition() {
    let (csv, md, fig) =
        (scratch().join("shootout.csv"), scratch().join("shootout.md"), scratch().join("shootout.png"));
    let args = [
        "sweep",
        "shootout",
        "--schemes",
        "wave,single-rate",
        "--stiffnesses",
        "100",
        "--ratios",
        "50",
        "--delays-ms",
        "0,100",
        "--losses",
        "0",
        "--out",
        csv.to_str().unwrap(),
        "--markdown",
        md.to_str().unwrap(),
        "--plot",
        fig.to_str().unwrap(),
        "--json",
    ];
    let points = json(&args);
    let points = points.as_array().unwrap();
    let order: Vec<(&str, f64)> =
        points.iter().map(|p| (p["scheme"].as_str().unwrap(), p["delay_ms"].as_f64().unwrap())).collect();
    assert_eq!(order, [("wave", 0.0), ("wave", 100.0), ("single-rate", 0.0), ("single-rate", 100.0)]);
    let verdict = |k: usize, run: &str| points[k][run]["verdict"].as_str().unwrap().to_owned();
    assert_eq!(verdict(1, "wall"), "stable", "{}", points[1]["wall"]);
    assert_ne!(verdict(3, "wall"), "stable", "{}", points[3]["wall"]);
    // the free-space run is the free-space experiment, with its drag
    assert!(points[0]["free_space"]["free_space_drag_nm"].as_f64().unwrap().abs() < 0.05, "{}", points[0]);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 5, "a header and four rows");
    let table = std::fs::read_to_string(&md).unwrap();
    assert_eq!(
        table.lines().filter(|l| l.starts_with("| wave ") || l.starts_with("| single-rate ")).count(),
        4
    );
    assert!(std::fs::metadata(&fig).unwrap().len() > 10_000, "a figure");
}

#[test]
fn bad_analysis_and_sweep_input_exits_2_with_one_line() {
    let out_csv = scratch().join("bad.csv");
    let out = out_csv.to_str().unwrap();
    for args in [
        vec!["analyze", "scattering", "--variables", "wave", "--n", "0"],
        vec!["analyze", "scattering", "--variables", "wave", "--b", "0"],
        vec!["analyze", "scattering", "--variables", "wave", "--b", "-1"],
        vec!["analyze", "scattering", "--variables", "wave", "--points", "0"],
        vec!["analyze", "scattering", "--variables", "magic"],
        vec!["analyze", "energy", "--n", "0"],
        vec!["analyze", "impedance", "--duration", "5"],
        vec!["analyze", "impedance", "--frequencies", "0:2:3"],
        vec!["analyze", "impedance", "--cycles", "0"],
        vec!["analyze", "impedance", "--amplitude-nm", "-1"],
        vec!["analyze", "impedance", "--watchdog", "5"],
        vec!["sweep", "zwidth", "--inject-fault", "motor@1", "--out", out],
        vec!["sweep", "stability", "--b", "1:2:2", "--inject-fault", "nan-ve@1", "--out", out],
        vec!["sweep", "stability", "--b", "3:1:4", "--out", out],
        vec!["sweep", "stability", "--b", "1:3:0", "--out", out],
        vec!["sweep", "stability", "--b", "a:b:c", "--out", out],
        vec!["sweep", "stability", "--n", "0:10:3", "--out", out],
        vec!["sweep", "stability", "--b", "0:1:3", "--out", out],
        vec![
            "sweep",
            "stability",
            "--b",
            "1:2:2",
            "--n",
            "10:20:2",
            "--period",
            "0.001:0.002:2",
            "--out",
            out,
        ],
        vec!["sweep", "stability", "--b", "1", "--out", out, "--plot", "map.jpg"],
        vec!["sweep", "zwidth", "--wall-damping", "2:1:3", "--out", out],
        vec!["sweep", "zwidth", "--min-stiffness", "10", "--max-stiffness", "5", "--out", out],
        vec!["sweep", "rendering", "--velocity", "lowpass:20", "--out", out],
        vec!["sweep", "shootout", "--scheme", "wave", "--out", out],
        vec!["sweep", "shootout", "--loss", "0.1", "--out", out],
        vec!["sweep", "shootout", "--stiffnesses", "-5", "--out", out],
        vec!["sweep", "shootout", "--ratios", "0", "--out", out],
        vec!["sweep", "rendering", "--estimators", "lowpass:0", "--out", out],
        vec!["sweep", "rendering", "--compensations", "tank:2", "--out", out],
        vec!["sweep", "rendering", "--b", "0:1:3", "--out", out],
        vec!["sweep", "stability", "--velocity", "foaw:500", "--out", out],
    ] {
        let result = haptic(&args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{args:?}: {stderr}");
        assert_one_error(&stderr, &format!("{args:?}"));
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
