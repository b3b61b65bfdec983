//! The drift compensation never makes the VE's port active: whatever the waves, the handle
//! angles it is pulled towards, the messages lost on the way and the integration, the energy
//! into the port covers the energy the environment stores (`Σ work ≥ E_stored − E_0`), with
//! the tank's level and what its cap discarded in between.

use haptic_driver::drift::DriftCompensation;
use haptic_driver::scheme::wave::{UpWave, WaveVe};
use haptic_driver::scheme::VeHalf;
use haptic_driver::ve::{Environment, Integration, VirtualWall};
use haptic_driver::wave::WaveImpedance;
use proptest::prelude::*;

/// One message: its wave sample, the handle's angle, and whether it is lost on the way.
fn message() -> impl Strategy<Value = (f64, f64, bool)> {
    (-3.0..3.0_f64, 1.45..1.75_f64, prop::bool::weighted(0.25))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn the_compensated_ve_is_passive_at_its_port(
        messages in prop::collection::vec(message(), 1..120),
        b in 0.2..4.0_f64,
        stiffness in 10.0..3000.0_f64,
        damping in 0.0..2.0_f64,
        gain in 0.0..=1.0_f64,
        capacity_j in 0.0..0.5_f64,
        explicit in any::<bool>(),
        start in 1.45..1.7_f64,
    ) {
        let wall = VirtualWall::new(core::f64::consts::FRAC_PI_2, stiffness, damping).unwrap();
        let integration = if explicit { Integration::Explicit } else { Integration::Implicit };
        let mut ve = WaveVe::with_integration(WaveImpedance::new(b).unwrap(), 0.05, wall, integration)
            .with_drift_compensation(DriftCompensation::Tank { gain, capacity_j });
        ve.start(start);
        let stored_0 = wall.stored_energy(start);
        // the explicit spring generates energy by itself: the tank's level then goes below
        // zero, and no correction may spend it; the identity below still holds
        let (mut work_j, mut sum) = (0.0, 0.0);
        for (seq, &(u, angle, lost)) in messages.iter().enumerate() {
            sum += u;
            if lost {
                continue;
            }
            let (_, out) = ve.step(UpWave { u, seq: seq as u64, sum, position_rad: angle });
            work_j += out.work_j;
            let tank_j = out.tank_j.unwrap();
            // Σ work = ΔE_stored + level + discarded, discarded ≥ 0
            let slack = 1e-9 * (1.0 + work_j.abs() + out.stored_j);
            prop_assert!(
                work_j - (out.stored_j - stored_0) - tank_j >= -slack,
                "work {work_j} stored {} (from {stored_0}) tank {tank_j}", out.stored_j
            );
            prop_assert!(tank_j <= capacity_j + 1e-12);
            if !explicit {
                // with a passive environment the tank never goes below empty, and the port
                // never gives out more than was stored at the start
                prop_assert!(tank_j >= -slack, "tank {tank_j}");
                prop_assert!(work_j >= -stored_0 - slack, "work {work_j}");
            }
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
    let mut ve = WaveVe::new(b, 0.05, wall).with_drift_compensation(DriftCompensation::TANK);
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
