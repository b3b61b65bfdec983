//! Environments in the plane and in space: the API an `N`-axis wave port drives, in task
//! space (metres, newtons), and a library of passive planar and spatial environments.
//!
//! The causalities are the 1-DOF ones ([`crate`]'s): a power update takes the port's
//! position and velocity and answers a force; a wave update sees a force source
//! `w = M·u_r` behind the impedance matrix `B` (symmetric positive definite, `2B = M·Mᵀ`)
//! and finds the port's velocity `ẋ` and force `f` with `B·ẋ + f = w` at the end of the step.
//!
//! An environment is passive at its port when, over any sequence of updates, the work into
//! the port `Σ ẋᵀ·f·T_ve` is at least the change of its stored energy.

use crate::{PlanarBodies, Step};

/// A vector of the task space, `N` coordinates (m, m/s or N).
pub type Vector<const N: usize> = nalgebra::SVector<f64, N>;
/// A square matrix on the task space (an impedance, N·s/m; a stiffness, N/m).
pub type Matrix<const N: usize> = nalgebra::SMatrix<f64, N, N>;

/// Where the port touches the environment's surface, for the instruments and the verdict.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact<const N: usize> {
    /// The surface's unit normal, pointing out of the environment (towards free space).
    pub normal: Vector<N>,
    /// How far the port is inside the surface along `−normal`, m (≥ 0).
    pub depth_m: f64,
}

/// A virtual environment with an `N`-dimensional port, as the multi-axis schemes see it.
///
/// Implement [`force`](Self::force) (a trial step, no state changed),
/// [`stored_energy`](Self::stored_energy), and for an environment with state of its own,
/// [`advance`](Self::advance); [`wave_response`](Self::wave_response) solves the wave
/// port's loop, and an environment that knows its structure overrides it exactly.
pub trait SpatialEnvironment<const N: usize> {
    /// A short name for summaries and recordings.
    fn name(&self) -> &'static str {
        "custom"
    }

    /// The force at the port, N, if it moved from `position_m` at `velocity_m_s` for `step`,
    /// evaluated `step.lookahead_s` into it; the environment's state is unchanged.
    fn force(&self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, step: Step) -> Vector<N>;

    /// The energy stored with the port at `position_m`, J (zero at rest in free space).
    fn stored_energy(&self, position_m: &Vector<N>) -> f64;

    /// Commits a step in which the port moved from `position_m` at `velocity_m_s` under
    /// `force_n`. Stateless environments keep the default, which does nothing.
    fn advance(&mut self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, force_n: &Vector<N>, step: Step) {
        let _ = (position_m, velocity_m_s, force_n, step);
    }

    /// The velocity and force `(ẋ, f)` with `B·ẋ + f = w` at the end of the step, without
    /// committing.
    fn wave_response(
        &self,
        position_m: &Vector<N>,
        w: &Vector<N>,
        b: &Matrix<N>,
        step: Step,
    ) -> (Vector<N>, Vector<N>);

    /// A power-causality update: the force at the sampled position and velocity, committed.
    fn power_step(&mut self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, step: Step) -> Vector<N> {
        let force = self.force(position_m, velocity_m_s, step);
        self.advance(position_m, velocity_m_s, &force, step);
        force
    }

    /// A wave-causality update: the port's `(ẋ, f)` with `B·ẋ + f = w`, committed.
    fn wave_step(
        &mut self,
        position_m: &Vector<N>,
        w: &Vector<N>,
        b: &Matrix<N>,
        step: Step,
    ) -> (Vector<N>, Vector<N>) {
        let (velocity, force) = self.wave_response(position_m, w, b, step);
        self.advance(position_m, &velocity, &force, step);
        (velocity, force)
    }

    /// Where the port at `position_m` is inside the environment's surface, if it is.
    fn contact(&self, position_m: &Vector<N>) -> Option<Contact<N>> {
        let _ = position_m;
        None
    }

    /// The stiffness of the environment's surface along its normal, N/m, if it has one.
    fn surface_stiffness(&self) -> Option<f64> {
        None
    }

    /// The environment's moving bodies in the plane of the first two coordinates, for the
    /// scene (a physics engine's boxes). The default holds none.
    fn bodies(&self, bodies: &mut PlanarBodies) {
        bodies.clear();
    }
}

/// Checks that every coordinate of `point` is finite.
fn finite_point<const N: usize>(name: &'static str, point: &Vector<N>) -> Result<(), haptic_hal::OutOfRange> {
    point.iter().try_for_each(|x| haptic_hal::range::finite(name, *x).map(|_| ()))
}

/// `direction` normalized, or an error naming it if it is zero or not finite.
fn unit<const N: usize>(
    name: &'static str,
    direction: &Vector<N>,
) -> Result<Vector<N>, haptic_hal::OutOfRange> {
    let norm = direction.norm();
    if norm.is_finite() && norm > 0.0 {
        Ok(direction / norm)
    } else {
        Err(haptic_hal::OutOfRange::new(name, norm, "a finite, non-zero vector"))
    }
}

mod ball;
mod fixture;
mod friction;
mod half_space;

pub use ball::Ball;
pub use fixture::LineFixture;
pub use half_space::HalfSpace;
