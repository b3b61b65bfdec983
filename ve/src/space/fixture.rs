//! A virtual fixture: a line the end effector is held to.

use super::{finite_point, unit, Matrix, SpatialEnvironment, Vector};
use crate::Step;
use haptic_hal::range::{non_negative, OutOfRange};

/// A spring-damper pulling the port towards the line through `point` along `direction`, free
/// along it: with `P = I − d·dᵀ` the projection off the line, the port's force is
/// `f = K·P·(x − p) + D·P·ẋ` (the port pushes the fixture as far as it strays from the line)
/// and the energy stored `½·K·|P·(x − p)|²`. Being linear, its wave response is exact: one
/// `N × N` solve, `(B + (K·Δt + D)·P)·ẋ = w − K·P·(x − p)`.
///
/// ```
/// use haptic_ve::space::{LineFixture, SpatialEnvironment, Vector};
/// use haptic_ve::{Integration, Step};
/// // the x axis of the plane, 500 N/m
/// let line = LineFixture::new(Vector::<2>::zeros(), Vector::<2>::new(1.0, 0.0), 500.0, 0.0).unwrap();
/// let f = line.force(&Vector::<2>::new(0.3, 0.01), &Vector::<2>::zeros(), Step::new(0.05, Integration::Explicit));
/// assert!((f - Vector::<2>::new(0.0, 5.0)).norm() < 1e-12); // 10 mm off: 5 N, none along
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFixture<const N: usize> {
    point: Vector<N>,
    projection: Matrix<N>,
    stiffness: f64,
    damping: f64,
}

impl<const N: usize> LineFixture<N> {
    /// The line through `point_m` along `direction` (normalized here), held with
    /// `stiffness_n_per_m` and `damping_ns_per_m` across it.
    ///
    /// # Errors
    /// [`OutOfRange`] for a non-finite point, a zero or non-finite direction, or a negative
    /// or non-finite stiffness or damping.
    pub fn new(
        point_m: Vector<N>,
        direction: Vector<N>,
        stiffness_n_per_m: f64,
        damping_ns_per_m: f64,
    ) -> Result<Self, OutOfRange> {
        finite_point("fixture-point", &point_m)?;
        let d = unit("fixture-direction", &direction)?;
        Ok(Self {
            point: point_m,
            projection: Matrix::<N>::identity() - d * d.transpose(),
            stiffness: non_negative("stiffness", stiffness_n_per_m)?,
            damping: non_negative("fixture-damping", damping_ns_per_m)?,
        })
    }

    /// How far `position_m` is off the line, as a vector across it, m.
    #[must_use]
    pub fn offset(&self, position_m: &Vector<N>) -> Vector<N> {
        self.projection * (position_m - self.point)
    }
}

impl<const N: usize> SpatialEnvironment<N> for LineFixture<N> {
    fn name(&self) -> &'static str {
        "line-fixture"
    }

    fn force(&self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, step: Step) -> Vector<N> {
        let across = self.projection * velocity_m_s;
        (self.offset(position_m) + across * step.lookahead_s) * self.stiffness + across * self.damping
    }

    fn stored_energy(&self, position_m: &Vector<N>) -> f64 {
        0.5 * self.stiffness * self.offset(position_m).norm_squared()
    }

    fn wave_response(
        &self,
        position_m: &Vector<N>,
        w: &Vector<N>,
        b: &Matrix<N>,
        step: Step,
    ) -> (Vector<N>, Vector<N>) {
        let spring = self.offset(position_m) * self.stiffness;
        let system = b + self.projection * (self.stiffness * step.lookahead_s + self.damping);
        let velocity =
            system.try_inverse().map_or(Vector::from_element(f64::NAN), |inverse| inverse * (w - spring));
        (velocity, w - b * velocity)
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
    fn the_wave_response_balances_and_is_the_force_law() {
        let line =
            LineFixture::new(Vector::<3>::new(0.0, 0.1, 0.0), Vector::<3>::new(1.0, 1.0, 0.0), 800.0, 2.0)
                .unwrap();
        let b = Matrix::<3>::new(8.0, 1.0, 0.5, 1.0, 6.0, 0.2, 0.5, 0.2, 5.0);
        for integration in [Integration::Implicit, Integration::Explicit] {
            let step = Step::new(0.05, integration);
            for (x, w) in [([0.01, 0.12, -0.02], [1.0, -2.0, 0.5]), ([0.0, 0.1, 0.0], [0.0, 0.0, 3.0])] {
                let (x, w) = (Vector::<3>::from(x), Vector::<3>::from(w));
                let (v, f) = line.wave_response(&x, &w, &b, step);
                assert!((b * v + f - w).norm() < 1e-12 * (1.0 + w.norm()));
                assert!((f - line.force(&x, &v, step)).norm() < 1e-9 * (1.0 + f.norm()));
            }
        }
        // along the line it is free
        let along = Vector::<3>::new(1.0, 1.0, 0.0).normalize();
        let f = line.force(
            &Vector::<3>::new(0.0, 0.1, 0.0),
            &(along * 0.3),
            Step::new(0.05, Integration::Implicit),
        );
        assert!(f.norm() < 1e-12, "{f:?}");
    }
}
