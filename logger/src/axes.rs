//! Recordings of the multi-axis runs (`haptic run --device pantograph|cartesian`): the
//! task-space wave scheme's every control step, in JSON.
//!
//! Channels ([`CHANNELS`]):
//! * `/axes/joints` (`haptic.Joints`): per joint, the measured angle, the commanded torque and,
//!   on a simulated device, the true angle, velocity and the hand's torque;
//! * `/axes/task` (`haptic.Task`): the end effector's position, estimated velocity and the
//!   controller's force in task space, the outgoing wave `u_l` and the held `v_l`, the
//!   manipulability;
//! * `/energy` (`haptic.Energy`, as in a one-axis recording): the ledger's totals over the
//!   joints.
//!
//! Vectors are JSON arrays, one entry per joint or task-space direction (Foxglove plots
//! `/axes/task.position_m[0]`). The writer is synchronous (a virtual-time run waits for it;
//! nothing is dropped). The protobuf encoding has no multi-axis messages yet.

use crate::channels::{self, ChannelSpec};
use crate::encoder::energy_message;
use crate::json::JsonMessage;
use crate::messages::Time;
use crate::options::{Encoding, LogError, RecordingOptions, WriteStats};
use crate::output::ChannelWriter;
use crate::schema::schema_bytes;
use haptic_driver::axes::AxesTick;
use schemars::JsonSchema;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

/// `/axes/joints`: the device's joints every control step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, JsonSchema)]
pub struct JointsMessage<'a> {
    /// Control step time.
    pub timestamp: Time,
    /// Measured (encoder) angle per joint, rad.
    pub angle_rad: &'a [f64],
    /// Torque commanded per joint after saturation, N·m.
    pub torque_nm: &'a [f64],
    /// Whether any joint's torque was clamped at its motor's limit.
    pub saturated: bool,
    /// True angle per joint, rad (simulated devices only; absent otherwise).
    #[serde(default, skip_serializing_if = "<[f64]>::is_empty")]
    pub true_angle_rad: &'a [f64],
    /// True angular velocity per joint, rad/s (simulated devices only).
    #[serde(default, skip_serializing_if = "<[f64]>::is_empty")]
    pub true_velocity_rad_s: &'a [f64],
    /// Torque the hand applies per joint, N·m (simulated devices only).
    #[serde(default, skip_serializing_if = "<[f64]>::is_empty")]
    pub hand_torque_nm: &'a [f64],
}

/// `/axes/task`: the end effector in task space every control step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, JsonSchema)]
pub struct TaskMessage<'a> {
    /// Control step time.
    pub timestamp: Time,
    /// Position from the measured angles, m.
    pub position_m: &'a [f64],
    /// Estimated velocity `J·q̇`, m/s.
    pub velocity_m_s: &'a [f64],
    /// The controller's task-space force (the port's reaction), N.
    pub force_n: &'a [f64],
    /// The outgoing wave `u_l`, √W.
    pub u_l: &'a [f64],
    /// The held incoming wave `v_l`, √W.
    pub v_l: &'a [f64],
    /// The manipulability at the measured angles.
    pub manipulability: f64,
}

impl JsonMessage for JointsMessage<'_> {}
impl JsonMessage for TaskMessage<'_> {}

/// `/axes/joints`.
pub const JOINTS: ChannelSpec = ChannelSpec {
    topic: "/axes/joints",
    schema_name: "haptic.Joints",
    schema: || schema_bytes::<JointsMessage<'static>>("haptic.Joints"),
    protobuf_schema: Vec::new,
};
/// `/axes/task`.
pub const TASK: ChannelSpec = ChannelSpec {
    topic: "/axes/task",
    schema_name: "haptic.Task",
    schema: || schema_bytes::<TaskMessage<'static>>("haptic.Task"),
    protobuf_schema: Vec::new,
};

/// The channels of a multi-axis recording, in the order they are created.
pub static CHANNELS: [ChannelSpec; 3] = [JOINTS, TASK, channels::ENERGY];

/// A multi-axis recording being written.
pub struct AxesRecording {
    out: ChannelWriter<File>,
    path: PathBuf,
    period_ns: u64,
    /// The device energy's lowest and last values so far, J (the ledger's `Σ f·Δθ`).
    device_j: (f64, f64),
    /// The first error met; nothing more is written after it.
    error: Option<LogError>,
}

impl AxesRecording {
    /// Creates the file at `path` for a run of control period `period_ns` started at
    /// `start_epoch_ns` (log times are that plus the run's time), its `parameters` as the
    /// metadata record `run`.
    ///
    /// # Errors
    /// [`LogError`] if the file cannot be created or its header written.
    pub fn create(
        path: &Path,
        start_epoch_ns: u64,
        period_ns: u64,
        parameters: BTreeMap<String, String>,
    ) -> Result<Self, LogError> {
        let file = File::create(path)
            .map_err(|source| LogError::Create { path: path.display().to_string(), source })?;
        let options = RecordingOptions { encoding: Encoding::Json, ..RecordingOptions::default() };
        let out = ChannelWriter::with_channels(file, start_epoch_ns, &options, &CHANNELS, |writer| {
            writer.write_metadata(&mcap::records::Metadata { name: "run".into(), metadata: parameters })
        })?;
        Ok(Self { out, path: path.to_path_buf(), period_ns, device_j: (0.0, 0.0), error: None })
    }

    /// Records one control step (after an error, nothing: [`finish`](Self::finish) reports
    /// it).
    pub fn record<const J: usize, const T: usize>(&mut self, tick: &AxesTick<J, T>) {
        if self.error.is_some() {
            return;
        }
        let time_ns = tick.tick.saturating_mul(self.period_ns);
        let timestamp = self.out.stamp(time_ns);
        let truth = tick.truth.as_ref();
        let joints = JointsMessage {
            timestamp,
            angle_rad: &tick.angles_rad,
            torque_nm: &tick.torque_nm,
            saturated: tick.saturated,
            true_angle_rad: truth.map_or(&[][..], |t| &t.angle_rad[..]),
            true_velocity_rad_s: truth.map_or(&[][..], |t| &t.velocity_rad_s[..]),
            hand_torque_nm: truth.map_or(&[][..], |t| &t.hand_torque_nm[..]),
        };
        let task = TaskMessage {
            timestamp,
            position_m: tick.position_m.as_slice(),
            velocity_m_s: tick.velocity_m_s.as_slice(),
            force_n: tick.force_n.as_slice(),
            u_l: tick.wave.0.as_slice(),
            v_l: tick.wave.1.as_slice(),
            manipulability: tick.manipulability,
        };
        let energy = energy_message(timestamp, &tick.energy);
        self.device_j = (self.device_j.0.min(tick.energy.device_j), tick.energy.device_j);
        let written = self
            .out
            .write_json(0, time_ns, &joints)
            .and_then(|()| self.out.write_json(1, time_ns, &task))
            .and_then(|()| self.out.write_json(2, time_ns, &energy));
        self.error = written.err();
    }

    /// Finalizes the file, with the metadata record `summary`: `summary`'s entries and the
    /// recorded device energy's lowest and last values (`device_energy_min_j`,
    /// `device_energy_final_j`, J), which `haptic inspect`'s audit recomputes from
    /// `/axes/joints`.
    ///
    /// # Errors
    /// The first [`LogError`] met while recording, or one finishing the file.
    pub fn finish(mut self, mut summary: BTreeMap<String, String>) -> Result<WriteStats, LogError> {
        if let Some(error) = self.error.take() {
            return Err(error);
        }
        summary.insert("device_energy_min_j".into(), self.device_j.0.to_string());
        summary.insert("device_energy_final_j".into(), self.device_j.1.to_string());
        self.out
            .mcap()
            .write_metadata(&mcap::records::Metadata { name: "summary".into(), metadata: summary })?;
        let messages = self.out.finish()?;
        Ok(WriteStats { path: self.path, messages, dropped: 0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::check_foxglove_rules;

    #[test]
    fn the_multi_axis_schemas_follow_foxglove_rules() {
        for channel in &CHANNELS {
            let schema: serde_json::Value = serde_json::from_slice(&(channel.schema)()).unwrap();
            check_foxglove_rules(&schema).unwrap_or_else(|e| panic!("{}: {e}", channel.topic));
            assert_eq!(schema["title"], channel.schema_name);
        }
        let joints: serde_json::Value = serde_json::from_slice(&(JOINTS.schema)()).unwrap();
        assert_eq!(joints["properties"]["angle_rad"]["type"], "array");
        assert_eq!(joints["properties"]["angle_rad"]["items"]["type"], "number");
        let required = joints["required"].as_array().unwrap();
        assert!(!required.contains(&"true_angle_rad".into()), "{joints}");
    }
}
