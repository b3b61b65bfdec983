//! The wave transform per joint: the same scheme with the joints' velocities and torques at
//! the port, the environment still in task space at the VE's side.
//!
//! # Task space or joint space
//! In task space ([`TaskHaptic`](super::TaskHaptic)) the haptic side maps `ẋ = J(q)·q̇`,
//! runs transform I at a task impedance `B` (N·s/m) and commands `τ = −Jᵀ(q)·f`; the waves
//! carry task-space power. Per joint ([`JointHaptic`]) transform I runs on `q̇` at a joint
//! impedance `B_q` (N·m·s/rad) and its reaction is the torque itself: the haptic side needs no
//! kinematics but for telemetry, and the waves carry the joints' power. Both are passive at
//! the device's port, for the same reason: the Jacobian maps power without loss at an
//! instant (`fᵀ·J·q̇ = (Jᵀf)ᵀ·q̇`), and each transform obeys `q̇ᵀτ = (|u|² − |v|²)/2` (or its
//! task form) step by step. What the choice changes is the damping the hand feels: a fixed
//! `B_q` is `J⁻ᵀ·B_q·J⁻¹` in task space, which changes with the pose (the wave's impedance
//! is isotropic in task space only where `B_q` was matched to it); and the steady drift
//! between the VE's position and the device's (wave variables carry no position) is in
//! joint angles.
//!
//! # The VE side
//! [`JointVe`] keeps the VE's joint angles `q_ve` and, each update, meets the task-space
//! environment through the Jacobian frozen at them: with `J = J(q_ve)`, the joint port's
//! wave relation `B_q·q̇ + τ = M_q·u_r` is, for `ẋ = J·q̇` and `τ = Jᵀ·f`, the task-space
//! relation `B_x·ẋ + f = J⁻ᵀ·M_q·u_r` at `B_x = J⁻ᵀ·B_q·J⁻¹`, which the environment solves
//! exactly ([`SpatialEnvironment::wave_step`]); `τ` then gives `v_r` by transform II. The
//! port's work `q̇ᵀτ·T_ve` equals the environment's `ẋᵀf·T_ve` exactly, and the wave identity
//! holds for the update.
//!
//! Where the discrete-time mapping breaks it: the environment evaluates its spring at
//! `x + ẋ·T_ve` (the implicit step), while the VE's next update starts from `fk(q_ve +
//! q̇·T_ve)`, which differs by the Jacobian's change over the step (second order in `q̇·T_ve`).
//! The environment's stored energy at the two points differs by as much, a change no power
//! crossed: the VE's ledger (`Σ ẋᵀf·T_ve`) and the environment's stored energy part by it.
//! It vanishes at rest (the contact a hand feels) and for a constant Jacobian (the Cartesian
//! device, on which the joint and task schemes agree to rounding: tested).
//!
//! Joint space needs as many joints as task coordinates (a square, invertible `J`); a VE pose
//! at a singularity answers with total reflection (`v_r = u_r`, no power), and leaves its
//! angles as they were.
//!
//! ```
//! use haptic_driver::axes::{AxesConfig, AxesRunner, Impedance, JointHaptic, JointVe, Matrix, Vector};
//! use haptic_hal::VirtualClock;
//! use haptic_sim::cartesian::{CartesianParams, SimCartesian};
//! use haptic_sim::task_hand::TaskHand;
//! use haptic_ve::space::HalfSpace;
//!
//! let clock = VirtualClock::new();
//! let params = CartesianParams::default();
//! let hand = TaskHand::pushing([1.0, 0.0, 0.0], 0.05, 0.03);
//! let mut device = SimCartesian::new(&clock, params, hand, [0.0; 3]).unwrap();
//! // 10 N·s/m in task space is 10·r² per joint on 10-mm drums
//! let b_q = Matrix::<3>::from_diagonal_element(10.0 * 0.01 * 0.01);
//! let config = AxesConfig { impedance: Impedance::new(b_q).unwrap(), ..AxesConfig::paper(1.0).unwrap() };
//! let wall = HalfSpace::new(Vector::<3>::new(0.015, 0.0, 0.0), Vector::<3>::new(-1.0, 0.0, 0.0), 1000.0, 0.0).unwrap();
//! let mut haptic = JointHaptic::new(params.kinematics, &config);
//! let mut ve = JointVe::new(params.kinematics, wall, &config);
//! let outcome = AxesRunner::new(config.period_ns, 5_000).run(&mut device, &clock, &mut haptic, &mut ve, |_| {}).unwrap();
//! assert!(outcome.energy.true_j.unwrap() >= -1e-9); // passive on the true angles
//! ```

use super::halves::{AxesHaptic, AxesVe, HapticRates};
use super::link::DownAxes;
use super::step::{compensate, manipulability, AxesConfig, TaskOutput, VeUpdate};
use super::{Impedance, Vector};
use crate::drift::{DriftCompensation, DriftTank};
use haptic_hal::kinematics::Kinematics;
use haptic_ve::space::SpatialEnvironment;
use haptic_ve::{PlanarBodies, Step};
use nalgebra::SMatrix;

/// The Jacobian `J(q)` of `kinematics` and the end effector's position, or `None` out of the
/// workspace.
fn pose<const N: usize, K: Kinematics<N, N>>(
    kinematics: &K,
    q: &[f64; N],
) -> Option<(Vector<N>, SMatrix<f64, N, N>)> {
    let (x, rows) = kinematics.forward_and_jacobian(q)?;
    Some((Vector::from(x), SMatrix::from_fn(|r, c| rows[r][c])))
}

/// The haptic half per joint: velocity estimators, transform I at the joint impedance, the
/// downsampler and the hold; the kinematics only for telemetry.
#[derive(Clone, Copy, Debug)]
pub struct JointHaptic<const N: usize, K> {
    kinematics: K,
    impedance: Impedance<N>,
    rates: HapticRates<N, N>,
}

impl<const N: usize, K: Kinematics<N, N>> JointHaptic<N, K> {
    /// The haptic half of `config`, its impedance the joints' (N·m·s/rad), on a device of
    /// geometry `kinematics`.
    #[must_use]
    pub fn new(kinematics: K, config: &AxesConfig<N>) -> Self {
        Self { kinematics, impedance: config.impedance, rates: HapticRates::new(config) }
    }
}

/// The VE starts at the joint angles.
impl<const N: usize, K: Kinematics<N, N>> AxesHaptic<N, N> for JointHaptic<N, K> {
    fn start(&mut self, angles_rad: &[f64; N]) -> Option<Vector<N>> {
        self.rates.start(angles_rad);
        self.kinematics.forward(angles_rad).map(|_| Vector::from(*angles_rad))
    }

    #[inline]
    fn step<F: FnMut(Option<Vector<N>>, &Vector<N>) -> Option<DownAxes<N>>>(
        &mut self,
        angles_rad: &[f64; N],
        exchange: F,
    ) -> Option<TaskOutput<N, N>> {
        let joint_velocity = self.rates.joint_velocity(angles_rad);
        let (position_m, jacobian) = pose(&self.kinematics, angles_rad)?;
        let q_dot = Vector::from(joint_velocity);
        let v_l = self.rates.held();
        let (reaction, u_l) = self.impedance.haptic_side(&q_dot, &v_l);
        self.rates.send(u_l, &Vector::from(*angles_rad), exchange);
        // the task-space force the reaction is, f = J⁻ᵀ·τ (telemetry; zero at a singularity)
        let force_n =
            jacobian.transpose().try_inverse().map_or_else(Vector::zeros, |inverse| inverse * reaction);
        Some(TaskOutput {
            position_m,
            velocity_m_s: jacobian * q_dot,
            joint_velocity_rad_s: joint_velocity,
            force_n,
            reaction_nm: reaction.into(),
            wave: (u_l, v_l),
            manipulability: manipulability(&jacobian),
        })
    }
}

/// The VE half per joint: transform II at the joint impedance, the task-space environment
/// met through the Jacobian at the VE's own joint angles.
#[derive(Clone, Copy, Debug)]
pub struct JointVe<const N: usize, K, E> {
    kinematics: K,
    impedance: Impedance<N>,
    step: Step,
    environment: E,
    angles_rad: Vector<N>,
    tank: Option<DriftTank>,
}

impl<const N: usize, K: Kinematics<N, N>, E: SpatialEnvironment<N>> JointVe<N, K, E> {
    /// The VE half of `config` (its impedance the joints') around `environment`, on a device
    /// of geometry `kinematics`.
    #[must_use]
    pub fn new(kinematics: K, environment: E, config: &AxesConfig<N>) -> Self {
        let duration_s = config.period_s() * f64::from(config.n.get());
        Self {
            kinematics,
            impedance: config.impedance,
            step: Step::new(duration_s, config.integration),
            environment,
            angles_rad: Vector::zeros(),
            tank: None,
        }
    }

    /// The same VE half, correcting its joint angles' drift from the device's as `drift`
    /// says, paid from an energy tank ([`super::drift`]; the energy stored at joint angles
    /// `q` is the environment's at `fk(q)`).
    #[must_use]
    pub fn with_drift_compensation(mut self, drift: DriftCompensation) -> Self {
        self.tank = DriftTank::new(drift);
        self
    }

    /// The VE's joint angles, rad.
    #[must_use]
    pub fn angles_rad(&self) -> &Vector<N> {
        &self.angles_rad
    }

    /// The drift tank's level, J, with drift compensation.
    #[must_use]
    pub fn tank_level_j(&self) -> Option<f64> {
        self.tank.as_ref().map(DriftTank::level_j)
    }
}

/// The VE's joints start at the device's.
impl<const N: usize, K: Kinematics<N, N>, E: SpatialEnvironment<N>> AxesVe<N> for JointVe<N, K, E> {
    fn start(&mut self, angles_rad: Vector<N>) {
        self.angles_rad = angles_rad;
        if let Some(tank) = &mut self.tank {
            tank.reset();
        }
    }

    #[inline]
    fn step(&mut self, u_r: &Vector<N>, sent_at: &Vector<N>) -> VeUpdate<N> {
        let reflect =
            VeUpdate { v_r: *u_r, velocity_m_s: Vector::zeros(), force_n: Vector::zeros(), work_j: 0.0 };
        let Some((position, jacobian)) = pose(&self.kinematics, &self.angles_rad.into()) else {
            return reflect;
        };
        let Some(inverse) = jacobian.try_inverse() else { return reflect };
        // the joint port's B_q·q̇ + τ = M_q·u_r as the task-space B_x·ẋ + f = w_x
        let b_x = inverse.transpose() * self.impedance.matrix() * inverse;
        let b_x = (b_x + b_x.transpose()) * 0.5;
        let w_x = inverse.transpose() * self.impedance.source(u_r);
        let (velocity, force) = self.environment.wave_step(&position, &w_x, &b_x, self.step);
        let torque = jacobian.transpose() * force;
        let (_, v_r) = self.impedance.environment_side(u_r, &torque);
        let before = self.angles_rad;
        self.angles_rad += inverse * velocity * self.step.duration_s;
        let mut update = VeUpdate {
            v_r,
            velocity_m_s: velocity,
            force_n: force,
            work_j: velocity.dot(&force) * self.step.duration_s,
        };
        if let Some(tank) = &mut self.tank {
            let (kinematics, environment) = (&self.kinematics, &self.environment);
            // none where the linkage cannot close: a move there is never affordable
            let stored = |q: &Vector<N>| {
                kinematics
                    .forward(&(*q).into())
                    .map_or(f64::INFINITY, |x| environment.stored_energy(&x.into()))
            };
            let half_period_s = 0.5 * self.step.duration_s;
            let after = self.angles_rad;
            self.angles_rad =
                compensate(tank, stored, &mut update, half_period_s, (&before, &after), sent_at);
        }
        update
    }

    fn period_s(&self) -> f64 {
        self.step.duration_s
    }

    /// The environment's, at the port's joint angles (none where the linkage cannot close);
    /// none with a drift tank (it banks the dissipation).
    fn stored_energy_j(&self) -> Option<f64> {
        let at = self.kinematics.forward(&self.angles_rad.into())?;
        self.tank.is_none().then(|| self.environment.stored_energy(&at.into()))
    }

    fn bodies(&self, bodies: &mut PlanarBodies) {
        self.environment.bodies(bodies);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axes::{wave_power, Matrix};
    use haptic_hal::kinematics::FiveBar;
    use haptic_ve::space::HalfSpace;

    /// Every update of the joint VE: the power its waves carry is the environment's work, to
    /// rounding, at poses across the workspace and against a wall that pushes back.
    #[test]
    fn the_joint_ve_delivers_to_the_environment_what_its_waves_carry() {
        let linkage = FiveBar::haply_like();
        let b_q = Matrix::<2>::new(4e-3, 1e-3, 1e-3, 3e-3);
        let config =
            AxesConfig { impedance: Impedance::new(b_q).unwrap(), ..AxesConfig::paper(1.0).unwrap() };
        let wall =
            HalfSpace::new(Vector::<2>::new(0.0, 0.09), Vector::<2>::new(0.0, -1.0), 2000.0, 5.0).unwrap();
        let mut worst = 0.0_f64;
        for k in 0..200 {
            let x = f64::from(k);
            let mut ve = JointVe::new(linkage, wall, &config);
            let home = linkage.home();
            let start = Vector::<2>::new(home[0] + 0.3 * (0.37 * x).sin(), home[1] + 0.3 * (0.53 * x).cos());
            ve.start(start);
            let u_r = Vector::<2>::new((1.3 * x).sin(), (0.7 * x).cos()) * 0.5;
            let update = ve.step(&u_r, &start);
            let carried = wave_power(&u_r, &update.v_r) * 0.05;
            worst = worst.max((carried - update.work_j).abs() / carried.abs().max(1e-12));
            assert!(update.work_j.is_finite());
        }
        assert!(worst < 1e-9, "relative mismatch {worst:e}");
    }

    /// A VE pose the linkage cannot take reflects the wave: no power, the angles kept.
    #[test]
    fn out_of_the_workspace_the_joint_ve_reflects() {
        let config = AxesConfig::<2>::paper(1.0).unwrap();
        let wall =
            HalfSpace::new(Vector::<2>::new(0.0, 0.09), Vector::<2>::new(0.0, -1.0), 2000.0, 0.0).unwrap();
        let mut ve = JointVe::new(FiveBar::haply_like(), wall, &config);
        let crossed = Vector::<2>::new(1.0, 2.2);
        ve.start(crossed);
        let u_r = Vector::<2>::new(0.3, -0.2);
        let update = ve.step(&u_r, &crossed);
        assert_eq!((update.v_r, update.work_j), (u_r, 0.0));
        assert_eq!(ve.angles_rad(), &crossed);
    }
}
