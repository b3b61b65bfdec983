//! What the multi-axis runner drives: a haptic half and a VE half, in task space
//! ([`TaskHaptic`](super::TaskHaptic), [`TaskVe`](super::TaskVe)) or per joint
//! ([`JointHaptic`](super::JointHaptic), [`JointVe`](super::JointVe)).
//!
//! The two halves exchange `T`-vectors of waves (`T` task coordinates, or as many joints in
//! joint space, which needs a square device), and the haptic half starts the VE where it
//! starts: the end effector's position, or the joint angles.

use super::step::{AxesConfig, TaskOutput, VeUpdate};
use super::Vector;
use crate::rate::{Downsampler, Hold};
use crate::velocity::VelocityEstimator;
use haptic_ve::PlanarBodies;

/// A haptic half of a `J`-joint device whose waves are `T`-vectors.
pub trait AxesHaptic<const J: usize, const T: usize> {
    /// Starts at the first measured angles; returns where the VE half starts (`None` out of
    /// the workspace).
    fn start(&mut self, angles_rad: &[f64; J]) -> Option<Vector<T>>;

    /// One step at measured angles; `exchange` is called with each slow `u_r` and the port's
    /// measured position when it was sent (the end effector's in task space, the joint angles
    /// per joint: what the VE's drift compensation pulls towards), and answers the `v_r` to
    /// hold (or `None`: nothing came back). `None` out of the workspace.
    fn step<F: FnMut(Vector<T>, &Vector<T>) -> Option<Vector<T>>>(
        &mut self,
        angles_rad: &[f64; J],
        exchange: F,
    ) -> Option<TaskOutput<J, T>>;
}

/// A VE half taking and returning `T`-vectors of waves.
pub trait AxesVe<const T: usize> {
    /// Starts the environment's port where the haptic half starts it.
    fn start(&mut self, at: Vector<T>);

    /// One update from the slow `u_r`, sent with the device's port at `sent_at` (see
    /// [`AxesHaptic::step`]).
    fn step(&mut self, u_r: &Vector<T>, sent_at: &Vector<T>) -> VeUpdate<T>;

    /// The environment's moving bodies, for the scene
    /// ([`SpatialEnvironment::bodies`](haptic_ve::space::SpatialEnvironment::bodies)). The
    /// default holds none.
    fn bodies(&self, bodies: &mut PlanarBodies) {
        bodies.clear();
    }
}

/// What both haptic halves keep between steps: a velocity estimator per joint, the
/// downsampler of `u_l` and the hold of `v_l` (`T`-vectors).
#[derive(Clone, Copy, Debug)]
pub(crate) struct HapticRates<const J: usize, const T: usize> {
    velocity: [VelocityEstimator; J],
    downsampler: Downsampler<Vector<T>>,
    hold: Hold<Vector<T>>,
}

impl<const J: usize, const T: usize> HapticRates<J, T> {
    pub(crate) fn new(config: &AxesConfig<T>) -> Self {
        Self {
            velocity: [VelocityEstimator::new(config.velocity, config.period_s()); J],
            downsampler: Downsampler::of(config.rule, config.n),
            hold: Hold::new(Vector::zeros()),
        }
    }

    /// Starts at the first measured angles: estimators from there, nothing held or pending.
    pub(crate) fn start(&mut self, angles_rad: &[f64; J]) {
        for (estimator, angle) in self.velocity.iter_mut().zip(angles_rad) {
            estimator.start(*angle);
        }
        self.hold.set(Vector::zeros());
        self.downsampler.reset();
    }

    /// The joints' velocity estimates at new measured angles, rad/s.
    #[inline]
    pub(crate) fn joint_velocity(&mut self, angles_rad: &[f64; J]) -> [f64; J] {
        core::array::from_fn(|i| self.velocity[i].update(angles_rad[i]))
    }

    /// The held `v_l`.
    #[inline]
    pub(crate) fn held(&self) -> Vector<T> {
        self.hold.get()
    }

    /// `u_l` into the downsampler, the port at `position`; with each slow `u_r`, `exchange`
    /// answers the `v_r` to hold.
    #[inline]
    pub(crate) fn send<F: FnMut(Vector<T>, &Vector<T>) -> Option<Vector<T>>>(
        &mut self,
        u_l: Vector<T>,
        position: &Vector<T>,
        mut exchange: F,
    ) {
        if let Some(u_r) = self.downsampler.push(u_l) {
            if let Some(v_r) = exchange(u_r, position) {
                self.hold.set(v_r);
            }
        }
    }
}
