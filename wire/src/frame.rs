//! The frames that cross the cut between the haptic half and the VE half.
//!
//! Every frame is a [`Frame`]: a header (protocol version, connection id, the sender's
//! sequence number) and a [`Body`]. The layout on the wire is postcard's (see the crate's
//! notes and `docs/wire-protocol.md`): fields in declaration order, unsigned integers as
//! LEB128 varints, `f64` as 8 little-endian bytes, `bool` as one byte, `Option` as a 0/1
//! byte then the value, enums as a varint variant index then the variant's fields.

use crate::bytes::Bytes;
use crate::config::Config;
use serde::{Deserialize, Serialize};

/// A frame: who sent it (connection), its place in the sender's stream, and what it says.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// The protocol version the sender speaks ([`VERSION`](crate::VERSION)).
    pub version: u16,
    /// The connection the frame belongs to: 0 in a hello (none yet), else the id the
    /// accepting side chose in its welcome. Frames of another connection are dropped.
    pub conn: u32,
    /// The sender's frame counter on this connection, from 0, one per frame sent.
    pub seq: u32,
    /// What the frame says.
    pub body: Body,
}

/// What a frame says.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Body {
    /// Index 0: Opens a connection, with the parameters both halves must agree on.
    Hello(Hello),
    /// Index 1: Accepts a hello.
    Welcome(Welcome),
    /// Index 2: Refuses a hello, and why.
    Refuse(Refuse),
    /// Index 3: A message from the haptic half to the VE half.
    Up(Up),
    /// Index 4: A message from the VE half to the haptic half, with the VE's report of its update.
    Down(Down),
    /// Index 5: Keeps a quiet connection alive, and measures the round trip.
    Heartbeat(Heartbeat),
    /// Index 6: One control step of a device, for the host's recording.
    Telemetry(Telemetry),
    /// Index 7: Ends the connection, and how the run ended.
    Stop(Stop),
    /// Index 8: A chunk of the VE's configuration, sent ahead of the hello that names it
    /// (see [`crate::config`]).
    Config(Config),
}

/// The scheme a connection runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Scheme {
    /// Index 0: The multirate wave transform.
    Wave,
    /// Index 1: Power variables through the rate transitions, with a controller damper.
    Conventional,
    /// Index 2: The VE updated every control period (`n = 1`), no damper.
    SingleRate,
}

/// Opens a connection. Sent by the side that connects (the haptic side to a VE server, the
/// host to a device), repeated until answered.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// A number the welcome or refusal echoes, so that an answer to an older hello is
    /// recognized.
    pub nonce: u32,
    /// The scheme.
    pub scheme: Scheme,
    /// Control period T, ns.
    pub period_ns: u64,
    /// Rate ratio `n = T_ve / T`.
    pub n: u32,
    /// Wave impedance b, N·m·s/rad.
    pub b: f64,
    /// Controller damper of the conventional scheme, N·m·s/rad.
    pub damping_nms_per_rad: f64,
    /// The haptic side's downsampling rule (what the VE receives depends on it).
    pub downsample: Downsample,
    /// The haptic side's velocity estimator (a device runs it).
    pub velocity: Velocity,
    /// The handle's first measured angle, rad, where the VE starts (from a haptic side);
    /// `None` from a host to a device (the device measures it and says it in the welcome).
    pub position_rad: Option<f64>,
    /// Control steps to run (to a device); 0 from a haptic side to a VE.
    pub ticks: u64,
    /// The receiver stops (a device: torque off, motor disabled) when no valid frame has
    /// arrived for this long, ms.
    pub timeout_ms: u32,
    /// A device sends a telemetry frame every this many control steps (0: none).
    pub telemetry_every: u32,
    /// The device's velocity watchdog, rad/s (infinite: none).
    pub velocity_limit_rad_s: f64,
    /// The length of the VE's configuration sent ahead in [`Config`] chunks, bytes (0 to a
    /// device, which renders no VE).
    pub config_len: u16,
    /// Its CRC-32 ([`crate::config::checksum`]; 0 when empty).
    pub config_crc: u32,
}

/// A downsampling rule (see the driver's `rate::DownsampleRule`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Downsample {
    /// Index 0: The mean of the period's samples (passive).
    Mean,
    /// Index 1: The period's first sample (the paper's).
    First,
}

/// A velocity estimator (see the driver's `velocity::VelocityFilter`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Velocity {
    /// Index 0: The backward difference (the paper's).
    Backward,
    /// Index 1: The backward difference through a first-order low-pass.
    LowPass {
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// Index 2: First-order adaptive windowing.
    AdaptiveWindow {
        /// The longest window, control periods.
        max_window: u32,
        /// The noise bound, rad.
        noise_rad: f64,
    },
}

/// The longest reason a [`Refusal::Config`] carries, bytes.
pub const REASON_LEN: usize = 96;

/// Accepts a hello; the frame's `conn` is the new connection's id.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Welcome {
    /// The hello's nonce.
    pub nonce: u32,
    /// Where the run starts, rad: the hello's position (a VE), or the device's first
    /// measured angle (a device).
    pub position_rad: f64,
    /// The device's encoder counts per revolution (0 from a VE).
    pub counts_per_rev: u32,
    /// The device's torque limit, N·m (0 from a VE).
    pub torque_limit_nm: f64,
}

/// Refuses a hello.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Refuse {
    /// The hello's nonce.
    pub nonce: u32,
    /// Why.
    pub reason: Refusal,
}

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
        /// [`Scheme`] as its variant index).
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
}

impl Parameter {
    /// The unit of its value in a [`Refusal::Mismatch`] (with a leading space; empty for a
    /// number without one): the control period in seconds, as the command line takes it.
    #[must_use]
    pub fn unit(self) -> &'static str {
        match self {
            Self::Period => " s",
            Self::Impedance | Self::Damping => " N·m·s/rad",
            Self::Position => " rad",
            Self::Timeout => " ms",
            Self::VelocityLimit => " rad/s",
            Self::Duration => " steps",
            Self::Scheme | Self::Ratio | Self::Velocity => "",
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
        }
    }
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
impl core::fmt::Display for Refusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Refusal::Version { ours } => {
                write!(f, "the peer speaks protocol version {ours}, this side version {}", crate::VERSION)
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
        ];
        let names = all.map(Parameter::name);
        assert_eq!(
            names,
            [
                "scheme", "period", "n", "b", "damping", "position", "timeout", "watchdog", "duration",
                "velocity"
            ]
        );
    }
}

/// A pair of waves `(u, v)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WavePair {
    /// Forward wave.
    pub u: f64,
    /// Returning wave.
    pub v: f64,
}

/// A message from the haptic half.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Up {
    /// The sender's control step.
    pub tick: u64,
    /// When it was sent, ns on the sender's clock (echoed by the answer: the round trip).
    pub sent_ns: u64,
    /// The scheme's message.
    pub message: UpMessage,
}

/// The schemes' messages to the VE half.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum UpMessage {
    /// Index 0: Wave scheme: `u_r`, its sequence number, the running sum of every `u_r` sent, this
    /// one included, and the handle's angle when it was sent.
    Wave {
        /// `u_r`.
        u: f64,
        /// Sequence number of the sample, from 0.
        seq: u64,
        /// `Σ u_r` so far.
        sum: f64,
        /// Measured angle, rad.
        position_rad: f64,
    },
    /// Index 1: Conventional and single-rate schemes: the sampled position and velocity.
    Power {
        /// Position, rad.
        position_rad: f64,
        /// Velocity through the downsampler, rad/s.
        velocity_rad_s: f64,
    },
}

/// A message from the VE half.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Down {
    /// The `sent_ns` of the up message it answers.
    pub echo_ns: u64,
    /// The scheme's message.
    pub message: DownMessage,
    /// What the VE computed in the update.
    pub report: Report,
}

/// The schemes' messages to the haptic half.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum DownMessage {
    /// Index 0: Wave scheme: `v_r`, and `Σ v_r²` of every answer emitted before it.
    Wave {
        /// `v_r`.
        v: f64,
        /// `Σ v_r²` before this one.
        emitted_before: f64,
    },
    /// Index 1: Conventional and single-rate schemes: the VE's force, N·m.
    Power {
        /// Force, N·m.
        force_nm: f64,
    },
}

/// What a VE update computed (the recording's `/ve` and the energy accounts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The VE's position of the handle, rad.
    pub position_rad: f64,
    /// Its velocity, rad/s.
    pub velocity_rad_s: f64,
    /// The environment's force, N·m.
    pub force_nm: f64,
    /// Penetration into the wall, rad.
    pub penetration_rad: f64,
    /// The VE-side waves `(u_r, v_r)` (wave scheme).
    pub wave: Option<WavePair>,
    /// Energy into the VE port over the update (and the updates it replayed), J.
    pub work_j: f64,
    /// Updates replayed for lost messages.
    pub replayed: u64,
    /// Energy the environment stores after the update, J.
    pub stored_j: f64,
    /// Energy it stored before, J.
    pub stored_before_j: f64,
    /// The drift compensation's tank, J.
    pub tank_j: Option<f64>,
    /// How far drift compensation moved the VE's position, rad.
    pub correction_rad: f64,
    /// The surface the handle meets, rad, if the environment has one.
    pub surface_rad: Option<f64>,
    /// The environment's own body on the handle's arc, rad, if it has one.
    pub body_rad: Option<f64>,
    /// Its velocity, rad/s.
    pub body_velocity_rad_s: Option<f64>,
}

/// Keeps a connection alive while no other frame is due.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Heartbeat {
    /// When it was sent, ns on the sender's clock.
    pub sent_ns: u64,
    /// The `sent_ns` of the last heartbeat received from the peer (0: none yet).
    pub echo_ns: u64,
}

/// A device's ground truth (a simulated one knows it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// True angle, rad.
    pub angle_rad: f64,
    /// True velocity, rad/s.
    pub velocity_rad_s: f64,
    /// The hand's torque, N·m.
    pub hand_torque_nm: f64,
    /// The motor's torque after saturation, N·m.
    pub motor_torque_nm: f64,
}

/// A device's energy accounts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Energy {
    /// Into the device port from the measured angles, J.
    pub device_j: f64,
    /// The same from the quantization-aware estimate, J.
    pub estimate_j: f64,
    /// The same from the true angle, J.
    pub true_j: Option<f64>,
    /// Into the VE port (from the reports the device received), J.
    pub ve_j: f64,
    /// Stored or dissipated by the controller and rate transitions, J.
    pub transform_j: f64,
    /// Generated or absorbed by the force's zero-order hold, J.
    pub hold_j: f64,
}

/// One control step of a device.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// Control step.
    pub tick: u64,
    /// Its time, ns since the run's start.
    pub time_ns: u64,
    /// Measured angle, rad.
    pub angle_rad: f64,
    /// Velocity estimate, rad/s.
    pub velocity_rad_s: f64,
    /// The force the controller decided, N·m.
    pub force_nm: f64,
    /// The torque commanded after saturation, N·m.
    pub torque_nm: f64,
    /// Whether the command was clamped.
    pub saturated: bool,
    /// Haptic-side waves `(u_l, v_l)`.
    pub wave: Option<WavePair>,
    /// Ground truth, if the device knows it.
    pub truth: Option<Truth>,
    /// Energy accounts after the step.
    pub energy: Energy,
    /// How late the step started after its deadline, ns.
    pub lateness_ns: u64,
}

/// Ends a connection.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stop {
    /// Why.
    pub reason: StopReason,
    /// Control steps completed (a device), or 0.
    pub ticks: u64,
    /// The angle measured after the last step, rad, if it could be.
    pub final_angle_rad: Option<f64>,
    /// Energy accounts at the end (a device).
    pub energy: Energy,
    /// Steps whose torque was clamped (a device).
    pub saturated_ticks: u64,
    /// Telemetry frames the device could not send (its link was full).
    pub telemetry_dropped: u64,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StopReason {
    /// Index 0: Every step ran.
    Finished,
    /// Index 1: Stopped early on request (a signal, the peer's stop).
    Interrupted,
    /// Index 2: No valid frame arrived within the timeout.
    LinkTimeout {
        /// The step at which it was noticed.
        tick: u64,
    },
    /// Index 3: The encoder failed (kind: the HAL's error kind, as its variant index).
    Encoder {
        /// Step.
        tick: u64,
        /// Error kind.
        kind: u8,
    },
    /// Index 4: The motor failed.
    Motor {
        /// Step.
        tick: u64,
        /// Error kind.
        kind: u8,
    },
    /// Index 5: The controller produced a non-finite force.
    NonFiniteForce {
        /// Step.
        tick: u64,
    },
    /// Index 6: The VE answered a non-finite number.
    NonFiniteVe {
        /// Step.
        tick: u64,
    },
    /// Index 7: The velocity watchdog tripped.
    Watchdog {
        /// Step.
        tick: u64,
        /// The velocity, rad/s.
        velocity_rad_s: f64,
    },
    /// Index 8: The sender is going away (a VE or host shutting down).
    Leaving,
}
