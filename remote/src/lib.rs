//! The halves on two ends of a wire ([`haptic_wire`]): what each end runs around the
//! protocol.
//!
//! * [`DeviceCore`] (`no_std`): the haptic half next to a device, as a board runs it: a
//!   timer interrupt calls [`DeviceCore::step`], the receive path feeds the transport; it
//!   drops torque and disables the motor when the host falls silent.
//! * [`RemoteVe`] (std): the haptic side's endpoint to a VE half in another process, for the
//!   real-time runner ([`haptic_realtime::RealTimeRunner::run_remote`]).
//! * [`VeService`] (std): a VE half answering one haptic side at a time, of one axis
//!   ([`OneAxis`]) or of several ([`Axes`]).
//! * [`RemoteAxesVe`] (std): the haptic side's end of a multi-axis VE in another process, for
//!   the multi-axis runner ([`axes_protocol`]: its messages on the wire).
//! * [`DeviceHost`] (std): the VE half and the recording on a host, for a device streaming
//!   its telemetry.
//!
//! The loss rules are the schemes' own: the wave VE rebuilds a lost `u_r` from the running
//! sum the next one carries and the haptic side's hold bridges a lost `v_r` on its credit;
//! frames that arrive out of order are dropped ([`haptic_wire::Session`]).

#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
mod axes_client;
pub mod axes_protocol;
#[cfg(feature = "std")]
mod connection;
mod device;
#[cfg(feature = "std")]
mod host;
mod protocol;
#[cfg(feature = "std")]
pub mod rate_limited_log;
#[cfg(feature = "std")]
mod service;
#[cfg(feature = "std")]
mod ve_client;

#[cfg(feature = "std")]
pub use axes_client::RemoteAxesVe;
pub use device::{DeviceConfig, DeviceCore};
#[cfg(feature = "std")]
pub use host::{DeviceHost, HostOutcome};
pub use protocol::{haptic_options, run_error, scheme_config, stop_reason, tuning, velocity_filter};
#[cfg(feature = "std")]
pub use service::{check_hello, Answers, Axes, OneAxis, ServiceEnd, VeService};
#[cfg(feature = "std")]
pub use ve_client::{probe, RemoteVe};

use haptic_driver::scheme::SchemeKind;

pub use haptic_driver::link::LinkFault;

/// The scheme variant index a refusal reports.
#[must_use]
pub fn scheme_index(scheme: SchemeKind) -> f64 {
    f64::from(scheme as u8)
}
