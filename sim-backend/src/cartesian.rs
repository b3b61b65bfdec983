//! A simulated 3-DOF Cartesian device: three capstan-driven axes carrying one point (see
//! [`crate::linkage`] for the model).
//!
//! Chosen for the 3-DOF case over a Phantom-like 3R arm because its Jacobian is constant and
//! diagonal: a spatial environment's rendering is then judged without a linkage's coupling
//! and singularities in the way (the pantograph has those), and a real gantry or a
//! delta-free 3-axis stage maps onto it directly.
//!
//! ```
//! use haptic_hal::axes::MultiAxis;
//! use haptic_hal::{NewtonMeters, VirtualClock};
//! use haptic_sim::cartesian::{CartesianParams, SimCartesian};
//! use haptic_sim::task_hand::TaskHand;
//!
//! let clock = VirtualClock::new();
//! let mut device = SimCartesian::new(&clock, CartesianParams::default(), TaskHand::holding(), [0.0; 3]).unwrap();
//! device.enable().unwrap();
//! device.set_torques([NewtonMeters(0.0), NewtonMeters(0.0), NewtonMeters(0.01)]).unwrap();
//! clock.advance_ns(10_000_000);
//! let q = device.read_angles().unwrap();
//! assert!(q[2] > 0.0 && q[0].abs() < 1e-3);
//! ```

use crate::linkage::{LinkageParams, SimLinkage};
use haptic_hal::kinematics::Cartesian;

/// The Cartesian device's parameters.
pub type CartesianParams = LinkageParams<Cartesian<3>>;

/// A simulated Cartesian device on a clock `C`.
pub type SimCartesian<C> = SimLinkage<C, Cartesian<3>, 3>;

impl Default for LinkageParams<Cartesian<3>> {
    /// 10 mm capstan drums on every axis, 5e-5 kg·m² rotors, a 20 g end effector, 1e-4
    /// N·m·s/rad of joint friction, 0.1 N·m per motor (10 N at the end effector), 40 000
    /// counts per revolution (1.6 µm per count); no singular poses.
    fn default() -> Self {
        Self {
            kinematics: Cartesian::new([0.01; 3]),
            rotor_inertia_kgm2: 5e-5,
            tip_mass_kg: 0.02,
            joint_damping_nms: 1e-4,
            torque_limit_nm: 0.1,
            counts_per_rev: 40_000,
            min_manipulability: 0.0,
        }
    }
}
