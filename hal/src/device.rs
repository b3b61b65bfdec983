//! Joining an encoder and a motor into the one device value a runner drives.

use crate::encoder::{self, Encoder};
use crate::motor::{self, Motor};
use crate::probe::{GroundTruth, HandleTruth};
use crate::units::NewtonMeters;

/// A real device is two peripherals; `Device` makes them one value implementing both
/// [`Encoder`] and [`Motor`] by delegation. It knows no ground truth.
///
/// ```
/// use haptic_hal::{Device, Encoder, Motor, VirtualClock};
/// // Any Encoder and any Motor will do; here both halves are simulated handles.
/// let clock = VirtualClock::new();
/// let sensor = haptic_sim::SimHandle::builder().build(&clock);
/// let actuator = haptic_sim::SimHandle::builder().build(&clock);
/// let mut device = Device::new(sensor, actuator);
/// assert_eq!(device.counts_per_rev(), 40_000);
/// let (_sensor, _actuator) = device.release();
/// ```
#[derive(Debug)]
pub struct Device<E, M> {
    encoder: E,
    motor: M,
}

impl<E, M> Device<E, M> {
    /// Pairs an encoder with a motor.
    pub fn new(encoder: E, motor: M) -> Self {
        Self { encoder, motor }
    }

    /// Gives both peripherals back.
    pub fn release(self) -> (E, M) {
        (self.encoder, self.motor)
    }
}

impl<E: encoder::ErrorType, M> encoder::ErrorType for Device<E, M> {
    type Error = E::Error;
}

impl<E: Encoder, M> Encoder for Device<E, M> {
    fn read_counts(&mut self) -> Result<i64, Self::Error> {
        self.encoder.read_counts()
    }
    fn counts_per_rev(&self) -> u32 {
        self.encoder.counts_per_rev()
    }
}

impl<E, M: motor::ErrorType> motor::ErrorType for Device<E, M> {
    type Error = M::Error;
}

impl<E, M: Motor> Motor for Device<E, M> {
    fn set_torque(&mut self, torque: NewtonMeters) -> Result<(), Self::Error> {
        self.motor.set_torque(torque)
    }
    fn torque_limit(&self) -> NewtonMeters {
        self.motor.torque_limit()
    }
    fn speed_limit_rad_s(&self) -> f64 {
        self.motor.speed_limit_rad_s()
    }
    fn enable(&mut self) -> Result<(), Self::Error> {
        self.motor.enable()
    }
    fn disable(&mut self) -> Result<(), Self::Error> {
        self.motor.disable()
    }
}

impl<E, M> GroundTruth for Device<E, M> {
    fn truth(&self) -> Option<HandleTruth> {
        None
    }
}
