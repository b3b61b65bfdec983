//! Free space: the drag a hand feels moving the handle at 0.5 rad/s away from the wall.

use haptic_driver::scheme::SchemeKind;
use haptic_lab::scenario::Preset;
use haptic_tests::{paper_with, run};

fn drag(scheme: SchemeKind, damping: f64) -> f64 {
    let e = run(&paper_with(scheme, |s| {
        s.scenario = Preset::FreeSpace;
        s.damping_nms_per_rad = damping;
    }));
    assert!(e.summary.summary.judgement.stable, "{scheme:?}: {:#?}", e.summary);
    e.summary.summary.force.free_space_drag_nm.expect("free-space runs report drag")
}

#[test]
fn the_wave_scheme_adds_no_drag_the_conventional_damper_does() {
    let friction = 5e-3 + 2e-3 * 0.5; // the default device's Coulomb and viscous friction
    let single_rate = drag(SchemeKind::SingleRate, 0.0);
    let wave = drag(SchemeKind::Wave, 0.0);
    let conventional = drag(SchemeKind::Conventional, 2.0);
    assert!((single_rate - friction).abs() < 0.2 * friction, "single-rate {single_rate}");
    assert!(wave.abs() < 2.0 * friction, "wave {wave}");
    // the damper's B·ẋ = 2 × 0.5 = 1 N·m, on top of friction
    assert!((conventional - 1.0 - friction).abs() < 0.05, "conventional {conventional}");
}
