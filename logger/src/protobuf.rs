//! Protobuf encoding of messages, and the schemas that describe it.
//!
//! Foxglove's channels (`/events`, `/tf`, `/scene`) are written with the `foxglove` crate's
//! prost types and carry its descriptors. The project's own channels (`/handle`, `/ve`,
//! `/wave`, `/energy`, `/timing`, and the multi-axis `/axes/joints`, `/axes/task`) are messages of the file `haptic.proto` of package `haptic`,
//! whose descriptor is built here from one table per message ([`MESSAGES`]); their wire format
//! is written directly, field by field, with no intermediate struct (the per-step channels
//! dominate a recording). Field names, order and meaning are those of the JSON encoding
//! (the types of [`crate::messages`]); field numbers count from 1 in that order; times are
//! `google.protobuf.Timestamp`; a value a JSON message leaves out when unknown (NaN) is a
//! proto3 `optional double`, absent when unknown. A test decodes every encoded message
//! through its own descriptor back to the JSON encoding's value.
//!
//! Unlike JSON, protobuf holds non-finite numbers: no message is ever left out.

use crate::axes::{JointsMessage, TaskMessage};
use crate::messages::{
    BodyMessage, EnergyMessage, FrameTransform, HandleMessage, Log, Quaternion, SceneUpdate, Time,
    TimingMessage, VeMessage, Vector3, WaveMessage,
};
use foxglove::messages as fg;
use prost::encoding::{encode_varint, encoded_len_varint};
use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet, OneofDescriptorProto,
};

/// A message that can encode itself as protobuf.
pub trait ProtobufMessage {
    /// Appends the message's protobuf encoding to `out`.
    fn encode_protobuf(&self, out: &mut Vec<u8>);
}

/// The kind of a field of the project's own messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldKind {
    /// `google.protobuf.Timestamp`.
    Timestamp,
    /// `double`, always written (NaN when not finite).
    Double,
    /// `optional double`, absent when unknown (NaN).
    OptionalDouble,
    /// `uint64`.
    Uint64,
    /// `bool`.
    Bool,
    /// `repeated haptic.Body`.
    Bodies,
    /// `repeated double` (packed): a vector, one entry per joint or direction.
    Doubles,
}

/// One message of `haptic.proto`: its name in the package and its fields, numbered from 1.
#[derive(Clone, Copy, Debug)]
pub struct MessageTable {
    /// Name in package `haptic`.
    pub name: &'static str,
    /// Field names and kinds, in field-number order.
    pub fields: &'static [(&'static str, FieldKind)],
}

use FieldKind::{Bodies, Bool, Double, Doubles, OptionalDouble, Timestamp, Uint64};

/// `haptic.Handle` ([`HandleMessage`]).
pub const HANDLE: MessageTable = MessageTable {
    name: "Handle",
    fields: &[
        ("timestamp", Timestamp),
        ("angle_rad", Double),
        ("velocity_rad_s", Double),
        ("torque_nm", Double),
        ("saturated", Bool),
        ("true_angle_rad", OptionalDouble),
        ("true_velocity_rad_s", OptionalDouble),
        ("hand_torque_nm", OptionalDouble),
    ],
};
/// `haptic.Ve` ([`VeMessage`]).
pub const VE: MessageTable = MessageTable {
    name: "Ve",
    fields: &[
        ("timestamp", Timestamp),
        ("tick", Uint64),
        ("position_rad", Double),
        ("velocity_rad_s", Double),
        ("force_nm", Double),
        ("penetration_rad", Double),
        ("drift_rad", Double),
        ("stored_j", OptionalDouble),
        ("stored_before_j", OptionalDouble),
        ("tank_j", OptionalDouble),
        ("correction_rad", OptionalDouble),
        ("surface_rad", OptionalDouble),
        ("body_rad", OptionalDouble),
        ("body_velocity_rad_s", OptionalDouble),
        ("bodies", Bodies),
    ],
};
/// `haptic.Body` ([`BodyMessage`]).
pub const BODY: MessageTable = MessageTable {
    name: "Body",
    fields: &[
        ("x_m", Double),
        ("y_m", Double),
        ("angle_rad", Double),
        ("half_width_m", Double),
        ("half_height_m", Double),
    ],
};
/// `haptic.Wave` ([`WaveMessage`]).
pub const WAVE: MessageTable = MessageTable {
    name: "Wave",
    fields: &[("timestamp", Timestamp), ("u_l", Double), ("v_l", Double), ("u_r", Double), ("v_r", Double)],
};
/// `haptic.Energy` ([`EnergyMessage`]).
pub const ENERGY: MessageTable = MessageTable {
    name: "Energy",
    fields: &[
        ("timestamp", Timestamp),
        ("device_j", Double),
        ("device_estimate_j", OptionalDouble),
        ("device_true_j", OptionalDouble),
        ("ve_j", Double),
        ("transform_j", Double),
        ("hold_j", Double),
        ("passivity_margin_j", Double),
        ("tdpa_observer_j", OptionalDouble),
        ("tdpa_damping_nms_per_rad", OptionalDouble),
        ("eba_consumable_j", OptionalDouble),
        ("eba_predicted_j", OptionalDouble),
        ("pspm_reservoir_j", OptionalDouble),
        ("pspm_set_position_rad", OptionalDouble),
        ("bank_local_stored_j", OptionalDouble),
        ("bank_engaged", OptionalDouble),
        ("model_reservoir_j", OptionalDouble),
        ("model_shortfall_rad", OptionalDouble),
    ],
};
/// `haptic.Timing` ([`TimingMessage`]).
pub const TIMING: MessageTable = MessageTable {
    name: "Timing",
    fields: &[
        ("timestamp", Timestamp),
        ("lateness_us", Double),
        ("period_error_us", Double),
        ("sink_queue", Uint64),
    ],
};

/// `haptic.Joints` ([`JointsMessage`]).
pub const JOINTS: MessageTable = MessageTable {
    name: "Joints",
    fields: &[
        ("timestamp", Timestamp),
        ("angle_rad", Doubles),
        ("torque_nm", Doubles),
        ("saturated", Bool),
        ("true_angle_rad", Doubles),
        ("true_velocity_rad_s", Doubles),
        ("hand_torque_nm", Doubles),
        ("device_j", Doubles),
        ("device_true_j", Doubles),
    ],
};
/// `haptic.Task` ([`TaskMessage`]).
pub const TASK: MessageTable = MessageTable {
    name: "Task",
    fields: &[
        ("timestamp", Timestamp),
        ("position_m", Doubles),
        ("velocity_m_s", Doubles),
        ("force_n", Doubles),
        ("u_l", Doubles),
        ("v_l", Doubles),
        ("manipulability", Double),
        ("u_r", Doubles),
        ("v_r", Doubles),
    ],
};

/// Every message of `haptic.proto`.
pub const MESSAGES: [MessageTable; 8] = [HANDLE, VE, BODY, WAVE, ENERGY, TIMING, JOINTS, TASK];

const TIMESTAMP_FILE: &str = "google/protobuf/timestamp.proto";

/// The descriptor of `haptic.proto`, built from [`MESSAGES`].
#[must_use]
pub fn haptic_file() -> FileDescriptorProto {
    FileDescriptorProto {
        name: Some("haptic.proto".into()),
        package: Some("haptic".into()),
        dependency: vec![TIMESTAMP_FILE.into()],
        message_type: MESSAGES.iter().map(message_descriptor).collect(),
        syntax: Some("proto3".into()),
        ..FileDescriptorProto::default()
    }
}

fn message_descriptor(table: &MessageTable) -> DescriptorProto {
    let mut oneof_decl = Vec::new();
    let field = table
        .fields
        .iter()
        .zip(1..)
        .map(|(&(name, kind), number)| {
            let (kind_type, type_name) = match kind {
                Timestamp => (Type::Message, Some(".google.protobuf.Timestamp".into())),
                Double | OptionalDouble | Doubles => (Type::Double, None),
                Uint64 => (Type::Uint64, None),
                Bool => (Type::Bool, None),
                Bodies => (Type::Message, Some(".haptic.Body".into())),
            };
            // proto3 `optional`: a synthetic one-field oneof, named after the field
            let oneof_index = (kind == OptionalDouble).then(|| {
                oneof_decl.push(OneofDescriptorProto { name: Some(format!("_{name}")), options: None });
                oneof_decl.len() as i32 - 1
            });
            FieldDescriptorProto {
                name: Some(name.into()),
                number: Some(number),
                label: Some(
                    if matches!(kind, Bodies | Doubles) { Label::Repeated } else { Label::Optional } as i32
                ),
                r#type: Some(kind_type as i32),
                type_name,
                json_name: Some(name.into()),
                oneof_index,
                proto3_optional: oneof_index.map(|_| true),
                ..FieldDescriptorProto::default()
            }
        })
        .collect();
    DescriptorProto { name: Some(table.name.into()), field, oneof_decl, ..DescriptorProto::default() }
}

/// The schema data of a project channel: the `FileDescriptorSet` of `haptic.proto` and its
/// dependency, as MCAP's `protobuf` schema encoding wants it.
#[must_use]
pub fn haptic_schema() -> Vec<u8> {
    let timestamp = foxglove_schema::<fg::Log>()
        .and_then(|bytes| FileDescriptorSet::decode(bytes.as_slice()).ok())
        .and_then(|set| set.file.into_iter().find(|f| f.name.as_deref() == Some(TIMESTAMP_FILE)))
        .unwrap_or_else(|| unreachable!("foxglove.Log's descriptor set holds {TIMESTAMP_FILE}"));
    FileDescriptorSet { file: vec![timestamp, haptic_file()] }.encode_to_vec()
}

/// The schema data (a `FileDescriptorSet`) the `foxglove` crate ships for `T`.
fn foxglove_schema<T: foxglove::Encode>() -> Option<Vec<u8>> {
    T::get_schema().map(|schema| schema.data.into_owned())
}

/// The schema data of `foxglove.Log`.
#[must_use]
pub fn log_schema() -> Vec<u8> {
    foxglove_schema::<fg::Log>().unwrap_or_default()
}

/// The schema data of `foxglove.FrameTransform`.
#[must_use]
pub fn frame_transform_schema() -> Vec<u8> {
    foxglove_schema::<fg::FrameTransform>().unwrap_or_default()
}

/// The schema data of `foxglove.SceneUpdate`.
#[must_use]
pub fn scene_update_schema() -> Vec<u8> {
    foxglove_schema::<fg::SceneUpdate>().unwrap_or_default()
}

/// The wire format, field by field.
mod wire {
    use super::{encode_varint, encoded_len_varint, Time};

    const VARINT: u32 = 0;
    const FIXED64: u32 = 1;
    const LENGTH_DELIMITED: u32 = 2;

    fn key(out: &mut Vec<u8>, field: u32, wire_type: u32) {
        encode_varint(u64::from(field << 3 | wire_type), out);
    }

    pub(super) fn double(out: &mut Vec<u8>, field: u32, value: f64) {
        key(out, field, FIXED64);
        out.extend_from_slice(&value.to_le_bytes());
    }

    /// An `optional double`: absent when unknown (NaN).
    pub(super) fn known(out: &mut Vec<u8>, field: u32, value: f64) {
        if !value.is_nan() {
            double(out, field, value);
        }
    }

    /// A packed `repeated double`: absent when empty.
    pub(super) fn doubles(out: &mut Vec<u8>, field: u32, values: &[f64]) {
        if values.is_empty() {
            return;
        }
        key(out, field, LENGTH_DELIMITED);
        encode_varint(8 * values.len() as u64, out);
        for value in values {
            out.extend_from_slice(&value.to_le_bytes());
        }
    }

    pub(super) fn uint64(out: &mut Vec<u8>, field: u32, value: u64) {
        key(out, field, VARINT);
        encode_varint(value, out);
    }

    pub(super) fn boolean(out: &mut Vec<u8>, field: u32, value: bool) {
        key(out, field, VARINT);
        out.push(u8::from(value));
    }

    /// A `google.protobuf.Timestamp` (`seconds` 1, `nanos` 2).
    pub(super) fn timestamp(out: &mut Vec<u8>, field: u32, time: Time) {
        let (sec, nsec) = (u64::from(time.sec), u64::from(time.nsec));
        key(out, field, LENGTH_DELIMITED);
        encode_varint((2 + encoded_len_varint(sec) + encoded_len_varint(nsec)) as u64, out);
        uint64(out, 1, sec);
        uint64(out, 2, nsec);
    }

    /// A nested message of `length` bytes, written by `body`.
    pub(super) fn nested(out: &mut Vec<u8>, field: u32, length: usize, body: impl FnOnce(&mut Vec<u8>)) {
        key(out, field, LENGTH_DELIMITED);
        encode_varint(length as u64, out);
        body(out);
    }
}

impl ProtobufMessage for HandleMessage {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::timestamp(out, 1, self.timestamp);
        wire::double(out, 2, self.angle_rad);
        wire::double(out, 3, self.velocity_rad_s);
        wire::double(out, 4, self.torque_nm);
        wire::boolean(out, 5, self.saturated);
        wire::known(out, 6, self.true_angle_rad);
        wire::known(out, 7, self.true_velocity_rad_s);
        wire::known(out, 8, self.hand_torque_nm);
    }
}

impl ProtobufMessage for WaveMessage {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::timestamp(out, 1, self.timestamp);
        wire::double(out, 2, self.u_l);
        wire::double(out, 3, self.v_l);
        wire::double(out, 4, self.u_r);
        wire::double(out, 5, self.v_r);
    }
}

impl ProtobufMessage for EnergyMessage {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::timestamp(out, 1, self.timestamp);
        wire::double(out, 2, self.device_j);
        wire::known(out, 3, self.device_estimate_j);
        wire::known(out, 4, self.device_true_j);
        wire::double(out, 5, self.ve_j);
        wire::double(out, 6, self.transform_j);
        wire::double(out, 7, self.hold_j);
        wire::double(out, 8, self.passivity_margin_j);
        wire::known(out, 9, self.tdpa_observer_j);
        wire::known(out, 10, self.tdpa_damping_nms_per_rad);
        wire::known(out, 11, self.eba_consumable_j);
        wire::known(out, 12, self.eba_predicted_j);
        wire::known(out, 13, self.pspm_reservoir_j);
        wire::known(out, 14, self.pspm_set_position_rad);
        wire::known(out, 15, self.bank_local_stored_j);
        wire::known(out, 16, self.bank_engaged);
        wire::known(out, 17, self.model_reservoir_j);
        wire::known(out, 18, self.model_shortfall_rad);
    }
}

impl ProtobufMessage for JointsMessage<'_> {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::timestamp(out, 1, self.timestamp);
        wire::doubles(out, 2, self.angle_rad);
        wire::doubles(out, 3, self.torque_nm);
        wire::boolean(out, 4, self.saturated);
        wire::doubles(out, 5, self.true_angle_rad);
        wire::doubles(out, 6, self.true_velocity_rad_s);
        wire::doubles(out, 7, self.hand_torque_nm);
        wire::doubles(out, 8, self.device_j);
        wire::doubles(out, 9, self.device_true_j);
    }
}

impl ProtobufMessage for TaskMessage<'_> {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::timestamp(out, 1, self.timestamp);
        wire::doubles(out, 2, self.position_m);
        wire::doubles(out, 3, self.velocity_m_s);
        wire::doubles(out, 4, self.force_n);
        wire::doubles(out, 5, self.u_l);
        wire::doubles(out, 6, self.v_l);
        wire::double(out, 7, self.manipulability);
        wire::doubles(out, 8, self.u_r);
        wire::doubles(out, 9, self.v_r);
    }
}

impl ProtobufMessage for TimingMessage {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::timestamp(out, 1, self.timestamp);
        wire::double(out, 2, self.lateness_us);
        wire::double(out, 3, self.period_error_us);
        wire::uint64(out, 4, self.sink_queue);
    }
}

/// Bytes of an encoded [`BodyMessage`]: five doubles, each a one-byte key and eight bytes.
const BODY_BYTES: usize = 5 * 9;

impl ProtobufMessage for BodyMessage {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::double(out, 1, self.x_m);
        wire::double(out, 2, self.y_m);
        wire::double(out, 3, self.angle_rad);
        wire::double(out, 4, self.half_width_m);
        wire::double(out, 5, self.half_height_m);
    }
}

impl ProtobufMessage for VeMessage {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        wire::timestamp(out, 1, self.timestamp);
        wire::uint64(out, 2, self.tick);
        wire::double(out, 3, self.position_rad);
        wire::double(out, 4, self.velocity_rad_s);
        wire::double(out, 5, self.force_nm);
        wire::double(out, 6, self.penetration_rad);
        wire::double(out, 7, self.drift_rad);
        wire::known(out, 8, self.stored_j);
        wire::known(out, 9, self.stored_before_j);
        wire::known(out, 10, self.tank_j);
        wire::known(out, 11, self.correction_rad);
        wire::known(out, 12, self.surface_rad);
        wire::known(out, 13, self.body_rad);
        wire::known(out, 14, self.body_velocity_rad_s);
        for body in &self.bodies {
            wire::nested(out, 15, BODY_BYTES, |out| body.encode_protobuf(out));
        }
    }
}

fn timestamp(time: Time) -> Option<fg::Timestamp> {
    Some(fg::Timestamp::new(time.sec, time.nsec))
}

fn vector3(v: Vector3) -> Option<fg::Vector3> {
    Some(fg::Vector3 { x: v.x, y: v.y, z: v.z })
}

fn quaternion(q: Quaternion) -> Option<fg::Quaternion> {
    Some(fg::Quaternion { x: q.x, y: q.y, z: q.z, w: q.w })
}

impl ProtobufMessage for Log {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        fg::Log {
            timestamp: timestamp(self.timestamp),
            level: i32::from(self.level),
            message: self.message.clone(),
            name: self.name.clone(),
            file: self.file.clone(),
            line: self.line,
        }
        .encode_raw(out);
    }
}

impl ProtobufMessage for FrameTransform {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        fg::FrameTransform {
            timestamp: timestamp(self.timestamp),
            parent_frame_id: self.parent_frame_id.clone(),
            child_frame_id: self.child_frame_id.clone(),
            translation: vector3(self.translation),
            rotation: quaternion(self.rotation),
        }
        .encode_raw(out);
    }
}

/// A cube's or sphere's pose, size and colour as Foxglove's messages hold them.
fn primitive(
    c: &crate::messages::CubePrimitive,
) -> (Option<fg::Pose>, Option<fg::Vector3>, Option<fg::Color>) {
    let pose = fg::Pose { position: vector3(c.pose.position), orientation: quaternion(c.pose.orientation) };
    (Some(pose), vector3(c.size), Some(fg::Color { r: c.color.r, g: c.color.g, b: c.color.b, a: c.color.a }))
}

impl ProtobufMessage for SceneUpdate {
    fn encode_protobuf(&self, out: &mut Vec<u8>) {
        let deletions = self
            .deletions
            .iter()
            .map(|d| fg::SceneEntityDeletion {
                timestamp: timestamp(d.timestamp),
                r#type: i32::from(d.kind),
                id: d.id.clone(),
            })
            .collect();
        // the primitive kinds a recording never uses (`Unused`) are always empty
        let entities = self
            .entities
            .iter()
            .map(|e| fg::SceneEntity {
                timestamp: timestamp(e.timestamp),
                frame_id: e.frame_id.clone(),
                id: e.id.clone(),
                lifetime: Some(fg::Duration::new(e.lifetime.sec, e.lifetime.nsec)),
                frame_locked: e.frame_locked,
                metadata: e
                    .metadata
                    .iter()
                    .map(|kv| fg::KeyValuePair { key: kv.key.clone(), value: kv.value.clone() })
                    .collect(),
                arrows: e
                    .arrows
                    .iter()
                    .map(|a| fg::ArrowPrimitive {
                        pose: Some(fg::Pose {
                            position: vector3(a.pose.position),
                            orientation: quaternion(a.pose.orientation),
                        }),
                        shaft_length: a.shaft_length,
                        shaft_diameter: a.shaft_diameter,
                        head_length: a.head_length,
                        head_diameter: a.head_diameter,
                        color: Some(fg::Color { r: a.color.r, g: a.color.g, b: a.color.b, a: a.color.a }),
                    })
                    .collect(),
                cubes: e
                    .cubes
                    .iter()
                    .map(|c| {
                        let (pose, size, color) = primitive(c);
                        fg::CubePrimitive { pose, size, color }
                    })
                    .collect(),
                spheres: e
                    .spheres
                    .iter()
                    .map(|c| {
                        let (pose, size, color) = primitive(c);
                        fg::SpherePrimitive { pose, size, color }
                    })
                    .collect(),
                ..fg::SceneEntity::default()
            })
            .collect();
        fg::SceneUpdate { deletions, entities }.encode_raw(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channels;
    use crate::messages::{Duration, KeyValuePair, SceneEntityDeletion};
    use crate::options::Encoding;
    use crate::protobuf_read::ProtobufDecoder;
    use proptest::prelude::*;
    use serde::Serialize;

    /// `message` encoded as protobuf and decoded through the descriptors of `channel`.
    fn through_descriptor<T: ProtobufMessage>(
        channel: channels::ChannelSpec,
        message: &T,
    ) -> serde_json::Value {
        let decoder = ProtobufDecoder::new(channel.schema_name, &channel.schema_data(Encoding::Protobuf))
            .unwrap_or_else(|e| panic!("{}: {e}", channel.topic));
        let mut out = Vec::new();
        message.encode_protobuf(&mut out);
        decoder.decode(&out).unwrap_or_else(|e| panic!("{}: {e}", channel.topic))
    }

    fn json<T: Serialize>(message: &T) -> serde_json::Value {
        serde_json::to_value(message).unwrap()
    }

    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![-1e3..1e3_f64, prop::num::f64::NORMAL, Just(0.0), Just(-0.0), Just(f64::NAN)]
    }

    fn time() -> impl Strategy<Value = Time> {
        (any::<u32>(), 0..1_000_000_000_u32).prop_map(|(sec, nsec)| Time { sec, nsec })
    }

    proptest! {
        #[test]
        fn per_step_messages_decode_to_their_json_value(t in time(), a in value(), b in value(), c in value(), d in value(), e in value(), f in value(), saturated in any::<bool>(), n in any::<u64>(), scheme in crate::messages::testing::scheme_state(value)) {
            let handle = HandleMessage {
                timestamp: t, angle_rad: a, velocity_rad_s: b, torque_nm: c, saturated,
                true_angle_rad: d, true_velocity_rad_s: e, hand_torque_nm: f,
            };
            prop_assert_eq!(through_descriptor(channels::HANDLE, &handle), json(&handle));
            let wave = WaveMessage { timestamp: t, u_l: a, v_l: b, u_r: c, v_r: d };
            prop_assert_eq!(through_descriptor(channels::WAVE, &wave), json(&wave));
            let energy = EnergyMessage {
                timestamp: t, device_j: a, device_estimate_j: b, device_true_j: c, ve_j: d,
                transform_j: e, hold_j: f, passivity_margin_j: a,
                ..EnergyMessage::default()
            }.with_scheme(scheme);
            prop_assert_eq!(through_descriptor(channels::ENERGY, &energy), json(&energy));
            let timing = TimingMessage { timestamp: t, lateness_us: a, period_error_us: b, sink_queue: n };
            prop_assert_eq!(through_descriptor(channels::TIMING, &timing), json(&timing));
        }

        #[test]
        fn ve_messages_decode_to_their_json_value(t in time(), x in prop::collection::vec(value(), 12), tick in any::<u64>(), bodies in 1..4_usize) {
            let body = |k: usize| BodyMessage { x_m: x[k], y_m: x[k + 1], angle_rad: x[k + 2], half_width_m: x[k + 3], half_height_m: x[k + 4] };
            let ve = VeMessage {
                timestamp: t, tick, position_rad: x[0], velocity_rad_s: x[1], force_nm: x[2],
                penetration_rad: x[3], drift_rad: x[4], stored_j: x[5], stored_before_j: x[6],
                tank_j: x[7], correction_rad: x[8], surface_rad: x[9], body_rad: x[10],
                body_velocity_rad_s: x[11], bodies: (0..bodies).map(body).collect(),
            };
            prop_assert_eq!(through_descriptor(channels::VE, &ve), json(&ve));
        }

        #[test]
        fn multi_axis_messages_decode_to_their_json_value(t in time(), x in prop::collection::vec(value(), 3), y in prop::collection::vec(value(), 2), truth in any::<bool>(), saturated in any::<bool>(), m in value()) {
            let known = |v: &[f64]| if truth { v.to_vec() } else { Vec::new() };
            let (true_angle, true_j) = (known(&x), known(&y));
            let joints = JointsMessage {
                timestamp: t, angle_rad: &x, torque_nm: &y, saturated, true_angle_rad: &true_angle,
                true_velocity_rad_s: &true_angle, hand_torque_nm: &true_angle, device_j: &x, device_true_j: &true_j,
            };
            let mut expected = json(&joints);
            // an empty vector is left out of JSON and absent from the wire, which reads as []
            for name in ["true_angle_rad", "true_velocity_rad_s", "hand_torque_nm", "device_true_j"] {
                expected.as_object_mut().unwrap().entry(name).or_insert_with(|| serde_json::json!([]));
            }
            prop_assert_eq!(through_descriptor(crate::axes::JOINTS, &joints), expected);
            let task = TaskMessage { timestamp: t, position_m: &x, velocity_m_s: &y, force_n: &x, u_l: &y, v_l: &x, u_r: &x, v_r: &y, manipulability: m };
            prop_assert_eq!(through_descriptor(crate::axes::TASK, &task), json(&task));
        }
    }

    #[test]
    fn foxglove_messages_decode_to_their_json_value() {
        let t = Time { sec: 1_700_000_000, nsec: 123 };
        let log = Log {
            timestamp: t,
            level: crate::messages::level::WARNING,
            message: "contact: \"wall\"".into(),
            name: "haptic".into(),
            file: String::new(),
            line: 7,
        };
        assert_eq!(through_descriptor(channels::EVENTS, &log), json(&log));
        let transform = FrameTransform {
            timestamp: t,
            parent_frame_id: "world".into(),
            child_frame_id: "handle".into(),
            translation: Vector3 { x: 0.5, y: -1.0, z: 0.0 },
            rotation: Quaternion::about_z(0.3),
        };
        assert_eq!(through_descriptor(channels::TF, &transform), json(&transform));
        let state = haptic_ve::EnvironmentState {
            surface_rad: Some(0.2),
            body_rad: Some(0.4),
            body_velocity_rad_s: Some(-0.1),
        };
        let body = haptic_ve::PlanarBody {
            x_m: 0.1,
            y_m: 0.2,
            angle_rad: 0.3,
            half_width_m: 0.02,
            half_height_m: 0.03,
        };
        let mut scene = crate::scene::scene(t, &state, &[body], &[0.1, 0.7], true);
        scene.entities[0].lifetime = Duration { sec: 2, nsec: 5 };
        scene.entities[0].metadata.push(KeyValuePair { key: "k".into(), value: "v".into() });
        scene.deletions.push(SceneEntityDeletion { timestamp: t, kind: 1, id: "old".into() });
        assert!(scene.entities.iter().map(|e| e.cubes.len()).sum::<usize>() >= 4);
        assert_eq!(through_descriptor(channels::SCENE, &scene), json(&scene));
    }

    #[test]
    fn the_project_schema_is_one_file_with_its_dependency_and_proto3_optionals() {
        let set = FileDescriptorSet::decode(haptic_schema().as_slice()).unwrap();
        let names: Vec<_> = set.file.iter().map(|f| f.name()).collect();
        assert_eq!(names, [TIMESTAMP_FILE, "haptic.proto"]);
        let handle = &set.file[1].message_type[0];
        assert_eq!(handle.name(), "Handle");
        let optional: Vec<_> =
            handle.field.iter().filter(|f| f.proto3_optional()).map(|f| f.name()).collect();
        assert_eq!(optional, ["true_angle_rad", "true_velocity_rad_s", "hand_torque_nm"]);
        let oneofs: Vec<_> = handle.oneof_decl.iter().map(|o| o.name()).collect();
        assert_eq!(oneofs, ["_true_angle_rad", "_true_velocity_rad_s", "_hand_torque_nm"]);
    }

    #[test]
    fn a_non_finite_required_number_is_kept_and_reads_back_as_nan() {
        let wave =
            WaveMessage { timestamp: Time::default(), u_l: f64::INFINITY, v_l: f64::NAN, u_r: 0.0, v_r: 1.0 };
        let value = through_descriptor(channels::WAVE, &wave);
        assert!(value["u_l"].is_null() && value["v_l"].is_null());
        let back: WaveMessage = serde_json::from_value(value).unwrap();
        assert!(back.u_l.is_nan() && back.v_l.is_nan() && back.v_r == 1.0);
    }

    #[test]
    fn an_unknown_value_is_absent_from_the_wire() {
        let handle = |truth: f64| HandleMessage {
            timestamp: Time::default(),
            angle_rad: 0.0,
            velocity_rad_s: 0.0,
            torque_nm: 0.0,
            saturated: false,
            true_angle_rad: truth,
            true_velocity_rad_s: truth,
            hand_torque_nm: truth,
        };
        let (mut known, mut unknown) = (Vec::new(), Vec::new());
        handle(1.0).encode_protobuf(&mut known);
        handle(f64::NAN).encode_protobuf(&mut unknown);
        assert_eq!(known.len() - unknown.len(), 3 * 9);
    }
}
