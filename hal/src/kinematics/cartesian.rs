//! A Cartesian device: one joint per axis, each driving its axis through a capstan.

use super::{Kinematics, VelocityProduct};

/// `N` independent axes, joint `i` moving task coordinate `i` by `radius_m[i]` per radian
/// (a capstan drum's radius): `x_i = r_i·q_i`. The Jacobian is constant and diagonal, so the
/// task-space and joint-space transforms coincide up to the radii, there are no singular
/// poses, and the dynamics have no velocity product: the reference against which a linkage's
/// coupling shows.
///
/// ```
/// use haptic_hal::kinematics::{Cartesian, Kinematics};
/// let device = Cartesian::new([0.01; 3]);
/// assert_eq!(device.forward(&[1.0, -2.0, 0.5]), Some([0.01, -0.02, 0.005]));
/// assert_eq!(device.jacobian(&[0.0; 3]).unwrap()[1], [0.0, 0.01, 0.0]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cartesian<const N: usize> {
    /// Each axis's travel per joint radian, m/rad.
    pub radius_m: [f64; N],
}

impl<const N: usize> Cartesian<N> {
    /// Axes of capstan radii `radius_m`.
    #[must_use]
    pub const fn new(radius_m: [f64; N]) -> Self {
        Self { radius_m }
    }
}

impl<const N: usize> Kinematics<N, N> for Cartesian<N> {
    fn forward(&self, q_rad: &[f64; N]) -> Option<[f64; N]> {
        Some(core::array::from_fn(|i| self.radius_m[i] * q_rad[i]))
    }

    fn jacobian(&self, _q_rad: &[f64; N]) -> Option<[[f64; N]; N]> {
        Some(core::array::from_fn(|r| core::array::from_fn(|c| if r == c { self.radius_m[r] } else { 0.0 })))
    }
}

impl<const N: usize> VelocityProduct<N, N> for Cartesian<N> {
    fn velocity_product(&self, _q_rad: &[f64; N], _q_dot_rad_s: &[f64; N]) -> Option<[f64; N]> {
        Some([0.0; N])
    }
}
