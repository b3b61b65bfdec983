//! Ground truth: what a simulator (or a rig with reference sensors) knows beyond the encoder.
//!
//! Runners log it when it is there and the stability classifier never needs it, so the
//! same controller and analysis run on hardware, where [`GroundTruth::truth`] is `None`.

/// The true mechanical state of the handle and the hand holding it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HandleTruth {
    /// True handle angle, radians.
    pub angle_rad: f64,
    /// True handle velocity, radians per second.
    pub velocity_rad_s: f64,
    /// Torque the hand applies to the handle, newton-metres (positive: +θ).
    pub hand_torque_nm: f64,
    /// Torque the motor actually applies after saturation, newton-metres.
    pub motor_torque_nm: f64,
}

/// A device that may know its true state.
pub trait GroundTruth {
    /// The true state now, or `None` when the backend cannot know it (real hardware).
    fn truth(&self) -> Option<HandleTruth>;
}

impl<T: GroundTruth + ?Sized> GroundTruth for &mut T {
    fn truth(&self) -> Option<HandleTruth> {
        T::truth(self)
    }
}
