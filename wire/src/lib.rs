//! The wire protocol between the haptic half of a multirate wave-transform controller and
//! its VE half, when they run in different processes or on different machines: a VE server
//! (in any language) for a haptic loop, or a host for a device on the other end of a serial
//! line or a UDP socket.
//!
//! * [`frame`]: what crosses the link: a hello with the parameters both halves must agree
//!   on (protocol version, scheme, T, n, b), the schemes' up and down messages with the
//!   sequence numbers and energy accounts their loss rules need, heartbeats, a device's
//!   telemetry, a stop; and the multi-axis conversation (a hello of the port's dimension,
//!   the wave pair as vectors of up to [`MAX_AXES`]);
//! * [`opening`]: a hello of either kind, to the handshake.
//! * [`codec`]: postcard, a CRC-32 and COBS framing: one frame per UDP datagram, or
//!   zero-delimited on a byte stream ([`StreamDecoder`]).
//! * [`session`]: connection ids and sequence numbers: every frame is validated (length,
//!   checksum, version, connection, sequence within [`session::SEQ_WINDOW`]), and a bad
//!   one is counted and dropped.
//! * [`key`]: with a [`Key`] both ends share, every frame authenticated (HMAC-SHA-256,
//!   truncated), so that no one without the key can forge, alter or reflect one.
//!
//! `no_std`, no allocation: a board's UART receive interrupt can feed a [`StreamDecoder`].
//! The byte-level specification, enough to write the other end in another language, is
//! `docs/wire-protocol.md` in the repository.
//!
//! ```
//! use haptic_wire::{codec, Body, Heartbeat, Session, MAX_ENCODED};
//! let mut session = Session::new(7);
//! let frame = session.frame(Body::Heartbeat(Heartbeat { sent_ns: 1_000, echo_ns: 0 }));
//! let mut bytes = [0; MAX_ENCODED];
//! let len = codec::encode(&frame, &mut bytes).unwrap();
//! assert_eq!(codec::decode(&mut bytes[..len]), Ok(frame));
//! ```

#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod codec;
pub mod config;
pub mod frame;
pub mod key;
pub mod opening;
pub mod session;

pub use codec::{FrameError, StreamDecoder, MAX_ENCODED, MAX_PAYLOAD};
pub use config::{ConfigBuffer, MAX_CONFIG};
pub use frame::*;
pub use key::{End, Key, KeyError, KEY_LEN, TAG_LEN};
pub use opening::Opening;
pub use session::{Counters, Session, Transport};

/// The protocol version this crate speaks: the driver's
/// [`PROTOCOL_VERSION`](haptic_driver::link::PROTOCOL_VERSION). The frames carry the driver's
/// types as they are (its schemes' messages, a VE update, a control step, the energy
/// accounts, the refusals), so a change to one of them is a change of protocol: the driver
/// owns the number, and this crate speaks it.
pub const VERSION: u16 = haptic_driver::link::PROTOCOL_VERSION;
