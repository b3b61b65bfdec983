//! A round obstacle: a disc in the plane, a sphere in space.

use super::{finite_point, friction, Contact, HalfSpace, Matrix, SpatialEnvironment, Vector};
use crate::Step;
use haptic_hal::range::{non_negative, positive, OutOfRange};

/// The ball of radius `R` about `centre`: inside, at depth `d = R − |x − c|`, it pushes the
/// port out along the radius with `φ = K·d + D·ḋ` (never pulling); the surface is
/// frictionless unless made otherwise by [`with_friction`](Self::with_friction). An update solves the wave port against the tangent plane at the point of the
/// surface nearest the port (the [`HalfSpace`] there, exactly); the curvature the port meets
/// within the update is what that plane leaves out, second order in the update's tangential
/// travel.
///
/// ```
/// use haptic_ve::space::{Ball, SpatialEnvironment, Vector};
/// let disc = Ball::new(Vector::<2>::zeros(), 0.02, 1000.0, 0.0).unwrap();
/// assert!((disc.stored_energy(&Vector::<2>::new(0.0, 0.019)) - 0.5e-3).abs() < 1e-12); // 1 mm in
/// assert!(disc.contact(&Vector::<2>::new(0.03, 0.0)).is_none());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball<const N: usize> {
    centre: Vector<N>,
    radius_m: f64,
    stiffness: f64,
    damping: f64,
    friction: f64,
}

impl<const N: usize> Ball<N> {
    /// The ball about `centre_m` of radius `radius_m`, stiffness `stiffness_n_per_m` and
    /// damping `damping_ns_per_m` along its radius.
    ///
    /// # Errors
    /// [`OutOfRange`] for a non-finite centre, a radius not positive, or a negative or
    /// non-finite stiffness or damping.
    pub fn new(
        centre_m: Vector<N>,
        radius_m: f64,
        stiffness_n_per_m: f64,
        damping_ns_per_m: f64,
    ) -> Result<Self, OutOfRange> {
        finite_point("ball-centre", &centre_m)?;
        Ok(Self {
            centre: centre_m,
            radius_m: positive("ball-radius", radius_m)?,
            stiffness: non_negative("stiffness", stiffness_n_per_m)?,
            damping: non_negative("ball-damping", damping_ns_per_m)?,
            friction: 0.0,
        })
    }

    /// The same ball with Coulomb friction of coefficient `coefficient` along its surface, as
    /// [`HalfSpace::with_friction`]'s on the tangent plane.
    ///
    /// # Errors
    /// [`OutOfRange`] for a negative or non-finite coefficient.
    pub fn with_friction(self, coefficient: f64) -> Result<Self, OutOfRange> {
        Ok(Self { friction: non_negative("friction", coefficient)?, ..self })
    }

    /// The outward unit normal at the surface point nearest `position_m` (any direction at
    /// the centre itself).
    fn normal(&self, position_m: &Vector<N>) -> Vector<N> {
        let radial = position_m - self.centre;
        let r = radial.norm();
        if r > 0.0 {
            radial / r
        } else {
            let mut any = Vector::<N>::zeros();
            any[0] = 1.0;
            any
        }
    }

    /// The tangent plane at the surface point nearest `position_m`.
    fn tangent(&self, position_m: &Vector<N>) -> HalfSpace<N> {
        let normal = self.normal(position_m);
        HalfSpace::new(self.centre + normal * self.radius_m, normal, self.stiffness, self.damping)
            .and_then(|plane| plane.with_friction(self.friction))
            .unwrap_or_else(|_| unreachable!("checked at construction"))
    }

    fn depth(&self, position_m: &Vector<N>) -> f64 {
        self.radius_m - (position_m - self.centre).norm()
    }
}

impl<const N: usize> SpatialEnvironment<N> for Ball<N> {
    fn name(&self) -> &'static str {
        "ball"
    }

    fn force(&self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, step: Step) -> Vector<N> {
        // evaluated at the look-ahead point, along its own radius
        let ahead = position_m + velocity_m_s * step.lookahead_s;
        let (depth, normal) = (self.depth(&ahead), self.normal(&ahead));
        if depth <= 0.0 {
            return Vector::zeros();
        }
        let push = (self.stiffness * depth - self.damping * normal.dot(velocity_m_s)).max(0.0);
        friction::sliding(&normal, velocity_m_s, self.friction * push) - normal * push
    }

    fn stored_energy(&self, position_m: &Vector<N>) -> f64 {
        let depth = self.depth(position_m).max(0.0);
        0.5 * self.stiffness * depth * depth
    }

    fn wave_response(
        &self,
        position_m: &Vector<N>,
        w: &Vector<N>,
        b: &Matrix<N>,
        step: Step,
    ) -> (Vector<N>, Vector<N>) {
        self.tangent(position_m).wave_response(position_m, w, b, step)
    }

    fn contact(&self, position_m: &Vector<N>) -> Option<Contact<N>> {
        let depth_m = self.depth(position_m);
        (depth_m > 0.0).then(|| Contact { normal: self.normal(position_m), depth_m })
    }

    fn surface_stiffness(&self) -> Option<f64> {
        Some(self.stiffness)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Integration;

    #[test]
    fn a_radial_approach_is_the_half_space_and_the_force_points_out() {
        let ball = Ball::new(Vector::<2>::new(0.0, 0.1), 0.02, 1000.0, 1.0).unwrap();
        let b = Matrix::<2>::new(10.0, 2.0, 2.0, 10.0);
        let step = Step::new(0.05, Integration::Implicit);
        // 2 mm inside, pushed towards the centre along the radius
        let x = Vector::<2>::new(0.0, 0.082);
        let w = Vector::<2>::new(0.0, 3.0);
        let (v, f) = ball.wave_response(&x, &w, &b, step);
        assert!((b * v + f - w).norm() < 1e-12);
        assert!(f.y > 0.0 && f.x.abs() < 1e-12 * f.y, "pushes into the ball along the radius: {f:?}");
        // outside and moving away: free
        let (v, f) = ball.wave_response(&Vector::<2>::new(0.05, 0.1), &Vector::<2>::new(1.0, 0.0), &b, step);
        assert_eq!(f, Vector::<2>::zeros());
        assert!((b * v - Vector::<2>::new(1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn sliding_round_the_surface_stores_no_energy_to_first_order() {
        // the port held at 1 mm depth while the wave drives it round the disc: the work in
        // over a revolution stays within the tangent plane's second-order error
        let ball = Ball::new(Vector::<2>::zeros(), 0.02, 2000.0, 0.0).unwrap();
        let b = Matrix::<2>::from_diagonal_element(10.0);
        let step = Step::new(0.005, Integration::Implicit);
        let mut x = Vector::<2>::new(0.0, 0.019);
        let (mut work_j, start_j) = (0.0, ball.stored_energy(&x));
        for _ in 0..2000 {
            let radial = x.normalize();
            let tangent = Vector::<2>::new(-radial.y, radial.x);
            // inwards to hold the depth, along the tangent to go round
            let w = -radial * 2.0 * 1.0 + tangent * 0.5;
            let (v, f) = ball.wave_response(&x, &w, &b, step);
            work_j += v.dot(&f) * step.duration_s;
            x += v * step.duration_s;
        }
        let stored_j = ball.stored_energy(&x) - start_j;
        assert!(work_j - stored_j > -1e-4, "the ball gave out {:.3e} J", stored_j - work_j);
    }
}
