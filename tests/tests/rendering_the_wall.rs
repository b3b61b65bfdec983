//! The wall rendered as well as single rate: the shipped best configuration
//! (`examples/best-wall.toml`: a 20 Hz low-passed velocity and the drift compensation's
//! energy tank) against the targets, at 5 s and 60 s, at n = 50 and 100, K = 100 and 1 000,
//! with 100 ms of delay and with 20 % loss; and what each of its two parts does.

use haptic_driver::drift::DriftCompensation;
use haptic_driver::rate::WaveHold;
use haptic_lab::render::{DriftChoice, VelocityChoice};
use haptic_lab::run_report::RunReport;
use haptic_lab::scenario::{LossBurst, Scenario};
use haptic_tests::summarize;
use std::path::Path;

/// `examples/NAME.toml`, edited.
fn example(name: &str, edit: impl FnOnce(&mut Scenario)) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../examples/{name}.toml"));
    let mut scenario = haptic_lab::scenario_file::load_scenario(&path).expect("the example loads");
    edit(&mut scenario);
    scenario
}

fn best(edit: impl FnOnce(&mut Scenario)) -> Scenario {
    example("best-wall", edit)
}

/// What keeps a run from the targets, if anything: it must be stable, feel at least
/// `min_felt`, not buzz (ripple SD <= 0.01 N·m), not drift (< 1 mrad), and the device must
/// never be active (in truth, and by the hardware estimate within 1 mJ).
fn shortfall(s: &RunReport, min_felt: f64) -> Option<String> {
    let felt = s.summary.contact.felt_stiffness_nm_per_rad.unwrap_or(0.0);
    let true_min = s.summary.energy.device_energy_true_min_j.unwrap_or(f64::NAN);
    [
        (s.summary.judgement.verdict.name() != "stable", format!("verdict {}", s.summary.judgement.verdict)),
        (felt < min_felt, format!("felt {felt} < {min_felt}")),
        (
            s.summary.force.torque_ripple_sd_nm > 0.01,
            format!("ripple SD {}", s.summary.force.torque_ripple_sd_nm),
        ),
        (
            s.summary.drift.position_drift_rad.abs() >= 1e-3,
            format!("drift {}", s.summary.drift.position_drift_rad),
        ),
        (true_min.is_nan() || true_min < -1e-9, format!("the device gave out {true_min} J")),
        (
            s.summary.energy.device_energy_estimate_min_j < -1e-3,
            format!("estimate {}", s.summary.energy.device_energy_estimate_min_j),
        ),
    ]
    .into_iter()
    .filter_map(|(failed, what)| failed.then_some(what))
    .reduce(|a, b| format!("{a}; {b}"))
}

fn meets_the_targets(name: &str, s: &RunReport, min_felt: f64) {
    if let Some(what) = shortfall(s, min_felt) {
        panic!("{name}: {what}");
    }
}

#[test]
fn the_best_configuration_meets_the_targets_at_k_100_and_1000_at_5_and_60_s() {
    for duration_s in [5.0, 60.0] {
        for (stiffness, min_felt) in [(100.0, 90.0), (1000.0, 500.0)] {
            let s = summarize(&best(|s| {
                s.duration_s = duration_s;
                s.wall.stiffness_nm_per_rad = stiffness;
            }));
            meets_the_targets(&format!("K = {stiffness}, {duration_s} s"), &s, min_felt);
        }
    }
}

#[test]
fn the_best_configuration_meets_the_targets_at_n_100() {
    for duration_s in [5.0, 60.0] {
        let s = summarize(&best(|s| {
            s.n = 100;
            s.duration_s = duration_s;
        }));
        meets_the_targets(&format!("n = 100, {duration_s} s"), &s, 90.0);
    }
}

/// With 100 ms each way the wave loop takes longer than 5 s to settle (the README says so);
/// once it has, the wall is as stiff as without delay.
#[test]
fn the_best_configuration_meets_the_targets_with_100_ms_of_delay_once_settled() {
    let s = summarize(&best(|s| {
        s.link.delay_ms = 100.0;
        s.duration_s = 60.0;
    }));
    meets_the_targets("100 ms delay, 60 s", &s, 90.0);
}

/// The loss matrix: 5 % and 20 % each way, ten seeds, 60 s and 600 s (virtual time: the
/// forty runs take seconds). The hold bridges a missing `v_r` on its account and settles a
/// debt without zeroing whole VE periods; the VE pays what its tank cannot bank into the
/// channel. Every run is stable, its true device energy never below the hold's credit
/// (`−CREDIT_J`; in fact never below zero), and the felt stiffness is at least 80 % of K,
/// except on one seed at 20 %: a gap during the first impact left the handle 1.8 mrad deeper
/// than the VE with the tank empty, and at rest nothing refills it (felt 72 N·m/rad).
#[test]
fn with_5_and_20_percent_loss_every_seed_holds_the_wall_for_60_and_600_s() {
    let mut soft = Vec::new();
    for duration_s in [60.0, 600.0] {
        for loss in [0.05, 0.2] {
            for seed in 0..10 {
                let s = summarize(&best(|s| {
                    (s.link.loss, s.seed, s.duration_s) = (loss, seed, duration_s);
                }));
                let name = format!("loss {loss}, seed {seed}, {duration_s} s");
                assert!(s.io.lost_up > 10 && s.io.lost_down > 10, "{name}: {s:#?}");
                assert_eq!(s.summary.judgement.verdict.name(), "stable", "{name}: {s:#?}");
                let true_min = s.summary.energy.device_energy_true_min_j.unwrap();
                assert!(true_min >= -WaveHold::CREDIT_J, "{name}: the device gave out {true_min} J");
                if s.summary.contact.felt_stiffness_nm_per_rad.unwrap_or(0.0) < 80.0 {
                    soft.push((loss, seed, duration_s));
                }
            }
        }
    }
    assert_eq!(soft, [(0.2, 3, 60.0), (0.2, 3, 600.0)]);
}

/// The configuration shipped for lossy links (`examples/lossy-wall.toml`: the best one with a
/// 50-mJ tank) holds the whole loss matrix: every seed at 5 % and 20 %, 60 s and 600 s, and
/// a burst of ten lost VE periods on top of 20 % loss, stable, felt at least 80 % of K,
/// passive within the run's tolerance; without loss it renders as the best configuration.
#[test]
fn the_lossy_link_configuration_holds_every_seed_of_the_loss_matrix() {
    let lossy = |edit: &dyn Fn(&mut Scenario)| summarize(&example("lossy-wall", |s| edit(s)));
    for duration_s in [60.0, 600.0] {
        for loss in [0.05, 0.2] {
            for seed in 0..10 {
                let s = lossy(&|s| (s.link.loss, s.seed, s.duration_s) = (loss, seed, duration_s));
                let name = format!("loss {loss}, seed {seed}, {duration_s} s");
                assert!(s.io.lost_up > 10 && s.io.lost_down > 10, "{name}: {s:#?}");
                assert!(s.summary.passivity.passive, "{name}: {s:#?}");
                meets_the_targets(&name, &s, 80.0);
            }
        }
    }
    for seed in 0..10 {
        let s = lossy(&|s| {
            s.link.burst = Some(LossBurst { at_s: 20.0, duration_ms: 500.0 });
            (s.link.loss, s.seed, s.duration_s) = (0.2, seed, 60.0);
        });
        meets_the_targets(&format!("burst and 20 % loss, seed {seed}"), &s, 80.0);
    }
    for duration_s in [5.0, 60.0] {
        let (lossless, best) =
            (lossy(&|s| s.duration_s = duration_s), summarize(&best(|s| s.duration_s = duration_s)));
        assert_eq!(lossless.summary.contact, best.summary.contact, "{duration_s} s");
        assert_eq!(lossless.summary.energy, best.summary.energy, "{duration_s} s");
    }
}

/// A burst: every message lost for 500 ms (ten VE periods), in steady contact, after the
/// first impact, or during it. The hold bridges it on its savings and the wall holds.
#[test]
fn a_burst_of_ten_lost_ve_periods_is_bridged() {
    for at_s in [0.2, 0.4, 20.0] {
        let s = summarize(&best(|s| {
            s.link.burst = Some(LossBurst { at_s, duration_ms: 500.0 });
            s.duration_s = 60.0;
        }));
        assert_eq!(s.io.lost_up, 10, "burst at {at_s} s: {s:#?}");
        meets_the_targets(&format!("burst at {at_s} s"), &s, 90.0);
    }
    // with 20 % loss besides, a burst in steady contact on every seed
    for seed in 0..10 {
        let s = summarize(&best(|s| {
            s.link.burst = Some(LossBurst { at_s: 20.0, duration_ms: 500.0 });
            (s.link.loss, s.seed, s.duration_s) = (0.2, seed, 60.0);
        }));
        assert_eq!(s.summary.judgement.verdict.name(), "stable", "seed {seed}: {s:#?}");
        assert!(s.summary.energy.device_energy_true_min_j.unwrap() >= -WaveHold::CREDIT_J, "seed {seed}");
        if seed != 3 {
            assert!(s.summary.contact.felt_stiffness_nm_per_rad.unwrap() >= 80.0, "seed {seed}: {s:#?}");
        }
    }
}

/// Without the compensation the low-passed wall is quiet but as soft as the paper's (the
/// drift); without the low-pass the compensated wall at K = 1 000 buzzes (one count is
/// K·q = 0.16 N·m, and b times a backward difference of it is 0.24 N·m).
#[test]
fn each_half_of_the_best_configuration_does_its_own_job() {
    let uncompensated = summarize(&best(|s| s.drift_compensation = DriftChoice(DriftCompensation::Off)));
    assert!(uncompensated.summary.force.torque_ripple_sd_nm < 1e-3, "{uncompensated:#?}");
    assert!(uncompensated.summary.contact.felt_stiffness_nm_per_rad.unwrap() < 50.0, "{uncompensated:#?}");
    assert!(uncompensated.summary.drift.position_drift_rad < -5e-3, "{uncompensated:#?}");

    let unfiltered = summarize(&best(|s| {
        s.velocity = VelocityChoice::Backward;
        s.wall.stiffness_nm_per_rad = 1000.0;
    }));
    assert!(unfiltered.summary.contact.felt_stiffness_nm_per_rad.unwrap() > 500.0, "{unfiltered:#?}");
    assert!(unfiltered.summary.force.torque_ripple_sd_nm > 0.03, "{unfiltered:#?}");
}

/// The estimate's lag in the `b·ẋ` term: at b = 3 the adaptive window (32 periods) cannot
/// follow the handle's 235 Hz oscillation, and the motor saturates; the backward difference
/// buzzes without saturating, and the 20 Hz low-pass is quiet. The energy the sampled
/// estimate and the zero-order hold generate unseen by the wave identity (the ledger's hold
/// term) is largest for the adaptive window.
#[test]
fn a_lagging_estimate_at_a_large_b_oscillates_and_generates_energy_the_wave_identity_does_not_see() {
    let at = |velocity: &str| {
        summarize(&Scenario { b: 3.0, velocity: velocity.parse().unwrap(), ..Scenario::default() })
    };
    let (backward, lowpass, foaw) = (at("backward"), at("lowpass:20"), at("foaw:32"));
    assert_eq!(foaw.summary.judgement.verdict.name(), "saturated", "{foaw:#?}");
    assert!(
        backward.summary.judgement.stable && lowpass.summary.judgement.stable,
        "{backward:#?} {lowpass:#?}"
    );
    assert!(
        lowpass.summary.force.torque_ripple_sd_nm < 1e-3 && backward.summary.force.torque_ripple_sd_nm > 0.1
    );
    assert!(
        foaw.summary.energy.hold_energy_final_j < 2.0 * backward.summary.energy.hold_energy_final_j,
        "{foaw:#?} {backward:#?}"
    );
    assert!(
        lowpass.summary.energy.hold_energy_final_j > 0.5 * backward.summary.energy.hold_energy_final_j,
        "{lowpass:#?}"
    );
}

/// Away from the defaults, one change at a time (5 s): the best configuration still meets the
/// targets, the felt stiffness at least 90 % of K up to K = 300.
#[test]
fn the_best_configuration_holds_away_from_the_defaults() {
    type Edit = fn(&mut Scenario);
    let cases: [(&str, Edit); 10] = [
        ("T = 0.5 ms, n = 100", |s| (s.period_s, s.n) = (0.5e-3, 100)),
        ("T = 2 ms, n = 25", |s| (s.period_s, s.n) = (2e-3, 25)),
        ("n = 20", |s| s.n = 20),
        ("b = 0.75", |s| s.b = 0.75),
        ("b = 3", |s| s.b = 3.0),
        ("K = 300", |s| s.wall.stiffness_nm_per_rad = 300.0),
        ("a lighter handle", |s| s.device.inertia_kgm2 = 0.5e-3),
        ("a heavier handle", |s| s.device.inertia_kgm2 = 2e-3),
        ("100 000 counts/rev", |s| s.device.counts_per_rev = 100_000),
        ("4× the Coulomb friction", |s| s.device.coulomb_nm *= 4.0),
    ];
    for (name, edit) in cases {
        let scenario = best(edit);
        let s = summarize(&scenario);
        meets_the_targets(name, &s, 0.9 * scenario.wall.stiffness_nm_per_rad);
    }
}

/// The configuration shipped for delayed links (`examples/delayed-wall.toml`: the best one's
/// drift compensation with the backward-difference velocity, 100 ms each way): over 60 s at
/// K = 100 and 1 000, n = 10, 50 and 100, 0 and 5 % loss, stable and passive in truth; at n = 50
/// and 100 without loss the hand feels at least 80 % of K; and it stays passive for 600 s.
#[test]
fn the_delayed_link_configuration_holds_100_ms_of_delay() {
    for stiffness in [100.0, 1000.0] {
        for n in [10, 50, 100] {
            for loss in [0.0, 0.05] {
                let s = summarize(&example("delayed-wall", |s| {
                    (s.wall.stiffness_nm_per_rad, s.n, s.link.loss, s.duration_s) =
                        (stiffness, n, loss, 60.0);
                }));
                let name = format!("K = {stiffness}, n = {n}, loss {loss}");
                assert_eq!(s.summary.judgement.verdict.name(), "stable", "{name}: {s:#?}");
                let truth = s.summary.energy.device_energy_true_min_j.unwrap();
                assert!(truth >= -s.summary.passivity.passivity_tolerance_j, "{name}: true energy {truth} J");
                if n >= 50 && loss == 0.0 {
                    let felt = s.summary.contact.felt_stiffness_nm_per_rad.unwrap_or(0.0);
                    assert!(felt >= 0.8 * stiffness, "{name}: felt {felt}");
                }
            }
        }
    }
    let long = summarize(&example("delayed-wall", |s| s.duration_s = 600.0));
    assert_eq!(long.summary.judgement.verdict.name(), "stable", "{long:#?}");
    assert!(
        long.summary.energy.device_energy_true_min_j.unwrap()
            >= -long.summary.passivity.passivity_tolerance_j
    );
}

/// The configuration shipped for a coarse encoder (`examples/coarse-encoder.toml`: 4 000
/// counts a revolution, b = 0.3, the 20 Hz low-pass and a 50 mJ tank): over 60 s at K = 100
/// and 1 000, n = 30, 50 and 100, stable and passive in truth at the wall and in free space, the
/// hand feeling at least 75 % of K = 100 (the single-rate reference at this resolution feels
/// 85 %); passive at the wall for 600 s. The default rendering at the same resolution is not
/// (it saturates the motor), and neither is the configuration at n = 10.
#[test]
fn the_coarse_encoder_configuration_holds_the_wall_at_a_tenth_of_the_resolution() {
    use haptic_lab::scenario::Preset;
    let passive = |s: &RunReport| {
        s.summary.judgement.stable
            && s.summary.energy.device_energy_true_min_j.unwrap()
                >= -s.summary.passivity.passivity_tolerance_j
    };
    for stiffness in [100.0, 1000.0] {
        for n in [30, 50, 100] {
            for preset in [Preset::PaperWall, Preset::FreeSpace] {
                let s = summarize(&example("coarse-encoder", |s| {
                    (s.wall.stiffness_nm_per_rad, s.n, s.scenario, s.duration_s) =
                        (stiffness, n, preset, 60.0);
                }));
                let name = format!("K = {stiffness}, n = {n}, {preset:?}");
                assert!(passive(&s), "{name}: {s:#?}");
                if preset == Preset::PaperWall && stiffness == 100.0 {
                    let felt = s.summary.contact.felt_stiffness_nm_per_rad.unwrap_or(0.0);
                    assert!(felt >= 75.0, "{name}: felt {felt}");
                }
            }
        }
    }
    let long = summarize(&example("coarse-encoder", |s| s.duration_s = 600.0));
    assert!(passive(&long), "600 s: {long:#?}");
    let default = summarize(&example("coarse-encoder", |s| {
        (s.b, s.velocity, s.drift_compensation, s.duration_s) =
            (1.5, "backward".parse().unwrap(), "off".parse().unwrap(), 60.0);
    }));
    assert!(!passive(&default), "the default rendering at 4 000 counts: {default:#?}");
    let fast = summarize(&example("coarse-encoder", |s| (s.n, s.duration_s) = (10, 60.0)));
    assert!(!passive(&fast), "n = 10: {fast:#?}");
}
