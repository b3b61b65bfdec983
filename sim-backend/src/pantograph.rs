//! A simulated 2-DOF pantograph: a five-bar linkage with two motors, gripped at its end
//! effector by a hand in task space.
//!
//! # The model
//! The linkage is massless but for the motors' rotor inertia `I` (each, at its joint) and a
//! point mass `m` at the end effector (the handle's and the hand's). With `x = fk(q)` and
//! `ẋ = J(q)·q̇`, the kinetic energy is `½·q̇ᵀ·(I·1 + m·JᵀJ)·q̇`, and Lagrange's equations are
//!
//! `(I·1 + m·JᵀJ)·q̈ = τ_motor + Jᵀ·f_hand − B_j·q̇ − m·Jᵀ·(J̇·q̇)`
//!
//! the configuration-dependent mass matrix and its velocity-product (Coriolis and
//! centripetal) term `m·Jᵀ·J̇q̇`, with `J̇q̇` in closed form
//! ([`FiveBar::velocity_product`]). The motor torques are saturated per joint and held
//! between commands; `B_j` is the joints' viscous friction. The state is integrated lazily to
//! the clock's time in classical Runge–Kutta sub-steps (0.1 ms), the inputs held over each:
//! without input and friction, the energy is conserved to 1e-9 relative over 60 s (tested).
//!
//! The mechanical stops: a sub-step that would take the linkage out of its workspace (where
//! it cannot close, or within `min_manipulability` of a singular pose) is not taken; the
//! joints stop there (an inelastic stop, velocity zeroed), and [`SimPantograph::stops`]
//! counts it.
//!
//! The encoders quantize each joint angle (`floor(q·cpr/2π)`).

use crate::task_hand::TaskHand;
use haptic_hal::axes::{AxisError, JointTruth, MultiAxis};
use haptic_hal::kinematics::{FiveBar, Kinematics};
use haptic_hal::{encoder, motor, Clock, NewtonMeters, OutOfRange};

/// The pantograph's physical parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PantographParams {
    /// The linkage's geometry.
    pub linkage: FiveBar,
    /// Each motor's rotor inertia at its joint, kg·m².
    pub rotor_inertia_kgm2: f64,
    /// The end effector's own mass, kg (the hand's is added).
    pub tip_mass_kg: f64,
    /// Each joint's viscous friction, N·m·s/rad.
    pub joint_damping_nms: f64,
    /// Each motor's torque limit, N·m.
    pub torque_limit_nm: f64,
    /// Encoder counts per revolution of each joint.
    pub counts_per_rev: u32,
    /// The smallest `|det J|` the stops allow, m²/rad².
    pub min_manipulability: f64,
}

impl Default for PantographParams {
    /// A Haply-2DIY-like device ([`FiveBar::haply_like`]): 5e-5 kg·m² per joint (a small
    /// motor's rotor through a capstan), a 20 g end effector, 1e-4 N·m·s/rad of joint friction,
    /// 0.5 N·m per motor, 40 000 counts per joint revolution, stops at 5 % of the home pose's
    /// manipulability.
    fn default() -> Self {
        let linkage = FiveBar::haply_like();
        let home = linkage.manipulability(&linkage.home()).unwrap_or(0.0);
        Self {
            linkage,
            rotor_inertia_kgm2: 5e-5,
            tip_mass_kg: 0.02,
            joint_damping_nms: 1e-4,
            torque_limit_nm: 0.5,
            counts_per_rev: 40_000,
            min_manipulability: 0.05 * home,
        }
    }
}

impl PantographParams {
    /// Checks every parameter.
    ///
    /// # Errors
    /// [`OutOfRange`] naming the first bad one.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        use haptic_hal::range::{non_negative, positive};
        positive("base", self.linkage.base_m)?;
        positive("proximal", self.linkage.proximal_m)?;
        positive("distal", self.linkage.distal_m)?;
        positive("rotor-inertia", self.rotor_inertia_kgm2)?;
        non_negative("tip-mass", self.tip_mass_kg)?;
        non_negative("joint-damping", self.joint_damping_nms)?;
        non_negative("torque-limit", self.torque_limit_nm)?;
        non_negative("min-manipulability", self.min_manipulability)?;
        if self.counts_per_rev == 0 {
            return Err(OutOfRange::new("counts-per-rev", 0.0, "at least 1"));
        }
        Ok(())
    }
}

/// Why a pantograph cannot start where it was asked to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartError {
    /// A parameter is out of range.
    Parameter(OutOfRange),
    /// The linkage cannot close at these joint angles.
    OutsideWorkspace([f64; 2]),
    /// The pose is singular, or nearer a singular pose than the stops allow.
    Singular {
        /// The joint angles, rad.
        angles_rad: [f64; 2],
        /// `|det J|` there, m²/rad².
        manipulability: f64,
    },
}

impl core::fmt::Display for StartError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Parameter(e) => write!(f, "{e}"),
            Self::OutsideWorkspace(q) => {
                write!(f, "the pantograph cannot close at joint angles ({:.4}, {:.4}) rad", q[0], q[1])
            }
            Self::Singular { angles_rad: q, manipulability } => write!(
                f,
                "joint angles ({:.4}, {:.4}) rad are too near a singular pose (|det J| = {manipulability:.3e} m²/rad²)",
                q[0], q[1]
            ),
        }
    }
}

impl std::error::Error for StartError {}

/// The joint state integrated by the simulator.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State {
    q: [f64; 2],
    q_dot: [f64; 2],
}

/// A simulated pantograph on a [`Clock`], implementing [`MultiAxis<2>`].
///
/// ```
/// use haptic_hal::axes::MultiAxis;
/// use haptic_hal::{NewtonMeters, VirtualClock};
/// use haptic_sim::pantograph::{PantographParams, SimPantograph};
/// use haptic_sim::task_hand::TaskHand;
///
/// let clock = VirtualClock::new();
/// let params = PantographParams::default();
/// let home = params.linkage.home();
/// let mut device = SimPantograph::new(&clock, params, TaskHand::holding(), home).unwrap();
/// device.enable().unwrap();
/// device.set_torques([NewtonMeters(0.01), NewtonMeters(0.01)]).unwrap();
/// clock.advance_ns(10_000_000);
/// let q = device.read_angles().unwrap();
/// assert!(q[0] > home[0] - 1e-3 && q[1] > home[1]); // both motors turned counter-clockwise
/// assert!(SimPantograph::new(&clock, params, TaskHand::holding(), [1.0, 2.2]).is_err());
/// ```
#[derive(Clone, Debug)]
pub struct SimPantograph<C> {
    clock: C,
    params: PantographParams,
    hand: TaskHand<2>,
    state: State,
    start_tip: [f64; 2],
    start_ns: u64,
    t_ns: u64,
    motor_nm: [f64; 2],
    enabled: bool,
    stops: u64,
    encoder_fault: [Option<u64>; 2],
}

/// The Runge–Kutta sub-step, ns.
const SUBSTEP_NS: u64 = 100_000;

impl<C: Clock> SimPantograph<C> {
    /// A pantograph at rest at joint angles `start_rad`, gripped by `hand`, on `clock`.
    ///
    /// # Errors
    /// [`StartError`] for a bad parameter, a pose outside the workspace or a singular one.
    pub fn new(
        clock: C,
        params: PantographParams,
        hand: TaskHand<2>,
        start_rad: [f64; 2],
    ) -> Result<Self, StartError> {
        params.validate().map_err(StartError::Parameter)?;
        let tip = params.linkage.forward(&start_rad).ok_or(StartError::OutsideWorkspace(start_rad))?;
        let manipulability = params.linkage.manipulability(&start_rad).unwrap_or(0.0);
        if manipulability.is_nan() || manipulability <= params.min_manipulability {
            return Err(StartError::Singular { angles_rad: start_rad, manipulability });
        }
        let now = clock.now_ns();
        Ok(Self {
            clock,
            params,
            hand,
            state: State { q: start_rad, q_dot: [0.0; 2] },
            start_tip: tip,
            start_ns: now,
            t_ns: now,
            motor_nm: [0.0; 2],
            enabled: false,
            stops: 0,
            encoder_fault: [None; 2],
        })
    }

    /// Sets the joints moving at `q_dot_rad_s` (a test of the free linkage).
    #[must_use]
    pub fn with_velocity(mut self, q_dot_rad_s: [f64; 2]) -> Self {
        self.state.q_dot = q_dot_rad_s;
        self
    }

    /// Joint `axis`'s encoder stops answering from `at_ns` on the clock.
    #[must_use]
    pub fn with_encoder_fault(mut self, axis: usize, at_ns: u64) -> Self {
        self.encoder_fault[axis.min(1)] = Some(at_ns);
        self
    }

    /// The device's parameters.
    #[must_use]
    pub fn params(&self) -> &PantographParams {
        &self.params
    }

    /// How many sub-steps the mechanical stops refused.
    #[must_use]
    pub fn stops(&self) -> u64 {
        self.stops
    }

    /// The end effector's true position and velocity, m and m/s.
    #[must_use]
    pub fn tip(&self) -> ([f64; 2], [f64; 2]) {
        let linkage = &self.params.linkage;
        let x = linkage.forward(&self.state.q).unwrap_or(self.start_tip);
        let j = linkage.jacobian(&self.state.q).unwrap_or([[0.0; 2]; 2]);
        (x, mul(&j, &self.state.q_dot))
    }

    /// The energy in the device and the grasp: kinetic plus the grasp spring's, J.
    #[must_use]
    pub fn mechanical_energy(&self) -> f64 {
        let (x, _) = self.tip();
        kinetic(&self.params, self.hand.mass_kg, &self.state)
            + self.hand.stored_energy(self.elapsed_s(), &self.start_tip, &x)
    }

    fn elapsed_s(&self) -> f64 {
        (self.t_ns - self.start_ns) as f64 * 1e-9
    }

    /// Joint accelerations at `state` and time `t_s`, or `None` out of the workspace.
    fn acceleration(&self, state: &State, t_s: f64) -> Option<[f64; 2]> {
        let p = &self.params;
        let linkage = &p.linkage;
        let x = linkage.forward(&state.q)?;
        let j = linkage.jacobian(&state.q)?;
        let x_dot = mul(&j, &state.q_dot);
        let bias = linkage.velocity_product(&state.q, &state.q_dot)?;
        let m = p.tip_mass_kg + self.hand.mass_kg;
        let hand = self.hand.force(t_s, &self.start_tip, &x, &x_dot);
        // task-space force on the mass besides the linkage's: the hand's, less m·J̇q̇
        let task = [hand[0] - m * bias[0], hand[1] - m * bias[1]];
        let jt = mul_transpose(&j, &task);
        let rhs: [f64; 2] =
            core::array::from_fn(|i| self.motor_nm[i] + jt[i] - p.joint_damping_nms * state.q_dot[i]);
        // M = I·1 + m·JᵀJ, symmetric 2×2
        let jtj = |a: usize, b: usize| j[0][a] * j[0][b] + j[1][a] * j[1][b];
        let (m00, m01, m11) =
            (p.rotor_inertia_kgm2 + m * jtj(0, 0), m * jtj(0, 1), p.rotor_inertia_kgm2 + m * jtj(1, 1));
        let det = m00 * m11 - m01 * m01;
        Some([(m11 * rhs[0] - m01 * rhs[1]) / det, (m00 * rhs[1] - m01 * rhs[0]) / det])
    }

    fn substep(&self, h: f64, t_s: f64) -> Option<State> {
        let s = self.state;
        let derivative = |st: &State, t: f64| self.acceleration(st, t).map(|a| (st.q_dot, a));
        let shift = |k: &([f64; 2], [f64; 2]), f: f64| State {
            q: core::array::from_fn(|i| s.q[i] + f * k.0[i]),
            q_dot: core::array::from_fn(|i| s.q_dot[i] + f * k.1[i]),
        };
        let k1 = derivative(&s, t_s)?;
        let k2 = derivative(&shift(&k1, 0.5 * h), t_s + 0.5 * h)?;
        let k3 = derivative(&shift(&k2, 0.5 * h), t_s + 0.5 * h)?;
        let k4 = derivative(&shift(&k3, h), t_s + h)?;
        let next = State {
            q: core::array::from_fn(|i| {
                s.q[i] + h / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i])
            }),
            q_dot: core::array::from_fn(|i| {
                s.q_dot[i] + h / 6.0 * (k1.1[i] + 2.0 * k2.1[i] + 2.0 * k3.1[i] + k4.1[i])
            }),
        };
        let manipulability = self.params.linkage.manipulability(&next.q)?;
        (manipulability > self.params.min_manipulability).then_some(next)
    }

    /// Integrates up to the clock's time.
    fn advance(&mut self) {
        let now = self.clock.now_ns();
        while self.t_ns < now {
            let dt_ns = (now - self.t_ns).min(SUBSTEP_NS);
            let h = dt_ns as f64 * 1e-9;
            match self.substep(h, self.elapsed_s()) {
                Some(next) => self.state = next,
                None => {
                    self.state.q_dot = [0.0; 2];
                    self.stops += 1;
                }
            }
            self.t_ns += dt_ns;
        }
    }
}

fn kinetic(p: &PantographParams, hand_mass_kg: f64, s: &State) -> f64 {
    let rotors = 0.5 * p.rotor_inertia_kgm2 * (s.q_dot[0] * s.q_dot[0] + s.q_dot[1] * s.q_dot[1]);
    let x_dot = p.linkage.jacobian(&s.q).map_or([0.0; 2], |j| mul(&j, &s.q_dot));
    rotors + 0.5 * (p.tip_mass_kg + hand_mass_kg) * (x_dot[0] * x_dot[0] + x_dot[1] * x_dot[1])
}

fn mul(j: &[[f64; 2]; 2], v: &[f64; 2]) -> [f64; 2] {
    [j[0][0] * v[0] + j[0][1] * v[1], j[1][0] * v[0] + j[1][1] * v[1]]
}

fn mul_transpose(j: &[[f64; 2]; 2], f: &[f64; 2]) -> [f64; 2] {
    [j[0][0] * f[0] + j[1][0] * f[1], j[0][1] * f[0] + j[1][1] * f[1]]
}

impl<C: Clock> MultiAxis<2> for SimPantograph<C> {
    type Error = AxisError<encoder::ErrorKind, motor::ErrorKind>;

    fn read_counts(&mut self) -> Result<[i64; 2], Self::Error> {
        self.advance();
        let now = self.clock.now_ns();
        if let Some(axis) = (0..2).find(|&i| self.encoder_fault[i].is_some_and(|t| now >= t)) {
            return Err(AxisError::Encoder { axis, error: encoder::ErrorKind::NotResponding });
        }
        let per_rad = f64::from(self.params.counts_per_rev) / core::f64::consts::TAU;
        Ok(self.state.q.map(|q| (q * per_rad).floor() as i64))
    }

    fn counts_per_rev(&self) -> [u32; 2] {
        [self.params.counts_per_rev; 2]
    }

    fn set_torques(&mut self, torques: [NewtonMeters; 2]) -> Result<(), Self::Error> {
        self.advance();
        if let Some(axis) = torques.iter().position(|t| t.0.is_nan()) {
            return Err(AxisError::Motor { axis, error: motor::ErrorKind::InvalidCommand });
        }
        let limit = NewtonMeters(self.params.torque_limit_nm);
        if self.enabled {
            self.motor_nm = torques.map(|t| t.saturate(limit).0);
        }
        Ok(())
    }

    fn torque_limits(&self) -> [NewtonMeters; 2] {
        [NewtonMeters(self.params.torque_limit_nm); 2]
    }

    fn enable(&mut self) -> Result<(), Self::Error> {
        self.advance();
        self.enabled = true;
        Ok(())
    }

    fn disable(&mut self) -> Result<(), Self::Error> {
        self.advance();
        self.enabled = false;
        self.motor_nm = [0.0; 2];
        Ok(())
    }

    fn truth(&self) -> Option<JointTruth<2>> {
        let linkage = &self.params.linkage;
        let (x, x_dot) = self.tip();
        let hand = self.hand.force(self.elapsed_s(), &self.start_tip, &x, &x_dot);
        let j = linkage.jacobian(&self.state.q).unwrap_or([[0.0; 2]; 2]);
        Some(JointTruth {
            angle_rad: self.state.q,
            velocity_rad_s: self.state.q_dot,
            hand_torque_nm: mul_transpose(&j, &hand),
            motor_torque_nm: self.motor_nm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_hal::VirtualClock;

    /// A conservative system: no joint friction, the hand a pure spring to a fixed point.
    fn free(clock: &VirtualClock) -> SimPantograph<&VirtualClock> {
        let params = PantographParams { joint_damping_nms: 0.0, ..PantographParams::default() };
        let hand = TaskHand { damping_ns_per_m: 0.0, ..TaskHand::holding() };
        SimPantograph::new(clock, params, hand, params.linkage.home()).unwrap().with_velocity([1.5, 0.4])
    }

    #[test]
    fn the_free_linkage_conserves_its_energy_over_60_s() {
        let clock = VirtualClock::new();
        let mut device = free(&clock);
        let start = device.mechanical_energy();
        let mut worst = 0.0_f64;
        for ms in 1..=60_000 {
            clock.set_ns(ms * 1_000_000);
            device.read_counts().unwrap();
            worst = worst.max((device.mechanical_energy() - start).abs());
        }
        assert_eq!(device.stops(), 0, "the motion stayed inside the workspace");
        assert!(worst < 1e-9 * start, "energy drifted by {worst:e} J of {start:e} J");
        // the motion is not trivial: the tip swung through centimetres
        assert!(start > 1e-4);
    }

    #[test]
    fn torques_saturate_per_joint_and_a_disabled_motor_applies_none() {
        let clock = VirtualClock::new();
        let params = PantographParams::default();
        let mut device =
            SimPantograph::new(&clock, params, TaskHand::holding(), params.linkage.home()).unwrap();
        device.set_torques([NewtonMeters(0.1), NewtonMeters(0.1)]).unwrap();
        assert_eq!(device.truth().unwrap().motor_torque_nm, [0.0; 2]);
        device.enable().unwrap();
        device.set_torques([NewtonMeters(3.0), NewtonMeters(-0.1)]).unwrap();
        assert_eq!(device.truth().unwrap().motor_torque_nm, [0.5, -0.1]);
        assert_eq!(
            device.set_torques([NewtonMeters(0.0), NewtonMeters(f64::NAN)]),
            Err(AxisError::Motor { axis: 1, error: motor::ErrorKind::InvalidCommand })
        );
    }

    #[test]
    fn a_start_outside_the_workspace_or_singular_is_refused() {
        let clock = VirtualClock::new();
        let params = PantographParams::default();
        let hand = TaskHand::holding();
        assert!(matches!(
            SimPantograph::new(&clock, params, hand, [1.0, 2.2]),
            Err(StartError::OutsideWorkspace(_))
        ));
        // near the stretched left arm (see the kinematics' tests) the manipulability vanishes
        let strict = PantographParams { min_manipulability: 1.0, ..params };
        let err = SimPantograph::new(&clock, strict, hand, params.linkage.home()).unwrap_err();
        assert!(matches!(err, StartError::Singular { .. }), "{err}");
        assert!(err.to_string().contains("singular"));
    }

    #[test]
    fn an_encoder_fault_names_its_joint() {
        let clock = VirtualClock::new();
        let params = PantographParams::default();
        let mut device = SimPantograph::new(&clock, params, TaskHand::holding(), params.linkage.home())
            .unwrap()
            .with_encoder_fault(1, 5);
        assert!(device.read_counts().is_ok());
        clock.set_ns(5);
        assert_eq!(
            device.read_counts(),
            Err(AxisError::Encoder { axis: 1, error: encoder::ErrorKind::NotResponding })
        );
    }
}
