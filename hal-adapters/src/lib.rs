//! Adapters from embedded-hal 1.0 peripherals to the [`haptic_hal`] traits, so a board's HAL
//! plugs in directly (as `embedded-hal-bus` stands beside `embedded-hal`).
//!
//! * [`quadrature`]: [`QuadratureEncoder`](quadrature::QuadratureEncoder), an
//!   [`Encoder`](haptic_hal::Encoder) decoding two
//!   [`InputPin`](embedded_hal::digital::InputPin)s x4 by polling, with an optional index pin;
//! * [`counter`]: [`CounterEncoder`](counter::CounterEncoder), an
//!   [`Encoder`](haptic_hal::Encoder) over a hardware counter (a timer in quadrature mode),
//!   through the small [`QuadratureCounter`](counter::QuadratureCounter) trait;
//! * [`dc_motor`]: [`DcMotor`](dc_motor::DcMotor), a [`Motor`](haptic_hal::Motor) over a PWM
//!   H-bridge, wired [`PWM + DIR`](dc_motor::PwmDir) or as [two PWMs](dc_motor::TwoPwm), with
//!   an enable pin.
//!
//! Errors are generic over each pin's error type, map onto the hal's `ErrorKind`s, and
//! implement `Display` and `core::error::Error::source()`.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod counter;
pub mod dc_motor;
pub mod quadrature;
