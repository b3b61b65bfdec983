//! A device's geometry: where its end effector is for given joint angles, and how joint
//! velocities map to its velocity.
//!
//! A multi-axis controller working in task space needs both: the end effector's position
//! `x = fk(q)` for the environment, its velocity `ẋ = J(q)·q̇`, and the joint torques
//! `τ = J(q)ᵀ·f` that display a task-space force `f`. The map is instantaneous and
//! lossless (`q̇ᵀ·τ = ẋᵀ·f` exactly, for every `q`), so it adds no energy of its own; what the
//! discrete-time loop does with it is the controller's business.
//!
//! The geometry is the device's, real or simulated: the simulated pantograph and a board
//! driving a real one share the same implementation.

/// Forward kinematics and Jacobian of a device with `J` joints and a `T`-dimensional task
/// space (metres).
pub trait Kinematics<const J: usize, const T: usize> {
    /// The end effector's position for joint angles `q_rad`, m; `None` where the linkage
    /// cannot close (outside its workspace).
    fn forward(&self, q_rad: &[f64; J]) -> Option<[f64; T]>;

    /// The Jacobian `∂x/∂q` at `q_rad`, row `r` the task coordinate, column `c` the joint
    /// (m/rad); `None` where the linkage cannot close.
    fn jacobian(&self, q_rad: &[f64; J]) -> Option<[[f64; J]; T]>;

    /// Both at once, as a control step needs them; a geometry that shares work between them
    /// (a linkage's pose) overrides it.
    #[allow(clippy::type_complexity)]
    fn forward_and_jacobian(&self, q_rad: &[f64; J]) -> Option<([f64; T], [[f64; J]; T])> {
        Some((self.forward(q_rad)?, self.jacobian(q_rad)?))
    }
}

/// The velocity-product term of a device's dynamics: `J̇·q̇`, the end effector's
/// acceleration at joint velocities `q̇` with no joint acceleration (m/s²). A simulator needs
/// it for the Coriolis and centripetal forces of a mass carried at the end effector.
pub trait VelocityProduct<const J: usize, const T: usize>: Kinematics<J, T> {
    /// `J̇(q)·q̇` at `q_rad` moving at `q_dot_rad_s`; `None` where the linkage cannot close.
    fn velocity_product(&self, q_rad: &[f64; J], q_dot_rad_s: &[f64; J]) -> Option<[f64; T]>;

    /// The position, the Jacobian and `J̇·q̇` at once, as a simulator's step needs them (the
    /// same values as [`forward_and_jacobian`](Kinematics::forward_and_jacobian) and
    /// [`velocity_product`](Self::velocity_product)); a geometry that shares work between
    /// them (a linkage's pose) overrides it.
    #[allow(clippy::type_complexity)]
    fn with_velocity_product(
        &self,
        q_rad: &[f64; J],
        q_dot_rad_s: &[f64; J],
    ) -> Option<([f64; T], [[f64; J]; T], [f64; T])> {
        let (x, j) = self.forward_and_jacobian(q_rad)?;
        Some((x, j, self.velocity_product(q_rad, q_dot_rad_s)?))
    }
}

mod cartesian;
mod five_bar;

pub use cartesian::Cartesian;
pub use five_bar::FiveBar;
