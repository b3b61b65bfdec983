//! The model-mediated scheme on the paper's experiment (Sec. V: K = 100 N·m/rad,
//! D = 0.5 N·m·s/rad, n = 50): the wall's model from the start, rendered at the haptic rate,
//! is the single-rate reference's rendering, so delay and loss on the link change nothing the
//! hand feels; the wall held for 60 s on every seed of 20 % loss over a 100-ms link.

use haptic_driver::scheme::SchemeKind;
use haptic_lab::environment::{DetentParams, VeParams};
use haptic_tests::{paper_with, summarize};

#[test]
fn over_a_delayed_lossy_link_the_wall_is_felt_as_the_single_rate_reference_renders_it() {
    let reference = summarize(&paper_with(SchemeKind::SingleRate, |s| s.duration_s = 60.0)).summary;
    for seed in 0..10 {
        let report = summarize(&paper_with(SchemeKind::ModelMediated, |s| {
            s.duration_s = 60.0;
            s.link.delay_ms = 100.0;
            s.link.loss = 0.2;
            s.seed = seed;
        }));
        let summary = &report.summary;
        assert!(summary.judgement.stable, "seed {seed}: {:#?}", summary.judgement);
        let truth = summary.energy.device_energy_true_min_j.expect("the simulator knows the truth");
        assert!(truth >= -summary.passivity.passivity_tolerance_j, "seed {seed}: true energy {truth} J");
        let felt = summary.contact.felt_stiffness_nm_per_rad.expect("in contact");
        assert!(felt >= 80.0, "seed {seed}: felt {felt} N·m/rad");
        assert_eq!(
            summary.contact.max_penetration_rad, reference.contact.max_penetration_rad,
            "seed {seed}: the impact is the reference's, bit for bit"
        );
        assert_eq!(summary.contact.felt_stiffness_nm_per_rad, reference.contact.felt_stiffness_nm_per_rad);
    }
}

#[test]
fn an_environment_without_a_contact_model_is_refused_with_the_reason() {
    let mut scenario = paper_with(SchemeKind::ModelMediated, |_| {});
    scenario.ve = VeParams::Detents(DetentParams::default());
    let error = scenario.resolve().unwrap_err().to_string();
    assert!(error.contains("model-mediated") && error.contains("wall"), "{error}");
}
