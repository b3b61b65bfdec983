//! The pantograph pushing a row of boxes along a rapier2d table against a rail through the
//! task-space wave scheme, for 60 s (`haptic run --device pantograph --ve boxes`): the
//! engine's world stepped once per VE period, coupled through the wave port.
//!
//! Judged as a haptics reviewer would: passive on the true joint angles throughout (the engine
//! is not passive by construction, the wave channel is), the hand held short of its
//! reference, the contact at rest once settled, and the stiffness the hand feels against the
//! row beside the rigid contact's closed form `2b/(n·T)` (what the wave's drift alone leaves of
//! a rigid wall), which it falls short of: the impacts of the puck on the boxes, inside one
//! VE period, leave the device deeper than the puck (wave variables carry no position).

use haptic_lab::space::run::{run, run_recorded, SpaceReport};
use haptic_lab::space::scenario::{SpaceDevice, SpaceScenario, SpaceVe};
use haptic_logger::axes::AxesRecording;
use haptic_logger::read::Recording;
use haptic_logger::writer::Encoding;
use std::collections::BTreeMap;

fn boxes(b: f64, n: u32, seconds: f64) -> SpaceScenario {
    SpaceScenario {
        device: SpaceDevice::Pantograph,
        ve: SpaceVe::Boxes,
        b_ns_per_m: b,
        n,
        duration_s: seconds,
        ..SpaceScenario::default()
    }
}

fn assert_holds(name: &str, r: &SpaceReport) {
    eprintln!(
        "{name}: {} felt {:.1} N/m (rigid closed form {:.1}), {:.3} N, max depth {:.2} mm of {:.1}, settled spread {:.4} mm, true energy {:.3e} J (lowest {:.3e}), ripple {:.4} N",
        r.verdict, r.felt_stiffness_n_per_m, r.closed_form_n_per_m, r.push_n, r.max_depth_m * 1e3,
        r.reach_m * 1e3, r.settled_spread_m * 1e3, r.energy.true_j.unwrap(), r.min_true_energy_j,
        r.force_ripple_sd_n
    );
    assert_eq!(r.verdict, "stable", "{name}");
    assert!(r.min_true_energy_j > -1e-6, "{name}: the device gave out {:.3e} J", -r.min_true_energy_j);
    // the row on the rail holds the hand: at rest, pressing, well short of its reference
    assert!(r.settled_spread_m < 1e-4, "{name}: still moving: {:.3} mm", r.settled_spread_m * 1e3);
    assert!(r.push_n > 0.5, "{name}: the hand presses with {:.3} N", r.push_n);
    assert!(r.max_depth_m < 0.8 * r.reach_m, "{name}: {:.2} mm deep", r.max_depth_m * 1e3);
    // softer than a rigid contact behind the wave's drift: nothing stiffer is reachable
    assert!(r.felt_stiffness_n_per_m < r.closed_form_n_per_m, "{name}");
    assert_eq!(r.saturated_ticks, 0, "{name}");
}

#[test]
fn the_pantograph_pushes_the_row_onto_the_rail_and_rests_against_it_for_60_s() {
    let slow = run(&boxes(10.0, 50, 60.0)).unwrap();
    assert_holds("b = 10, n = 50", &slow);
    assert!(slow.felt_stiffness_n_per_m > 100.0, "{}", slow.felt_stiffness_n_per_m);
    let fast = run(&boxes(10.0, 10, 60.0)).unwrap();
    assert_holds("b = 10, n = 10", &fast);
    // a faster VE drifts less: the row feels stiffer
    assert!(fast.felt_stiffness_n_per_m > 3.0 * slow.felt_stiffness_n_per_m);
}

#[test]
fn a_recording_draws_the_boxes_where_the_engine_moved_them() {
    let dir = std::env::temp_dir().join(format!("haptic-boxes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("boxes.mcap");
    let scenario = boxes(10.0, 50, 3.0);
    let mut recording =
        AxesRecording::create(&path, Encoding::Json, (0, scenario.period_ns()), BTreeMap::new(), &[])
            .unwrap();
    run_recorded(&scenario, Some(&mut recording)).unwrap();
    recording.finish(BTreeMap::new()).unwrap();
    let recording = Recording::open(&path).unwrap();
    // the first box's centre in each scene (the rail is drawn first)
    let first_box: Vec<(f64, f64)> = recording
        .topic("/axes/scene")
        .map(|scene| {
            let entities = scene.value["entities"].as_array().unwrap();
            let environment = entities.iter().find(|e| e["id"] == "environment").unwrap();
            let cubes = environment["cubes"].as_array().unwrap();
            assert_eq!(cubes.len(), 3, "the rail and two boxes");
            let at = &cubes[1]["pose"]["position"];
            (at["x"].as_f64().unwrap(), at["y"].as_f64().unwrap())
        })
        .collect();
    let (start, end) = (first_box[0], first_box[first_box.len() - 1]);
    let moved_m = (end.0 - start.0).hypot(end.1 - start.1);
    // pushed up to the rail: its spacing and the second box's closed, 10 mm
    assert!((moved_m - 0.010).abs() < 1e-3, "the first box moved {:.2} mm", moved_m * 1e3);
    std::fs::remove_dir_all(&dir).ok();
}
