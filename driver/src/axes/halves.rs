//! What the multi-axis runner drives: a haptic half and a VE half, in task space
//! ([`TaskHaptic`](super::TaskHaptic), [`TaskVe`](super::TaskVe)) or per joint
//! ([`JointHaptic`](super::JointHaptic), [`JointVe`](super::JointVe)).
//!
//! The two halves exchange `T`-vectors of waves (`T` task coordinates, or as many joints in
//! joint space, which needs a square device), and the haptic half starts the VE where it
//! starts: the end effector's position, or the joint angles.

use super::link::DownAxes;
use super::step::{AxesConfig, TaskOutput, VeUpdate};
use super::Vector;
use crate::rate::{Downsampler, WaveHold};
use crate::velocity::VelocityEstimator;
use haptic_ve::PlanarBodies;

/// A haptic half of a `J`-joint device whose waves are `T`-vectors.
pub trait AxesHaptic<const J: usize, const T: usize> {
    /// Starts at the first measured angles; returns where the VE half starts (`None` out of
    /// the workspace).
    fn start(&mut self, angles_rad: &[f64; J]) -> Option<Vector<T>>;

    /// One step at measured angles; `exchange` is called every step with the slow `u_r` when
    /// one is due (else `None`) and the port's measured position (the end effector's in task
    /// space, the joint angles per joint: what the VE's drift compensation pulls towards), and
    /// answers the `v_r` that arrived, with its account, for the hold (or `None`: nothing
    /// came). `None` out of the workspace.
    fn step<F: FnMut(Option<Vector<T>>, &Vector<T>) -> Option<DownAxes<T>>>(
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

    /// The VE period, s.
    fn period_s(&self) -> f64;

    /// The energy the environment stores now, J, for the channel's grants
    /// ([`super::link`]: what it dissipated, paid into the hold's savings); `None` grants
    /// nothing (the default, and a VE half whose drift tank banks the dissipation itself).
    fn stored_energy_j(&self) -> Option<f64> {
        None
    }

    /// The environment's moving bodies, for the scene
    /// ([`SpatialEnvironment::bodies`](haptic_ve::space::SpatialEnvironment::bodies)). The
    /// default holds none.
    fn bodies(&self, bodies: &mut PlanarBodies) {
        bodies.clear();
    }
}

/// What both haptic halves keep between steps: a velocity estimator per joint, the
/// downsampler of `u_l` and the energy-supervised hold of `v_l` (`T`-vectors; see
/// [`super::link`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct HapticRates<const J: usize, const T: usize> {
    velocity: [VelocityEstimator; J],
    downsampler: Downsampler<Vector<T>>,
    hold: WaveHold<Vector<T>>,
    fresh_hold: WaveHold<Vector<T>>,
}

impl<const J: usize, const T: usize> HapticRates<J, T> {
    pub(crate) fn new(config: &AxesConfig<T>) -> Self {
        let hold = WaveHold::new(config.n).with_energy_limits(
            config.period_s(),
            WaveHold::CREDIT_J,
            WaveHold::SAVINGS_J,
        );
        Self {
            velocity: [VelocityEstimator::new(config.velocity, config.period_s()); J],
            downsampler: Downsampler::of(config.rule, config.n),
            hold,
            fresh_hold: hold,
        }
    }

    /// Starts at the first measured angles: estimators from there, nothing held or pending.
    pub(crate) fn start(&mut self, angles_rad: &[f64; J]) {
        for (estimator, angle) in self.velocity.iter_mut().zip(angles_rad) {
            estimator.start(*angle);
        }
        self.hold = self.fresh_hold;
        self.downsampler.reset();
    }

    /// The joints' velocity estimates at new measured angles, rad/s.
    #[inline]
    pub(crate) fn joint_velocity(&mut self, angles_rad: &[f64; J]) -> [f64; J] {
        core::array::from_fn(|i| self.velocity[i].update(angles_rad[i]))
    }

    /// The held `v_l` for this step (once per step: the hold spends its account).
    #[inline]
    pub(crate) fn held(&mut self) -> Vector<T> {
        self.hold.take()
    }

    /// `u_l` into the downsampler, the port at `position`; `exchange` sends the slow `u_r`
    /// when one is due and answers the `v_r` that arrived, for the hold.
    #[inline]
    pub(crate) fn send<F: FnMut(Option<Vector<T>>, &Vector<T>) -> Option<DownAxes<T>>>(
        &mut self,
        u_l: Vector<T>,
        position: &Vector<T>,
        mut exchange: F,
    ) {
        if let Some(down) = exchange(self.downsampler.push(u_l), position) {
            self.hold.set(down.v, down.emitted_before);
        }
    }
}
