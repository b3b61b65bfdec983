//! Every environment of the library, under random inputs through both ports:
//!
//! * passive at its port when evaluated at the end of the step: the work into the port
//!   covers the change of its stored energy (`Σ ẋ·f·T ≥ E − E_0`), through the wave port
//!   (the scheme's VE half) and through the power port (a sampled, consistent motion);
//! * the detents' discrete gradient conserves energy exactly (no damper: `Σ work = ΔE`);
//! * the wave loop's solution is exact: `b·ẋ + f = w`, and `f` is the environment's own
//!   force at `ẋ` (or lies in its jump, where it has one);
//! * the generic solver agrees with the closed forms of the wall, the spring and the
//!   friction field.

use haptic_driver::scheme::conventional::{PowerSample, PowerVe};
use haptic_driver::scheme::wave::{UpWave, WaveVe};
use haptic_driver::scheme::VeHalf;
use haptic_driver::wave::WaveImpedance;
use haptic_ve::solve::wave_port;
use haptic_ve::{
    Block, BlockParams, Detents, Environment, FrictionField, Integration, Library, Spring, Step, VirtualWall,
};
use proptest::prelude::*;

const SURFACE: f64 = core::f64::consts::FRAC_PI_2;

/// Any environment of the library, with random parameters.
fn environment() -> impl Strategy<Value = Library> {
    prop_oneof![
        (10.0..3000.0_f64, 0.0..2.0_f64)
            .prop_map(|(k, d)| Library::Wall(VirtualWall::new(SURFACE, k, d).unwrap())),
        (1_u32..60, 0.01..1.0_f64, -3.0..3.0_f64, 0.0..0.5_f64)
            .prop_map(|(n, t, phase, d)| Library::Detents(Detents::new(n, t, phase, d).unwrap())),
        (1e-4..0.1_f64, 0.0..50.0_f64, 0.0..0.5_f64, 0.0..0.5_f64, 10.0..3000.0_f64, 0.0..2.0_f64).prop_map(
            |(mass, spring, viscous, coulomb, k, d)| {
                Library::Block(
                    Block::new(BlockParams {
                        rest_rad: SURFACE,
                        mass_kg_m2: mass,
                        ground_stiffness_nm_per_rad: spring,
                        viscous_nms_per_rad: viscous,
                        coulomb_nm: coulomb,
                        contact_stiffness_nm_per_rad: k,
                        contact_damping_nms_per_rad: d,
                    })
                    .unwrap(),
                )
            }
        ),
        (0.0..2.0_f64, 0.0..1.0_f64).prop_map(|(v, c)| Library::Friction(FrictionField::new(v, c).unwrap())),
        (-1.0..3.0_f64, 0.0..500.0_f64, 0.0..2.0_f64)
            .prop_map(|(x, k, d)| Library::Spring(Spring::new(x, k, d).unwrap())),
    ]
}

fn slack(scale: f64) -> f64 {
    1e-9 * (1.0 + scale)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn every_environment_is_passive_through_the_power_port(
        environment in environment(),
        velocities in prop::collection::vec(-20.0..20.0_f64, 1..150),
        start in 1.3..1.8_f64,
    ) {
        let step = Step::new(0.05, Integration::Implicit);
        let mut environment = environment;
        environment.reset(start);
        let stored_0 = environment.stored_energy(start);
        let (mut x, mut work_j) = (start, 0.0);
        for &v in &velocities {
            let f = environment.power_step(x, v, step);
            work_j += f * v * step.duration_s;
            x += v * step.duration_s;
            let stored = environment.stored_energy(x) - stored_0;
            prop_assert!(work_j >= stored - slack(work_j.abs() + stored.abs()),
                "{}: work {work_j} < stored {stored}", environment.name());
        }
    }

    #[test]
    fn detents_without_a_damper_conserve_energy_exactly(
        count in 1_u32..60,
        torque in 0.01..1.0_f64,
        waves in prop::collection::vec(-3.0..3.0_f64, 1..150),
        b in 0.2..4.0_f64,
        start in -3.0..3.0_f64,
    ) {
        let detents = Detents::new(count, torque, 0.3, 0.0).unwrap();
        let mut ve = WaveVe::new(WaveImpedance::new(b).unwrap(), 0.05, detents);
        ve.start(start);
        let stored_0 = detents.stored_energy(start);
        let (mut work_j, mut sum) = (0.0, 0.0);
        for (seq, &u) in waves.iter().enumerate() {
            sum += u;
            let (_, out) = ve.step(UpWave { u, seq: seq as u64, sum, position_rad: start });
            work_j += out.work_j;
            prop_assert!((work_j - (out.stored_j - stored_0)).abs() <= 1e-9 * (1.0 + work_j.abs()),
                "work {work_j} vs stored {}", out.stored_j - stored_0);
        }
    }

    #[test]
    fn the_wave_loop_is_solved_exactly(
        environment in environment(),
        x in 1.3..1.8_f64,
        w in -5.0..5.0_f64,
        b in 0.2..4.0_f64,
        explicit in any::<bool>(),
    ) {
        let integration = if explicit { Integration::Explicit } else { Integration::Implicit };
        let step = Step::new(0.05, integration);
        let (v, f) = environment.wave_response(x, w, b, step);
        prop_assert!((b * v + f - w).abs() <= 1e-9 * (1.0 + w.abs()), "{}: b·ẋ + f − w = {}", environment.name(), b * v + f - w);
        // the environment's own force at ẋ, or inside its jump there
        let delta = 1e-9 * (1.0 + v.abs());
        let (below, above) = (environment.force(x, v - delta, step), environment.force(x, v + delta, step));
        let tolerance = 1e-6 * (1.0 + f.abs());
        prop_assert!(f >= below.min(above) - tolerance && f <= below.max(above) + tolerance,
            "{}: f = {f} outside [{below}, {above}] at ẋ = {v}", environment.name());
    }

    #[test]
    fn the_generic_solver_agrees_with_the_closed_forms(
        environment in environment(),
        x in 1.3..1.8_f64,
        w in -5.0..5.0_f64,
        b in 0.2..4.0_f64,
        explicit in any::<bool>(),
    ) {
        prop_assume!(matches!(environment, Library::Wall(_) | Library::Spring(_) | Library::Friction(_)));
        let integration = if explicit { Integration::Explicit } else { Integration::Implicit };
        let step = Step::new(0.05, integration);
        let (closed_v, closed_f) = environment.wave_response(x, w, b, step);
        let (generic_v, generic_f) = wave_port(|v| environment.force(x, v, step), w, b);
        prop_assert!((closed_v - generic_v).abs() <= 1e-9 * (1.0 + closed_v.abs()),
            "{}: closed {closed_v} generic {generic_v}", environment.name());
        prop_assert!((closed_f - generic_f).abs() <= 1e-9 * (1.0 + closed_f.abs()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Through the wave port, and whatever is tuned when: a change that would add energy waits.
    #[test]
    fn every_environment_is_passive_through_the_wave_port_however_it_is_tuned(
        environment in environment(),
        waves in prop::collection::vec((-3.0..3.0_f64, prop::option::weighted(0.3, (0_usize..4, 0.0..3000.0_f64))), 1..120),
        b in 0.2..4.0_f64,
        start in 1.3..1.8_f64,
    ) {
        let mut ve = WaveVe::new(WaveImpedance::new(b).unwrap(), 0.05, environment);
        ve.start(start);
        let stored_0 = ve.environment().stored_energy(start);
        let names = ve.environment().parameter_names();
        let (mut work_j, mut sum) = (0.0, 0.0);
        for (seq, &(u, tune)) in waves.iter().enumerate() {
            if let (Some((which, value)), false) = (tune, names.is_empty()) {
                if let Some((environment, position_rad)) = ve.tunable_environment() {
                    let _ = environment.tune(names[which % names.len()], value, position_rad);
                }
            }
            sum += u;
            let (_, out) = ve.step(UpWave { u, seq: seq as u64, sum, position_rad: start });
            work_j += out.work_j;
            let stored = out.stored_j - stored_0;
            prop_assert!(work_j >= stored - slack(work_j.abs() + out.stored_j),
                "{}: work {work_j} < stored {stored}", environment.name());
        }
    }
}

#[test]
fn the_block_is_pushed_and_springs_back() {
    let step = Step::new(0.05, Integration::Implicit);
    let mut block = Block::new(BlockParams::default()).unwrap();
    // the handle held 50 mrad inside the face's rest for 5 s: the block gives way until its
    // spring and friction balance the contact
    let inside = SURFACE + 0.05;
    for _ in 0..100 {
        block.power_step(inside, 0.0, step);
    }
    let face = block.face_rad();
    assert!(face > SURFACE + 0.01 && face < inside, "face {face}");
    let contact = block.force(inside, 0.0, step);
    let spring = 5.0 * (face - SURFACE);
    assert!((contact - spring).abs() <= 0.1 + 1e-9, "contact {contact} spring {spring}: within Coulomb");
    // released: it comes back to within Coulomb friction of its rest
    for _ in 0..200 {
        block.power_step(SURFACE - 0.5, 0.0, step);
    }
    assert!((block.face_rad() - SURFACE).abs() <= 0.1 / 5.0 + 1e-9, "{}", block.face_rad());
    assert_eq!(block.force(SURFACE - 0.5, 0.0, step), 0.0);
}

#[test]
fn a_power_ve_with_state_reports_what_it_stored_before() {
    let block: Library = Library::from(Block::new(BlockParams::default()).unwrap());
    let mut ve = PowerVe::with_integration(0.05, block, Integration::Implicit);
    ve.start(SURFACE - 0.1);
    let mut previous = 0.0;
    for k in 0..40 {
        let position_rad = SURFACE - 0.1 + 0.005 * f64::from(k);
        let (_, out) = ve.step(PowerSample { position_rad, velocity_rad_s: 0.1 });
        assert_eq!(out.stored_before_j, previous);
        previous = out.stored_j;
        assert_eq!(out.state.surface_rad, Some(ve.environment().state().surface_rad.unwrap()));
    }
    assert!(previous > 0.0, "the block was pushed into");
}
