//! Shared fixtures of the cross-crate integration tests and benchmarks.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use haptic_driver::scheme::SchemeKind;
use haptic_lab::scenario::Scenario;
use haptic_lab::simulate::{simulate, Experiment};

/// The paper's experiment (Sec. V) with `scheme`, adjusted by `edit`.
#[must_use]
pub fn paper_with(scheme: SchemeKind, edit: impl FnOnce(&mut Scenario)) -> Scenario {
    let mut scenario = Scenario { scheme, ..Scenario::default() };
    edit(&mut scenario);
    scenario
}

/// Runs a scenario on the simulated handle.
///
/// # Panics
/// If the scenario is invalid or the run faults: fixtures are meant to be valid.
#[must_use]
pub fn run(scenario: &Scenario) -> Experiment {
    let resolved = scenario.resolve().expect("valid scenario");
    simulate(&resolved).expect("run completes")
}

/// Runs a scenario on the simulated handle without keeping its steps (long runs).
///
/// # Panics
/// If the scenario is invalid or the run faults: fixtures are meant to be valid.
#[must_use]
pub fn summarize(scenario: &Scenario) -> haptic_lab::run_report::RunReport {
    let resolved = scenario.resolve().expect("valid scenario");
    let stop = std::sync::atomic::AtomicBool::new(false);
    haptic_lab::simulate::run_summarized(&resolved, haptic_driver::telemetry::NullSink, &stop)
        .expect("run completes")
        .1
}
