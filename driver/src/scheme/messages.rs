//! The schemes' messages as they cross a wire: one enum per direction, whatever the scheme
//! (each scheme's own messages convert with [`Message`](super::Message)). A frame of
//! `haptic-wire` carries them as they are (postcard: a varint variant index, then the fields
//! in order).

use serde::{Deserialize, Serialize};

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
    /// Index 2: Model-mediated scheme: the VE's contact as a surface with a spring and a
    /// damper, rendered at the haptic rate.
    Model {
        /// The surface's angle, rad.
        surface_rad: f64,
        /// Its spring, N·m/rad.
        stiffness_nm_per_rad: f64,
        /// Its damper, N·m·s/rad.
        damping_nms_per_rad: f64,
    },
}
