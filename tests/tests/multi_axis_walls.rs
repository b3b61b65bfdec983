//! The task-space wave scheme on the simulated pantograph against a planar wall and on the
//! simulated 3-DOF Cartesian device against a spatial one: a hand pushes the end effector
//! into it and holds, for 60 s, at the paper's rates (`n = 50`).
//!
//! Judged as a haptics reviewer would: the device stays passive (over the run it takes in at
//! least the energy it gives back, on the true angles), the end effector does not go through
//! the wall, the contact settles, and the stiffness the hand feels along the wall's normal
//! (its force over the end effector's true depth, once settled) is reported beside the wall's.

use haptic_driver::axes::{AxesConfig, AxesRunner, AxesTick, Impedance, Matrix, TaskHaptic, TaskVe, Vector};
use haptic_driver::rate::RateRatio;
use haptic_hal::kinematics::{Kinematics, VelocityProduct};
use haptic_hal::VirtualClock;
use haptic_sim::cartesian::{CartesianParams, SimCartesian};
use haptic_sim::linkage::SimLinkage;
use haptic_sim::pantograph::{PantographParams, SimPantograph};
use haptic_sim::task_hand::TaskHand;
use haptic_ve::space::{Ball, HalfSpace, LineFixture, SpatialEnvironment};

/// The wall: the half-plane beyond `y = 0.11 m`, its normal tilted 15° from `−y`.
fn wall(stiffness_n_per_m: f64) -> HalfSpace<2> {
    let tilt = 15f64.to_radians();
    HalfSpace::new(
        Vector::<2>::new(0.0, 0.11),
        Vector::<2>::new(tilt.sin(), -tilt.cos()),
        stiffness_n_per_m,
        0.0,
    )
    .unwrap()
}

struct Run {
    /// The hand's mean force along the measured direction over the last 10 s, N.
    push_n: f64,
    /// The hand's mean force across it (along a wall or a fixture's free line), N.
    sideways_n: f64,
    /// The hand's force along the wall's inward normal over the true depth, last 10 s, N/m.
    felt_stiffness_n_per_m: f64,
    /// The deepest the end effector went, m.
    max_depth_m: f64,
    /// The spread of the true depth over the last 10 s, m.
    settled_spread_m: f64,
    /// Energy into the device over the run on its true angles, J (≥ 0: passive).
    true_j: f64,
    /// The lowest running `true_j`, J.
    min_true_j: f64,
    saturated_ticks: u64,
    /// Sub-steps the device's mechanical stops refused.
    stops: u64,
    /// The ledger's transform and hold shares at the end, J.
    split_j: (f64, f64),
}

/// A run of the task-space wave scheme on `device` against `environment`, the hand (already
/// in `device`) pushing along `inward`, the direction the felt stiffness is measured in, and
/// `depth_of` the end effector's depth into the environment along it.
fn run_on<K, E, const N: usize>(
    clock: &VirtualClock,
    mut device: SimLinkage<&VirtualClock, K, N>,
    environment: E,
    (inward, depth_of): (Vector<N>, impl Fn(&Vector<N>) -> f64),
    config: &AxesConfig<N>,
    seconds: u64,
) -> Run
where
    K: VelocityProduct<N, N> + Copy,
    E: SpatialEnvironment<N>,
{
    let kinematics = device.params().kinematics;
    let mut haptic = TaskHaptic::new(kinematics, config);
    let mut ve = TaskVe::new(environment, config);
    let ticks = seconds * 1000;
    let settle_from = ticks.saturating_sub(10_000);
    let (mut max_depth_m, mut min_true_j) = (0.0_f64, 0.0_f64);
    let (mut depths, mut pushes, mut sideways) = (Vec::new(), Vec::new(), Vec::new());
    let outcome = AxesRunner::new(config.period_ns, ticks)
        .run(&mut device, clock, &mut haptic, &mut ve, |tick: &AxesTick<N, N>| {
            let truth = tick.truth.unwrap();
            min_true_j = min_true_j.min(tick.energy.true_j.unwrap());
            let (x, j) = kinematics.forward_and_jacobian(&truth.angle_rad).unwrap();
            let depth = depth_of(&Vector::<N>::from(x));
            max_depth_m = max_depth_m.max(depth);
            if tick.tick >= settle_from {
                // the hand's task-space force from its joint torques, f = J⁻ᵀ·τ_hand
                let jt = Matrix::<N>::from_fn(|r, c| j[c][r]);
                let push = jt.try_inverse().unwrap() * Vector::<N>::from(truth.hand_torque_nm);
                depths.push(depth);
                pushes.push(push.dot(&inward));
                sideways.push((push - inward * push.dot(&inward)).norm());
            }
        })
        .unwrap();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let spread = depths.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - depths.iter().copied().fold(f64::INFINITY, f64::min);
    Run {
        felt_stiffness_n_per_m: mean(&pushes) / mean(&depths),
        push_n: mean(&pushes),
        sideways_n: mean(&sideways),
        max_depth_m,
        settled_spread_m: spread,
        true_j: outcome.energy.true_j.unwrap(),
        min_true_j,
        saturated_ticks: outcome.saturated_ticks,
        stops: device.stops(),
        split_j: (outcome.energy.transform_j, outcome.energy.hold_j),
    }
}

fn config<const N: usize>(n: u32, b: Matrix<N>) -> AxesConfig<N> {
    AxesConfig {
        n: RateRatio::new(n).unwrap(),
        impedance: Impedance::new(b).unwrap(),
        ..AxesConfig::paper(1.0).unwrap()
    }
}

/// The pantograph from home against [`wall`], the hand pushing 35 mm along its inward normal
/// (home is 14.3 mm from the wall) at 5 cm/s.
fn run(n: u32, b: Matrix<2>, stiffness: f64, seconds: u64) -> Run {
    let clock = VirtualClock::new();
    let params = PantographParams::default();
    let wall = wall(stiffness);
    let inward = -*wall.normal();
    let hand = TaskHand::pushing([inward[0], inward[1]], 0.05, 0.035);
    let device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
    run_on(&clock, device, wall, (inward, |x: &Vector<2>| wall.depth(x)), &config(n, b), seconds)
}

/// The Cartesian device from the origin against a half-space 15 mm away along `(1, 1, 1)`,
/// the hand pushing 35 mm into it at 5 cm/s.
fn run_3d(n: u32, b: Matrix<3>, stiffness: f64, seconds: u64) -> Run {
    let clock = VirtualClock::new();
    let normal = -Vector::<3>::new(1.0, 1.0, 1.0).normalize();
    let wall = HalfSpace::new(-normal * 0.015, normal, stiffness, 0.0).unwrap();
    let hand = TaskHand::pushing([1.0, 1.0, 1.0], 0.05, 0.035);
    let device = SimCartesian::new(&clock, CartesianParams::default(), hand, [0.0; 3]).unwrap();
    run_on(&clock, device, wall, (-normal, |x: &Vector<3>| wall.depth(x)), &config(n, b), seconds)
}

/// The stiffness a hand feels through the wave scheme resting against a wall of stiffness
/// `k`: in series with the VE's steady drift `F·T_ve/(2b)` (wave variables carry no
/// position), `1/(1/K + T_ve/(2b))`, N/m.
fn felt_closed_form(k: f64, b: f64, n: u32) -> f64 {
    1.0 / (1.0 / k + f64::from(n) * 1e-3 / (2.0 * b))
}

/// Judges a 60-s run at `n = 50` against an environment of stiffness `k` as a reviewer
/// would, printing what it measured under `name`.
fn assert_renders(name: &str, r: &Run, b: f64, k: f64) {
    let expected = felt_closed_form(k, b, 50);
    eprintln!(
        "{name}, b = {b} N·s/m, K = {k} N/m: felt {:.1} N/m (closed form {expected:.1}), {:.4} N sideways of {:.3} N, max depth {:.2} mm, settled spread {:.4} mm, true energy in {:.3e} J (lowest {:.3e})",
        r.felt_stiffness_n_per_m, r.sideways_n, r.push_n, r.max_depth_m * 1e3, r.settled_spread_m * 1e3, r.true_j, r.min_true_j
    );
    // passive on the true angles throughout, to rounding
    assert!(r.min_true_j > -1e-6, "{name}: the device gave out {:.3e} J", -r.min_true_j);
    // the hand's reference ends 20 mm inside: the environment holds it well short of that
    assert!(r.max_depth_m < 0.012, "{name}: through: {:.2} mm", r.max_depth_m * 1e3);
    // settled: the last 10 s rest within a few encoder counts (16 µm at the pantograph's tip)
    assert!(r.settled_spread_m < 1e-4, "{name}: still moving: {:.3} mm", r.settled_spread_m * 1e3);
    assert!(
        (r.felt_stiffness_n_per_m / expected - 1.0).abs() < 0.01,
        "{name}: felt {} vs {expected}",
        r.felt_stiffness_n_per_m
    );
    // frictionless surfaces, a free line: nothing left across the measured direction at rest
    assert!(r.sideways_n < 0.01 * r.push_n, "{name}: {:.4} N sideways of {:.3} N", r.sideways_n, r.push_n);
    assert_eq!((r.saturated_ticks, r.stops), (0, 0), "{name}: saturated steps, stops");
}

#[test]
fn a_planar_wall_at_n_50_is_passive_and_holds_for_60_s() {
    for (b, k) in [(10.0, 1000.0), (30.0, 3000.0)] {
        assert_renders("pantograph, wall", &run(50, Matrix::<2>::from_diagonal_element(b), k, 60), b, k);
    }
}

#[test]
fn a_spatial_wall_on_the_3_dof_device_at_n_50_is_passive_and_holds_for_60_s() {
    let (b, k) = (10.0, 1000.0);
    assert_renders("3-DOF, wall", &run_3d(50, Matrix::<3>::from_diagonal_element(b), k, 60), b, k);
}

/// A sphere (20 mm radius) 15 mm from the 3-DOF device's start along `(1, 1, 1)`, the hand
/// pushing towards its centre: the round obstacle renders as the flat wall does.
#[test]
fn a_sphere_on_the_3_dof_device_renders_like_a_wall() {
    let (b, k, radius) = (10.0, 1000.0, 0.02);
    let clock = VirtualClock::new();
    let towards = Vector::<3>::new(1.0, 1.0, 1.0).normalize();
    let centre = towards * (0.015 + radius);
    let sphere = Ball::new(centre, radius, k, 0.0).unwrap();
    let hand = TaskHand::pushing([1.0, 1.0, 1.0], 0.05, 0.035);
    let device = SimCartesian::new(&clock, CartesianParams::default(), hand, [0.0; 3]).unwrap();
    let depth = move |x: &Vector<3>| radius - (x - centre).norm();
    let config = config(50, Matrix::<3>::from_diagonal_element(b));
    assert_renders("3-DOF, sphere", &run_on(&clock, device, sphere, (towards, depth), &config, 60), b, k);
}

/// A line fixture through the pantograph's home, 30° from the `x` axis; the hand's reference
/// goes 20 mm at 45° to it and holds. Across the line the hand feels the fixture in series with
/// the wave's drift (the closed form again); along it, nothing once at rest (the end effector
/// has followed the hand's reference along the line).
#[test]
fn a_line_fixture_holds_across_and_lets_go_along() {
    let (b, k) = (10.0, 1000.0);
    let clock = VirtualClock::new();
    let params = PantographParams::default();
    let home = Vector::<2>::from(params.kinematics.forward(&params.kinematics.home()).unwrap());
    let along = Vector::<2>::new(30f64.to_radians().cos(), 30f64.to_radians().sin());
    let across = Vector::<2>::new(-along.y, along.x);
    let line = LineFixture::new(home, along, k, 0.0).unwrap();
    let push = (along + across).normalize();
    let hand = TaskHand::pushing([push.x, push.y], 0.05, 0.02);
    let device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
    let offset = move |x: &Vector<2>| line.offset(x).dot(&across);
    let config = config(50, Matrix::<2>::from_diagonal_element(b));
    assert_renders(
        "pantograph, line fixture",
        &run_on(&clock, device, line, (across, offset), &config, 60),
        b,
        k,
    );
}

/// Below `n ≈ 20` the plain multirate wave loop on this device goes unstable at moderate `b`
/// (the energy is created in the torque's hold, the transform stays passive), as it does on
/// a bare mass (docs/multi-axis.md): `n = 5` at `b = 10` breaks out, `n = 20` holds.
#[test]
fn the_small_n_limit_of_the_wave_loop_shows() {
    let b = Matrix::<2>::from_diagonal_element(10.0);
    let unstable = run(5, b, 1000.0, 20);
    assert!(unstable.min_true_j < -1e-2 && unstable.split_j.1 < -1.0, "n = 5: {:.3e} J", unstable.min_true_j);
    let stable = run(20, b, 1000.0, 20);
    assert!(stable.min_true_j > -1e-6 && stable.max_depth_m < 0.012);
    assert!((stable.felt_stiffness_n_per_m / felt_closed_form(1000.0, 10.0, 20) - 1.0).abs() < 0.01);
}

/// The sweep quoted in docs/multi-axis.md: `cargo test -p haptic-tests --test
/// multi_axis_walls sweep -- --ignored --nocapture`.
#[test]
#[ignore = "a 20-s sweep over n and b for the docs"]
fn sweep() {
    for n in [1u32, 2, 5, 10, 20, 50, 100] {
        for b in [1.0, 3.0, 10.0, 30.0, 100.0] {
            let r = run(n, Matrix::<2>::from_diagonal_element(b), 1000.0, 20);
            eprintln!(
                "n {n:3} b {b:5}: felt {:7.1} (closed form {:7.1}) max depth {:6.2} mm spread {:.3} mm true {:+.3e} J lowest {:+.3e} saturated {} transform {:+.3e} hold {:+.3e}",
                r.felt_stiffness_n_per_m, felt_closed_form(1000.0, b, n), r.max_depth_m * 1e3, r.settled_spread_m * 1e3,
                r.true_j, r.min_true_j, r.saturated_ticks, r.split_j.0, r.split_j.1
            );
        }
    }
}
