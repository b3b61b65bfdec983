//! The model-mediated scheme (`examples/model-mediated-wall.toml`: the paper's wall over 100 ms
//! each way and 20 % loss) on the paper's experiment (Sec. V: K = 100 N·m/rad, D = 0.5
//! N·m·s/rad, n = 50): the wall's model from the start, rendered at the haptic rate, is the
//! single-rate reference's rendering, so delay and loss on the link change nothing the hand
//! feels. The targets for a delayed and lossy link: settled within 1 s of the first
//! contact; every seed of 5 % and 20 % loss held for 60 s and 600 s (stable, felt ≥ 80 % of
//! K, true device energy above the tolerance); a burst of ten lost VE periods at the first
//! impact recovered.

use haptic_driver::scheme::SchemeKind;
use haptic_lab::environment::{DetentParams, VeParams};
use haptic_lab::scenario::{LossBurst, Scenario};
use haptic_tests::{paper_with, run, summarize};
use std::path::Path;

/// `examples/model-mediated-wall.toml`, edited.
fn example(edit: impl FnOnce(&mut Scenario)) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/model-mediated-wall.toml");
    let mut scenario = haptic_lab::scenario_file::load_scenario(&path).expect("the example loads");
    edit(&mut scenario);
    scenario
}

/// Held: stable, felt at least 80 N·m/rad of K = 100, the true device energy above the
/// passivity tolerance.
fn assert_held(summary: &haptic_analysis::summary::RunSummary, case: &str) {
    assert!(summary.judgement.stable, "{case}: {:#?}", summary.judgement);
    let truth = summary.energy.device_energy_true_min_j.expect("the simulator knows the truth");
    assert!(truth >= -summary.passivity.passivity_tolerance_j, "{case}: true energy {truth} J");
    let felt = summary.contact.felt_stiffness_nm_per_rad.expect("in contact");
    assert!(felt >= 80.0, "{case}: felt {felt} N·m/rad");
}

#[test]
fn with_5_and_20_percent_loss_over_100_ms_every_seed_holds_the_wall_for_60_and_600_s() {
    for duration_s in [60.0, 600.0] {
        let reference = summarize(&paper_with(SchemeKind::SingleRate, |s| s.duration_s = duration_s)).summary;
        for loss in [0.05, 0.2] {
            for seed in 0..10 {
                let summary = summarize(&example(|s| {
                    s.duration_s = duration_s;
                    s.link.loss = loss;
                    s.seed = seed;
                }))
                .summary;
                let case = format!("{loss} loss, seed {seed}, {duration_s} s");
                assert_held(&summary, &case);
                assert_eq!(
                    summary.contact.max_penetration_rad, reference.contact.max_penetration_rad,
                    "{case}: the impact is the single-rate reference's, bit for bit"
                );
                assert_eq!(
                    summary.contact.felt_stiffness_nm_per_rad,
                    reference.contact.felt_stiffness_nm_per_rad
                );
            }
        }
    }
}

#[test]
fn a_burst_of_ten_lost_periods_at_the_first_impact_changes_nothing() {
    let without = summarize(&example(|s| s.duration_s = 20.0)).summary;
    for at_s in [0.0, 0.2, 0.4] {
        for seed in 0..4 {
            let summary = summarize(&example(|s| {
                s.duration_s = 20.0;
                s.seed = seed;
                s.link.burst = Some(LossBurst { at_s, duration_ms: 500.0 });
            }))
            .summary;
            let case = format!("burst at {at_s} s, seed {seed}");
            assert_held(&summary, &case);
            assert_eq!(summary.contact.max_penetration_rad, without.contact.max_penetration_rad, "{case}");
        }
    }
}

/// When the handle last was more than 1 mrad from where it rests (its mean over the last
/// second), after the first contact, s.
fn settling_after_contact_s(scenario: &Scenario) -> f64 {
    let steps = run(scenario).recording.ticks;
    let angle = |k: usize| steps[k].truth.expect("the simulator knows the truth").angle_rad;
    let surface = core::f64::consts::FRAC_PI_2;
    let contact = (0..steps.len()).find(|&k| angle(k) > surface).expect("the handle meets the wall");
    let last_second = steps.len() - 1000..steps.len();
    let rest = last_second.clone().map(angle).sum::<f64>() / last_second.len() as f64;
    let last_away = (contact..steps.len()).rev().find(|&k| (angle(k) - rest).abs() > 1e-3).unwrap_or(contact);
    (steps[last_away].time_ns - steps[contact].time_ns) as f64 * 1e-9
}

#[test]
fn over_100_ms_it_settles_within_a_second_of_the_first_contact_where_the_wave_scheme_rings() {
    let settled = settling_after_contact_s(&example(|s| s.duration_s = 5.0));
    assert!(settled <= 1.0, "settled {settled} s after the first contact");
    // the same link under the paper's wave scheme: the wave bounces between the wall and the
    // hand for seconds (docs/paper-notes.md, section 13)
    let wave = settling_after_contact_s(&paper_with(SchemeKind::Wave, |s| {
        s.duration_s = 5.0;
        s.link.delay_ms = 100.0;
    }));
    assert!(wave > 1.0, "the wave scheme settled {wave} s after the first contact");
}

#[test]
fn an_environment_without_a_contact_model_is_refused_with_the_reason() {
    let mut scenario = example(|_| {});
    scenario.ve = VeParams::Detents(DetentParams::default());
    let error = scenario.resolve().unwrap_err().to_string();
    assert!(error.contains("model-mediated") && error.contains("wall"), "{error}");
}
