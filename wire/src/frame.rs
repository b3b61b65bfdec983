//! The frames that cross the cut between the haptic half and the VE half.
//!
//! Every frame is a [`Frame`]: a header (protocol version, connection id, the sender's
//! sequence number) and a [`Body`]. The layout on the wire is postcard's (see the crate's
//! notes and `docs/wire-protocol.md`): fields in declaration order, unsigned integers as
//! LEB128 varints, `f64` as 8 little-endian bytes, `bool` as one byte, `Option` as a 0/1
//! byte then the value, enums as a varint variant index then the variant's fields.
//!
//! The payloads are the driver's own types ([`SchemeKind`], [`UpMessage`], [`DownMessage`],
//! [`VeOutput`], [`TickSample`], [`EnergySample`], [`Refusal`]): one type per concept, so a
//! change to one of them is a change of protocol ([`VERSION`](crate::VERSION) is the
//! driver's [`PROTOCOL_VERSION`](haptic_driver::link::PROTOCOL_VERSION)). The wire's own are
//! the frames, and the terms of the protocol that are not the driver's (see [`Downsample`],
//! [`Velocity`], [`StopReason`]).

use haptic_driver::energy::EnergySample;
use haptic_driver::link::{Bytes, Refusal};
use haptic_driver::scheme::{DownMessage, SchemeKind, UpMessage, VeOutput};
use haptic_driver::telemetry::TickSample;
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

/// Bytes of configuration one chunk carries (every chunk but the last is full).
pub const CONFIG_CHUNK: usize = 192;
/// One chunk of a configuration (see [`crate::config`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// The nonce of the hello it belongs to.
    pub nonce: u32,
    /// Where the chunk starts in the configuration, bytes (a multiple of [`CONFIG_CHUNK`]).
    pub offset: u16,
    /// The configuration's length, bytes (the hello's `config_len`).
    pub total: u16,
    /// The chunk's bytes.
    pub bytes: Bytes<CONFIG_CHUNK>,
}

/// What a frame says.
// A down frame holds the VE's whole `VeOutput` (its planar bodies inline, not sent): no
// allocator to box it in, and a frame is plain data.
#[allow(clippy::large_enum_variant)]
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
    /// Index 9: Opens a connection to a multi-axis VE (since protocol version 5).
    AxesHello(AxesHello),
    /// Index 10: A multi-axis message from the haptic half to the VE half.
    AxesUp(AxesUp),
    /// Index 11: A multi-axis message from the VE half to the haptic half.
    AxesDown(AxesDown),
}

/// Opens a connection. Sent by the side that connects (the haptic side to a VE server, the
/// host to a device), repeated until answered.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// A number the welcome or refusal echoes, so that an answer to an older hello is
    /// recognized.
    pub nonce: u32,
    /// The scheme.
    pub scheme: SchemeKind,
    /// Control period T, ns.
    pub period_ns: u64,
    /// Rate ratio `n = T_ve / T`.
    pub n: u32,
    /// Wave impedance b, N·m·s/rad.
    pub b: f64,
    /// Controller damper of the conventional scheme, N·m·s/rad.
    pub damping_nms_per_rad: f64,
    /// The parameters of `eba`, `pspm`, `tdpa` and the filter bank (since version 6).
    pub tuning: Tuning,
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

/// The parameters of the schemes beyond the paper's two (the wave impedance and the
/// conventional scheme's damper, in [`Hello`] itself): what the haptic halves of `eba`,
/// `pspm`, `tdpa` and `wave-filter-bank` run with. Each scheme reads its own; the others
/// carry them unread. On the wire, its fields in order.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tuning {
    /// The device's physical damping the energy bounds count on (`eba`, `pspm`), N·m·s/rad.
    pub device_damping_nms_per_rad: f64,
    /// The coupling spring of set-position modulation (`pspm`), N·m/rad.
    pub coupling_nm_per_rad: f64,
    /// The passivity controller's largest damping (`tdpa`), N·m·s/rad; infinite: no cap.
    pub max_pc_damping_nms_per_rad: f64,
    /// The filter bank's local spring, N·m/rad.
    pub local_stiffness_nm_per_rad: f64,
    /// The filter bank's local damper, N·m·s/rad.
    pub local_damping_nms_per_rad: f64,
}

impl Tuning {
    /// A scheme configuration's defaults ([`SchemeConfig::new`](haptic_driver::scheme::SchemeConfig::new)):
    /// no device damping, the coupling spring
    /// [`COUPLING_NM_PER_RAD`](haptic_driver::scheme::SchemeConfig::COUPLING_NM_PER_RAD), no cap,
    /// the local model [`LOCAL_MODEL`](haptic_driver::scheme::SchemeConfig::LOCAL_MODEL).
    pub const DEFAULT: Self = Self {
        device_damping_nms_per_rad: 0.0,
        coupling_nm_per_rad: haptic_driver::scheme::SchemeConfig::COUPLING_NM_PER_RAD,
        max_pc_damping_nms_per_rad: f64::INFINITY,
        local_stiffness_nm_per_rad: haptic_driver::scheme::SchemeConfig::LOCAL_MODEL.0,
        local_damping_nms_per_rad: haptic_driver::scheme::SchemeConfig::LOCAL_MODEL.1,
    };
}

/// The most axes a multi-axis conversation carries: a vector on the wire is this many
/// numbers, the first [`AxesHello::axes`] of them the port's, the rest 0.
pub const MAX_AXES: usize = 3;

/// A task-space (or joint-space) vector on the wire.
pub type AxesVector = [f64; MAX_AXES];

/// The moving bodies a multi-axis answer carries for the scene (a VE with more shows its
/// first ones).
pub const WIRE_BODIES: usize = 6;

/// A moving body of the VE's, for the scene: centre `x`, `y` (m), orientation (rad), half
/// width and half height (m), as the VE's `PlanarBody` holds them (`f32`, 4 bytes each).
pub type WireBody = [f32; 5];

/// Opens a connection to a multi-axis VE: the task-space wave scheme (or the per-joint one)
/// on an `axes`-dimensional port. Sent by the haptic side, repeated until answered, behind
/// the chunks of its configuration (for `haptic serve-ve`, the whole multi-axis scenario
/// file: what the VE renders, where, and how the port maps to it). A hello without a start
/// asks whether the VE would take it (a probe), as a one-axis hello without a position does.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxesHello {
    /// A number the welcome or refusal echoes.
    pub nonce: u32,
    /// The port's dimension, 1 to [`MAX_AXES`].
    pub axes: u8,
    /// Control period T, ns.
    pub period_ns: u64,
    /// Rate ratio `n = T_ve / T`.
    pub n: u32,
    /// The scenario's wave impedance b, the same along every direction, N·s/m (per joint, the
    /// task-space impedance the joints' one is made from at the start pose).
    pub b: f64,
    /// Where the VE's port starts (the haptic half's first measured port), or `None` (a
    /// probe).
    pub start: Option<AxesVector>,
    /// The receiver stops when no valid frame has arrived for this long, ms.
    pub timeout_ms: u32,
    /// The length of the VE's configuration sent ahead in [`Config`] chunks, bytes.
    pub config_len: u16,
    /// Its CRC-32 ([`crate::config::checksum`]; 0 when empty).
    pub config_crc: u32,
}

/// `u_r` on its way to a multi-axis VE, with what the VE needs to rebuild lost ones (the
/// driver's `UpAxes`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxesUp {
    /// The sender's control step.
    pub tick: u64,
    /// When it was sent, ns on the sender's clock (echoed by the answer).
    pub sent_ns: u64,
    /// The sample `u_r`.
    pub u: AxesVector,
    /// Its sequence number, from 0.
    pub seq: u64,
    /// The sum of every `u_r` sent so far, this one included.
    pub sum: AxesVector,
    /// The haptic side's port when it was sent.
    pub sent_at: AxesVector,
}

/// `v_r` from a multi-axis VE, with its account and its report of the update (the driver's
/// `Answer`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxesDown {
    /// The `sent_ns` of the up message it answers.
    pub echo_ns: u64,
    /// The sample `v_r`.
    pub v: AxesVector,
    /// `Σ |v_r|²` of every answer the VE emitted before this one, and of its grants.
    pub emitted_before: f64,
    /// The work into the environment's port over the update and its replays, J.
    pub work_j: f64,
    /// Whether every wave the VE returned was finite.
    pub finite: bool,
    /// How many of [`bodies`](Self::bodies) are the VE's.
    pub body_count: u8,
    /// The environment's moving bodies after the update (the first `body_count`).
    pub bodies: [WireBody; WIRE_BODIES],
}

/// A downsampling rule (see the driver's [`DownsampleRule`](haptic_driver::rate::DownsampleRule)).
///
/// The wire's own: the driver's rule lists its variants in another order, and the protocol's
/// indices do not follow the driver's declaration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Downsample {
    /// Index 0: The mean of the period's samples (passive).
    Mean,
    /// Index 1: The period's first sample (the paper's).
    First,
    /// Index 2: A low-pass at a quarter of the VE rate, sampled at the period's end (passive
    /// by its energy account; since protocol version 3).
    Lowpass,
}

/// A velocity estimator (see the driver's [`VelocityFilter`](haptic_driver::velocity::VelocityFilter)).
///
/// The wire's own: the driver's filter serializes (its TOML form) as an internally tagged
/// enum, which postcard cannot carry.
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

/// A message from the VE half.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Down {
    /// The `sent_ns` of the up message it answers.
    pub echo_ns: u64,
    /// The scheme's message.
    pub message: DownMessage,
    /// What the VE computed in the update (without its planar bodies and tuning: see
    /// [`VeOutput`]'s serialization).
    pub report: VeOutput,
}

/// Keeps a connection alive while no other frame is due.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Heartbeat {
    /// When it was sent, ns on the sender's clock.
    pub sent_ns: u64,
    /// The `sent_ns` of the last heartbeat received from the peer (0: none yet).
    pub echo_ns: u64,
}

/// One control step of a device: the driver's record of it, and how late it started.
///
/// On the wire as the sample's fields in order, then `lateness_ns` (postcard lays a nested
/// struct out as its fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// The step.
    pub sample: TickSample,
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
    pub energy: EnergySample,
    /// Steps whose torque was clamped (a device).
    pub saturated_ticks: u64,
    /// Telemetry frames the device could not send (its link was full).
    pub telemetry_dropped: u64,
}

/// How a run ended.
///
/// The wire's own: the protocol's statement of how a run ended, not the driver's
/// [`RunError`](haptic_driver::runner::RunError) (whose faults carry what only one side knows).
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
    /// Index 9: The device's safety layer tripped (the breach: a
    /// [`Trip`](haptic_driver::safety::Trip), by its variant index).
    Tripped {
        /// Step.
        tick: u64,
        /// What was breached, and by how much.
        trip: haptic_driver::safety::Trip,
    },
}
