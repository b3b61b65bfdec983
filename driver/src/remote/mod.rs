//! The halves on two ends of a wire ([`haptic_wire`]): what each end runs around the
//! protocol.
//!
//! * [`DeviceCore`] (`no_std`): the haptic half next to a device, as a board runs it: a
//!   timer interrupt calls [`DeviceCore::step`], the receive path feeds the transport; it
//!   drops torque and disables the motor when the host falls silent.
//! * [`RemoteVe`] (std): the haptic side's endpoint to a VE half in another process, for the
//!   real-time runner ([`crate::realtime::RealTimeRunner::run_remote`]).
//! * [`VeService`] (std): a VE half answering one haptic side at a time.
//! * [`DeviceHost`] (std): the VE half and the recording on a host, for a device streaming
//!   its telemetry.
//!
//! The loss rules are the schemes' own: the wave VE rebuilds a lost `u_r` from the running
//! sum the next one carries and the haptic side's hold bridges a lost `v_r` on its credit;
//! frames that arrive out of order are dropped ([`haptic_wire::Session`]).

mod convert;
mod device;
#[cfg(feature = "std")]
mod host;
#[cfg(feature = "std")]
mod service;
#[cfg(feature = "std")]
mod ve_client;

pub use convert::{
    energy, energy_sample, haptic_options, report, run_error, scheme_config, stop_reason, telemetry,
    tick_sample, ve_output, velocity_filter,
};
pub use device::{DeviceConfig, DeviceCore};
#[cfg(feature = "std")]
pub use host::{DeviceHost, HostOutcome};
#[cfg(feature = "std")]
pub use service::{check_hello, ServiceEnd, VeService};
#[cfg(feature = "std")]
pub use ve_client::{probe, RemoteVe};

use haptic_wire::{Parameter, Refusal, Scheme};

/// How the link to the other half failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinkFault {
    /// No valid frame from the peer for `timeout_ms`.
    Timeout {
        /// The timeout, ms.
        timeout_ms: u32,
    },
    /// The device stopped: it heard nothing valid from the host for `timeout_ms`.
    DeviceTimeout {
        /// The device's timeout, ms.
        timeout_ms: u32,
    },
    /// No answer to the hello within `waited_ms`.
    NoAnswer {
        /// How long the hello was repeated, ms.
        waited_ms: u32,
    },
    /// The peer refused the hello.
    Refused(Refusal),
    /// The peer said it was leaving.
    PeerLeft,
    /// The peer sent a message of another scheme.
    WrongScheme,
}

/// A scheme's name from its variant index on the wire.
fn scheme_name(index: f64) -> &'static str {
    match index as u8 {
        0 => "wave",
        1 => "conventional",
        _ => "single-rate",
    }
}

/// Says what a refusal means, from the refused side's point of view.
pub struct RefusalText(pub Refusal);

impl core::fmt::Display for RefusalText {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            Refusal::Version { ours } => write!(
                f,
                "the peer speaks protocol version {ours}, this side version {}",
                haptic_wire::VERSION
            ),
            Refusal::Busy => f.write_str("the peer is serving another connection"),
            Refusal::Mismatch { parameter: Parameter::Scheme, ours } => {
                write!(f, "the peer runs the {} scheme", scheme_name(ours))
            }
            Refusal::Mismatch { parameter, ours } => {
                write!(f, "the peer runs {} = {ours}{}", parameter.name(), parameter.unit())
            }
            Refusal::Invalid { parameter } => write!(f, "the peer finds {} out of range", parameter.name()),
            Refusal::Config { reason } => {
                write!(f, "the peer cannot render this configuration: {}", reason.as_str())
            }
        }
    }
}

impl core::fmt::Display for LinkFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Timeout { timeout_ms } => {
                write!(f, "link lost: no valid frame from the peer for {timeout_ms} ms")
            }
            Self::DeviceTimeout { timeout_ms } => {
                write!(f, "the device heard nothing valid from the host for {timeout_ms} ms and stopped")
            }
            Self::NoAnswer { waited_ms } => write!(f, "no answer to the hello within {waited_ms} ms"),
            Self::Refused(refusal) => write!(f, "refused: {}", RefusalText(*refusal)),
            Self::PeerLeft => f.write_str("the peer left"),
            Self::WrongScheme => f.write_str("the peer sent a message of another scheme"),
        }
    }
}

/// The scheme variant index a refusal reports.
#[must_use]
pub fn scheme_index(scheme: Scheme) -> f64 {
    f64::from(scheme as u8)
}
