//! The rapier2d table top ([`Table`]) as an environment of an `N`-axis port: the first two
//! coordinates are the table's plane. Only the pantograph (`N = 2`) runs against it (the
//! scenario refuses the others), so no coordinate is ever left out.

use haptic_driver::axes::{Matrix, Vector};
use haptic_ve::space::SpatialEnvironment;
use haptic_ve::{PlanarBodies, Step};
use haptic_ve_rapier::Table;

/// The table in `N` coordinates (`N = 2`; see the module's notes).
#[derive(Clone, Debug)]
pub(crate) struct OnTable<const N: usize>(pub(crate) Table);

/// The first two coordinates of `v`.
fn planar<const N: usize>(v: &Vector<N>) -> Vector<2> {
    Vector::<2>::from_fn(|i, _| v[i])
}

/// `v` in `N` coordinates.
fn lifted<const N: usize>(v: &Vector<2>) -> Vector<N> {
    Vector::<N>::from_fn(|i, _| if i < 2 { v[i] } else { 0.0 })
}

impl<const N: usize> SpatialEnvironment<N> for OnTable<N> {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn force(&self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, step: Step) -> Vector<N> {
        lifted(&self.0.force(&planar(position_m), &planar(velocity_m_s), step))
    }

    fn stored_energy(&self, position_m: &Vector<N>) -> f64 {
        self.0.stored_energy(&planar(position_m))
    }

    fn advance(&mut self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, force_n: &Vector<N>, step: Step) {
        self.0.advance(&planar(position_m), &planar(velocity_m_s), &planar(force_n), step);
    }

    fn wave_response(
        &self,
        position_m: &Vector<N>,
        w: &Vector<N>,
        b: &Matrix<N>,
        step: Step,
    ) -> (Vector<N>, Vector<N>) {
        let b = Matrix::<2>::from_fn(|r, c| b[(r, c)]);
        let (velocity, force) = self.0.wave_response(&planar(position_m), &planar(w), &b, step);
        (lifted(&velocity), lifted(&force))
    }

    fn bodies(&self, bodies: &mut PlanarBodies) {
        self.0.bodies(bodies);
    }
}
