//! A multi-axis scenario run in virtual time, and what the hand felt.
//!
//! The environment is placed ahead of where the end effector starts, along the direction
//! the hand pushes (its reference travels [`push_m`](SpaceScenario::push_m) and holds, 20 mm
//! beyond the surface by default). Every step the end effector's true position (forward
//! kinematics of the true joint angles) gives its depth into the environment along the
//! measured direction, and the hand's true joint torques its task-space force
//! (`f = J⁻ᵀ·τ_hand`). Once settled (the last half of the run, at most its last 10 s, and
//! after a slide) the felt stiffness is the mean force along the surface's normal where the
//! end effector touches it (along the push off the surface, across the fixture's line) over
//! the mean depth: what a hand resting against the surface feels. With a slide
//! ([`SpaceScenario::slide_m`]), the drag the hand felt along the surface is measured too
//! ([`SlideReport`]).

use super::drawing::{self, Draw};
use super::scenario::{Space, SpaceDevice, SpaceScenario, SpaceVe};
use haptic_driver::axes::{
    AxesError, AxesHaptic, AxesRunner, AxesTick, AxesVe, Impedance, JointHaptic, JointVe, Matrix, TaskHaptic,
    TaskVe, Vector,
};
use haptic_driver::energy::{EnergySample, GENERATING_J};
use haptic_hal::kinematics::VelocityProduct;
use haptic_hal::VirtualClock;
use haptic_logger::axes::{AxesRecording, Drawing, Surface};
use haptic_sim::cartesian::{CartesianParams, SimCartesian};
use haptic_sim::linkage::SimLinkage;
use haptic_sim::pantograph::{PantographParams, SimPantograph};
use haptic_sim::task_hand::TaskHand;
use haptic_ve::space::{Ball, Contact, HalfSpace, LineFixture, SpatialEnvironment};
use serde::Serialize;

/// The settled part of a run lasts at most this long, s.
const SETTLED_S: f64 = 10.0;

/// The end effector counts as at rest when its true depth spreads less than this over the
/// settled part, m (a few encoder counts at the pantograph's tip).
const AT_REST_M: f64 = 1e-4;

/// What a multi-axis run measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpaceReport {
    /// The scenario run.
    pub scenario: SpaceScenario,
    /// The device's joints (and task-space directions).
    pub axes: usize,
    /// Control steps run.
    pub ticks: u64,
    /// `stable` (passive, held short of the hand's reference, at rest once settled), or the
    /// first that failed: `generating` (the true device energy fell below −1 mJ), `through`
    /// (the end effector reached the hand's reference beyond the surface), `chattering` (the
    /// rendered force swings, settled, by more than the hand's push along the measured
    /// direction: the contact buzzes), `moving` (not at rest once settled).
    pub verdict: &'static str,
    /// The hand's settled force along the normal (the surface's where the end effector
    /// touches it, else the measured direction) over the end effector's settled depth, N/m.
    pub felt_stiffness_n_per_m: f64,
    /// What a hand resting against the environment feels through the wave scheme without
    /// drift compensation: the environment in series with the VE's steady drift, `1/(1/K + T_ve/2·dᵀ·B_x⁻¹·d)` along
    /// the measured direction `d`, the task-space impedance `B_x` at the pose the end
    /// effector rests in (`b·I` in task space, [`SpaceScenario::closed_form_n_per_m`];
    /// `J⁻ᵀ·B_q·J⁻¹` per joint), N/m.
    pub closed_form_n_per_m: f64,
    /// The hand's mean settled force along that normal, N.
    pub push_n: f64,
    /// The hand's mean settled force across it (along the surface or the fixture's line), N.
    pub sideways_n: f64,
    /// The ripple of the force the motors render, settled: the standard deviation of the
    /// controller's task-space force vector about its mean (`√(mean |f − f̄|²)`), N.
    pub force_ripple_sd_n: f64,
    /// Its peak to peak along the measured direction, settled, N.
    pub force_ripple_peak_to_peak_n: f64,
    /// The deepest the end effector went along the measured direction, m.
    pub max_depth_m: f64,
    /// How far beyond the surface the hand's reference ends along the measured direction,
    /// m: an end effector this deep went through.
    pub reach_m: f64,
    /// The spread of its settled depth, m.
    pub settled_spread_m: f64,
    /// When the settled part starts, s.
    pub settled_from_s: f64,
    /// The energy accounts at the end, J (`true_j` on the true joint angles: ≥ 0 is passive).
    pub energy: EnergySample,
    /// The lowest true device energy over the run, J.
    pub min_true_energy_j: f64,
    /// Steps in which some joint's torque was clamped at its motor's limit.
    pub saturated_ticks: u64,
    /// Integrator sub-steps the device's mechanical stops refused.
    pub stops: u64,
    /// The smallest manipulability seen (`|det J|`, m² per rad² on the pantograph).
    pub min_manipulability: f64,
    /// What the hand felt sliding the end effector along the surface, with a slide
    /// ([`SpaceScenario::slide_m`]).
    pub slide: Option<SlideReport>,
}

/// What the hand felt while its reference slid along the surface at a steady speed: the
/// middle half of the slide (the start's and the end's transients left out), on the true
/// joint angles and the hand's true force, in the steps the end effector touched the
/// surface. The drag is along the reference's motion in the surface's tangent plane at the
/// point touched (the sphere's turns with it), the normal force into the surface there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SlideReport {
    /// When the measured part starts and ends, s.
    pub from_s: f64,
    /// When it ends, s.
    pub to_s: f64,
    /// The share of the measured steps in which the end effector touched the surface (1 on
    /// the fixture's line).
    pub touching: f64,
    /// The end effector's mean speed along the slide, m/s (the reference's: it slid; near 0:
    /// it stuck).
    pub speed_m_s: f64,
    /// The hand's mean force along the slide, N: the drag it feels.
    pub drag_n: f64,
    /// Its standard deviation over the measured part, N (stick-slip shows here).
    pub drag_sd_n: f64,
    /// The hand's mean force along the measured direction (into the surface), N.
    pub normal_n: f64,
    /// The drag over the normal force: the friction coefficient the hand feels (the
    /// surface's own, [`SpaceScenario::friction`], plus what the scheme adds). `None`
    /// without a normal force (the fixture's line).
    pub felt_friction: Option<f64>,
}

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
            let params =
                PantographParams { counts_per_rev: scenario.counts_per_rev, ..PantographParams::default() };
            let tilt = 15f64.to_radians();
            let push = Vector::<2>::new(-tilt.sin(), tilt.cos());
            let start = params.kinematics.home();
            let device = |hand| SimPantograph::new(&clock, params, hand, start);
            place(&clock, scenario, (recording, &drawing::pantograph(params.kinematics)), push, device)
        }
        SpaceDevice::Cartesian => {
            let push = Vector::<3>::new(1.0, 1.0, 1.0).normalize();
            let params =
                CartesianParams { counts_per_rev: scenario.counts_per_rev, ..CartesianParams::default() };
            let device = |hand| SimCartesian::new(&clock, params, hand, [0.0; 3]);
            place(&clock, scenario, (recording, &drawing::cartesian), push, device)
        }
    }
}

/// The environment of `scenario` placed along `push` ahead of the device's start, and the
/// run against it, recorded in `recording` (its scene drawn by `draw`) when there is one.
fn place<'c, K, S, const N: usize>(
    clock: &'c VirtualClock,
    scenario: &SpaceScenario,
    (recording, draw): (Option<&mut AxesRecording>, Draw<'_, N>),
    push: Vector<N>,
    device: impl Fn(TaskHand<N>) -> Result<SimLinkage<&'c VirtualClock, K, N>, S>,
) -> Result<SpaceReport, SpaceError>
where
    K: VelocityProduct<N, N> + Copy,
    S: core::fmt::Display,
{
    let mut config = scenario.config::<N>()?;
    let hand = hand(scenario, &push);
    let device = device(hand).map_err(|e| SpaceError::Start(e.to_string()))?;
    let kinematics = device.params().kinematics;
    let cannot_close = || SpaceError::Start("the linkage cannot close at its start".into());
    let (start, jacobian) =
        kinematics.forward_and_jacobian(&device_start(&device)).ok_or_else(cannot_close)?;
    let start = Vector::<N>::from(start);
    if scenario.space == Space::Joint {
        // the joint impedance that is b·I in task space at the start pose, B_q = Jᵀ·b·J
        let j = Matrix::<N>::from_fn(|r, c| jacobian[r][c]);
        config.impedance = Impedance::new(j.transpose() * j * scenario.b_ns_per_m)?;
    }
    let (k, d) = (scenario.stiffness_n_per_m, scenario.damping_ns_per_m);
    let surface = start + push * scenario.gap_m;
    let beyond_m = scenario.push_m - scenario.gap_m;
    let run = |reach_m, surface| Run {
        clock,
        scenario,
        config: &config,
        reach_m,
        hand,
        recording: recording.map(|recording| Recorded { recording, draw, surface }),
    };
    let space = |v: &Vector<N>| drawing::in_space(&(*v).into());
    match scenario.ve {
        SpaceVe::Wall => {
            let wall = HalfSpace::new(surface, -push, k, d)?.with_friction(scenario.friction)?;
            let shown = Surface::Plane { point: space(&surface), normal: space(&-push) };
            run(beyond_m, shown).on(device, wall, push, move |x| wall.depth(x))
        }
        SpaceVe::Sphere => {
            let centre = surface + push * scenario.radius_m;
            let radius = scenario.radius_m;
            let ball = Ball::new(centre, radius, k, d)?.with_friction(scenario.friction)?;
            let shown = Surface::Ball { centre: space(&centre), radius_m: radius };
            run(beyond_m, shown).on(device, ball, push, move |x| radius - (x - centre).norm())
        }
        SpaceVe::Fixture => {
            let (along, across) = fixture_axes(&push);
            let line = LineFixture::new(start, along, k, d)?;
            let shown = Surface::Line { point: space(&start), direction: space(&along) };
            // the line passes through the start: the reference ends its push's share across
            run(scenario.push_m / 2f64.sqrt(), shown)
                .on(device, line, across, move |x| line.offset(x).dot(&across))
        }
    }
}

/// The joint angles a device starts at (its true ones, before anything moved).
fn device_start<C: haptic_hal::Clock, K: VelocityProduct<N, N>, const N: usize>(
    device: &SimLinkage<C, K, N>,
) -> [f64; N] {
    use haptic_hal::axes::MultiAxis;
    device.truth().map_or([0.0; N], |t| t.angle_rad)
}

/// The fixture's line and the direction across it, 45° either side of `push`.
fn fixture_axes<const N: usize>(push: &Vector<N>) -> (Vector<N>, Vector<N>) {
    let side = perpendicular(push);
    ((push - side) / 2f64.sqrt(), (push + side) / 2f64.sqrt())
}

/// The hand of `scenario`, pushing along `push`, then sliding, if it does: across the push
/// on the wall, along the fixture's line, and round the sphere's centre at the distance the
/// push left its reference from it (straight across, if the push reached the centre), as
/// fast round it, and as far, as a point of the surface going at the push's speed for
/// `slide_m`.
fn hand<const N: usize>(scenario: &SpaceScenario, push: &Vector<N>) -> TaskHand<N> {
    let pushing = TaskHand::pushing((*push).into(), scenario.push_speed_m_s, scenario.push_m);
    let Some((from_s, _)) = scenario.slide_window_s() else { return pushing };
    let (speed, distance) = (scenario.push_speed_m_s, scenario.slide_m);
    let across = perpendicular(push);
    let from_centre_m = scenario.gap_m + scenario.radius_m - scenario.push_m;
    match scenario.ve {
        SpaceVe::Sphere if from_centre_m > 0.0 => {
            // as fast round the centre as a point on the surface going at `speed`
            let scale = from_centre_m / scenario.radius_m;
            let towards = (*push).into();
            pushing.then_circling(
                across.into(),
                towards,
                from_centre_m,
                speed * scale,
                distance * scale,
                from_s,
            )
        }
        SpaceVe::Wall | SpaceVe::Sphere => pushing.then_sliding(across.into(), speed, distance, from_s),
        SpaceVe::Fixture => pushing.then_sliding(fixture_axes(push).0.into(), speed, distance, from_s),
    }
}

/// A unit vector perpendicular to the unit vector `v`: the coordinate axis least aligned
/// with it, less its component along `v`.
fn perpendicular<const N: usize>(v: &Vector<N>) -> Vector<N> {
    let axis = (0..N).min_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(0);
    let e = Vector::<N>::from_fn(|i, _| f64::from(u8::from(i == axis)));
    (e - v * v[axis]).normalize()
}

/// What a run needs besides the device and the environment.
struct Run<'a, const N: usize> {
    clock: &'a VirtualClock,
    scenario: &'a SpaceScenario,
    config: &'a haptic_driver::axes::AxesConfig<N>,
    /// See [`SpaceReport::reach_m`].
    reach_m: f64,
    /// The hand, whose reference says which way a slide goes.
    hand: TaskHand<N>,
    recording: Option<Recorded<'a, N>>,
}

/// A recording, and what its scene draws.
struct Recorded<'a, const N: usize> {
    recording: &'a mut AxesRecording,
    draw: Draw<'a, N>,
    surface: Surface,
}

/// Running sums over the settled part of a run.
struct Settled<const N: usize> {
    steps: u64,
    depth: f64,
    push: f64,
    sideways: f64,
    /// The lowest and highest depth, m.
    depth_range: (f64, f64),
    /// `Σ f` and `Σ |f|²` of the controller's force.
    force: (Vector<N>, f64),
    /// The lowest and highest controller's force along the measured direction, N.
    force_range: (f64, f64),
}

impl<const N: usize> Settled<N> {
    fn new() -> Self {
        let empty = (f64::INFINITY, f64::NEG_INFINITY);
        Self {
            steps: 0,
            depth: 0.0,
            push: 0.0,
            sideways: 0.0,
            depth_range: empty,
            force: (Vector::<N>::zeros(), 0.0),
            force_range: empty,
        }
    }
}

/// How a run measures where the end effector is against the environment.
struct Probe<D, C, const N: usize> {
    /// The end effector's depth along the measured direction, m.
    depth_of: D,
    /// Where it touches the surface, if it does.
    contact_of: C,
    /// The measured direction (into the surface, or across the fixture's line).
    inward: Vector<N>,
}

/// Running sums over the measured part of a slide.
#[derive(Default)]
struct Sliding {
    steps: u64,
    /// Steps on the surface (every step, on the fixture), over which the rest is summed.
    touching: u64,
    speed: f64,
    /// `Σ drag` and `Σ drag²`.
    drag: (f64, f64),
    normal: f64,
}

impl Sliding {
    /// Adds a step in which the hand's reference moved at `reference`, the end effector at
    /// `velocity` under the hand's `force`, touching the surface of `ve` at `contact`: the
    /// drag along the reference's motion in the surface's tangent plane, the normal force
    /// into the surface.
    fn add<const N: usize>(
        &mut self,
        reference: &Vector<N>,
        (contact, ve): (Option<Contact<N>>, SpaceVe),
        force: &Vector<N>,
        velocity: &Vector<N>,
    ) {
        self.steps += 1;
        let (inward, along) = match contact {
            Some(c) => (Some(-c.normal), reference - c.normal * c.normal.dot(reference)),
            None if ve == SpaceVe::Fixture => (None, *reference),
            None => return,
        };
        let Some(along) = along.try_normalize(0.0) else { return };
        self.touching += 1;
        self.speed += velocity.dot(&along);
        let drag = force.dot(&along);
        self.drag.0 += drag;
        self.drag.1 += drag * drag;
        self.normal += inward.map_or(0.0, |n| force.dot(&n));
    }
}

/// `range` widened to hold `x`.
fn widen((low, high): (f64, f64), x: f64) -> (f64, f64) {
    (low.min(x), high.max(x))
}

impl<const N: usize> Run<'_, N> {
    /// Runs against `environment`, measuring the hand's force along `inward` and the end
    /// effector's depth by `depth_of`.
    fn on<K, E>(
        self,
        device: SimLinkage<&VirtualClock, K, N>,
        environment: E,
        inward: Vector<N>,
        depth_of: impl Fn(&Vector<N>) -> f64,
    ) -> Result<SpaceReport, SpaceError>
    where
        K: VelocityProduct<N, N> + Copy,
        E: SpatialEnvironment<N> + Copy,
    {
        let kinematics = device.params().kinematics;
        let probe = Probe { depth_of, contact_of: move |x: &Vector<N>| environment.contact(x), inward };
        let drift = self.scenario.drift.0;
        match self.scenario.space {
            Space::Task => {
                let haptic = TaskHaptic::new(kinematics, self.config);
                let ve = TaskVe::new(environment, self.config).with_drift_compensation(drift);
                self.measure(device, (haptic, ve), probe)
            }
            Space::Joint => {
                let haptic = JointHaptic::new(kinematics, self.config);
                let ve = JointVe::new(kinematics, environment, self.config).with_drift_compensation(drift);
                self.measure(device, (haptic, ve), probe)
            }
        }
    }

    /// Runs `halves` on `device`, measuring as [`on`](Self::on) says.
    fn measure<K, H, V, D, C>(
        mut self,
        mut device: SimLinkage<&VirtualClock, K, N>,
        (mut haptic, mut ve): (H, V),
        probe: Probe<D, C, N>,
    ) -> Result<SpaceReport, SpaceError>
    where
        K: VelocityProduct<N, N> + Copy,
        H: AxesHaptic<N, N>,
        V: AxesVe<N>,
        D: Fn(&Vector<N>) -> f64,
        C: Fn(&Vector<N>) -> Option<Contact<N>>,
    {
        let Probe { depth_of, contact_of, inward } = probe;
        let kinematics = device.params().kinematics;
        let ticks = self.scenario.ticks();
        let settled_ticks = ((SETTLED_S / self.scenario.period_s) as u64).min(ticks / 2);
        let tick_at = |t_s: f64| (t_s / self.scenario.period_s).round() as u64;
        // the slide's middle half; the settled part starts once the slide is over
        let slide_window = self.scenario.slide_window_s().map(|(from, to)| {
            let quarter = 0.25 * (to - from);
            (tick_at(from + quarter), tick_at(to - quarter), tick_at(to))
        });
        let settle_from = (ticks - settled_ticks).max(slide_window.map_or(0, |w| w.2).min(ticks - 1));
        let mut sliding = Sliding::default();
        let (mut max_depth_m, mut min_true_j) = (f64::NEG_INFINITY, 0.0_f64);
        let mut settled = Settled::<N>::new();
        let (mut rest_jacobian, mut rest_normal) = (Matrix::<N>::identity(), inward);
        let outcome = AxesRunner::new(self.config.period_ns, ticks)
            .run(&mut device, self.clock, &mut haptic, &mut ve, |tick: &AxesTick<N, N>| {
                if let Some(recorded) = self.recording.as_mut() {
                    recorded.recording.record(tick);
                }
                let Some(truth) = tick.truth else { return };
                min_true_j = min_true_j.min(tick.energy.true_j.unwrap_or(0.0));
                let Some((x, j)) = kinematics.forward_and_jacobian(&truth.angle_rad) else { return };
                let depth = depth_of(&Vector::<N>::from(x));
                max_depth_m = max_depth_m.max(depth);
                if let Some(recorded) = self.recording.as_mut().filter(|r| r.recording.scene_due(tick.tick)) {
                    let links = (recorded.draw)(&truth.angle_rad, &x);
                    let drawing = Drawing {
                        links: &links,
                        tip: drawing::in_space(&x),
                        force_n: drawing::in_space(&tick.force_n.into()),
                        surface: recorded.surface,
                        in_contact: depth > 0.0,
                    };
                    recorded.recording.scene(tick.tick, &drawing);
                }
                let slid = slide_window.is_some_and(|(from, to, _)| (from..to).contains(&tick.tick));
                if tick.tick < settle_from && !slid {
                    return;
                }
                // the hand's task-space force from its joint torques, f = J⁻ᵀ·τ_hand
                let jt = Matrix::<N>::from_fn(|r, c| j[c][r]);
                let Some(inverse) = jt.try_inverse() else { return };
                let force = inverse * Vector::<N>::from(truth.hand_torque_nm);
                let x = Vector::<N>::from(x);
                let contact = contact_of(&x);
                if slid {
                    let velocity = jt.transpose() * Vector::<N>::from(truth.velocity_rad_s);
                    let t_s = tick.tick as f64 * self.scenario.period_s;
                    sliding.add(
                        &self.hand.reference(t_s).1.into(),
                        (contact, self.scenario.ve),
                        &force,
                        &velocity,
                    );
                }
                if tick.tick < settle_from {
                    return;
                }
                // into the surface where the end effector touches it (round a sphere, where a
                // slide left it), else along the measured direction
                let normal = contact.map_or(inward, |c| -c.normal);
                let along = force.dot(&normal);
                rest_jacobian = jt.transpose();
                rest_normal = normal;
                settled.steps += 1;
                settled.depth += depth;
                settled.push += along;
                settled.sideways += (force - normal * along).norm();
                settled.depth_range = widen(settled.depth_range, depth);
                settled.force.0 += tick.force_n;
                settled.force.1 += tick.force_n.norm_squared();
                settled.force_range = widen(settled.force_range, tick.force_n.dot(&normal));
            })
            .map_err(|e: AxesError<_>| SpaceError::Run(e.to_string()))?;
        let steps = settled.steps.max(1) as f64;
        let (depth, push_n) = (settled.depth / steps, settled.push / steps);
        let mean_force = settled.force.0 / steps;
        let force_variance = (settled.force.1 / steps - mean_force.norm_squared()).max(0.0);
        // the task-space compliance of the wave's drift at the rest pose, B_x⁻¹
        let impedance = self.config.impedance.matrix().try_inverse().unwrap_or_else(Matrix::<N>::zeros);
        let compliance = match self.scenario.space {
            Space::Task => impedance,
            Space::Joint => rest_jacobian * impedance * rest_jacobian.transpose(),
        };
        let drift_m_per_n = 0.5
            * self.scenario.period_s
            * f64::from(self.scenario.n)
            * rest_normal.dot(&(compliance * rest_normal));
        let report = SpaceReport {
            scenario: *self.scenario,
            axes: N,
            ticks: outcome.ticks,
            verdict: "stable",
            felt_stiffness_n_per_m: push_n / depth,
            closed_form_n_per_m: 1.0 / (1.0 / self.scenario.stiffness_n_per_m + drift_m_per_n),
            push_n,
            sideways_n: settled.sideways / steps,
            force_ripple_sd_n: force_variance.sqrt(),
            force_ripple_peak_to_peak_n: settled.force_range.1 - settled.force_range.0,
            max_depth_m,
            reach_m: self.reach_m,
            settled_spread_m: settled.depth_range.1 - settled.depth_range.0,
            settled_from_s: settle_from as f64 * self.scenario.period_s,
            energy: outcome.energy,
            min_true_energy_j: min_true_j,
            saturated_ticks: outcome.saturated_ticks,
            stops: device.stops(),
            min_manipulability: outcome.min_manipulability,
            slide: slide_window.map(|(from, to, _)| {
                let steps = sliding.touching.max(1) as f64;
                let (drag_n, normal_n) = (sliding.drag.0 / steps, sliding.normal / steps);
                SlideReport {
                    from_s: from as f64 * self.scenario.period_s,
                    to_s: to as f64 * self.scenario.period_s,
                    speed_m_s: sliding.speed / steps,
                    drag_n,
                    drag_sd_n: (sliding.drag.1 / steps - drag_n * drag_n).max(0.0).sqrt(),
                    touching: sliding.touching as f64 / sliding.steps.max(1) as f64,
                    normal_n,
                    felt_friction: (self.scenario.ve != SpaceVe::Fixture && normal_n > 0.0)
                        .then(|| drag_n / normal_n),
                }
            }),
        };
        Ok(SpaceReport { verdict: verdict(&report), ..report })
    }
}

/// The run's verdict (see [`SpaceReport::verdict`]).
fn verdict(report: &SpaceReport) -> &'static str {
    if report.min_true_energy_j < GENERATING_J {
        "generating"
    } else if report.max_depth_m >= report.reach_m.max(0.0) {
        "through"
    } else if report.force_ripple_peak_to_peak_n > report.push_n.abs() {
        "chattering"
    } else if report.settled_spread_m.is_nan() || report.settled_spread_m >= AT_REST_M {
        "moving"
    } else {
        "stable"
    }
}
