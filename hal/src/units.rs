//! Unit newtypes for the quantities that cross the hardware boundary.
//!
//! Each is a `#[repr(transparent)]` wrapper over `f64` with a public field, so it costs
//! nothing and reads plainly (`NewtonMeters(0.5)`, `angle.0`).

/// An angle in radians.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct Radians(pub f64);

/// An angular velocity in radians per second.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct RadiansPerSecond(pub f64);

/// A torque in newton-metres.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct NewtonMeters(pub f64);

impl NewtonMeters {
    /// Clamps the torque to `[-limit, limit]`; a NaN torque becomes zero (the safe value).
    ///
    /// ```
    /// use haptic_hal::NewtonMeters;
    /// assert_eq!(NewtonMeters(3.0).saturate(NewtonMeters(2.0)), NewtonMeters(2.0));
    /// assert_eq!(NewtonMeters(f64::NAN).saturate(NewtonMeters(2.0)), NewtonMeters(0.0));
    /// ```
    #[inline]
    #[must_use]
    pub fn saturate(self, limit: NewtonMeters) -> NewtonMeters {
        if self.0.is_nan() {
            NewtonMeters(0.0)
        } else {
            NewtonMeters(self.0.clamp(-limit.0.abs(), limit.0.abs()))
        }
    }
}
