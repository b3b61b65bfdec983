//! JSON encoding of messages: `serde_json` for most, a direct writer for the three channels
//! written every control step (`/handle`, `/wave`, `/energy`), which dominate a recording.
//!
//! The direct writer produces the same bytes as `serde_json` (a test checks it on random
//! messages), so the schemas derived from the types still describe it exactly; it skips
//! serde's per-field machinery and key escaping, which is a fifth of the writer's time.

use crate::messages::{
    EnergyMessage, FrameTransform, HandleMessage, Log, SceneUpdate, Time, VeMessage, WaveMessage,
};
use serde::Serialize;

/// A message that can encode itself as JSON.
pub trait JsonMessage: Serialize {
    /// Appends the message's JSON to `out`. Returns whether a non-finite number had to be
    /// written as `null` (JSON has no NaN; no message holds a `null` otherwise).
    fn encode(&self, out: &mut Vec<u8>) -> bool {
        let start = out.len();
        serde_json::to_writer(&mut *out, self).unwrap_or_else(|e| unreachable!("messages serialize: {e}"));
        holds_null(&out[start..])
    }
}

/// Whether JSON text holds a `null` outside its strings: how `serde_json` writes a
/// non-finite number.
fn holds_null(json: &[u8]) -> bool {
    let (mut in_string, mut escaped) = (false, false);
    for (i, &byte) in json.iter().enumerate() {
        if in_string {
            match byte {
                _ if escaped => escaped = false,
                b'\\' => escaped = true,
                b'"' => in_string = false,
                _ => {}
            }
        } else if byte == b'"' {
            in_string = true;
        } else if byte == b'n' && json[i..].starts_with(b"null") {
            return true;
        }
    }
    false
}

impl JsonMessage for VeMessage {}
impl JsonMessage for crate::messages::TimingMessage {}
impl JsonMessage for Log {}
impl JsonMessage for FrameTransform {}
impl JsonMessage for SceneUpdate {}

/// Writes one JSON object, field by field, as `serde_json` would.
struct Object<'a> {
    out: &'a mut Vec<u8>,
    first: bool,
    non_finite: bool,
    float: zmij::Buffer,
}

impl<'a> Object<'a> {
    fn open(out: &'a mut Vec<u8>) -> Self {
        out.push(b'{');
        Self { out, first: true, non_finite: false, float: zmij::Buffer::new() }
    }

    /// `"key":` (keys are plain identifiers: nothing to escape).
    fn key(&mut self, key: &str) {
        if !self.first {
            self.out.push(b',');
        }
        self.first = false;
        self.out.push(b'"');
        self.out.extend_from_slice(key.as_bytes());
        self.out.extend_from_slice(b"\":");
    }

    fn time(&mut self, key: &str, time: Time) {
        self.key(key);
        let mut integer = itoa::Buffer::new();
        self.out.extend_from_slice(b"{\"sec\":");
        self.out.extend_from_slice(integer.format(time.sec).as_bytes());
        self.out.extend_from_slice(b",\"nsec\":");
        self.out.extend_from_slice(integer.format(time.nsec).as_bytes());
        self.out.push(b'}');
    }

    /// A required number.
    fn number(&mut self, key: &str, value: f64) {
        self.key(key);
        if value.is_finite() {
            self.out.extend_from_slice(self.float.format_finite(value).as_bytes());
        } else {
            self.non_finite = true;
            self.out.extend_from_slice(b"null");
        }
    }

    fn boolean(&mut self, key: &str, value: bool) {
        self.key(key);
        self.out.extend_from_slice(if value { b"true" } else { b"false" });
    }

    /// An optional number: left out when unknown (NaN), as the serde attributes say.
    fn known(&mut self, key: &str, value: f64) {
        if !value.is_nan() {
            self.number(key, value);
        }
    }

    fn close(self) -> bool {
        self.out.push(b'}');
        self.non_finite
    }
}

impl JsonMessage for HandleMessage {
    fn encode(&self, out: &mut Vec<u8>) -> bool {
        let mut o = Object::open(out);
        o.time("timestamp", self.timestamp);
        o.number("angle_rad", self.angle_rad);
        o.number("velocity_rad_s", self.velocity_rad_s);
        o.number("torque_nm", self.torque_nm);
        o.boolean("saturated", self.saturated);
        o.known("true_angle_rad", self.true_angle_rad);
        o.known("true_velocity_rad_s", self.true_velocity_rad_s);
        o.known("hand_torque_nm", self.hand_torque_nm);
        o.close()
    }
}

impl JsonMessage for WaveMessage {
    fn encode(&self, out: &mut Vec<u8>) -> bool {
        let mut o = Object::open(out);
        o.time("timestamp", self.timestamp);
        o.number("u_l", self.u_l);
        o.number("v_l", self.v_l);
        o.number("u_r", self.u_r);
        o.number("v_r", self.v_r);
        o.close()
    }
}

impl JsonMessage for EnergyMessage {
    fn encode(&self, out: &mut Vec<u8>) -> bool {
        let mut o = Object::open(out);
        o.time("timestamp", self.timestamp);
        o.number("device_j", self.device_j);
        o.known("device_estimate_j", self.device_estimate_j);
        o.known("device_true_j", self.device_true_j);
        o.number("ve_j", self.ve_j);
        o.number("transform_j", self.transform_j);
        o.number("hold_j", self.hold_j);
        o.number("passivity_margin_j", self.passivity_margin_j);
        o.known("tdpa_observer_j", self.tdpa_observer_j);
        o.known("tdpa_damping_nms_per_rad", self.tdpa_damping_nms_per_rad);
        o.known("eba_consumable_j", self.eba_consumable_j);
        o.known("eba_predicted_j", self.eba_predicted_j);
        o.known("pspm_reservoir_j", self.pspm_reservoir_j);
        o.known("pspm_set_position_rad", self.pspm_set_position_rad);
        o.known("bank_local_stored_j", self.bank_local_stored_j);
        o.known("bank_engaged", self.bank_engaged);
        o.known("model_reservoir_j", self.model_reservoir_j);
        o.known("model_shortfall_rad", self.model_shortfall_rad);
        o.close()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn serde_bytes<T: Serialize>(message: &T) -> Vec<u8> {
        serde_json::to_vec(message).unwrap()
    }

    fn fast_bytes<T: JsonMessage>(message: &T) -> Vec<u8> {
        let mut out = Vec::new();
        assert!(!message.encode(&mut out));
        out
    }

    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![-1e3..1e3_f64, prop::num::f64::NORMAL, Just(0.0), Just(-0.0), Just(1e-300), Just(1.0)]
    }

    fn time() -> impl Strategy<Value = Time> {
        (any::<u32>(), 0..1_000_000_000_u32).prop_map(|(sec, nsec)| Time { sec, nsec })
    }

    proptest! {
        #[test]
        fn handle_bytes_match_serde(t in time(), a in value(), b in value(), c in value(), d in value(), e in value(), unknown in any::<bool>(), saturated in any::<bool>()) {
            let m = HandleMessage {
                timestamp: t, angle_rad: a, velocity_rad_s: b, torque_nm: c, saturated,
                true_angle_rad: if unknown { f64::NAN } else { d },
                true_velocity_rad_s: e,
                hand_torque_nm: if unknown { f64::NAN } else { a },
            };
            prop_assert_eq!(String::from_utf8(fast_bytes(&m)).unwrap(), String::from_utf8(serde_bytes(&m)).unwrap());
        }

        #[test]
        fn wave_and_energy_bytes_match_serde(t in time(), a in value(), b in value(), c in value(), d in value(), e in value(), unknown in any::<bool>(), scheme in crate::messages::testing::scheme_state(value)) {
            let w = WaveMessage { timestamp: t, u_l: a, v_l: b, u_r: c, v_r: d };
            prop_assert_eq!(fast_bytes(&w), serde_bytes(&w));
            let m = EnergyMessage {
                timestamp: t, device_j: a, device_estimate_j: e, device_true_j: if unknown { f64::NAN } else { c },
                ve_j: b, transform_j: c, hold_j: d, passivity_margin_j: e,
                ..EnergyMessage::default()
            }.with_scheme(scheme);
            prop_assert_eq!(fast_bytes(&m), serde_bytes(&m));
        }
    }

    #[test]
    fn a_non_finite_number_in_a_serde_message_is_flagged_and_null_in_a_string_is_not() {
        let mut log = Log {
            timestamp: Time::default(),
            level: 1,
            message: "null \\\" null".into(),
            name: "n".into(),
            file: String::new(),
            line: 0,
        };
        let mut out = Vec::new();
        assert!(!log.encode(&mut out), "{}", String::from_utf8_lossy(&out));
        log.message = "\\".into();
        assert!(!log.encode(&mut out));
        let transform = FrameTransform {
            timestamp: Time::default(),
            parent_frame_id: "world".into(),
            child_frame_id: "handle".into(),
            translation: crate::messages::Vector3::default(),
            rotation: crate::messages::Quaternion::about_z(f64::NAN),
        };
        assert!(transform.encode(&mut out));
    }

    #[test]
    fn a_non_finite_required_value_is_flagged() {
        let w = WaveMessage { timestamp: Time::default(), u_l: f64::INFINITY, v_l: 0.0, u_r: 0.0, v_r: 0.0 };
        let mut out = Vec::new();
        assert!(w.encode(&mut out));
        assert!(serde_json::from_slice::<serde_json::Value>(&out).is_ok(), "still valid JSON");
    }
}
