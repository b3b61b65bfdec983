//! The drift compensation never makes the VE's port active: whatever the waves, the handle
//! angles it is pulled towards, the messages lost on the way and the integration, the energy
//! into the port covers the energy the environment stores (`Σ work ≥ E_stored − E_0`), with
//! the tank's level and what its cap discarded in between. (The VE sees messages in order,
//! whatever their delay: delay matters to the whole chain, tested below.)
//!
//! And the whole wave chain with it: a haptic half with any estimator, a link with delay and
//! loss, and the compensated VE absorb at the haptic port at least `−(E_0 + credit)`, the
//! hold's bounded credit of the loss rules, whatever the handle does.

use haptic_driver::drift::DriftCompensation;
use haptic_driver::link::{Link, LossyDelayLink};
use haptic_driver::rate::{DownsampleRule, RateRatio, WaveHold};
use haptic_driver::scheme::wave::{DownWave, UpWave, WaveHaptic, WaveVe};
use haptic_driver::scheme::{HapticHalf, Port, VeHalf};
use haptic_driver::velocity::VelocityFilter;
use haptic_driver::wave::WaveImpedance;
use haptic_ve::{Environment, Integration, VirtualWall};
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
        let mut ve = WaveVe::new(b, period_s * f64::from(n), wall)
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
