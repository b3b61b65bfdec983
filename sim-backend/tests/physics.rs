//! The simulated handle against closed-form physics, through the hal traits only.

use haptic_hal::{Encoder, GroundTruth, Motor, NewtonMeters, VirtualClock};
use haptic_sim::{DeviceParams, HandParams, Intent, SimHandle};

const MS: u64 = 1_000_000;

fn frictionless() -> DeviceParams {
    DeviceParams { coulomb_nm: 0.0, ..DeviceParams::default() }
}

#[test]
fn a_constant_push_accelerates_as_a_damped_inertia() {
    let device = frictionless();
    let hand = HandParams::default();
    let clock = VirtualClock::new();
    let mut handle = SimHandle::builder()
        .device(device)
        .hand(hand)
        .intent(Intent::ConstantPush { torque_nm: 0.5 })
        .build(&clock);
    let j = device.inertia_kgm2 + hand.inertia_kgm2;
    let b = device.viscous_nms_per_rad + hand.damping_nms_per_rad;
    for t_ms in [1_u64, 7, 50, 300] {
        clock.set_ns(t_ms * MS);
        handle.read_counts().unwrap();
        let t = t_ms as f64 * 1e-3;
        let (tau, v_inf) = (j / b, 0.5 / b);
        let v = v_inf * (1.0 - (-t / tau).exp());
        let x = v_inf * (t - tau * (1.0 - (-t / tau).exp()));
        let truth = handle.truth().unwrap();
        assert!(
            (truth.velocity_rad_s - v).abs() < 1e-9 * v_inf,
            "v at {t_ms} ms: {} vs {v}",
            truth.velocity_rad_s
        );
        assert!((truth.angle_rad - x).abs() < 1e-9 * v_inf, "x at {t_ms} ms: {} vs {x}", truth.angle_rad);
    }
}

/// The composed fast path (constant intent) and the plain sub-stepped path (a sinusoid of
/// zero amplitude: the same torque, evaluated every sub-step) integrate the same physics,
/// through motor commands that reverse the motion and friction that sticks.
#[test]
fn composed_sub_steps_equal_plain_sub_steps() {
    let clock_a = VirtualClock::new();
    let clock_b = VirtualClock::new();
    let device = DeviceParams { coulomb_nm: 0.05, ..DeviceParams::default() };
    let build = |clock, intent| SimHandle::builder().device(device).intent(intent).build(clock);
    let mut fast = build(&clock_a, Intent::ConstantPush { torque_nm: 0.1 });
    let mut plain =
        build(&clock_b, Intent::Sinusoid { offset_nm: 0.1, amplitude_nm: 0.0, frequency_hz: 0.0 });
    fast.enable().unwrap();
    plain.enable().unwrap();
    let mut stuck_steps = 0;
    for k in 1..=3000_u64 {
        // a torque that reverses the motion, then sits inside the friction band
        let command = match (k / 150) % 3 {
            0 => -0.3,
            1 => 0.2,
            _ => -0.13,
        };
        for (handle, clock) in [(&mut fast, &clock_a), (&mut plain, &clock_b)] {
            clock.set_ns(k * MS);
            handle.set_torque(NewtonMeters(command)).unwrap();
        }
        let (a, b) = (fast.truth().unwrap(), plain.truth().unwrap());
        assert!((a.angle_rad - b.angle_rad).abs() < 1e-9, "angle at step {k}: {a:?} vs {b:?}");
        assert!((a.velocity_rad_s - b.velocity_rad_s).abs() < 1e-6, "velocity at step {k}: {a:?} vs {b:?}");
        stuck_steps += u32::from(a.velocity_rad_s == 0.0);
    }
    assert!(stuck_steps > 100, "the test must exercise sticking ({stuck_steps} stuck steps)");
}

#[test]
fn coulomb_friction_holds_a_push_it_can_resist() {
    let clock = VirtualClock::new();
    let device = DeviceParams { coulomb_nm: 0.05, ..DeviceParams::default() };
    let mut handle =
        SimHandle::builder().device(device).intent(Intent::ConstantPush { torque_nm: 0.04 }).build(&clock);
    clock.set_ns(2_000 * MS);
    assert_eq!(handle.read_counts().unwrap(), 0);
    assert_eq!(handle.truth().unwrap().velocity_rad_s, 0.0);
}

#[test]
fn torque_is_saturated_refused_when_nan_and_zero_while_disabled() {
    let clock = VirtualClock::new();
    let mut handle = SimHandle::builder().build(&clock);
    assert_eq!(handle.set_torque(NewtonMeters(0.1)), Err(haptic_hal::motor::ErrorKind::Disabled));
    handle.enable().unwrap();
    handle.set_torque(NewtonMeters(-50.0)).unwrap();
    assert_eq!(handle.applied_torque(), NewtonMeters(-2.0));
    assert_eq!(handle.set_torque(NewtonMeters(f64::NAN)), Err(haptic_hal::motor::ErrorKind::InvalidCommand));
    assert_eq!(handle.applied_torque(), NewtonMeters(-2.0), "a refused command changes nothing");
    handle.disable().unwrap();
    assert_eq!(handle.applied_torque(), NewtonMeters(0.0));
}

#[test]
fn the_encoder_floors_the_true_angle_to_counts() {
    let clock = VirtualClock::new();
    let mut handle = SimHandle::builder().intent(Intent::ConstantPush { torque_nm: -0.3 }).build(&clock);
    let per_count = core::f64::consts::TAU / f64::from(handle.counts_per_rev());
    for t_ms in 1..200 {
        clock.set_ns(t_ms * MS);
        let counts = handle.read_counts().unwrap();
        let angle = handle.truth().unwrap().angle_rad;
        assert_eq!(counts, (angle / per_count).floor() as i64, "at {t_ms} ms, angle {angle}");
    }
    assert!(handle.read_counts().unwrap() < -100, "the handle moved in the negative direction");
}

#[test]
fn encoder_noise_is_seeded() {
    let reads = |seed| {
        let clock = VirtualClock::new();
        let device = DeviceParams { encoder_noise_counts: 2.0, ..DeviceParams::default() };
        let mut handle = SimHandle::builder()
            .device(device)
            .intent(Intent::ConstantPush { torque_nm: 0.0 })
            .seed(seed)
            .build(&clock);
        (0..100).map(|_| handle.read_counts().unwrap()).collect::<Vec<_>>()
    };
    assert_eq!(reads(1), reads(1));
    assert_ne!(reads(1), reads(2));
    let spread = reads(3).iter().map(|&c| c * c).sum::<i64>() as f64 / 100.0;
    assert!(spread > 1.0 && spread < 10.0, "noise of 2 counts has a mean square of about 4.25: {spread}");
}

#[test]
fn the_hand_tracks_a_constant_speed_motion() {
    let clock = VirtualClock::new();
    let mut handle = SimHandle::builder()
        .intent(Intent::ConstantSpeed { speed_rad_s: -0.5 })
        .initial_angle_rad(1.0)
        .build(&clock);
    clock.set_ns(3_000 * MS);
    handle.read_counts().unwrap();
    let truth = handle.truth().unwrap();
    assert!((truth.velocity_rad_s + 0.5).abs() < 0.01, "{truth:?}");
    // It pulls just hard enough to overcome the device's friction, in the direction of motion.
    let device = DeviceParams::default();
    let friction = device.coulomb_nm + device.viscous_nms_per_rad * 0.5;
    assert!((truth.hand_torque_nm + friction).abs() < 0.2 * friction, "{truth:?}");
}

#[test]
fn out_of_range_parameters_are_refused_by_name() {
    let clock = VirtualClock::new();
    let bad = DeviceParams { inertia_kgm2: -1.0, ..DeviceParams::default() };
    let error = SimHandle::builder().device(bad).try_build(&clock).unwrap_err();
    assert_eq!(error.name, "device.inertia_kgm2");
    let bad = HandParams { damping_nms_per_rad: f64::NAN, ..HandParams::default() };
    assert_eq!(
        SimHandle::builder().hand(bad).try_build(&clock).unwrap_err().name,
        "hand.damping_nms_per_rad"
    );
    let error =
        SimHandle::builder().intent(Intent::ConstantPush { torque_nm: f64::INFINITY }).try_build(&clock);
    assert_eq!(error.unwrap_err().name, "hand.intent.torque_nm");
}
