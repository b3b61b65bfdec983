//! A multi-axis scenario run in virtual time, and what the hand felt.
//!
//! The environment is placed ahead of where the end effector starts, along the direction
//! the hand pushes (its reference travels [`push_m`](SpaceScenario::push_m) and holds, 20 mm
//! beyond the surface by default; the module `layout`). The run is measured step by step on the
//! true joint angles and the hand's true force (the module `meter`: the felt stiffness, the
//! ripple, the drag of a slide, the verdict).

use super::drawing::{self, Draw};
use super::layout::{self, Layout, Place};
use super::meter::{Ended, Meter, Probe};
use super::scenario::{Space, SpaceDevice, SpaceScenario};
use haptic_driver::axes::{
    AxesError, AxesHaptic, AxesRunner, AxesTick, AxesVe, JointHaptic, JointVe, TaskHaptic, TaskVe, Vector,
};
use haptic_driver::link::LossyDelayLink;
use haptic_hal::kinematics::VelocityProduct;
use haptic_hal::VirtualClock;
use haptic_logger::axes::{AxesRecording, Drawing, Surface};
use haptic_sim::cartesian::SimCartesian;
use haptic_sim::linkage::SimLinkage;
use haptic_sim::pantograph::SimPantograph;
use haptic_ve::space::{Contact, SpatialEnvironment};
use haptic_ve::PlanarBodies;

pub use super::meter::{SlideReport, SpaceReport};

/// Why a multi-axis run could not be made or did not finish (one line).
#[derive(Debug, thiserror::Error)]
pub enum SpaceError {
    /// A parameter is out of range.
    #[error("{0}")]
    Parameter(#[from] haptic_hal::OutOfRange),
    /// The device refused its start.
    #[error("the device refused its start: {0}")]
    Start(String),
    /// The run stopped (motors disabled).
    #[error("run failed at {0}; motors disabled")]
    Run(String),
}

/// Runs `scenario` in virtual time.
///
/// # Errors
/// [`SpaceError`] for a parameter out of range, a start the device refuses, or a run that
/// stopped (a fault, the workspace left, a non-finite force).
pub fn run(scenario: &SpaceScenario) -> Result<SpaceReport, SpaceError> {
    run_recorded(scenario, None)
}

/// [`run`], every control step recorded in `recording` when there is one (made for the
/// scenario's period, [`SpaceScenario::period_ns`]).
///
/// # Errors
/// As [`run`]; the recording's own errors are [`AxesRecording::finish`]'s.
pub fn run_recorded(
    scenario: &SpaceScenario,
    recording: Option<&mut AxesRecording>,
) -> Result<SpaceReport, SpaceError> {
    let clock = VirtualClock::new();
    match scenario.device {
        SpaceDevice::Pantograph => {
            let (params, start, push) = layout::pantograph(scenario);
            let placed = layout::layout(scenario, params.kinematics, &start, push)?;
            let device = SimPantograph::new(&clock, params, placed.hand, start)
                .map_err(|e| SpaceError::Start(e.to_string()))?;
            let draw = drawing::pantograph(params.kinematics);
            place(&clock, scenario, (recording, &draw), placed, device)
        }
        SpaceDevice::Cartesian => {
            let (params, start, push) = layout::cartesian(scenario);
            let placed = layout::layout(scenario, params.kinematics, &start, push)?;
            let device = SimCartesian::new(&clock, params, placed.hand, start)
                .map_err(|e| SpaceError::Start(e.to_string()))?;
            place(&clock, scenario, (recording, &drawing::cartesian), placed, device)
        }
    }
}

/// The run on `device` against the environment `placed` says, recorded in `recording` (its
/// scene drawn by `draw`) when there is one.
fn place<'c, K, const N: usize>(
    clock: &'c VirtualClock,
    scenario: &SpaceScenario,
    (recording, draw): (Option<&mut AxesRecording>, Draw<'_, N>),
    placed: Layout<K, N>,
    device: SimLinkage<&'c VirtualClock, K, N>,
) -> Result<SpaceReport, SpaceError>
where
    K: VelocityProduct<N, N> + Copy,
{
    let run =
        Run { clock, scenario, placed, device, recording: recording.map(|recording| (recording, draw)) };
    layout::environment(scenario, (placed.start, placed.push), run)?
}

/// A run waiting for its environment.
struct Run<'a, 'c, K, const N: usize> {
    clock: &'c VirtualClock,
    scenario: &'a SpaceScenario,
    placed: Layout<K, N>,
    device: SimLinkage<&'c VirtualClock, K, N>,
    recording: Option<(&'a mut AxesRecording, Draw<'a, N>)>,
}

impl<K: VelocityProduct<N, N> + Copy, const N: usize> Place<N> for Run<'_, '_, K, N> {
    type Out = Result<SpaceReport, SpaceError>;

    fn place<E, D, C>(
        self,
        environment: E,
        probe: Probe<D, C, N>,
        surface: Surface,
        reach_m: f64,
    ) -> Self::Out
    where
        E: SpatialEnvironment<N>,
        D: Fn(&Vector<N>) -> f64,
        C: Fn(&Vector<N>) -> Option<Contact<N>>,
    {
        let (kinematics, config) = (self.placed.kinematics, &self.placed.config);
        let drift = self.scenario.drift.0;
        let meter = Meter::new(
            (kinematics, self.scenario, self.placed.hand),
            probe,
            reach_m,
            *config.impedance.matrix(),
        );
        match self.scenario.space {
            Space::Task => {
                let haptic = TaskHaptic::new(kinematics, config);
                let ve = TaskVe::new(environment, config).with_drift_compensation(drift);
                self.measure((haptic, ve), meter, surface)
            }
            Space::Joint => {
                let haptic = JointHaptic::new(kinematics, config);
                let ve = JointVe::new(kinematics, environment, config).with_drift_compensation(drift);
                self.measure((haptic, ve), meter, surface)
            }
        }
    }
}

impl<K: VelocityProduct<N, N> + Copy, const N: usize> Run<'_, '_, K, N> {
    /// Runs `halves` on the device, each step into `meter` (and the recording, its scene
    /// showing `surface`).
    fn measure<H, V, D, C>(
        mut self,
        (mut haptic, mut ve): (H, V),
        mut meter: Meter<K, D, C, N>,
        surface: Surface,
    ) -> Result<SpaceReport, SpaceError>
    where
        H: AxesHaptic<N, N>,
        V: AxesVe<N>,
        D: Fn(&Vector<N>) -> f64,
        C: Fn(&Vector<N>) -> Option<Contact<N>>,
    {
        let ticks = self.scenario.ticks();
        let mut bodies = PlanarBodies::new();
        let s = self.scenario;
        let mut link = LossyDelayLink::new(s.delay_ticks(), s.loss, s.seed);
        let outcome = AxesRunner::new(self.placed.config.period_ns, ticks)
            .with_budgets(self.scenario.safety)
            .run_linked(
                &mut self.device,
                self.clock,
                (&mut haptic, &mut ve),
                &mut link,
                |tick: &AxesTick<N, N>, ve: &V| {
                    if let Some((recording, _)) = self.recording.as_mut() {
                        recording.record(tick);
                    }
                    let Some(truth) = tick.truth else { return };
                    let Some((x, depth)) = meter.add(tick.tick, &truth, &tick.force_n, tick.energy.true_j)
                    else {
                        return;
                    };
                    if let Some((recording, draw)) =
                        self.recording.as_mut().filter(|r| r.0.scene_due(tick.tick))
                    {
                        let links = draw(&truth.angle_rad, &x);
                        ve.bodies(&mut bodies);
                        let drawing = Drawing {
                            links: &links,
                            tip: drawing::in_space(&x),
                            force_n: drawing::in_space(&tick.force_n.into()),
                            surface,
                            bodies: bodies.as_slice(),
                            in_contact: depth > 0.0,
                        };
                        recording.scene(tick.tick, &drawing);
                    }
                },
            )
            .map_err(|e: AxesError<_>| SpaceError::Run(e.to_string()))?;
        Ok(meter.finish(Ended {
            ticks: outcome.ticks,
            energy: outcome.energy,
            saturated_ticks: outcome.saturated_ticks,
            stops: self.device.stops(),
            min_manipulability: outcome.min_manipulability,
        }))
    }
}
