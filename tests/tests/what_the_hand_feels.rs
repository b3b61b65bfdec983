//! The verdict knows a saturated, soft or broken-through wall, and the summary says what the
//! hand feels: the stiffness, the torque ripple, the saturation.

use haptic_driver::scheme::SchemeKind;
use haptic_tests::{paper_with, summarize};

#[test]
fn a_wave_impedance_that_saturates_the_motor_is_not_stable() {
    let s = summarize(&paper_with(SchemeKind::Wave, |s| s.b = 10.0));
    assert_eq!(s.summary.judgement.verdict.name(), "saturated", "{s:#?}");
    assert!(
        s.summary.force.saturated_fraction > 0.5 && s.summary.force.window_saturated_fraction > 0.5,
        "{s:#?}"
    );
    assert!(s.summary.force.torque_ripple_sd_nm > 1.0, "{s:#?}");
}

#[test]
fn verdicts_are_monotone_in_b() {
    for b in [0.5, 1.0, 1.5, 2.0, 2.5, 3.0] {
        let s = summarize(&paper_with(SchemeKind::Wave, |s| s.b = b));
        assert!(s.summary.judgement.stable, "b = {b}: {s:#?}");
    }
    for b in [4.0, 5.0, 6.0, 8.0, 10.0] {
        let s = summarize(&paper_with(SchemeKind::Wave, |s| s.b = b));
        assert!(!s.summary.judgement.stable, "b = {b}: {s:#?}");
    }
}

/// `b = 0.01`: the wave impedance is too small to carry the wall's force; the handle sinks
/// 1.26 rad deep while the VE rests 5 mrad in. `n = 5001`: the VE never updates in the run,
/// and the handle moves through the wall at the terminal speed the damping b allows.
#[test]
fn a_handle_that_went_through_the_wall_is_not_stable() {
    for (name, scenario) in [
        ("b = 0.01", paper_with(SchemeKind::Wave, |s| s.b = 0.01)),
        ("n = 5001", paper_with(SchemeKind::Wave, |s| s.n = 5001)),
    ] {
        let s = summarize(&scenario);
        assert_eq!(s.summary.judgement.verdict.name(), "through-wall", "{name}: {s:#?}");
        assert!(s.summary.contact.steady_penetration_rad > 1.0, "{name}: {s:#?}");
        assert!(s.summary.contact.felt_stiffness_nm_per_rad.unwrap() < 1.0, "{name}: {s:#?}");
    }
}

#[test]
fn the_single_rate_wall_feels_as_commanded_and_the_wave_wall_softer_and_buzzing() {
    let single = summarize(&paper_with(SchemeKind::SingleRate, |_| {}));
    let felt = single.summary.contact.felt_stiffness_nm_per_rad.unwrap();
    assert!((felt - 100.0).abs() < 5.0, "{single:#?}");
    assert!(single.summary.force.torque_ripple_sd_nm < 1e-3, "{single:#?}");
    assert_eq!(single.summary.force.ripple_frequency_hz, None, "a steady torque has no ripple: {single:#?}");
    assert!((single.summary.force.steady_force_nm - 0.5).abs() < 0.01, "{single:#?}");

    let wave = summarize(&paper_with(SchemeKind::Wave, |_| {}));
    // the VE rests near where K holds the push; the handle, by the drift, further in
    let ve = wave.summary.contact.ve_penetration_rad.unwrap();
    assert!((ve - 0.005).abs() < 5e-4, "{wave:#?}");
    assert!(wave.summary.contact.steady_penetration_rad > 2.0 * ve, "{wave:#?}");
    let felt = wave.summary.contact.felt_stiffness_nm_per_rad.unwrap();
    assert!((25.0..50.0).contains(&felt), "{wave:#?}");
    // one encoder count per period is b·q/T = 0.24 N·m: the torque buzzes at hundreds of Hz
    assert!((0.05..0.15).contains(&wave.summary.force.torque_ripple_sd_nm), "{wave:#?}");
    assert!(wave.summary.force.ripple_frequency_hz.unwrap() > 100.0, "{wave:#?}");
    assert!(wave.summary.force.torque_ripple_peak_to_peak_nm > 0.24, "{wave:#?}");
}

/// A stiffer commanded wall is felt stiffer only up to what b and T_ve let through.
#[test]
fn the_wave_scheme_at_k_10000_is_stable_but_feels_about_60() {
    let s = summarize(&paper_with(SchemeKind::Wave, |s| s.wall.stiffness_nm_per_rad = 1e4));
    assert!(s.summary.judgement.stable, "{s:#?}");
    let felt = s.summary.contact.felt_stiffness_nm_per_rad.unwrap();
    assert!((40.0..80.0).contains(&felt), "{s:#?}");
}

/// The paper's first-sample downsampler lets the handle sink: fine at 5 s, through the wall
/// by 20 s (80 mrad deep under a force the wall holds at 5 mrad).
#[test]
fn with_the_papers_downsampler_the_handle_sinks_through_the_wall_over_time() {
    let at = |duration_s| {
        summarize(&paper_with(SchemeKind::Wave, |s| {
            s.downsample = haptic_driver::rate::DownsampleRule::First;
            s.duration_s = duration_s;
        }))
    };
    let (short, long) = (at(5.0), at(20.0));
    assert!(short.summary.judgement.stable, "{short:#?}");
    assert_eq!(long.summary.judgement.verdict.name(), "through-wall", "{long:#?}");
    assert!(
        long.summary.contact.steady_penetration_rad
            > 4.0 * short.summary.contact.steady_penetration_rad.max(0.01),
        "{long:#?}"
    );
}
