//! Adapters from embedded-hal 1.0 peripherals to this crate's traits, so a board's HAL plugs
//! in directly:
//!
//! * [`quadrature::QuadratureEncoder`]: an [`Encoder`](crate::Encoder) decoding two
//!   [`InputPin`](embedded_hal::digital::InputPin)s x4 by polling, with an optional index pin;
//! * [`counter::CounterEncoder`]: an [`Encoder`](crate::Encoder) over a hardware counter
//!   (a timer in quadrature mode), through the small [`counter::QuadratureCounter`] trait;
//! * [`dc_motor::DcMotor`]: a [`Motor`](crate::Motor) over a PWM H-bridge, wired
//!   [`PWM + DIR`](dc_motor::PwmDir) or as [two PWMs](dc_motor::TwoPwm), with an enable pin.
//!
//! Errors are generic over each pin's error type, map onto this crate's `ErrorKind`s, and
//! implement `Display` and `core::error::Error::source()`.

pub mod counter;
pub mod dc_motor;
pub mod quadrature;
