//! The task-space wave scheme on the simulated pantograph against a planar wall and on the
//! simulated 3-DOF Cartesian device against a spatial one: a hand pushes the end effector
//! into it and holds, for 60 s, at the paper's rates (`n = 50`), as `haptic run --device`
//! runs it (`haptic_lab::space`).
//!
//! Judged as a haptics reviewer would: the device stays passive (over the run it takes in at
//! least the energy it gives back, on the true angles), the end effector does not go through
//! the wall, the contact settles, and the stiffness the hand feels along the wall's normal
//! (its force over the end effector's true depth, once settled) is reported beside the wall's.

use haptic_lab::space::run::{run, SpaceReport};
use haptic_lab::space::scenario::{Space, SpaceDevice, SpaceScenario, SpaceVe};

/// `device` against `ve` of stiffness `k` at `b` and `n` for `seconds`, the hand pushing
/// 20 mm beyond the surface 15 mm ahead.
fn scenario(device: SpaceDevice, ve: SpaceVe, (b, k): (f64, f64), n: u32, seconds: f64) -> SpaceScenario {
    SpaceScenario {
        device,
        ve,
        b_ns_per_m: b,
        n,
        stiffness_n_per_m: k,
        duration_s: seconds,
        ..SpaceScenario::default()
    }
}

fn pantograph_wall(b: f64, k: f64, n: u32, seconds: f64) -> SpaceReport {
    run(&scenario(SpaceDevice::Pantograph, SpaceVe::Wall, (b, k), n, seconds)).unwrap()
}

/// Judges a 60-s run at `n = 50` as a reviewer would, printing what it measured under `name`.
fn assert_renders(name: &str, r: &SpaceReport) {
    let (b, k) = (r.scenario.b_ns_per_m, r.scenario.stiffness_n_per_m);
    eprintln!(
        "{name}, b = {b} N·s/m, K = {k} N/m: felt {:.1} N/m (closed form {:.1}), {:.4} N sideways of {:.3} N, max depth {:.2} mm, settled spread {:.4} mm, true energy in {:.3e} J (lowest {:.3e}), manipulability at least {:.3e}",
        r.felt_stiffness_n_per_m, r.closed_form_n_per_m, r.sideways_n, r.push_n, r.max_depth_m * 1e3,
        r.settled_spread_m * 1e3, r.energy.true_j.unwrap(), r.min_true_energy_j, r.min_manipulability
    );
    assert_eq!(r.ticks, 60_000);
    // passive on the true angles throughout, to rounding
    assert!(r.min_true_energy_j > -1e-6, "{name}: the device gave out {:.3e} J", -r.min_true_energy_j);
    // the hand's reference ends 20 mm inside: the environment holds it well short of that
    assert!(r.max_depth_m < 0.012, "{name}: through: {:.2} mm", r.max_depth_m * 1e3);
    // settled: the last 10 s rest within a few encoder counts (16 µm at the pantograph's tip)
    assert!(r.settled_spread_m < 1e-4, "{name}: still moving: {:.3} mm", r.settled_spread_m * 1e3);
    assert!(
        (r.felt_stiffness_n_per_m / r.closed_form_n_per_m - 1.0).abs() < 0.01,
        "{name}: felt {} vs {}",
        r.felt_stiffness_n_per_m,
        r.closed_form_n_per_m
    );
    // frictionless surfaces, a free line: nothing left across the measured direction at rest
    assert!(r.sideways_n < 0.01 * r.push_n, "{name}: {:.4} N sideways of {:.3} N", r.sideways_n, r.push_n);
    assert_eq!((r.saturated_ticks, r.stops), (0, 0), "{name}: saturated steps, stops");
    assert_eq!(r.verdict, "stable", "{name}");
}

#[test]
fn a_planar_wall_at_n_50_is_passive_and_holds_for_60_s() {
    for (b, k) in [(10.0, 1000.0), (30.0, 3000.0)] {
        assert_renders("pantograph, wall", &pantograph_wall(b, k, 50, 60.0));
    }
}

#[test]
fn a_spatial_wall_on_the_3_dof_device_at_n_50_is_passive_and_holds_for_60_s() {
    let r = run(&scenario(SpaceDevice::Cartesian, SpaceVe::Wall, (10.0, 1000.0), 50, 60.0)).unwrap();
    assert_renders("3-DOF, wall", &r);
}

/// A sphere (50 mm radius) 15 mm from the 3-DOF device's start along `(1, 1, 1)`, and a
/// disc as large ahead of the pantograph, the hand pushing towards the centre: the round
/// obstacle renders as the flat wall does.
#[test]
fn a_sphere_or_a_disc_renders_like_a_wall() {
    let r = run(&scenario(SpaceDevice::Cartesian, SpaceVe::Sphere, (10.0, 1000.0), 50, 60.0)).unwrap();
    assert_renders("3-DOF, sphere", &r);
    let r = run(&scenario(SpaceDevice::Pantograph, SpaceVe::Sphere, (10.0, 1000.0), 50, 60.0)).unwrap();
    assert_renders("pantograph, disc", &r);
}

/// A disc whose centre the hand's reference reaches (20 mm, the reference 20 mm beyond the
/// surface): the grasp pulls to the centre from anywhere on the rim, the rest is neutral
/// around it, and the end effector drifts round the disc (the scenario's physics, which the
/// default radius avoids). Measured along the surface's normal where it comes to rest, the
/// hand feels the closed form and nothing across (a frictionless surface holds no tangential
/// force); passive and held.
#[test]
fn a_disc_whose_centre_the_hand_reaches_renders_along_its_normal_wherever_it_rests() {
    let small = SpaceScenario {
        radius_m: 0.02,
        ..scenario(SpaceDevice::Pantograph, SpaceVe::Sphere, (10.0, 1000.0), 50, 60.0)
    };
    let r = run(&small).unwrap();
    assert!((r.felt_stiffness_n_per_m / r.closed_form_n_per_m - 1.0).abs() < 0.01, "{r:?}");
    assert!(r.sideways_n < 1e-3 * r.push_n, "{r:?}");
    assert!(r.min_true_energy_j > -1e-6 && r.max_depth_m < 0.012, "{r:?}");
}

/// A line fixture through the pantograph's home, 45° from the hand's push. Across the line
/// the hand feels the fixture in series with the wave's drift (the closed form again); along
/// it, nothing once at rest (the end effector has followed the hand's reference along the
/// line).
#[test]
fn a_line_fixture_holds_across_and_lets_go_along() {
    let r = run(&scenario(SpaceDevice::Pantograph, SpaceVe::Fixture, (10.0, 1000.0), 50, 60.0)).unwrap();
    assert_renders("pantograph, line fixture", &r);
}

/// Per joint on the Cartesian device (a constant Jacobian, the joint impedance `r²·b` per
/// drum): the joint scheme is the task scheme, to rounding, over 60 s against the wall.
#[test]
fn per_joint_on_a_constant_jacobian_is_the_task_scheme() {
    let task = scenario(SpaceDevice::Cartesian, SpaceVe::Wall, (10.0, 1000.0), 50, 60.0);
    let (t, j) = (run(&task).unwrap(), run(&SpaceScenario { space: Space::Joint, ..task }).unwrap());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    assert!(close(t.felt_stiffness_n_per_m, j.felt_stiffness_n_per_m), "{t:?}\n{j:?}");
    assert!(close(t.energy.true_j.unwrap(), j.energy.true_j.unwrap()), "{t:?}\n{j:?}");
    assert!(close(t.max_depth_m, j.max_depth_m) && close(t.closed_form_n_per_m, j.closed_form_n_per_m));
}

/// Per joint on the pantograph at the joint impedance that is `b·I` in task space at home:
/// passive and held as in task space, but the impedance the hand meets is the pose's
/// (`J⁻ᵀ·B_q·J⁻¹`): at the rest pose, 8 mm from home, the felt stiffness is 8 % above the
/// task scheme's, as the closed form at that pose says.
#[test]
fn per_joint_on_the_pantograph_the_felt_stiffness_is_the_poses() {
    let task = scenario(SpaceDevice::Pantograph, SpaceVe::Wall, (10.0, 1000.0), 50, 60.0);
    let joint = run(&SpaceScenario { space: Space::Joint, ..task }).unwrap();
    eprintln!(
        "per joint: felt {:.2} N/m (closed form at the rest pose {:.2}), depth {:.2} mm, lowest true energy {:.2e} J",
        joint.felt_stiffness_n_per_m, joint.closed_form_n_per_m, joint.max_depth_m * 1e3, joint.min_true_energy_j
    );
    assert_eq!(joint.verdict, "stable", "{joint:?}");
    assert!(joint.min_true_energy_j > -1e-6 && joint.max_depth_m < 0.012, "{joint:?}");
    assert!((joint.felt_stiffness_n_per_m / joint.closed_form_n_per_m - 1.0).abs() < 0.01, "{joint:?}");
    let task = run(&task).unwrap();
    assert!(joint.felt_stiffness_n_per_m > 1.05 * task.felt_stiffness_n_per_m, "{joint:?}\n{task:?}");
}

/// Below `n ≈ 20` the plain multirate wave loop on this device goes unstable at moderate `b`
/// (the energy is created in the torque's hold, the transform stays passive), as it does on
/// a bare mass (docs/multi-axis.md): `n = 5` at `b = 10` breaks out, `n = 20` holds.
#[test]
fn the_small_n_limit_of_the_wave_loop_shows() {
    let unstable = pantograph_wall(10.0, 1000.0, 5, 20.0);
    assert!(
        unstable.min_true_energy_j < -1e-2 && unstable.energy.hold_j < -1.0,
        "n = 5: {:.3e} J",
        unstable.min_true_energy_j
    );
    assert_ne!(unstable.verdict, "stable");
    let stable = pantograph_wall(10.0, 1000.0, 20, 20.0);
    assert!(stable.min_true_energy_j > -1e-6 && stable.max_depth_m < 0.012);
    assert!((stable.felt_stiffness_n_per_m / stable.closed_form_n_per_m - 1.0).abs() < 0.01);
    assert_eq!(stable.verdict, "stable");
}

/// The rendered force's ripple at rest is the velocity estimate's quantum times `b` (one
/// encoder count at the tip over one period): with 10 000 counts per revolution at
/// `b = 30 N·s/m` the contact buzzes (the force swings by more than the push) and the verdict
/// says so, though the device stays passive; 16 times finer, it is a few per cent of the push.
#[test]
fn a_coarse_encoder_at_a_high_impedance_chatters_and_is_judged_so() {
    let at = |counts_per_rev| {
        run(&SpaceScenario {
            counts_per_rev,
            ..scenario(SpaceDevice::Pantograph, SpaceVe::Wall, (30.0, 1000.0), 50, 20.0)
        })
        .unwrap()
    };
    let coarse = at(10_000);
    assert_eq!(coarse.verdict, "chattering", "{coarse:?}");
    assert!(coarse.force_ripple_peak_to_peak_n > coarse.push_n && coarse.min_true_energy_j > -1e-6);
    let fine = at(160_000);
    assert_eq!(fine.verdict, "stable", "{fine:?}");
    assert!(fine.force_ripple_peak_to_peak_n < 0.1 * fine.push_n, "{fine:?}");
    assert!(fine.force_ripple_sd_n < coarse.force_ripple_sd_n / 8.0, "{fine:?} {coarse:?}");
}

/// The ripple of the pantograph's wall against the encoders' resolution and `b`, quoted in
/// docs/multi-axis.md: `cargo test -p haptic-tests --test multi_axis_walls
/// ripple_sweep -- --ignored --nocapture`.
#[test]
#[ignore = "a sweep over the encoders' resolution and b for the docs"]
fn ripple_sweep() {
    for counts_per_rev in [10_000u32, 40_000, 160_000, 640_000] {
        for b in [3.0, 10.0, 30.0] {
            let r = run(&SpaceScenario {
                counts_per_rev,
                ..scenario(SpaceDevice::Pantograph, SpaceVe::Wall, (b, 1000.0), 50, 60.0)
            })
            .unwrap();
            eprintln!(
                "counts {counts_per_rev:6} b {b:4}: felt {:6.1} (closed form {:6.1}) ripple sd {:.4} N p-p {:.4} N of {:.3} N, spread {:.4} mm, lowest true {:+.2e} J, {}",
                r.felt_stiffness_n_per_m, r.closed_form_n_per_m, r.force_ripple_sd_n, r.force_ripple_peak_to_peak_n,
                r.push_n, r.settled_spread_m * 1e3, r.min_true_energy_j, r.verdict
            );
        }
    }
}

/// The sweep quoted in docs/multi-axis.md: `cargo test -p haptic-tests --test
/// multi_axis_walls sweep -- --ignored --nocapture`.
#[test]
#[ignore = "a 20-s sweep over n and b for the docs"]
fn sweep() {
    for n in [1u32, 2, 5, 10, 20, 50, 100] {
        for b in [1.0, 3.0, 10.0, 30.0, 100.0] {
            let r = pantograph_wall(b, 1000.0, n, 20.0);
            eprintln!(
                "n {n:3} b {b:5}: felt {:7.1} (closed form {:7.1}) max depth {:6.2} mm spread {:.3} mm true {:+.3e} J lowest {:+.3e} saturated {} transform {:+.3e} hold {:+.3e} {}",
                r.felt_stiffness_n_per_m, r.closed_form_n_per_m, r.max_depth_m * 1e3, r.settled_spread_m * 1e3,
                r.energy.true_j.unwrap(), r.min_true_energy_j, r.saturated_ticks, r.energy.transform_j, r.energy.hold_j, r.verdict
            );
        }
    }
}
