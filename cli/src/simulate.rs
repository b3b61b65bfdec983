//! Runs a resolved scenario on the simulated handle in virtual time.

use crate::scenario::{Preset, Resolved};
use haptic_driver::classify::StabilityCriteria;
use haptic_driver::runner::{RunError, RunOutcome, VirtualTimeRunner};
use haptic_driver::scheme::{HapticHalf, SchemeVisitor, VeHalf};
use haptic_driver::summary::{free_space_drag_nm, RunSummary};
use haptic_driver::telemetry::{Recorder, TelemetrySink};
use haptic_hal::VirtualClock;
use haptic_sim::SimHandle;
use std::time::Instant;

/// A finished simulated run: everything recorded, and its summary.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Every control step and VE update.
    pub recording: Recorder,
    /// The runner's totals.
    pub outcome: RunOutcome,
    /// The figures users judge the run by.
    pub summary: RunSummary,
}

/// Runs the scheme's halves on a freshly built simulated handle.
struct OnSimHandle<'a, S> {
    resolved: &'a Resolved,
    sink: S,
}

impl<S: TelemetrySink> SchemeVisitor for OnSimHandle<'_, S> {
    type Output = Result<RunOutcome, RunError>;

    fn visit<H, V>(mut self, mut haptic: H, mut ve: V) -> Self::Output
    where
        H: HapticHalf,
        V: VeHalf<Up = H::Up, Down = H::Down>,
    {
        let r = self.resolved;
        let clock = VirtualClock::new();
        let mut handle = SimHandle::builder()
            .device(r.scenario.device)
            .hand(r.scenario.hand)
            .intent(r.intent)
            .initial_angle_rad(r.initial_angle_rad)
            .substep_ns(r.substep_ns)
            .seed(r.scenario.seed)
            .build(&clock);
        let runner = VirtualTimeRunner::for_duration(r.scheme.period_ns, r.scenario.duration_s);
        runner.run(&mut handle, &clock, &mut haptic, &mut ve, &mut self.sink)
    }
}

/// Runs `resolved` into `sink` and returns the runner's totals.
///
/// # Errors
/// [`RunError`] if the run faulted.
pub fn run_into<S: TelemetrySink>(resolved: &Resolved, sink: S) -> Result<RunOutcome, RunError> {
    resolved
        .scheme
        .build(resolved.wall, OnSimHandle { resolved, sink })
}

/// Runs `resolved`, records it in memory, and summarizes it.
///
/// # Errors
/// [`RunError`] if the run faulted.
pub fn simulate(resolved: &Resolved) -> Result<Experiment, RunError> {
    let ticks = (resolved.scenario.duration_s / resolved.scheme.period_s()) as usize + 1;
    let mut recording =
        Recorder::with_capacity(ticks, ticks / resolved.scheme.effective_n() as usize + 1);
    let started = Instant::now();
    let outcome = run_into(resolved, &mut recording)?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let mut summary = RunSummary::of(
        &resolved.scheme,
        &resolved.wall,
        &recording,
        &outcome,
        &StabilityCriteria::default(),
    );
    summary.wall_seconds = wall_seconds;
    if resolved.scenario.scenario == Preset::FreeSpace {
        summary.free_space_drag_nm = free_space_drag_nm(&recording);
    }
    Ok(Experiment {
        recording,
        outcome,
        summary,
    })
}
