//! The task-space wave scheme's control step, its two halves, and the virtual-time runner.
//!
//! Each control step (period `T`): read every joint; `q̇` per joint by the velocity
//! estimators; `x = fk(q)`, `ẋ = J(q)·q̇`; transform I at the held `v_l` gives the force
//! `f` and `u_l`; `u_l` goes into the downsampler, and once per VE period (`n` steps) the
//! VE half takes the slow `u_r`, updates the environment by transform II and returns `v_r`,
//! held from the next step on; the motors get `τ = −Jᵀ·f`, saturated joint by joint. Over an
//! ideal link (virtual time) the VE half runs within the step that completes its sample, as
//! the one-axis runner does.

use super::halves::{AxesHaptic, AxesVe, HapticRates};
use super::link::{DownAxes, Receiver, Sender, UpAxes};
use super::{Impedance, Ledger, Vector};
use crate::drift::{DriftCompensation, DriftTank};
use crate::energy::EnergySample;
use crate::link::{IdealLink, Link};
use crate::rate::{DownsampleRule, RateRatio};
use crate::safety::{Safety, SafetyLimits, SafetyMargins, Trip};
use crate::velocity::VelocityFilter;
use haptic_hal::axes::{JointTruth, MultiAxis};
use haptic_hal::kinematics::Kinematics;
use haptic_hal::{NewtonMeters, VirtualClock};
use haptic_ve::space::SpatialEnvironment;
use haptic_ve::{Integration, PlanarBodies, Step};
use nalgebra::SMatrix;

/// What a task-space wave run is configured with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxesConfig<const T: usize> {
    /// The control period `T`, ns.
    pub period_ns: u64,
    /// The rate ratio `n` (`T_ve = n·T`).
    pub n: RateRatio,
    /// The wave impedance, task space (N·s/m).
    pub impedance: Impedance<T>,
    /// Which samples of a VE period the downsampler passes on.
    pub rule: DownsampleRule,
    /// How the environment integrates its update.
    pub integration: Integration,
    /// The joints' velocity estimator.
    pub velocity: VelocityFilter,
}

impl<const T: usize> AxesConfig<T> {
    /// The paper's rates (1 kHz, `n = 50`, mean downsampling, implicit VE, backward
    /// difference) at the isotropic impedance `b_ns_per_m`.
    ///
    /// # Errors
    /// [`OutOfRange`](haptic_hal::OutOfRange) unless `b_ns_per_m` is finite and positive.
    pub fn paper(b_ns_per_m: f64) -> Result<Self, haptic_hal::OutOfRange> {
        Ok(Self {
            period_ns: 1_000_000,
            n: RateRatio::new(50)?,
            impedance: Impedance::isotropic(b_ns_per_m)?,
            rule: DownsampleRule::Mean,
            integration: Integration::Implicit,
            velocity: VelocityFilter::Backward,
        })
    }

    pub(crate) fn period_s(&self) -> f64 {
        self.period_ns as f64 * 1e-9
    }
}

/// Why a multi-axis run stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxesError<E> {
    /// A joint's encoder or motor failed at control step `tick`.
    Device {
        /// Control step.
        tick: u64,
        /// The device's error (which joint, what).
        error: E,
    },
    /// The measured joint angles are outside the linkage's workspace at step `tick`.
    Workspace {
        /// Control step.
        tick: u64,
    },
    /// The controller's force or the VE's answer was not finite at step `tick`.
    NonFinite {
        /// Control step.
        tick: u64,
    },
    /// The end effector's estimated speed exceeded the runner's limit at step `tick` (the
    /// torques were zeroed at once).
    Watchdog {
        /// Control step.
        tick: u64,
        /// The speed `|J·q̇|` that tripped it, m/s.
        speed_m_s: f64,
    },
    /// The safety layer's energy or wave-channel budget was breached at step `tick`
    /// ([`AxesRunner::with_budgets`]; the torques were zeroed before any reached the motors).
    Tripped {
        /// Control step.
        tick: u64,
        /// The breach ([`Trip::Energy`] or [`Trip::Channel`]).
        trip: Trip,
    },
}

impl<E: core::fmt::Display> core::fmt::Display for AxesError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Device { tick, error } => write!(f, "step {tick}: {error}"),
            Self::Workspace { tick } => write!(f, "step {tick}: the joint angles are outside the workspace"),
            Self::NonFinite { tick } => write!(f, "step {tick}: a non-finite force or wave"),
            Self::Watchdog { tick, speed_m_s } => {
                write!(
                    f,
                    "step {tick}: the end effector moved at {speed_m_s:.3} m/s, beyond the watchdog's limit"
                )
            }
            Self::Tripped { tick, trip } => write!(f, "step {tick}: tripped: {trip}"),
        }
    }
}

/// One control step's record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxesTick<const J: usize, const T: usize> {
    /// Control step.
    pub tick: u64,
    /// Measured joint angles, rad.
    pub angles_rad: [f64; J],
    /// The end effector's position from the measured angles, m.
    pub position_m: Vector<T>,
    /// Its estimated velocity `J·q̇`, m/s.
    pub velocity_m_s: Vector<T>,
    /// The task-space force the controller decided (the port's reaction, `f`), N.
    pub force_n: Vector<T>,
    /// The torques commanded, after saturation, N·m.
    pub torque_nm: [f64; J],
    /// Whether any joint's torque was clamped.
    pub saturated: bool,
    /// The outgoing wave `u_l` and the held `v_l`.
    pub wave: (Vector<T>, Vector<T>),
    /// The manipulability `√det(J·Jᵀ)` at the measured angles.
    pub manipulability: f64,
    /// The energy accounts after the step.
    pub energy: EnergySample,
    /// Each joint's own account after the step ([`energy`](Self::energy) is their sum; the
    /// environment's is in the total only).
    pub joint_energy: [EnergySample; J],
    /// The device's true state as the torques were applied, if it knows it.
    pub truth: Option<JointTruth<J>>,
}

/// The haptic half: joints, kinematics, transform I, the downsampler and the hold.
#[derive(Clone, Copy, Debug)]
pub struct TaskHaptic<const J: usize, const T: usize, K> {
    kinematics: K,
    impedance: Impedance<T>,
    rates: HapticRates<J, T>,
}

/// What the haptic half decided in one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskOutput<const J: usize, const T: usize> {
    /// `x = fk(q)`, m.
    pub position_m: Vector<T>,
    /// `ẋ = J·q̇`, m/s.
    pub velocity_m_s: Vector<T>,
    /// The joint velocities, rad/s.
    pub joint_velocity_rad_s: [f64; J],
    /// The force `f`, N.
    pub force_n: Vector<T>,
    /// The joints' reactions `Jᵀ·f`, N·m (the torques to apply are their negatives).
    pub reaction_nm: [f64; J],
    /// `u_l` and `v_l`.
    pub wave: (Vector<T>, Vector<T>),
    /// `√det(J·Jᵀ)`.
    pub manipulability: f64,
}

impl<const J: usize, const T: usize, K: Kinematics<J, T>> TaskHaptic<J, T, K> {
    /// The haptic half of `config` on a device of geometry `kinematics`.
    #[must_use]
    pub fn new(kinematics: K, config: &AxesConfig<T>) -> Self {
        Self { kinematics, impedance: config.impedance, rates: HapticRates::new(config) }
    }
}

/// The end effector's position is where the VE starts.
impl<const J: usize, const T: usize, K: Kinematics<J, T>> AxesHaptic<J, T> for TaskHaptic<J, T, K> {
    fn start(&mut self, angles_rad: &[f64; J]) -> Option<Vector<T>> {
        self.rates.start(angles_rad);
        self.kinematics.forward(angles_rad).map(Vector::from)
    }

    #[inline]
    fn step<F: FnMut(Option<Vector<T>>, &Vector<T>) -> Option<DownAxes<T>>>(
        &mut self,
        angles_rad: &[f64; J],
        exchange: F,
    ) -> Option<TaskOutput<J, T>> {
        let joint_velocity = self.rates.joint_velocity(angles_rad);
        let (position, rows) = self.kinematics.forward_and_jacobian(angles_rad)?;
        let position_m = Vector::from(position);
        let jacobian = SMatrix::<f64, T, J>::from_fn(|r, c| rows[r][c]);
        let velocity_m_s = jacobian * SMatrix::<f64, J, 1>::from(joint_velocity);
        let v_l = self.rates.held();
        let (force_n, u_l) = self.impedance.haptic_side(&velocity_m_s, &v_l);
        self.rates.send(u_l, &position_m, exchange);
        let reaction = jacobian.tr_mul(&force_n);
        Some(TaskOutput {
            position_m,
            velocity_m_s,
            joint_velocity_rad_s: joint_velocity,
            force_n,
            reaction_nm: core::array::from_fn(|i| reaction[i]),
            wave: (u_l, v_l),
            manipulability: manipulability(&jacobian),
        })
    }
}

/// `√det(J·Jᵀ)` (Yoshikawa's measure), the product of the Cholesky factor's diagonal; zero
/// where `J·Jᵀ` is singular.
pub(crate) fn manipulability<const J: usize, const T: usize>(jacobian: &SMatrix<f64, T, J>) -> f64 {
    let j = |r: usize, c: usize| jacobian[(r, c)];
    match (J, T) {
        // square: |det J|, in closed form for the devices labs own
        (2, 2) => (j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0)).abs(),
        (3, 3) => (j(0, 0) * (j(1, 1) * j(2, 2) - j(1, 2) * j(2, 1))
            - j(0, 1) * (j(1, 0) * j(2, 2) - j(1, 2) * j(2, 0))
            + j(0, 2) * (j(1, 0) * j(2, 1) - j(1, 1) * j(2, 0)))
        .abs(),
        _ if J >= T => {
            (jacobian * jacobian.transpose()).cholesky().map_or(0.0, |c| c.l().diagonal().product())
        }
        // fewer joints than task coordinates: the volume the joints span, √det(JᵀJ)
        _ => jacobian.tr_mul(jacobian).cholesky().map_or(0.0, |c| c.l().diagonal().product()),
    }
}

/// The VE half: transform II around a task-space environment.
#[derive(Clone, Copy, Debug)]
pub struct TaskVe<const T: usize, E> {
    impedance: Impedance<T>,
    step: Step,
    environment: E,
    position_m: Vector<T>,
    tank: Option<DriftTank>,
}

/// One VE update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VeUpdate<const T: usize> {
    /// The returning wave `v_r`.
    pub v_r: Vector<T>,
    /// The environment port's velocity `ẋ_ve`, m/s.
    pub velocity_m_s: Vector<T>,
    /// The environment port's force `f_ve`, N.
    pub force_n: Vector<T>,
    /// The work into the environment port `ẋ_veᵀ·f_ve·T_ve`, J.
    pub work_j: f64,
}

impl<const T: usize, E: SpatialEnvironment<T>> TaskVe<T, E> {
    /// The VE half of `config` around `environment`.
    #[must_use]
    pub fn new(environment: E, config: &AxesConfig<T>) -> Self {
        let duration_s = config.period_s() * f64::from(config.n.get());
        Self {
            impedance: config.impedance,
            step: Step::new(duration_s, config.integration),
            environment,
            position_m: Vector::zeros(),
            tank: None,
        }
    }

    /// The same VE half, correcting its port's drift from the end effector's position as
    /// `drift` says, paid from an energy tank ([`super::drift`]).
    #[must_use]
    pub fn with_drift_compensation(mut self, drift: DriftCompensation) -> Self {
        self.tank = DriftTank::new(drift);
        self
    }

    /// The drift tank's level, J, with drift compensation.
    #[must_use]
    pub fn tank_level_j(&self) -> Option<f64> {
        self.tank.as_ref().map(DriftTank::level_j)
    }

    /// The environment.
    #[must_use]
    pub fn environment(&self) -> &E {
        &self.environment
    }

    /// The environment port's position, m.
    #[must_use]
    pub fn position_m(&self) -> &Vector<T> {
        &self.position_m
    }
}

/// The environment's port starts at the end effector's position.
impl<const T: usize, E: SpatialEnvironment<T>> AxesVe<T> for TaskVe<T, E> {
    fn start(&mut self, position_m: Vector<T>) {
        self.position_m = position_m;
        if let Some(tank) = &mut self.tank {
            tank.reset();
        }
    }

    #[inline]
    fn step(&mut self, u_r: &Vector<T>, sent_at: &Vector<T>) -> VeUpdate<T> {
        let w = self.impedance.source(u_r);
        let before = self.position_m;
        let (velocity, force) = self.environment.wave_step(&before, &w, self.impedance.matrix(), self.step);
        let (_, v_r) = self.impedance.environment_side(u_r, &force);
        self.position_m += velocity * self.step.duration_s;
        let mut update = VeUpdate {
            v_r,
            velocity_m_s: velocity,
            force_n: force,
            work_j: velocity.dot(&force) * self.step.duration_s,
        };
        if let Some(tank) = &mut self.tank {
            let stored = |x: &Vector<T>| self.environment.stored_energy(x);
            let half_period_s = 0.5 * self.step.duration_s;
            let after = self.position_m;
            self.position_m =
                compensate(tank, stored, &mut update, half_period_s, (&before, &after), sent_at);
        }
        update
    }

    fn period_s(&self) -> f64 {
        self.step.duration_s
    }

    /// The environment's, at the port; none with a drift tank (it banks the dissipation).
    fn stored_energy_j(&self) -> Option<f64> {
        self.tank.is_none().then(|| self.environment.stored_energy(&self.position_m))
    }

    fn bodies(&self, bodies: &mut PlanarBodies) {
        self.environment.bodies(bodies);
    }
}

/// The drift compensation of one VE update (`before` and `after` the update's step, the
/// device's port at `sent_at`): the environment's dissipation credited, an overdrawn level
/// made up (`update`'s `v_r` shrunk, the absorbed energy in its work), and the port moved
/// towards the device's as far as the tank pays; the port's new position.
pub(crate) fn compensate<const T: usize>(
    tank: &mut DriftTank,
    stored: impl Fn(&Vector<T>) -> f64,
    update: &mut VeUpdate<T>,
    half_period_s: f64,
    (before, after): (&Vector<T>, &Vector<T>),
    sent_at: &Vector<T>,
) -> Vector<T> {
    tank.credit(update.work_j, stored(before), stored(after));
    let made = tank.make_up_axes(&stored, update.v_r, half_period_s, (before, after));
    update.v_r = made.v_r;
    update.work_j += made.absorbed_j;
    tank.correct_axes(&stored, &made.position, sent_at)
}

/// What a completed run reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxesOutcome {
    /// Control steps run.
    pub ticks: u64,
    /// The energy totals, including the displacement after the last step.
    pub energy: EnergySample,
    /// Steps in which some joint's torque was clamped.
    pub saturated_ticks: u64,
    /// The smallest manipulability seen.
    pub min_manipulability: f64,
    /// How close the run came to the safety layer's budgets.
    pub safety: SafetyMargins,
}

/// Runs the task-space wave scheme on a `J`-joint device in virtual time.
///
/// ```
/// use haptic_driver::axes::{AxesConfig, AxesRunner, TaskHaptic, TaskVe, Vector};
/// use haptic_hal::VirtualClock;
/// use haptic_sim::pantograph::{PantographParams, SimPantograph};
/// use haptic_sim::task_hand::TaskHand;
/// use haptic_ve::space::HalfSpace;
///
/// let clock = VirtualClock::new();
/// let params = PantographParams::default();
/// let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.03); // 30 mm along +y at 5 cm/s
/// let mut device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
/// // the wall beyond y = 0.11 m (home is at 0.096), 1 000 N/m
/// let wall = HalfSpace::new(Vector::<2>::new(0.0, 0.11), Vector::<2>::new(0.0, -1.0), 1000.0, 0.0).unwrap();
/// let config = AxesConfig::paper(10.0).unwrap(); // 1 kHz, n = 50, B = 10·I N·s/m
/// let (mut haptic, mut ve) = (TaskHaptic::new(params.kinematics, &config), TaskVe::new(wall, &config));
/// let mut deepest_m = 0.0_f64;
/// let outcome = AxesRunner::new(config.period_ns, 5_000)
///     .run(&mut device, &clock, &mut haptic, &mut ve, |tick| deepest_m = deepest_m.max(tick.position_m.y - 0.11))
///     .unwrap();
/// assert_eq!(outcome.ticks, 5_000);
/// assert!(outcome.energy.true_j.unwrap() >= -1e-9); // passive on the true angles
/// assert!(deepest_m > 0.0 && deepest_m < 0.015); // in contact, held well short of the hand's 16 mm
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxesRunner {
    period_ns: u64,
    ticks: u64,
    speed_limit_m_s: f64,
    budgets: SafetyLimits,
}

impl AxesRunner {
    /// `ticks` control steps of `period_ns`, with no speed limit and the safety layer's
    /// default budgets ([`with_budgets`](Self::with_budgets)).
    #[must_use]
    pub fn new(period_ns: u64, ticks: u64) -> Self {
        Self { period_ns, ticks, speed_limit_m_s: f64::INFINITY, budgets: SafetyLimits::default() }
    }

    /// The one-axis safety layer's budgets ([`crate::safety`]), over the joints: the run
    /// trips (torques zeroed in that step, the motors disabled) when the device has handed
    /// out `energy_budget_j` more than it took in over about the last second, on the joints'
    /// summed quantization-aware estimate, or when the VE has returned `channel_budget_j` more
    /// wave energy than it was sent (`Σ (|v_r|² − |u_r|²)/2·T_ve`, the negative of its port's
    /// work), at the step its answer arrives. The speed is [`with_speed_limit`](Self::with_speed_limit)'s,
    /// in m/s: `limits.velocity_rad_s` is not used.
    #[must_use]
    pub fn with_budgets(mut self, limits: SafetyLimits) -> Self {
        self.budgets = limits;
        self
    }

    /// Stops the run, torques zeroed, the first step the end effector's estimated speed
    /// exceeds `speed_m_s` (a device's own bound on a runaway).
    #[must_use]
    pub fn with_speed_limit(mut self, speed_m_s: f64) -> Self {
        self.speed_limit_m_s = speed_m_s;
        self
    }

    /// Runs `haptic` and `ve` (task space or per joint) on `device`, advancing `clock`, each
    /// step's record passed to `record`. The motors are disabled at the end, whatever happened.
    ///
    /// # Errors
    /// [`AxesError`] naming the step that failed.
    pub fn run<const J: usize, const T: usize, D, H, V, R>(
        &self,
        device: &mut D,
        clock: &VirtualClock,
        haptic: &mut H,
        ve: &mut V,
        mut record: R,
    ) -> Result<AxesOutcome, AxesError<D::Error>>
    where
        D: MultiAxis<J>,
        H: AxesHaptic<J, T>,
        V: AxesVe<T>,
        R: FnMut(&AxesTick<J, T>),
    {
        let mut link = IdealLink::default();
        self.run_linked(device, clock, (haptic, ve), &mut link, |tick, _| record(tick))
    }

    /// [`run`](Self::run) with the halves talking across `link` (delay and loss: see
    /// [`super::link`]), each step's record passed to `record` with the VE half as it is after
    /// the step (its environment's bodies for the scene, [`AxesVe::bodies`]).
    ///
    /// # Errors
    /// [`AxesError`] naming the step that failed.
    pub fn run_linked<const J: usize, const T: usize, D, H, V, L, R>(
        &self,
        device: &mut D,
        clock: &VirtualClock,
        (haptic, ve): (&mut H, &mut V),
        link: &mut L,
        mut record: R,
    ) -> Result<AxesOutcome, AxesError<D::Error>>
    where
        D: MultiAxis<J>,
        H: AxesHaptic<J, T>,
        V: AxesVe<T>,
        L: Link<UpAxes<T>, DownAxes<T>>,
        R: FnMut(&AxesTick<J, T>, &V),
    {
        let result = self.steps(device, clock, (haptic, ve), link, &mut record);
        let disabled = device.disable();
        let outcome = result?;
        disabled.map_err(|error| AxesError::Device { tick: outcome.ticks, error })?;
        Ok(outcome)
    }

    fn steps<const J: usize, const T: usize, D, H, V, L, R>(
        &self,
        device: &mut D,
        clock: &VirtualClock,
        (haptic, ve): (&mut H, &mut V),
        link: &mut L,
        record: &mut R,
    ) -> Result<AxesOutcome, AxesError<D::Error>>
    where
        D: MultiAxis<J>,
        H: AxesHaptic<J, T>,
        V: AxesVe<T>,
        L: Link<UpAxes<T>, DownAxes<T>>,
        R: FnMut(&AxesTick<J, T>, &V),
    {
        let device_error = |tick: u64| move |error| AxesError::Device { tick, error };
        device.enable().map_err(device_error(0))?;
        let start = device.read_angles().map_err(device_error(0))?;
        let position = haptic.start(&start).ok_or(AxesError::Workspace { tick: 0 })?;
        ve.start(position);
        let per_rev = device.counts_per_rev();
        let resolution: [f64; J] =
            core::array::from_fn(|i| core::f64::consts::TAU / f64::from(per_rev[i].max(1)));
        let true_angles = |d: &D| d.truth().map(|t| t.angle_rad);
        let mut ledger = Ledger::new(&start, &resolution, true_angles(device).as_ref());
        let limits = device.torque_limits();
        let period_s = self.period_ns as f64 * 1e-9;
        let mut outcome = AxesOutcome {
            ticks: 0,
            energy: EnergySample::default(),
            saturated_ticks: 0,
            min_manipulability: f64::INFINITY,
            safety: SafetyMargins::default(),
        };
        let mut angles = start;
        let (mut sender, mut receiver) = (Sender::new(), Receiver::new());
        let mut safety =
            Safety::new(SafetyLimits { velocity_rad_s: f64::INFINITY, ..self.budgets }, period_s);
        for tick in 0..self.ticks {
            clock.set_ns(tick * self.period_ns);
            if tick > 0 {
                angles = device.read_angles().map_err(device_error(tick))?;
            }
            ledger.measure(&angles);
            let mut finite_ve = true;
            let out = haptic
                .step(&angles, |u_r, sent_at| {
                    if let Some(u_r) = u_r {
                        link.send_up(tick, sender.message(u_r, sent_at));
                    }
                    while let Some(up) = link.take_up(tick) {
                        let answer = receiver.answer(ve, &up);
                        finite_ve &= answer.finite;
                        ledger.add_ve(answer.work_j);
                        link.send_down(tick, answer.down);
                    }
                    link.take_down(tick)
                })
                .ok_or(AxesError::Workspace { tick })?;
            if !finite_ve || out.force_n.iter().any(|x| !x.is_finite()) {
                let _ = device.set_torques([NewtonMeters(0.0); J]);
                return Err(AxesError::NonFinite { tick });
            }
            let speed_m_s = out.velocity_m_s.norm();
            if speed_m_s > self.speed_limit_m_s {
                let _ = device.set_torques([NewtonMeters(0.0); J]);
                return Err(AxesError::Watchdog { tick, speed_m_s });
            }
            // the device's energy so far (the torque of this step not yet applied) and the
            // wave energy the VE has returned beyond what it was sent
            let energy = ledger.sample();
            if let Err(trip) = safety.check(0.0, energy.estimate_j, -energy.ve_j) {
                let _ = device.set_torques([NewtonMeters(0.0); J]);
                return Err(AxesError::Tripped { tick, trip });
            }
            let torques: [NewtonMeters; J] =
                core::array::from_fn(|i| NewtonMeters(-out.reaction_nm[i]).saturate(limits[i]));
            let saturated = (0..J).any(|i| torques[i].0 != -out.reaction_nm[i]);
            outcome.saturated_ticks += u64::from(saturated);
            device.set_torques(torques).map_err(device_error(tick))?;
            let truth = device.truth();
            ledger.true_angles(truth.map(|t| t.angle_rad).as_ref());
            let applied: [f64; J] = core::array::from_fn(|i| -torques[i].0);
            ledger.apply(&out.reaction_nm, &applied, &out.joint_velocity_rad_s, period_s);
            outcome.ticks = tick + 1;
            outcome.min_manipulability = outcome.min_manipulability.min(out.manipulability);
            record(
                &AxesTick {
                    tick,
                    angles_rad: angles,
                    position_m: out.position_m,
                    velocity_m_s: out.velocity_m_s,
                    force_n: out.force_n,
                    torque_nm: torques.map(|t| t.0),
                    saturated,
                    wave: out.wave,
                    manipulability: out.manipulability,
                    energy: ledger.sample(),
                    joint_energy: core::array::from_fn(|i| ledger.joint(i)),
                    truth,
                },
                ve,
            );
        }
        clock.set_ns(self.ticks * self.period_ns);
        let last = device.read_angles().map_err(device_error(self.ticks))?;
        ledger.measure(&last);
        ledger.true_angles(true_angles(device).as_ref());
        outcome.energy = ledger.sample();
        outcome.safety = safety.margins();
        Ok(outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_sim::pantograph::{PantographParams, SimPantograph};
    use haptic_sim::task_hand::TaskHand;
    use haptic_ve::space::HalfSpace;

    type SimError = haptic_hal::axes::AxisError<haptic_hal::encoder::ErrorKind, haptic_hal::motor::ErrorKind>;

    /// A pantograph run pushed at `speed_m_s` towards a wall; its result and the motors'
    /// torques after it.
    fn pantograph_run(
        runner: AxesRunner,
        speed_m_s: f64,
    ) -> (Result<AxesOutcome, AxesError<SimError>>, [f64; 2]) {
        let clock = VirtualClock::new();
        let params = PantographParams::default();
        let hand = TaskHand::pushing([0.0, 1.0], speed_m_s, 0.03);
        let mut device = SimPantograph::new(&clock, params, hand, params.kinematics.home()).unwrap();
        let wall =
            HalfSpace::new(Vector::<2>::new(0.0, 0.11), Vector::<2>::new(0.0, -1.0), 1000.0, 0.0).unwrap();
        let config = AxesConfig::paper(10.0).unwrap();
        let (mut haptic, mut ve) = (TaskHaptic::new(params.kinematics, &config), TaskVe::new(wall, &config));
        let result = runner.run(&mut device, &clock, &mut haptic, &mut ve, |_| {});
        (result, device.truth().unwrap().motor_torque_nm)
    }

    #[test]
    fn the_watchdog_stops_a_fast_hand_and_leaves_the_motors_off() {
        // the hand's reference at 0.5 m/s: the grasp drags the end effector past 0.1 m/s
        let runner = AxesRunner::new(1_000_000, 2_000).with_speed_limit(0.1);
        let (result, torques) = pantograph_run(runner, 0.5);
        let Err(AxesError::Watchdog { tick, speed_m_s }) = result else { panic!("{result:?}") };
        assert!(speed_m_s > 0.1 && tick > 0, "tripped at step {tick}, {speed_m_s} m/s");
        assert_eq!(torques, [0.0; 2]);
        // at 5 cm/s it runs to the end
        let (result, _) = pantograph_run(runner, 0.05);
        assert_eq!(result.unwrap().ticks, 2_000);
    }

    /// An environment that pushes its port along `+y` with 2 N whatever it does: it hands
    /// out energy as the port moves along the push.
    #[derive(Clone, Copy)]
    struct Pusher;

    impl SpatialEnvironment<2> for Pusher {
        fn force(&self, _: &Vector<2>, _: &Vector<2>, _: haptic_ve::Step) -> Vector<2> {
            Vector::<2>::new(0.0, -2.0)
        }
        fn stored_energy(&self, _: &Vector<2>) -> f64 {
            0.0
        }
        fn wave_response(
            &self,
            _: &Vector<2>,
            w: &Vector<2>,
            b: &super::super::Matrix<2>,
            _: haptic_ve::Step,
        ) -> (Vector<2>, Vector<2>) {
            let force = Vector::<2>::new(0.0, -2.0);
            (b.try_inverse().unwrap() * (w - force), force)
        }
    }

    /// `runner` on the pantograph held by the hand against the [`Pusher`].
    fn pushed(runner: AxesRunner) -> (Result<AxesOutcome, AxesError<SimError>>, [f64; 2]) {
        let clock = VirtualClock::new();
        let params = PantographParams::default();
        let mut device =
            SimPantograph::new(&clock, params, TaskHand::holding(), params.kinematics.home()).unwrap();
        let config = AxesConfig::paper(10.0).unwrap();
        let (mut haptic, mut ve) =
            (TaskHaptic::new(params.kinematics, &config), TaskVe::new(Pusher, &config));
        let result = runner.run(&mut device, &clock, &mut haptic, &mut ve, |_| {});
        (result, device.truth().unwrap().motor_torque_nm)
    }

    #[test]
    fn an_environment_handing_out_energy_trips_the_budgets_and_leaves_the_motors_off() {
        let runner = AxesRunner::new(1_000_000, 5_000);
        let budgets = |energy_budget_j, channel_budget_j| SafetyLimits {
            energy_budget_j,
            channel_budget_j,
            ..SafetyLimits::default()
        };
        // the device's budget: it hands the hand 5 mJ more than it took in
        let (result, torques) = pushed(runner.with_budgets(budgets(0.005, 1e3)));
        let Err(AxesError::Tripped { tick, trip: Trip::Energy { energy_j, budget_j } }) = result else {
            panic!("{result:?}")
        };
        assert!(energy_j < -budget_j && tick > 0, "step {tick}: {energy_j} J");
        assert_eq!(torques, [0.0; 2]);
        // the channel's: the VE returns 5 mJ more wave energy than it was sent
        let (result, torques) = pushed(runner.with_budgets(budgets(1e3, 0.005)));
        let Err(AxesError::Tripped { trip: Trip::Channel { excess_j, .. }, .. }) = result else {
            panic!("{result:?}")
        };
        assert!(excess_j > 0.005);
        assert_eq!(torques, [0.0; 2]);
        // with the default budgets it runs on, the margins saying how much it handed out
        let (result, _) = pushed(runner);
        let outcome = result.unwrap();
        assert!(
            outcome.safety.peak_channel_excess_j > 0.005 && outcome.safety.lowest_recent_energy_j < -0.005
        );
        // a passive wall under the tight budgets runs to the end
        let (result, _) =
            pantograph_run(AxesRunner::new(1_000_000, 5_000).with_budgets(budgets(0.005, 0.005)), 0.05);
        assert_eq!(result.unwrap().ticks, 5_000);
    }

    fn gram(jacobian: &SMatrix<f64, 3, 3>) -> f64 {
        (jacobian * jacobian.transpose()).cholesky().map_or(0.0, |c| c.l().diagonal().product())
    }

    #[test]
    fn the_closed_form_manipulabilities_are_the_gram_determinants() {
        let j3 = SMatrix::<f64, 3, 3>::new(0.3, -0.1, 0.05, 0.02, 0.2, -0.07, 0.1, 0.04, 0.25);
        assert!((manipulability(&j3) - gram(&j3)).abs() < 1e-15);
        let j2 = j3.fixed_view::<2, 2>(0, 0).into_owned();
        let gram2 = (j2 * j2.transpose()).cholesky().unwrap().l().diagonal().product();
        assert!((manipulability(&j2) - gram2).abs() < 1e-15);
        // a 2-joint device in 3-D (non-square): the Gram route, zero when the columns align
        let tall = SMatrix::<f64, 3, 2>::new(0.1, 0.2, 0.0, 0.0, 0.3, 0.6);
        assert_eq!(manipulability(&tall), 0.0);
        let tall = SMatrix::<f64, 3, 2>::new(0.1, 0.0, 0.0, 0.1, 0.0, 0.0);
        assert!((manipulability(&tall) - 0.01).abs() < 1e-15);
        assert_eq!(manipulability(&SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 4.0)), 0.0);
    }
}
