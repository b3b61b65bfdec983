//! The device energy at any run length: the measured sum drifts with encoder quantization,
//! the quantization-aware estimate follows the simulator's true energy, and the verdict,
//! judged on the truth, stays right for the length of the run.

use haptic_driver::scheme::SchemeKind;
use haptic_tests::{paper_with, summarize};

/// One configuration of the paper's experiment, 600 s long.
struct Case {
    name: &'static str,
    b: f64,
    period_s: f64,
    counts_per_rev: u32,
}

const CASES: [Case; 6] = [
    Case { name: "paper", b: 1.5, period_s: 1e-3, counts_per_rev: 40_000 },
    Case { name: "b = 1", b: 1.0, period_s: 1e-3, counts_per_rev: 40_000 },
    Case { name: "b = 2", b: 2.0, period_s: 1e-3, counts_per_rev: 40_000 },
    Case { name: "T = 0.5 ms", b: 1.5, period_s: 5e-4, counts_per_rev: 40_000 },
    Case { name: "20 000 counts", b: 1.5, period_s: 1e-3, counts_per_rev: 20_000 },
    Case { name: "100 000 counts", b: 1.5, period_s: 1e-3, counts_per_rev: 100_000 },
];

#[test]
fn over_600_s_the_estimate_follows_the_true_energy_and_the_measured_sum_does_not() {
    for case in &CASES {
        let s = summarize(&paper_with(SchemeKind::Wave, |s| {
            s.duration_s = 600.0;
            s.b = case.b;
            s.period_s = case.period_s;
            s.n = (0.05 / case.period_s).round() as u32;
            s.device.counts_per_rev = case.counts_per_rev;
        }));
        let truth = s.summary.energy.device_energy_true_final_j.unwrap();
        let (estimate, measured) =
            (s.summary.energy.device_energy_estimate_final_j, s.summary.energy.device_energy_final_j);
        println!("{}: true {truth:.4} J, estimate {estimate:.4} J, measured {measured:.4} J", case.name);
        assert!((estimate - truth).abs() < 0.25, "{}: {s:#?}", case.name);
        if (measured - truth).abs() > 1.0 {
            // where quantization misleads the measured sum, the estimate removes nearly all of it
            assert!((estimate - truth).abs() < 0.1 * (measured - truth).abs(), "{}: {s:#?}", case.name);
        }
        // a run that stayed passive in truth stays passive on the estimate
        if s.summary.energy.device_energy_true_min_j.unwrap() >= 0.0 {
            assert!(s.summary.energy.device_energy_estimate_min_j >= -1e-9, "{}: {s:#?}", case.name);
        }
    }
}

#[test]
fn the_paper_run_stays_stable_and_passive_at_63_and_600_s() {
    for duration_s in [63.0, 600.0] {
        let s = summarize(&paper_with(SchemeKind::Wave, |s| s.duration_s = duration_s));
        assert_eq!(s.summary.contact.basis.name(), "true");
        assert!(s.summary.judgement.stable, "{duration_s} s: {s:#?}");
        assert!(s.summary.energy.device_energy_true_min_j.unwrap() >= -1e-12, "{duration_s} s: {s:#?}");
        // what misled the verdict before: the measured sum alone reads active by 63 s
        assert!(s.summary.energy.device_energy_min_j < -0.1, "{duration_s} s: {s:#?}");
    }
}

/// The price at length: the paper run's sub-count limit cycle hands the hand a fraction of a
/// milliwatt, so its true energy falls slowly once the wall is reached (from 92 mJ at 5 s to
/// about 9 mJ at 600 s). Passive over 600 s; not for ever.
#[test]
fn the_paper_run_loses_a_fraction_of_a_milliwatt_in_steady_contact() {
    let short = summarize(&paper_with(SchemeKind::Wave, |_| {}));
    let long = summarize(&paper_with(SchemeKind::Wave, |s| s.duration_s = 600.0));
    let (at_5, at_600) = (
        short.summary.energy.device_energy_true_final_j.unwrap(),
        long.summary.energy.device_energy_true_final_j.unwrap(),
    );
    let power_w = (at_600 - at_5) / 595.0;
    assert!((-3e-4..-5e-5).contains(&power_w), "{power_w} W: {at_5} J at 5 s, {at_600} J at 600 s");
    assert!((long.summary.energy.steady_device_power_w - power_w).abs() < 1e-4, "{long:#?}");
}

/// The conventional scheme with the B = 2 damper chatters in contact and, in truth, hands
/// out energy all along: stable at 60 s, active (beyond 0.1 J) by 600 s.
#[test]
fn the_damped_conventional_scheme_turns_active_at_length_in_truth() {
    let at = |duration_s| {
        summarize(&paper_with(SchemeKind::Conventional, |s| {
            s.damping_nms_per_rad = 2.0;
            s.duration_s = duration_s;
        }))
    };
    let (minute, ten) = (at(60.0), at(600.0));
    assert!(minute.summary.judgement.stable, "{minute:#?}");
    assert_eq!(ten.summary.judgement.verdict.name(), "active", "{ten:#?}");
    assert!(ten.summary.energy.device_energy_true_min_j.unwrap() < -1.0, "{ten:#?}");
    assert!(ten.summary.energy.steady_device_power_w < 0.0, "{ten:#?}");
}
