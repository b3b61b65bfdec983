//! The paper's claims at its own parameters (Sec. V: T = 1 ms, T_ve = 50 ms, K = 100 N·m/rad,
//! D = 0.5 N·m·s/rad, b = 1.5 N·m·s/rad), on the default simulated device and hand.

use haptic_driver::rate::DownsampleRule;
use haptic_driver::scheme::SchemeKind;
use haptic_tests::{paper_with, run};

/// Rounding of an energy sum over 5 000 steps of ≈0.1 J.
const ENERGY_ROUNDING_J: f64 = 1e-12;

#[test]
fn the_wave_scheme_renders_the_wall_stably_and_passively() {
    for rule in [DownsampleRule::Mean, DownsampleRule::First, DownsampleRule::Lowpass] {
        let e = run(&paper_with(SchemeKind::Wave, |s| s.downsample = rule));
        let s = &e.summary;
        assert!(s.summary.judgement.stable, "{rule:?}: {s:#?}");
        assert!(s.summary.energy.device_energy_min_j >= -ENERGY_ROUNDING_J, "{rule:?}: {s:#?}");
        for tick in &e.recording.ticks {
            assert!(tick.energy.device_j >= -ENERGY_ROUNDING_J, "{rule:?}: E_dev < 0 at {tick:?}");
        }
        // It is a wall: the handle is held near the surface, not pushed through. (Position
        // drift lets the wall be felt a little off its surface: with the paper's downsampler
        // about 15 mrad before it on the default device.)
        let off_surface = e.outcome.final_angle_rad - std::f64::consts::FRAC_PI_2;
        assert!(off_surface.abs() < 0.05, "{rule:?}: {off_surface} rad from the surface");
        // saturation counted from the steps: clamped torque is at the device's limit
        let limit = haptic_sim::DeviceParams::default().torque_limit_nm;
        let clamped = e.recording.ticks.iter().filter(|t| t.saturated).count() as u64;
        assert!(e
            .recording
            .ticks
            .iter()
            .filter(|t| t.saturated)
            .all(|t| (t.torque_nm.abs() - limit).abs() < 1e-12));
        assert_eq!(s.summary.force.saturated_steps, clamped, "{rule:?}");
    }
}

#[test]
fn the_conventional_scheme_without_damping_is_unstable() {
    let e = run(&paper_with(SchemeKind::Conventional, |s| s.damping_nms_per_rad = 0.0));
    let s = &e.summary;
    assert!(!s.summary.judgement.stable, "{s:#?}");
    // and it is active: the device hands the operator energy it never received
    assert!(s.summary.energy.device_energy_min_j < -0.1, "{s:#?}");
}

#[test]
fn the_conventional_scheme_with_enough_damping_is_stable() {
    // B = 2 N·m·s/rad: below about 1.5 the contact chatters (see README's table).
    let e = run(&paper_with(SchemeKind::Conventional, |s| s.damping_nms_per_rad = 2.0));
    assert!(e.summary.summary.judgement.stable, "{:#?}", e.summary);
}

#[test]
fn the_single_rate_reference_is_stable() {
    let e = run(&paper_with(SchemeKind::SingleRate, |_| {}));
    let s = &e.summary;
    assert!(s.summary.judgement.stable, "{s:#?}");
    assert_eq!(s.summary.rates.n, 1);
    // it settles where the wall's spring balances the 0.5 N·m push: 5 mrad
    assert!((s.summary.contact.final_penetration_rad - 0.005).abs() < 1e-3, "{s:#?}");
}

#[test]
fn the_mean_downsampler_drifts_and_chatters_less_than_the_papers() {
    let mean = run(&paper_with(SchemeKind::Wave, |s| s.downsample = DownsampleRule::Mean)).summary;
    let first = run(&paper_with(SchemeKind::Wave, |s| s.downsample = DownsampleRule::First)).summary;
    assert!(
        mean.summary.motion.residual_oscillation_rad < first.summary.motion.residual_oscillation_rad,
        "{mean:#?}\n{first:#?}"
    );
    assert!(
        mean.summary.drift.position_drift_rad.abs() < first.summary.drift.position_drift_rad.abs(),
        "{mean:#?}\n{first:#?}"
    );
}

#[test]
fn the_sample_and_hold_limit_on_b_t_over_j_shows() {
    // The sampled damper b·ẋ bounds b·T/J near 1.5: with J = 0.5e-3 kg·m² (b·T/J = 3) the
    // wave scheme loses the wall.
    let light = run(&paper_with(SchemeKind::Wave, |s| {
        s.downsample = DownsampleRule::First;
        s.device.inertia_kgm2 = 0.25e-3;
        s.hand.inertia_kgm2 = 0.25e-3;
    }));
    assert!(!light.summary.summary.judgement.stable, "{:#?}", light.summary);
}

#[test]
fn the_small_n_limit_of_the_wave_loop_shows_on_one_axis() {
    // The plain multirate wave loop has a limit at small n besides b·T/J (see
    // docs/multi-axis.md, "A limit at small n"): at the paper's b = 1.5 and inertia (b·T/J =
    // 1), n = 2 loses the wall while n = 3 and n = 50 hold it.
    let at = |n: u32| {
        run(&paper_with(SchemeKind::Wave, |s| {
            s.n = n;
            s.duration_s = 20.0;
        }))
    };
    let two = at(2);
    assert!(!two.summary.summary.judgement.stable, "{:#?}", two.summary);
    for n in [3, 50] {
        let held = at(n);
        assert!(held.summary.summary.judgement.stable, "n = {n}: {:#?}", held.summary);
    }
}

/// The README's tables at 60 s, row by row: the verdict, and the lowest true device energy
/// (zero for the passive rows; the damped conventional scheme already about −92 mJ).
#[test]
fn the_readme_verdicts_hold_at_60_s() {
    use haptic_tests::summarize;
    let first = |s: &mut haptic_lab::scenario::Scenario| s.downsample = DownsampleRule::First;
    let damped = |b: f64| move |s: &mut haptic_lab::scenario::Scenario| s.damping_nms_per_rad = b;
    let passive = 0.0..=0.0;
    let lowpass = |s: &mut haptic_lab::scenario::Scenario| s.downsample = DownsampleRule::Lowpass;
    let rows: [(&str, haptic_lab::scenario::Scenario, &str, std::ops::RangeInclusive<f64>); 13] = [
        ("wave", paper_with(SchemeKind::Wave, |_| {}), "stable", passive.clone()),
        ("wave, low-pass", paper_with(SchemeKind::Wave, lowpass), "stable", passive.clone()),
        ("wave filter bank", paper_with(SchemeKind::WaveFilterBank, |_| {}), "stable", passive.clone()),
        ("wave, first sample", paper_with(SchemeKind::Wave, first), "through-wall", passive.clone()),
        (
            "conventional B = 0",
            paper_with(SchemeKind::Conventional, |_| {}),
            "oscillating",
            f64::MIN..=-100.0,
        ),
        ("conventional B = 1", paper_with(SchemeKind::Conventional, damped(1.0)), "oscillating", -2.0..=-0.5),
        ("conventional B = 2", paper_with(SchemeKind::Conventional, damped(2.0)), "stable", -0.1..=-0.08),
        (
            "conventional B = 2, first sample",
            paper_with(SchemeKind::Conventional, |s| {
                damped(2.0)(s);
                first(s);
            }),
            "stable",
            -0.03..=-0.02,
        ),
        ("single rate", paper_with(SchemeKind::SingleRate, |_| {}), "stable", passive.clone()),
        ("tdpa B = 0", paper_with(SchemeKind::Tdpa, |_| {}), "oscillating", -3.0..=-2.0),
        ("tdpa B = 2", paper_with(SchemeKind::Tdpa, damped(2.0)), "saturated", -0.2..=-0.15),
        ("eba", paper_with(SchemeKind::Eba, |_| {}), "runaway", passive.clone()),
        ("pspm", paper_with(SchemeKind::Pspm, |_| {}), "runaway", passive),
    ];
    for (name, mut scenario, verdict, energy) in rows {
        scenario.duration_s = 60.0;
        let s = summarize(&scenario);
        assert_eq!(s.summary.judgement.verdict.name(), verdict, "{name}: {s:#?}");
        let lowest = s.summary.energy.device_energy_true_min_j.unwrap();
        assert!(energy.contains(&lowest), "{name}: {lowest} J not in {energy:?}");
    }
}
