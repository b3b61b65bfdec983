//! The messages of a recording, one type per channel. Their JSON schemas are derived from
//! these types ([`crate::schema`]), so schema and data cannot drift apart.
//!
//! Foxglove conventions (checked by [`crate::schema::check_foxglove_rules`]): no `Option` (a nullable type is
//! refused), so a value that is not known is left out of the message (`NaN` in Rust, never
//! written); times are `{sec, nsec}`; nothing a user may plot is inside an array.

use haptic_driver::scheme::SchemeState;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

fn nan() -> f64 {
    f64::NAN
}

/// Unknown values are NaN in Rust and absent in JSON (which has no NaN).
#[allow(clippy::trivially_copy_pass_by_ref)] // serde passes a reference
fn is_unknown(value: &f64) -> bool {
    value.is_nan()
}

/// A required number that a writer had to write as `null` (it was not finite) reads back as
/// NaN, so that a reader sees that it was not finite instead of failing on the message.
fn number_or_nan<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(deserializer).map(|x| x.unwrap_or(f64::NAN))
}

/// A time as Foxglove writes it: whole seconds and nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, 0 to 999 999 999.
    pub nsec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after the epoch.
    #[must_use]
    pub fn from_ns(ns: u64) -> Self {
        Self { sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX), nsec: (ns % 1_000_000_000) as u32 }
    }
}

/// `/handle`: the device, every control step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct HandleMessage {
    /// When the angle was measured.
    pub timestamp: Time,
    /// Measured (encoder) angle, rad.
    #[serde(deserialize_with = "number_or_nan")]
    pub angle_rad: f64,
    /// The controller's velocity estimate, rad/s.
    #[serde(deserialize_with = "number_or_nan")]
    pub velocity_rad_s: f64,
    /// Torque commanded to the motor (after saturation), N·m.
    #[serde(deserialize_with = "number_or_nan")]
    pub torque_nm: f64,
    /// Whether the controller's torque was clamped at the motor's limit (absent from
    /// recordings made before it was recorded: false).
    #[serde(default)]
    pub saturated: bool,
    /// True angle, rad (simulated devices only).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub true_angle_rad: f64,
    /// True velocity, rad/s (simulated devices only).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub true_velocity_rad_s: f64,
    /// Torque the hand applies, N·m (simulated devices only).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub hand_torque_nm: f64,
}

/// `/ve`: the virtual environment, every VE update.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct VeMessage {
    /// When the VE updated.
    pub timestamp: Time,
    /// Control step during which it updated.
    pub tick: u64,
    /// The VE's position of the handle, rad.
    #[serde(deserialize_with = "number_or_nan")]
    pub position_rad: f64,
    /// The VE's velocity of the handle, rad/s.
    #[serde(deserialize_with = "number_or_nan")]
    pub velocity_rad_s: f64,
    /// The wall's force, N·m.
    #[serde(deserialize_with = "number_or_nan")]
    pub force_nm: f64,
    /// Penetration of the VE's position into the wall, rad.
    #[serde(deserialize_with = "number_or_nan")]
    pub penetration_rad: f64,
    /// The VE's position minus the measured angle at that step, rad.
    #[serde(deserialize_with = "number_or_nan")]
    pub drift_rad: f64,
    /// The energy the environment stores, J (the wall's `K·p²/2`; absent from recordings
    /// made before it was recorded).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub stored_j: f64,
    /// The energy it stored before the update, J (absent from recordings made before it
    /// was recorded).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub stored_before_j: f64,
    /// The drift compensation's energy tank, J (absent without compensation).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub tank_j: f64,
    /// How far the drift compensation moved the VE's position in this update, rad (absent
    /// without compensation).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub correction_rad: f64,
    /// The angle of the environment's surface, rad (absent for environments without one).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub surface_rad: f64,
    /// The angle of the environment's own body (the block's face), rad (absent without one).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub body_rad: f64,
    /// Its velocity, rad/s (absent without one).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub body_velocity_rad_s: f64,
    /// A physics engine's bodies in the handle's plane (absent for 1-DOF environments).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodyMessage>,
}

/// A body in the handle's plane: the origin at the pivot, `x` along the handle at angle 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BodyMessage {
    /// Centre, m.
    pub x_m: f64,
    /// Centre, m.
    pub y_m: f64,
    /// Orientation, rad.
    pub angle_rad: f64,
    /// Half its width, m.
    pub half_width_m: f64,
    /// Half its height, m.
    pub half_height_m: f64,
}

impl From<&haptic_ve::PlanarBody> for BodyMessage {
    fn from(body: &haptic_ve::PlanarBody) -> Self {
        Self {
            x_m: f64::from(body.x_m),
            y_m: f64::from(body.y_m),
            angle_rad: f64::from(body.angle_rad),
            half_width_m: f64::from(body.half_width_m),
            half_height_m: f64::from(body.half_height_m),
        }
    }
}

/// `/wave`: the wave variables, every control step (wave scheme only).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct WaveMessage {
    /// Control step time.
    pub timestamp: Time,
    /// Outgoing wave on the haptic side, this step.
    #[serde(deserialize_with = "number_or_nan")]
    pub u_l: f64,
    /// Returning wave held on the haptic side, this step.
    #[serde(deserialize_with = "number_or_nan")]
    pub v_l: f64,
    /// Wave that reached the VE side at its last update (downsampled `u_l`).
    #[serde(deserialize_with = "number_or_nan")]
    pub u_r: f64,
    /// Wave the VE side sent back at its last update.
    #[serde(deserialize_with = "number_or_nan")]
    pub v_r: f64,
}

/// `/energy`: the energy ledger, every control step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct EnergyMessage {
    /// Control step time.
    pub timestamp: Time,
    /// Energy into the device port from the measured angles, `Σ f·Δθ`, J.
    #[serde(deserialize_with = "number_or_nan")]
    pub device_j: f64,
    /// The same from the quantization-aware estimate of the angle (the last encoder edge
    /// crossed), J (absent from recordings made before it was recorded).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub device_estimate_j: f64,
    /// The same from the true angle, J (simulated devices only).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub device_true_j: f64,
    /// Energy into the VE port, `Σ ẋ_ve·f_ve·T_ve`, J.
    #[serde(deserialize_with = "number_or_nan")]
    pub ve_j: f64,
    /// Stored (positive) or released by the controller and rate transitions, J.
    #[serde(deserialize_with = "number_or_nan")]
    pub transform_j: f64,
    /// Absorbed (positive) or generated by the force's zero-order hold, J.
    #[serde(deserialize_with = "number_or_nan")]
    pub hold_j: f64,
    /// The passivity observer's margin: energy the device may still return before it has
    /// given out more than it took, on the best-known device energy (true when known, else
    /// the estimate); negative means the interface is active.
    #[serde(deserialize_with = "number_or_nan")]
    pub passivity_margin_j: f64,
    /// `tdpa`: the passivity observer after the controller, J (absent for other schemes).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub tdpa_observer_j: f64,
    /// `tdpa`: the passivity controller's damping, N·m·s/rad (0: not acting).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub tdpa_damping_nms_per_rad: f64,
    /// `eba`: the consumable energy the force-change bound spends, J.
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub eba_consumable_j: f64,
    /// `eba`: the energy bound's prediction of the port's energy, J (never negative).
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub eba_predicted_j: f64,
    /// `pspm`: the energy reservoir, J.
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub pspm_reservoir_j: f64,
    /// `pspm`: the set position the coupling spring pulls towards, rad.
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub pspm_set_position_rad: f64,
    /// `wave-filter-bank`: the energy the local model's spring stores, J.
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub bank_local_stored_j: f64,
    /// `wave-filter-bank`: 1 while the local model is engaged (the VE renders a force), else 0.
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub bank_engaged: f64,
    /// `model-mediated`: the energy reservoir that pays for moving the rendered surface, J.
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub model_reservoir_j: f64,
    /// `model-mediated`: how far the rendered surface is short of the model's, rad.
    #[serde(default = "nan", skip_serializing_if = "is_unknown")]
    pub model_shortfall_rad: f64,
}

/// Zero sums at time zero, every value that may be unknown left out (NaN).
impl Default for EnergyMessage {
    fn default() -> Self {
        Self {
            timestamp: Time::default(),
            device_j: 0.0,
            device_estimate_j: f64::NAN,
            device_true_j: f64::NAN,
            ve_j: 0.0,
            transform_j: 0.0,
            hold_j: 0.0,
            passivity_margin_j: 0.0,
            tdpa_observer_j: f64::NAN,
            tdpa_damping_nms_per_rad: f64::NAN,
            eba_consumable_j: f64::NAN,
            eba_predicted_j: f64::NAN,
            pspm_reservoir_j: f64::NAN,
            pspm_set_position_rad: f64::NAN,
            bank_local_stored_j: f64::NAN,
            bank_engaged: f64::NAN,
            model_reservoir_j: f64::NAN,
            model_shortfall_rad: f64::NAN,
        }
    }
}

impl EnergyMessage {
    /// The scheme-state fields of `state`, the others left out (NaN).
    #[must_use]
    pub fn with_scheme(self, state: Option<SchemeState>) -> Self {
        let unknown = Self::default();
        let mut m = Self {
            tdpa_observer_j: unknown.tdpa_observer_j,
            tdpa_damping_nms_per_rad: unknown.tdpa_damping_nms_per_rad,
            eba_consumable_j: unknown.eba_consumable_j,
            eba_predicted_j: unknown.eba_predicted_j,
            pspm_reservoir_j: unknown.pspm_reservoir_j,
            pspm_set_position_rad: unknown.pspm_set_position_rad,
            bank_local_stored_j: unknown.bank_local_stored_j,
            bank_engaged: unknown.bank_engaged,
            model_reservoir_j: unknown.model_reservoir_j,
            model_shortfall_rad: unknown.model_shortfall_rad,
            ..self
        };
        match state {
            None => {}
            Some(SchemeState::Tdpa { observer_j, damping_nms_per_rad }) => {
                (m.tdpa_observer_j, m.tdpa_damping_nms_per_rad) = (observer_j, damping_nms_per_rad);
            }
            Some(SchemeState::Eba { consumable_j, predicted_j }) => {
                (m.eba_consumable_j, m.eba_predicted_j) = (consumable_j, predicted_j);
            }
            Some(SchemeState::Pspm { reservoir_j, set_position_rad }) => {
                (m.pspm_reservoir_j, m.pspm_set_position_rad) = (reservoir_j, set_position_rad);
            }
            Some(SchemeState::FilterBank { local_stored_j, engaged }) => {
                (m.bank_local_stored_j, m.bank_engaged) = (local_stored_j, f64::from(u8::from(engaged)));
            }
            Some(SchemeState::ModelMediated { reservoir_j, shortfall_rad }) => {
                (m.model_reservoir_j, m.model_shortfall_rad) = (reservoir_j, shortfall_rad);
            }
        }
        m
    }

    /// The scheme state its fields hold (`None` if it holds none, as for the wave scheme, or
    /// for a recording made before they were recorded).
    #[must_use]
    pub fn scheme(&self) -> Option<SchemeState> {
        let both = |a: f64, b: f64| !(a.is_nan() || b.is_nan());
        if both(self.tdpa_observer_j, self.tdpa_damping_nms_per_rad) {
            Some(SchemeState::Tdpa {
                observer_j: self.tdpa_observer_j,
                damping_nms_per_rad: self.tdpa_damping_nms_per_rad,
            })
        } else if both(self.eba_consumable_j, self.eba_predicted_j) {
            Some(SchemeState::Eba { consumable_j: self.eba_consumable_j, predicted_j: self.eba_predicted_j })
        } else if both(self.pspm_reservoir_j, self.pspm_set_position_rad) {
            Some(SchemeState::Pspm {
                reservoir_j: self.pspm_reservoir_j,
                set_position_rad: self.pspm_set_position_rad,
            })
        } else if both(self.bank_local_stored_j, self.bank_engaged) {
            Some(SchemeState::FilterBank {
                local_stored_j: self.bank_local_stored_j,
                engaged: self.bank_engaged != 0.0,
            })
        } else if both(self.model_reservoir_j, self.model_shortfall_rad) {
            Some(SchemeState::ModelMediated {
                reservoir_j: self.model_reservoir_j,
                shortfall_rad: self.model_shortfall_rad,
            })
        } else {
            None
        }
    }
}

/// `/timing`: how a real-time step kept time (real-time runs only: the in-process loop's own,
/// or a device's as it reported them).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TimingMessage {
    /// The step's deadline.
    pub timestamp: Time,
    /// How late the step started, µs.
    pub lateness_us: f64,
    /// `|period − T|` since the previous step, µs.
    pub period_error_us: f64,
    /// Telemetry records waiting for the writer.
    pub sink_queue: u64,
}

/// `foxglove.Log` levels.
pub mod level {
    /// Information.
    pub const INFO: u8 = 2;
    /// Warning.
    pub const WARNING: u8 = 3;
    /// Error.
    pub const ERROR: u8 = 4;
}

/// `/events`: `foxglove.Log`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Log {
    /// When it happened.
    pub timestamp: Time,
    /// 1 debug, 2 info, 3 warning, 4 error, 5 fatal.
    pub level: u8,
    /// What happened.
    pub message: String,
    /// Who said it.
    pub name: String,
    /// Source file (empty).
    pub file: String,
    /// Source line (0).
    pub line: u32,
}

/// A 3-vector.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A rotation quaternion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// A rotation by `angle_rad` about the z axis.
    #[must_use]
    pub fn about_z(angle_rad: f64) -> Self {
        let half = 0.5 * angle_rad;
        Self { x: 0.0, y: 0.0, z: half.sin(), w: half.cos() }
    }
}

/// `/tf`: `foxglove.FrameTransform`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct FrameTransform {
    /// When.
    pub timestamp: Time,
    /// Parent frame.
    pub parent_frame_id: String,
    /// Child frame.
    pub child_frame_id: String,
    /// Child origin in the parent.
    pub translation: Vector3,
    /// Child orientation in the parent.
    pub rotation: Quaternion,
}

/// A position and orientation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Pose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// An RGBA colour, components 0 to 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity.
    pub a: f64,
}

/// A box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Edge lengths, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// An arrow along its pose's `x` axis: a shaft, then a cone (Foxglove's `ArrowPrimitive`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ArrowPrimitive {
    /// Where the shaft starts, and the arrow's direction (its `x` axis).
    pub pose: Pose,
    /// The shaft's length, m.
    pub shaft_length: f64,
    /// The shaft's diameter, m.
    pub shaft_diameter: f64,
    /// The head's length, m.
    pub head_length: f64,
    /// The head's diameter at its base, m.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// A signed duration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nsec: u32,
}

/// A primitive kind this recording never uses (its arrays are always empty).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(extend("properties" = {}))]
pub struct Unused {}

/// A key and a value.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// One object of a 3D scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SceneEntity {
    /// When.
    pub timestamp: Time,
    /// Frame the primitives are in.
    pub frame_id: String,
    /// Identifier, unique on the topic.
    pub id: String,
    /// How long it stays (zero: until replaced).
    pub lifetime: Duration,
    /// Whether it moves with its frame.
    pub frame_locked: bool,
    /// Extra information.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Boxes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres (Foxglove's `SpherePrimitive` has a cube's fields: pose, size, color).
    pub spheres: Vec<CubePrimitive>,
    /// Always empty.
    pub cylinders: Vec<Unused>,
    /// Always empty.
    pub lines: Vec<Unused>,
    /// Always empty.
    pub triangles: Vec<Unused>,
    /// Always empty.
    pub texts: Vec<Unused>,
    /// Always empty.
    pub models: Vec<Unused>,
}

/// Removal of an entity (never used: entities are replaced instead).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SceneEntityDeletion {
    /// When.
    pub timestamp: Time,
    /// 0 by id, 1 all.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Entity id.
    pub id: String,
}

/// `/scene`: `foxglove.SceneUpdate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SceneUpdate {
    /// Always empty.
    pub deletions: Vec<SceneEntityDeletion>,
    /// The handle and the environment.
    pub entities: Vec<SceneEntity>,
}

/// Strategies the encodings' tests share.
#[cfg(test)]
pub(crate) mod testing {
    use super::SchemeState;
    use proptest::prelude::*;

    /// Every scheme's state, or none, with finite numbers from `value`.
    pub(crate) fn scheme_state<S: Strategy<Value = f64> + 'static>(
        value: fn() -> S,
    ) -> impl Strategy<Value = Option<SchemeState>> {
        let pair = || (value(), value());
        prop_oneof![
            Just(None),
            pair().prop_map(|(a, b)| Some(SchemeState::Tdpa { observer_j: a, damping_nms_per_rad: b })),
            pair().prop_map(|(a, b)| Some(SchemeState::Eba { consumable_j: a, predicted_j: b })),
            pair().prop_map(|(a, b)| Some(SchemeState::Pspm { reservoir_j: a, set_position_rad: b })),
            (value(), any::<bool>())
                .prop_map(|(a, engaged)| Some(SchemeState::FilterBank { local_stored_j: a, engaged })),
            pair().prop_map(|(a, b)| Some(SchemeState::ModelMediated { reservoir_j: a, shortfall_rad: b })),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn energy() -> EnergyMessage {
        serde_json::from_str(
            r#"{"timestamp":{"sec":1,"nsec":0},"device_j":0.1,"ve_j":0.1,"transform_j":0.0,"hold_j":0.0,"passivity_margin_j":0.1}"#,
        )
        .unwrap()
    }

    proptest! {
        #[test]
        fn a_scheme_state_reads_back_from_its_fields(state in testing::scheme_state(|| -1e3..1e3_f64)) {
            let message = energy().with_scheme(state);
            prop_assert_eq!(message.scheme(), state);
            // and through JSON, which leaves the other schemes' fields out
            let json = serde_json::to_string(&message).unwrap();
            let back: EnergyMessage = serde_json::from_str(&json).unwrap();
            prop_assert_eq!(back.scheme(), state);
            prop_assert_eq!(json.matches("tdpa_").count() + json.matches("eba_").count()
                + json.matches("pspm_").count() + json.matches("bank_").count()
                + json.matches("model_").count(), if state.is_some() { 2 } else { 0 });
        }
    }

    #[test]
    fn older_recordings_and_non_finite_numbers_read_back() {
        // before saturation and the estimate were recorded
        let handle: HandleMessage = serde_json::from_str(
            r#"{"timestamp":{"sec":1,"nsec":0},"angle_rad":1.5,"velocity_rad_s":0.0,"torque_nm":-0.5}"#,
        )
        .unwrap();
        assert!(!handle.saturated && handle.true_angle_rad.is_nan());
        let energy: EnergyMessage = serde_json::from_str(
            r#"{"timestamp":{"sec":1,"nsec":0},"device_j":0.1,"ve_j":0.1,"transform_j":0.0,"hold_j":0.0,"passivity_margin_j":0.1}"#,
        )
        .unwrap();
        assert!(energy.device_estimate_j.is_nan() && energy.device_true_j.is_nan());
        assert_eq!(energy.scheme(), None, "before the schemes' state was recorded");
        // a number the writer had to write as null is NaN, not a failed message
        let ve: VeMessage = serde_json::from_str(
            r#"{"timestamp":{"sec":1,"nsec":0},"tick":3,"position_rad":null,"velocity_rad_s":0.0,"force_nm":null,"penetration_rad":0.0,"drift_rad":0.0}"#,
        )
        .unwrap();
        assert!(ve.position_rad.is_nan() && ve.force_nm.is_nan() && ve.velocity_rad_s == 0.0);
    }
}
