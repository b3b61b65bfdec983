//! The drift compensation never makes the VE's port active, and its tank is never
//! overdrawn: whatever the environment of the library, its integration, the waves, the
//! handle angles it is pulled towards and the messages lost on the way, the tank's level stays
//! at or above zero (to [`OVERDRAWN_J`]) after every update, and the energy into the port
//! covers the energy the environment stores (`Σ work ≥ E_stored − E_0`), with the level and
//! what its cap discarded in between. An environment that refuses a correction under an
//! integration ([`Environment::drift_correction`]) is left out: a configuration refuses it.
//! (The VE sees messages in order, whatever their delay: delay matters to the whole chain,
//! tested below.)
//!
//! With the rule before the passivity controller (an update that generated energy credited
//! as it is, nothing else), the explicit cases fail at once: the level goes negative at the
//! first update into the wall.
//!
//! And the whole wave chain with it: a haptic half with any estimator, a link with delay and
//! loss, and the compensated VE absorb at the haptic port at least `−(E_0 + credit)`, the
//! hold's bounded credit of the loss rules, whatever the handle does.

use haptic_driver::drift::{DriftCompensation, OVERDRAWN_J};
use haptic_driver::link::{Link, LossyDelayLink};
use haptic_driver::rate::{DownsampleRule, RateRatio, WaveHold};
use haptic_driver::scheme::wave::{DownWave, UpWave, WaveHaptic, WaveVe};
use haptic_driver::scheme::{HapticHalf, Port, VeHalf};
use haptic_driver::velocity::VelocityFilter;
use haptic_driver::wave::WaveImpedance;
use haptic_ve::{
    Block, BlockParams, Detents, Environment, FrictionField, Integration, Library, Spring, VirtualWall,
};
use proptest::prelude::*;

const SURFACE_RAD: f64 = core::f64::consts::FRAC_PI_2;

/// One of the library's environments, with random parameters around the paper's.
fn environment() -> impl Strategy<Value = Library> {
    let stiffness = 10.0..3000.0_f64;
    let damping = 0.0..2.0_f64;
    prop_oneof![
        (stiffness.clone(), damping.clone())
            .prop_map(|(k, d)| Library::from(VirtualWall::new(SURFACE_RAD, k, d).unwrap())),
        (stiffness.clone(), damping.clone())
            .prop_map(|(k, d)| Library::from(Spring::new(SURFACE_RAD, k, d).unwrap())),
        (1u32..60, 0.01..1.0_f64, damping.clone())
            .prop_map(|(n, t, d)| Library::from(Detents::new(n, t, SURFACE_RAD, d).unwrap())),
        (0.0..2.0_f64, 0.0..0.5_f64).prop_map(|(d, c)| Library::from(FrictionField::new(d, c).unwrap())),
        (0.001..0.1_f64, 0.0..20.0_f64, 0.0..0.3_f64, stiffness, damping).prop_map(|(m, kg, c, k, d)| {
            Library::from(
                Block::new(BlockParams {
                    mass_kg_m2: m,
                    ground_stiffness_nm_per_rad: kg,
                    coulomb_nm: c,
                    contact_stiffness_nm_per_rad: k,
                    contact_damping_nms_per_rad: d,
                    ..BlockParams::default()
                })
                .unwrap(),
            )
        }),
    ]
}

/// One message: its wave sample, the handle's angle, and whether it is lost on the way.
fn message() -> impl Strategy<Value = (f64, f64, bool)> {
    (-3.0..3.0_f64, 1.45..1.75_f64, prop::bool::weighted(0.2))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    #[test]
    fn the_tank_is_never_overdrawn(
        environment in environment(),
        explicit in any::<bool>(),
        messages in prop::collection::vec(message(), 1..150),
        b in 0.2..4.0_f64,
        period_s in prop::sample::select(vec![0.001, 0.01, 0.05, 0.2]),
        gain in 0.0..=1.0_f64,
        capacity_j in 0.0..0.5_f64,
        start in 1.45..1.7_f64,
    ) {
        // (the block refuses compensation when explicit: it runs implicit here, and the test
        // below shows why it refuses)
        let integration = if explicit && environment.drift_correction(Integration::Explicit).is_ok() {
            Integration::Explicit
        } else {
            Integration::Implicit
        };
        let mut ve = WaveVe::with_integration(WaveImpedance::new(b).unwrap(), period_s, environment, integration)
            .with_drift_compensation(DriftCompensation::Tank { gain, capacity_j });
        ve.start(start);
        let stored_0 = ve.environment().stored_energy(start);
        let (mut work_j, mut sum) = (0.0, 0.0);
        for (seq, &(u, angle, lost)) in messages.iter().enumerate() {
            sum += u;
            if lost {
                continue;
            }
            let (down, out) = ve.step(UpWave { u, seq: seq as u64, sum, position_rad: angle });
            work_j += out.work_j;
            let tank_j = out.tank_j.unwrap();
            prop_assert!(tank_j >= -OVERDRAWN_J, "update {seq}: tank {tank_j} J, stored {} J", out.stored_j);
            prop_assert!(tank_j <= capacity_j + 1e-12);
            // the wave the VE emits carries the port's work: (u_r² − v_r²)/2·T_ve
            let port_j = 0.5 * (u * u - down.v * down.v) * period_s;
            if out.replayed == 0 {
                let tolerance = 1e-9 * (1.0 + u * u * period_s + out.stored_j + out.stored_before_j);
                prop_assert!((out.work_j - port_j).abs() <= tolerance, "work {} vs port {port_j}", out.work_j);
            }
            // Σ work = ΔE_stored + level + discarded, discarded ≥ 0; and so, with the level
            // never below zero, the port never gives out more than was stored at the start
            let slack = 1e-9 * (1.0 + work_j.abs() + out.stored_j + stored_0);
            prop_assert!(
                work_j - (out.stored_j - stored_0) - tank_j >= -slack,
                "work {work_j} stored {} (from {stored_0}) tank {tank_j}", out.stored_j
            );
            prop_assert!(work_j >= -stored_0 - slack, "work {work_j}, stored at the start {stored_0}");
        }
    }
}

/// The haptic half's port: the link, with the VE half answering what reaches it.
struct Chain<'a> {
    link: &'a mut LossyDelayLink<UpWave, DownWave>,
    ve: &'a mut WaveVe<VirtualWall>,
    tick: u64,
}

impl Port<UpWave, DownWave> for Chain<'_> {
    fn send(&mut self, message: UpWave) {
        self.link.send_up(self.tick, message);
    }
    fn recv(&mut self) -> Option<DownWave> {
        while let Some(up) = self.link.take_up(self.tick) {
            let (down, _) = self.ve.step(up);
            self.link.send_down(self.tick, down);
        }
        self.link.take_down(self.tick)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn the_wave_chain_with_compensation_is_passive_up_to_the_holds_credit(
        // per-step motion: slow (a hand resting against the wall) to fast, biased outwards
        steps in prop::collection::vec(-1.0..0.6_f64, 50..1500),
        speed in prop::sample::select(vec![1e-5, 1e-4, 1e-3, 3e-3]),
        n in 1u32..60,
        delay in 0u64..150,
        loss in 0.0..0.3_f64,
        seed in any::<u64>(),
        estimator in 0usize..3,
        gain in 0.0..=1.0_f64,
        start in 1.5..1.65_f64,
        ve_start in 1.5..1.65_f64,
        explicit in any::<bool>(),
    ) {
        let period_s = 1e-3;
        let b = WaveImpedance::new(1.5).unwrap();
        let ratio = RateRatio::new(n).unwrap();
        let velocity = [
            VelocityFilter::Backward,
            VelocityFilter::LowPass { cutoff_hz: 20.0 },
            VelocityFilter::Foaw { max_window: 32, noise_rad: 1.6e-4 },
        ][estimator];
        let wall = VirtualWall::paper();
        let mut haptic = WaveHaptic::new(b, period_s, ratio, DownsampleRule::Mean).with_velocity(velocity);
        // an explicit wall generates energy: the tank's controller takes it back at the port
        let integration = if explicit { Integration::Explicit } else { Integration::Implicit };
        let mut ve = WaveVe::with_integration(b, period_s * f64::from(n), wall, integration)
            .with_drift_compensation(DriftCompensation::Tank { gain, capacity_j: 0.05 });
        let mut link = LossyDelayLink::new(delay, loss, seed);
        let mut position = start;
        haptic.start(position);
        // the VE may start apart from the handle: the compensation then has a drift to pull in
        ve.start(ve_start);
        let stored_0 = wall.stored_energy(ve_start);
        let (mut absorbed_j, mut largest_v2) = (0.0, 0.0_f64);
        for (tick, step) in steps.iter().enumerate() {
            position += step * speed;
            let out = haptic.step(position, &mut Chain { link: &mut link, ve: &mut ve, tick: tick as u64 });
            absorbed_j += out.force_nm * out.velocity_rad_s * period_s;
            let v_l = out.wave.unwrap().v;
            largest_v2 = largest_v2.max(v_l * v_l);
            // the hold may deliver on credit up to CREDIT_PERIODS·n periods of its largest sample
            let credit_j = f64::from(WaveHold::CREDIT_PERIODS * n) * period_s * largest_v2 / 2.0;
            prop_assert!(
                absorbed_j >= -(stored_0 + credit_j) * (1.0 + 1e-9) - 1e-9,
                "tick {tick}: absorbed {absorbed_j} J, stored at start {stored_0}, credit {credit_j}"
            );
        }
    }
}

/// The same VE without compensation moves nowhere it was not driven; with it, a VE that
/// drifted out of the wall in free space is pulled to the handle (free: no energy stored),
/// and one that lags the handle into the wall follows as far as the tank pays.
#[test]
fn the_ve_follows_the_handle_in_free_space_and_into_the_wall_as_far_as_paid() {
    let wall = VirtualWall::paper();
    let b = WaveImpedance::new(1.5).unwrap();
    let s = wall.surface_rad();
    let mut ve = WaveVe::new(b, 0.05, wall)
        .with_drift_compensation(DriftCompensation::Tank { gain: 1.0, capacity_j: 0.05 });
    ve.start(s - 0.2);
    let (_, out) = ve.step(UpWave { u: 0.0, seq: 0, sum: 0.0, position_rad: s - 0.1 });
    assert!((out.position_rad - (s - 0.1)).abs() < 1e-15, "{out:?}");
    assert_eq!(out.tank_j, Some(0.0));
    // an empty tank cannot pull the VE into the wall
    let (_, out) = ve.step(UpWave { u: 0.0, seq: 1, sum: 0.0, position_rad: s + 0.01 });
    assert!(out.position_rad <= s + 1e-12, "{out:?}");
    // a push into the wall dissipates (implicit spring, damper): the tank then pays
    let (mut sum, mut last, mut into_wall) = (0.0, out, 0.0_f64);
    for seq in 2..40 {
        sum += 0.8;
        let (_, out) = ve.step(UpWave { u: 0.8, seq, sum, position_rad: last.position_rad + 0.002 });
        if out.penetration_rad > 0.0 {
            into_wall = into_wall.max(out.correction_rad);
        }
        last = out;
    }
    assert!(into_wall > 1e-4, "paid corrections into the wall: {into_wall}");
    let uncompensated = WaveVe::new(b, 0.05, wall);
    assert_eq!(uncompensated.clone().step(UpWave::default()).1.tank_j, None);
}

/// Why the block refuses compensation when explicit: pressed into it at the start, its
/// explicit contact kicks the block away with more energy than the port can take back, and
/// the tank is overdrawn whatever it does. The other environments accept either integration;
/// the engine-backed `rapier-boxes` refuses (its own crate's tests).
#[test]
fn the_explicit_block_would_overdraw_the_tank_and_refuses() {
    let block = Block::new(BlockParams {
        mass_kg_m2: 0.001,
        ground_stiffness_nm_per_rad: 0.0,
        contact_stiffness_nm_per_rad: 1355.0,
        contact_damping_nms_per_rad: 0.0,
        ..BlockParams::default()
    })
    .unwrap();
    assert!(block.drift_correction(Integration::Implicit).is_ok());
    let refusal = block.drift_correction(Integration::Explicit).unwrap_err();
    assert!(refusal.starts_with("off with --ve block and --ve-integration explicit"), "{refusal}");
    let mut ve =
        WaveVe::with_integration(WaveImpedance::new(0.2).unwrap(), 0.001, block, Integration::Explicit)
            .with_drift_compensation(DriftCompensation::Tank { gain: 0.0, capacity_j: 0.0 });
    ve.start(SURFACE_RAD + 0.126);
    let (_, out) = ve.step(UpWave { u: 0.0, seq: 0, sum: 0.0, position_rad: SURFACE_RAD });
    assert!(out.tank_j.unwrap() < -1.0, "{out:?}");
    let accepting: [Library; 4] = [
        Library::from(VirtualWall::paper()),
        Library::from(Spring::new(SURFACE_RAD, 100.0, 0.5).unwrap()),
        Library::from(Detents::new(12, 0.1, SURFACE_RAD, 0.0).unwrap()),
        Library::from(FrictionField::new(0.1, 0.05).unwrap()),
    ];
    for accepting in accepting {
        for integration in Integration::ALL {
            assert_eq!(accepting.drift_correction(integration), Ok(()), "{}", accepting.name());
        }
    }
}
