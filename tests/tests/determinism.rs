//! Virtual time is integer ticks: the same scenario and seed give the same run, bit for bit.

use haptic_driver::scheme::SchemeKind;
use haptic_driver::telemetry::TickSample;
use haptic_tests::{paper_with, run};

fn bits(tick: &TickSample) -> Vec<u64> {
    let truth = tick.truth.unwrap();
    let wave = tick.wave.unwrap_or_default();
    [
        tick.angle_rad,
        tick.velocity_rad_s,
        tick.force_nm,
        tick.torque_nm,
        wave.u,
        wave.v,
        truth.angle_rad,
        truth.velocity_rad_s,
        truth.hand_torque_nm,
        tick.energy.device_j,
        tick.energy.ve_j,
    ]
    .iter()
    .map(|x| x.to_bits())
    .collect()
}

#[test]
fn two_runs_with_the_same_seed_are_identical() {
    for scheme in [SchemeKind::Wave, SchemeKind::Conventional, SchemeKind::SingleRate] {
        let scenario = paper_with(scheme, |s| {
            s.device.encoder_noise_counts = 0.7;
            s.seed = 42;
            s.duration_s = 2.0;
        });
        let (a, b) = (run(&scenario), run(&scenario));
        assert_eq!(a.recording.ticks.len(), b.recording.ticks.len());
        for (x, y) in a.recording.ticks.iter().zip(&b.recording.ticks) {
            assert_eq!(bits(x), bits(y), "{scheme:?} differs at tick {}", x.tick);
        }
        assert_eq!(a.recording.ve, b.recording.ve);
    }
}

#[test]
fn a_different_seed_gives_a_different_run() {
    let with_seed = |seed| {
        run(&paper_with(SchemeKind::Wave, |s| {
            s.device.encoder_noise_counts = 0.7;
            s.seed = seed;
            s.duration_s = 1.0;
        }))
    };
    let (a, b) = (with_seed(1), with_seed(2));
    assert!(a.recording.ticks.iter().zip(&b.recording.ticks).any(|(x, y)| bits(x) != bits(y)));
}
