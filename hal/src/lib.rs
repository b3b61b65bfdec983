//! Hardware-abstraction traits for a haptic device: one joint, or several.
//!
//! The layer is shaped like `embedded-hal` 1.0: every peripheral module pairs an
//! `ErrorType` supertrait with an `Error` trait whose [`kind`](encoder::Error::kind)
//! returns a `#[non_exhaustive]` `ErrorKind`; `core::convert::Infallible` implements
//! `Error`, so infallible (simulated) peripherals cost nothing; every trait has a blanket
//! impl for `&mut T`, so a runner can borrow a device instead of owning it. Quantities use
//! concrete unit types ([`Radians`], [`NewtonMeters`]) instead of open associated types,
//! which is what keeps generic controllers possible.
//!
//! # For controller authors
//! Write against [`Encoder`] + [`Motor`] (and a [`Clock`] when time matters):
//!
//! ```
//! use haptic_hal::{Encoder, Motor, NewtonMeters};
//!
//! /// A stiff spring to zero, rendered once.
//! fn spring_step<D: Encoder + Motor>(device: &mut D, k_nm_per_rad: f64) {
//!     let angle = device.read_angle().expect("encoder");
//!     device.set_torque(NewtonMeters(-k_nm_per_rad * angle.0)).expect("motor");
//! }
//! # let clock = haptic_hal::VirtualClock::new();
//! # let mut device = haptic_sim::SimHandle::builder().build(&clock);
//! # device.enable().unwrap();
//! # spring_step(&mut device, 10.0);
//! ```
//!
//! # For backend authors
//! Implement [`Encoder`] on whatever reads the position and [`Motor`] on whatever drives
//! the torque, then join them with [`Device`] so the runner sees one value. `haptic-sim`
//! implements both traits on its simulated handle; adapters from embedded-hal 1.0 peripherals
//! (quadrature pins, hardware counters, PWM H-bridges) live beside this crate, in
//! `haptic-hal-adapters`.
//!
//! # Modules
//! * [`encoder`]: position sensing, an incremental encoder read in counts ([`Encoder`]);
//! * [`motor`]: a torque-commanded motor with a hard limit ([`Motor`]);
//! * [`device`]: an encoder and a motor joined into one value ([`Device`]);
//! * [`axes`]: devices of `N` joints ([`axes::MultiAxis`]), and `N` encoders and motors
//!   joined into one ([`axes::Axes`]);
//! * [`kinematics`]: a multi-axis device's geometry, forward kinematics and Jacobian
//!   ([`kinematics::Kinematics`]);
//! * [`clock`]: time as integer nanoseconds through an injected clock ([`Clock`],
//!   [`VirtualClock`]);
//! * [`probe`]: ground truth beyond the encoder, from a simulator or a reference rig
//!   ([`GroundTruth`], [`HandleTruth`]);
//! * [`range`]: parameter validation, [`OutOfRange`] errors named as the user wrote them,
//!   [`UnknownName`] for a choice given by a name none of its values goes by;
//! * [`units`]: the unit newtypes crossing the hardware boundary ([`Radians`],
//!   [`RadiansPerSecond`], [`NewtonMeters`]).
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod axes;
pub mod clock;
pub mod device;
pub mod encoder;
pub mod kinematics;
pub mod motor;
pub mod probe;
pub mod range;
pub mod units;

pub use clock::{Clock, VirtualClock};
pub use device::Device;
pub use encoder::Encoder;
pub use motor::Motor;
pub use probe::{GroundTruth, HandleTruth};
pub use range::{OutOfRange, UnknownName};
pub use units::{NewtonMeters, Radians, RadiansPerSecond};
