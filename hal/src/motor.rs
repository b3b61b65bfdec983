//! Actuation: a torque-commanded motor with a hard limit, enabled and disabled explicitly.

use crate::units::NewtonMeters;

/// What went wrong driving a motor, independent of the backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The power stage reported a fault (over-temperature, under-voltage, short).
    DriverFault,
    /// The commanded torque is not a number; nothing was applied.
    InvalidCommand,
    /// A torque was commanded while the motor is disabled.
    Disabled,
    /// A pin or bus between controller and power stage failed.
    Io,
    /// Any other failure.
    Other,
}

impl core::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::DriverFault => "motor driver fault",
            Self::InvalidCommand => "invalid torque command",
            Self::Disabled => "motor is disabled",
            Self::Io => "motor i/o error",
            Self::Other => "motor error",
        })
    }
}

/// A motor error: any backend error type that can say which [`ErrorKind`] it is.
pub trait Error: core::fmt::Debug {
    /// The backend-independent kind of this error.
    fn kind(&self) -> ErrorKind;
}

impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

/// Names the error type of a motor.
pub trait ErrorType {
    /// The error this motor returns.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}

/// A motor that applies a torque about the handle's axis (positive: counter-clockwise, +θ).
pub trait Motor: ErrorType {
    /// Commands a torque, held until the next command (zero-order hold).
    ///
    /// A finite command beyond [`torque_limit`](Motor::torque_limit) is saturated to the
    /// limit by the implementation, never applied as given.
    ///
    /// ```
    /// use haptic_hal::{Motor, NewtonMeters, VirtualClock};
    /// let clock = VirtualClock::new();
    /// let mut handle = haptic_sim::SimHandle::builder().build(&clock);
    /// handle.enable().unwrap();
    /// handle.set_torque(NewtonMeters(100.0)).unwrap();
    /// assert_eq!(handle.applied_torque(), handle.torque_limit());
    /// ```
    ///
    /// # Errors
    /// [`ErrorKind::InvalidCommand`] for a NaN torque, [`ErrorKind::Disabled`] while
    /// disabled, or a backend fault.
    fn set_torque(&mut self, torque: NewtonMeters) -> Result<(), Self::Error>;

    /// The largest torque magnitude the motor applies.
    fn torque_limit(&self) -> NewtonMeters;

    /// The fastest the handle may turn under the motor's power, rad/s: the controller's
    /// safety layer ends a run whose handle stays faster, and a configuration may lower it,
    /// never raise it. The default, infinite, states no limit (the energy limits still
    /// apply).
    fn speed_limit_rad_s(&self) -> f64 {
        f64::INFINITY
    }

    /// Powers the output stage. Torque commands before this are refused.
    ///
    /// # Errors
    /// A backend fault.
    fn enable(&mut self) -> Result<(), Self::Error>;

    /// Removes power (zero torque). Safe to call in any state, including after a fault.
    ///
    /// # Errors
    /// A backend fault; the implementation must still have removed torque if it can.
    fn disable(&mut self) -> Result<(), Self::Error>;
}

impl<T: Motor + ?Sized> Motor for &mut T {
    fn set_torque(&mut self, torque: NewtonMeters) -> Result<(), Self::Error> {
        T::set_torque(self, torque)
    }
    fn torque_limit(&self) -> NewtonMeters {
        T::torque_limit(self)
    }
    fn speed_limit_rad_s(&self) -> f64 {
        T::speed_limit_rad_s(self)
    }
    fn enable(&mut self) -> Result<(), Self::Error> {
        T::enable(self)
    }
    fn disable(&mut self) -> Result<(), Self::Error> {
        T::disable(self)
    }
}
