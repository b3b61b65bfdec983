//! Why a peer refused a hello: on the wire in the refusal frame (`haptic_wire::Refuse`),
//! and in [`LinkFault::Refused`](super::LinkFault::Refused) when a link could not open.

use super::bytes::Bytes;
use super::PROTOCOL_VERSION;
use crate::scheme::SchemeKind;
use serde::{Deserialize, Serialize};

/// The longest reason a [`Refusal::Config`] carries, bytes.
pub const REASON_LEN: usize = 96;

/// Why a hello was refused.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Refusal {
    /// Index 0: The hello's protocol version is not this side's, which is `ours`; this variant's
    /// layout is the same in every version of the protocol.
    Version {
        /// The version this side speaks.
        ours: u16,
    },
    /// Index 1: Another connection is in progress.
    Busy,
    /// Index 2: A parameter differs from this side's own configuration.
    Mismatch {
        /// Which.
        parameter: Parameter,
        /// This side's value, in the unit of [`Parameter::unit`] (the period in seconds; a
        /// [`SchemeKind`] as its variant index).
        ours: f64,
    },
    /// Index 3: A parameter is out of its range.
    Invalid {
        /// Which.
        parameter: Parameter,
    },
    /// Index 4: The VE cannot render the configuration: a key it does not know or serve, or
    /// a value out of its range. The reason names the key (`ve.kind`, `wall.stiffness_nm_per_rad`).
    Config {
        /// Why, as text (UTF-8, at most [`REASON_LEN`] bytes).
        reason: Bytes<REASON_LEN>,
    },
}

/// A parameter of a hello.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Parameter {
    /// 0.
    Scheme,
    /// Index 1: Control period.
    Period,
    /// Index 2: Rate ratio.
    Ratio,
    /// Index 3: Wave impedance.
    Impedance,
    /// Index 4: Controller damper.
    Damping,
    /// Index 5: Start position.
    Position,
    /// Index 6: Timeout.
    Timeout,
    /// Index 7: Velocity watchdog.
    VelocityLimit,
    /// Index 8: Run length (`ticks`).
    Duration,
    /// Index 9: Velocity estimator.
    Velocity,
    /// Index 10: The port's dimension (a multi-axis hello's `axes`; since version 5).
    Axes,
    /// Index 11: The device damping the energy bounds of `eba` and `pspm` count on (since
    /// version 6).
    DeviceDamping,
    /// Index 12: The coupling spring of `pspm` (since version 6).
    Coupling,
    /// Index 13: The cap on `tdpa`'s passivity controller's damping (since version 6).
    MaxPcDamping,
    /// Index 14: The filter bank's local spring (since version 6).
    LocalStiffness,
    /// Index 15: The filter bank's local damper (since version 6).
    LocalDamping,
}

impl Parameter {
    /// The unit of its value in a [`Refusal::Mismatch`] (with a leading space; empty for a
    /// number without one): the control period in seconds, as the command line takes it.
    #[must_use]
    pub fn unit(self) -> &'static str {
        match self {
            Self::Period => " s",
            Self::Impedance
            | Self::Damping
            | Self::DeviceDamping
            | Self::MaxPcDamping
            | Self::LocalDamping => " N·m·s/rad",
            Self::Coupling | Self::LocalStiffness => " N·m/rad",
            Self::Position => " rad",
            Self::Timeout => " ms",
            Self::VelocityLimit => " rad/s",
            Self::Duration => " steps",
            Self::Scheme | Self::Ratio | Self::Velocity => "",
            Self::Axes => " axes",
        }
    }

    /// Its name, as the command line spells it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Scheme => "scheme",
            Self::Period => "period",
            Self::Ratio => "n",
            Self::Impedance => "b",
            Self::Damping => "damping",
            Self::Position => "position",
            Self::Timeout => "timeout",
            Self::VelocityLimit => "watchdog",
            Self::Duration => "duration",
            Self::Velocity => "velocity",
            Self::Axes => "axes",
            Self::DeviceDamping => "device-damping",
            Self::Coupling => "coupling",
            Self::MaxPcDamping => "max-pc-damping",
            Self::LocalStiffness => "local-stiffness",
            Self::LocalDamping => "local-damping",
        }
    }
}

/// A scheme's name from its variant index on the wire (past the last: the last).
fn scheme_name(index: f64) -> &'static str {
    let last = SchemeKind::ALL.len() - 1;
    SchemeKind::ALL[usize::from(index as u8).min(last)].name()
}

/// Says what a refusal means, from the refused side's point of view.
impl core::fmt::Display for Refusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Refusal::Version { ours } => {
                write!(f, "the peer speaks protocol version {ours}, this side version {PROTOCOL_VERSION}")
            }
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

#[cfg(test)]
mod tests {
    use super::Parameter;

    #[test]
    fn parameters_are_named_as_the_command_line_spells_them() {
        let all = [
            Parameter::Scheme,
            Parameter::Period,
            Parameter::Ratio,
            Parameter::Impedance,
            Parameter::Damping,
            Parameter::Position,
            Parameter::Timeout,
            Parameter::VelocityLimit,
            Parameter::Duration,
            Parameter::Velocity,
            Parameter::Axes,
            Parameter::DeviceDamping,
            Parameter::Coupling,
            Parameter::MaxPcDamping,
            Parameter::LocalStiffness,
            Parameter::LocalDamping,
        ];
        let names = all.map(Parameter::name);
        assert_eq!(
            names,
            [
                "scheme",
                "period",
                "n",
                "b",
                "damping",
                "position",
                "timeout",
                "watchdog",
                "duration",
                "velocity",
                "axes",
                "device-damping",
                "coupling",
                "max-pc-damping",
                "local-stiffness",
                "local-damping"
            ]
        );
    }
}
