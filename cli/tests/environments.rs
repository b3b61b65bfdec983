//! `--ve NAME`, its flags and the `[ve]` table, as a user runs them; and the paper's run
//! unchanged by the environments becoming generic.

mod common;
use common::*;

use haptic_logger::read::Recording;

/// Every figure of the paper's experiment, as summarized before the refactor, comes out bit
/// for bit the same (the golden file was written by the code before it).
#[test]
fn the_papers_runs_are_bit_for_bit_those_made_before_the_refactor() {
    let golden: serde_json::Value =
        serde_json::from_str(include_str!("../../tests/golden/paper-summaries.json")).unwrap();
    for (name, case) in golden["cases"].as_object().unwrap() {
        let command = case["command"].as_str().unwrap();
        let mut args: Vec<&str> = command.split_whitespace().skip(1).collect();
        args.push("--json");
        let now = json(&args);
        for (key, then) in case["summary"].as_object().unwrap() {
            assert_eq!(&now[key], then, "{name} ({command}): {key}");
            if let (Some(a), Some(b)) = (now[key].as_f64(), then.as_f64()) {
                assert_eq!(a.to_bits(), b.to_bits(), "{name}: {key}");
            }
        }
    }
}

#[test]
fn every_environment_runs_and_names_itself() {
    for (ve, preset) in [
        ("wall", "paper-wall"),
        ("detents", "free-space"),
        ("block", "paper-wall"),
        ("friction", "free-space"),
        ("spring", "paper-wall"),
        ("rapier-boxes", "paper-wall"),
    ] {
        let s = json(&["run", "--ve", ve, "--scenario", preset, "--json"]);
        assert_eq!(s["environment"], ve);
        let figure = |key: &str| s[key].as_f64().unwrap_or_else(|| panic!("{ve}: {key}: {s}"));
        // E_ve = ΔE_stored + dissipated: what the environment stored at the start
        let stored_0 =
            figure("ve_stored_final_j") - (figure("ve_energy_final_j") - figure("ve_dissipated_j"));
        // passive: it dissipates (the detents conserve, to rounding), it started with a
        // non-negative store (boxes count their potential from the start: zero), and the
        // device gives out at most what the environment held at the start
        assert!(figure("ve_dissipated_j") >= -1e-9, "{ve}: {s}");
        assert!(stored_0 >= -1e-9, "{ve}: stored at the start {stored_0}");
        assert!(figure("device_energy_true_min_j") >= -stored_0 - 1e-3, "{ve}: {s}");
    }
}

#[test]
fn the_stack_of_boxes_renders_a_wall_and_the_block_gives_way() {
    let boxes = json(&["run", "--ve", "rapier-boxes", "--json"]);
    assert_eq!(boxes["verdict"], "stable", "{boxes}");
    // the lever rests against the stack at the paper's wall angle, holding the push
    assert!((boxes["steady_force_nm"].as_f64().unwrap() - 0.5).abs() < 0.01, "{boxes}");
    // a block on a 5 N·m/rad spring gives way about 80 mrad; the handle follows it
    let block = json(&["run", "--ve", "block", "--json"]);
    assert_eq!(block["verdict"], "stable", "{block}");
    let wall = json(&["run", "--json"]);
    assert!(
        block["ve_stored_final_j"].as_f64().unwrap() > 10.0 * wall["ve_stored_final_j"].as_f64().unwrap()
    );
}

/// A config file in the scratch folder, as a command-line argument.
fn config_file(name: &str, text: &str) -> String {
    temp_file(name, text).to_str().unwrap().to_owned()
}

#[test]
fn bad_environments_and_parameters_exit_2_with_one_line() {
    for (args, name) in [
        (&["run", "--ve", "teleporter"][..], "unknown environment 'teleporter'"),
        (&["run", "--ve", ""], "unknown environment"),
        (&["run", "--detents", "12"], "--detents applies to --ve detents"),
        (&["run", "--ve", "spring", "--block-mass", "0.1"], "--block-mass applies to --ve block"),
        (&["run", "--ve", "detents", "--detents", "0"], "detents = 0"),
        (&["run", "--ve", "detents", "--detent-torque", "-1"], "detent-torque = -1"),
        (&["run", "--ve", "detents", "--detents", "-3"], "--detents"),
        (&["run", "--ve", "block", "--block-mass", "0"], "block-mass = 0"),
        (&["run", "--ve", "block", "--block-spring", "nan"], "block-spring = NaN"),
        (&["run", "--ve", "block", "--stiffness", "-5"], "stiffness = -5"),
        (&["run", "--ve", "friction", "--coulomb", "-0.1"], "coulomb = -0.1"),
        (&["run", "--ve", "spring", "--set-point", "inf"], "set-point = inf"),
        (&["run", "--ve", "rapier-boxes", "--boxes", "0"], "boxes = 0"),
        (&["run", "--ve", "rapier-boxes", "--boxes", "20000"], "boxes = 20000"),
        (&["run", "--ve", "rapier-boxes", "--drift-compensation", "tank"], "off with --ve rapier-boxes"),
        (
            &["run", "--ve", "block", "--ve-integration", "explicit", "--drift-compensation", "tank"],
            "off with --ve block and --ve-integration explicit",
        ),
    ] {
        assert_bad_input(args, name);
    }
    let unknown_kind = config_file("ve-kind.toml", "[ve]\nkind = \"teleporter\"\n");
    assert_bad_input(&["run", "--config", &unknown_kind], "unknown variant `teleporter`");
    let unknown_field = config_file("ve-field.toml", "[ve]\nkind = \"block\"\nmass = 0.1\n");
    assert_bad_input(&["run", "--config", &unknown_field], "unknown field `mass`");
    let corrected =
        config_file("ve-tank.toml", "drift_compensation = \"tank\"\n[ve]\nkind = \"rapier-boxes\"\n");
    assert_bad_input(&["run", "--config", &corrected], "the engine integrates its own lever");
    let bad_value = config_file("ve-value.toml", "[ve]\nkind = \"detents\"\ncount = 0\n");
    assert_bad_input(&["run", "--config", &bad_value], "detents = 0");
}

#[test]
fn the_ve_table_configures_the_environment_and_flags_override_it() {
    let config =
        config_file("block.toml", "[ve]\nkind = \"block\"\nmass_kg_m2 = 0.02\nspring_nm_per_rad = 2.0\n");
    let soft = json(&["run", "--config", &config, "--json"]);
    assert_eq!(soft["environment"], "block");
    // --ve block keeps the table's parameters; --block-spring overrides one of them
    let same = json(&["run", "--config", &config, "--ve", "block", "--json"]);
    assert_eq!(soft["ve_stored_final_j"], same["ve_stored_final_j"]);
    let stiff = json(&["run", "--config", &config, "--block-spring", "20", "--json"]);
    let (soft_j, stiff_j) =
        (soft["ve_stored_final_j"].as_f64().unwrap(), stiff["ve_stored_final_j"].as_f64().unwrap());
    assert!(
        stiff_j < soft_j,
        "a stiffer block spring stores less under the same push: {stiff_j} vs {soft_j}"
    );
    // another --ve replaces the table
    let wall = json(&["run", "--config", &config, "--ve", "wall", "--json"]);
    assert_eq!(wall["environment"], "wall");
}

#[test]
fn recordings_carry_each_environments_state_and_scene() {
    let dir = scratch();
    for (ve, entity) in
        [("block", "block"), ("detents", "marks"), ("rapier-boxes", "bodies"), ("spring", "marks")]
    {
        let path = dir.join(format!("{ve}.mcap"));
        let out = haptic(&["run", "--ve", ve, "--duration", "2", "--out", path.to_str().unwrap()]);
        assert!(out.status.success(), "{ve}: {}", String::from_utf8_lossy(&out.stderr));
        let recording = Recording::open(&path).unwrap();
        let scenes: Vec<_> = recording.topic("/scene").collect();
        let last = &scenes.last().unwrap().value;
        let ids: Vec<&str> =
            last["entities"].as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap()).collect();
        assert!(ids.contains(&entity), "{ve}: {ids:?}");
        let ves: Vec<_> = recording.topic("/ve").collect();
        let last_ve = &ves.last().unwrap().value;
        match ve {
            "block" => {
                // the block moved, and the scene drew it where /ve says it is
                let body = last_ve["body_rad"].as_f64().unwrap();
                assert!(body > core::f64::consts::FRAC_PI_2 + 0.01, "{last_ve}");
                assert_eq!(last_ve["surface_rad"].as_f64(), Some(body));
            }
            "rapier-boxes" => {
                let bodies = last_ve["bodies"].as_array().unwrap();
                assert_eq!(bodies.len(), 4, "the shelf and three boxes: {last_ve}");
            }
            _ => {
                assert!(last_ve.get("surface_rad").is_none(), "{ve}: no surface: {last_ve}");
                assert!(last_ve.get("body_rad").is_none(), "{ve}: {last_ve}");
            }
        }
        let inspected = haptic(&["inspect", path.to_str().unwrap()]);
        assert!(inspected.status.success(), "{ve}: {}", String::from_utf8_lossy(&inspected.stderr));
    }
}
