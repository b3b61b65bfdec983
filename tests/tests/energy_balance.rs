//! The energy ledger against quantities recomputed independently from the recording.

use haptic_driver::rate::DownsampleRule;
use haptic_driver::scheme::SchemeKind;
use haptic_driver::wave::wave_power;
use haptic_tests::{paper_with, run};

#[test]
fn device_energy_is_force_held_times_displacement() {
    let e = run(&paper_with(SchemeKind::Wave, |_| {}));
    let ticks = &e.recording.ticks;
    let mut device = 0.0;
    for pair in ticks.windows(2) {
        device += -pair[0].torque_nm * (pair[1].angle_rad - pair[0].angle_rad);
        assert_eq!(device.to_bits(), pair[1].energy.device_j.to_bits());
    }
    let last = ticks.last().unwrap();
    device += -last.torque_nm * (e.outcome.final_angle_rad - last.angle_rad);
    assert!((device - e.summary.summary.energy.device_energy_final_j).abs() < 1e-15);
}

#[test]
fn wave_energies_match_the_power_identity_on_both_sides() {
    for rule in [DownsampleRule::Mean, DownsampleRule::First] {
        let e = run(&paper_with(SchemeKind::Wave, |s| s.downsample = rule));
        let (t, t_ve) = (e.summary.summary.rates.period_s, e.summary.summary.rates.ve_period_s);
        // haptic side: Σ T·(u_l² − v_l²)/2 is the sampled power Σ f·ẋ·T
        let haptic: f64 = e.recording.ticks.iter().map(|k| t * wave_power(k.wave.unwrap())).sum();
        assert!(
            (haptic - e.outcome.energy.sampled_j()).abs() < 1e-9,
            "{haptic} vs {}",
            e.outcome.energy.sampled_j()
        );
        // VE side: Σ T_ve·(u_r² − v_r²)/2 is the VE energy Σ ẋ_ve·f_ve·T_ve
        let ve: f64 = e.recording.ve.iter().map(|s| t_ve * wave_power(s.ve.wave.unwrap())).sum();
        assert!(
            (ve - e.summary.summary.energy.ve_energy_final_j).abs() < 1e-9,
            "{ve} vs {}",
            e.summary.summary.energy.ve_energy_final_j
        );
        // and the ledger's parts are those sums: transform = haptic − VE, hold = device −
        // haptic, with the device energy recomputed from the steps (not the ledger's own
        // difference of its own totals, which would close by construction)
        let s = &e.summary;
        assert!((s.summary.energy.transform_energy_final_j - (haptic - ve)).abs() < 1e-9, "{s:#?}");
        let ticks = &e.recording.ticks;
        let mut device: f64 =
            ticks.windows(2).map(|p| -p[0].torque_nm * (p[1].angle_rad - p[0].angle_rad)).sum();
        device +=
            -ticks.last().unwrap().torque_nm * (e.outcome.final_angle_rad - ticks.last().unwrap().angle_rad);
        assert!((s.summary.energy.hold_energy_final_j - (device - haptic)).abs() < 1e-9, "{s:#?}");
    }
}

/// The transform's own energy `E_s − E_ve` is what the rate transitions hold: the part of
/// each VE period's `u` energy the mean did not pass on (≥ 0 by Cauchy–Schwarz) plus the
/// returning `v` energy still in the hold, to be delivered over the rest of the period
/// (≥ 0). So with the mean downsampler it is never negative, at any step.
#[test]
fn the_mean_rate_transitions_never_create_energy() {
    let e = run(&paper_with(SchemeKind::Wave, |s| s.downsample = DownsampleRule::Mean));
    for tick in &e.recording.ticks {
        assert!(tick.energy.transform_j >= -1e-12, "E_transform < 0 at {tick:?}");
    }
}

/// Finding (`docs/paper-notes.md` §6): the paper's first-sample downsampler does create energy
/// in closed loop. In the
/// push-release experiment the transform's energy goes negative: the rate transitions gave
/// back more than they took.
#[test]
fn the_first_sample_rate_transitions_create_energy_in_push_release() {
    let e = run(&paper_with(SchemeKind::Wave, |s| {
        s.downsample = DownsampleRule::First;
        s.scenario = haptic_lab::scenario::Preset::PushRelease;
    }));
    let min = e.recording.ticks.iter().map(|t| t.energy.transform_j).fold(f64::INFINITY, f64::min);
    assert!(min < -1e-3, "min E_transform = {min} J");
}
