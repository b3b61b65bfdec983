//! What the hand intends: the torque it pushes with, or the motion it tries to make.

use haptic_hal::range::{finite, non_negative};
use haptic_hal::OutOfRange;

/// The hand's intent over time, measured from the start of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields))]
pub enum Intent {
    /// Push with a constant torque (the paper's experiment: 0.5 N·m into the wall).
    ConstantPush {
        /// Torque, N·m (positive: +θ, towards the paper's wall).
        torque_nm: f64,
    },
    /// Ramp the push up, hold it, ramp it down, then let go (zero torque).
    RampPushHoldRelease {
        /// Torque held at the top, N·m.
        peak_nm: f64,
        /// Duration of the ramp up, s.
        ramp_s: f64,
        /// Duration of the hold, s.
        hold_s: f64,
        /// Duration of the ramp down, s.
        release_s: f64,
    },
    /// Push with `offset + amplitude·sin(2π·f·t)`.
    Sinusoid {
        /// Mean torque, N·m.
        offset_nm: f64,
        /// Amplitude, N·m.
        amplitude_nm: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
    },
    /// Move the handle at constant speed: the hand tracks `θ_0 + speed·t` through its grasp
    /// stiffness and damping (free-space transparency test).
    ConstantSpeed {
        /// Speed of the reference motion, rad/s.
        speed_rad_s: f64,
    },
}

impl Default for Intent {
    fn default() -> Self {
        Self::ConstantPush { torque_nm: 0.5 }
    }
}

/// What the hand does at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct HandInput {
    /// Muscle torque independent of the motion, N·m.
    pub feedforward_nm: f64,
    /// Reference angle relative to the start angle, rad (zero without a reference).
    pub reference_rad: f64,
    /// Reference velocity, rad/s (zero without a reference: the damper then acts to ground).
    pub reference_rad_s: f64,
}

impl Intent {
    /// Whether the hand tracks a reference motion (so its stiffness acts).
    #[must_use]
    pub fn has_reference(&self) -> bool {
        matches!(self, Self::ConstantSpeed { .. })
    }

    /// Whether the hand's input is the same at every instant.
    pub(crate) fn is_constant(&self) -> bool {
        matches!(self, Self::ConstantPush { .. })
    }

    /// Checks the intent's parameters.
    ///
    /// # Errors
    /// The first field out of range.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        match *self {
            Self::ConstantPush { torque_nm } => finite("hand.intent.torque_nm", torque_nm).map(drop),
            Self::RampPushHoldRelease { peak_nm, ramp_s, hold_s, release_s } => {
                finite("hand.intent.peak_nm", peak_nm)?;
                non_negative("hand.intent.ramp_s", ramp_s)?;
                non_negative("hand.intent.hold_s", hold_s)?;
                non_negative("hand.intent.release_s", release_s).map(drop)
            }
            Self::Sinusoid { offset_nm, amplitude_nm, frequency_hz } => {
                finite("hand.intent.offset_nm", offset_nm)?;
                finite("hand.intent.amplitude_nm", amplitude_nm)?;
                non_negative("hand.intent.frequency_hz", frequency_hz).map(drop)
            }
            Self::ConstantSpeed { speed_rad_s } => finite("hand.intent.speed_rad_s", speed_rad_s).map(drop),
        }
    }

    /// The hand's input at `t_s` seconds after the start.
    pub(crate) fn at(&self, t_s: f64) -> HandInput {
        let push = |feedforward_nm| HandInput { feedforward_nm, reference_rad: 0.0, reference_rad_s: 0.0 };
        match *self {
            Self::ConstantPush { torque_nm } => push(torque_nm),
            Self::RampPushHoldRelease { peak_nm, ramp_s, hold_s, release_s } => {
                let fraction = if t_s < ramp_s {
                    t_s / ramp_s
                } else if t_s < ramp_s + hold_s {
                    1.0
                } else if t_s < ramp_s + hold_s + release_s {
                    1.0 - (t_s - ramp_s - hold_s) / release_s
                } else {
                    0.0
                };
                push(peak_nm * fraction)
            }
            Self::Sinusoid { offset_nm, amplitude_nm, frequency_hz } => {
                push(offset_nm + amplitude_nm * (core::f64::consts::TAU * frequency_hz * t_s).sin())
            }
            Self::ConstantSpeed { speed_rad_s } => HandInput {
                feedforward_nm: 0.0,
                reference_rad: speed_rad_s * t_s,
                reference_rad_s: speed_rad_s,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_push_hold_release_is_continuous_and_ends_at_zero() {
        let intent = Intent::RampPushHoldRelease { peak_nm: 1.0, ramp_s: 0.5, hold_s: 1.0, release_s: 0.5 };
        assert_eq!(intent.at(0.0).feedforward_nm, 0.0);
        assert!((intent.at(0.25).feedforward_nm - 0.5).abs() < 1e-12);
        assert_eq!(intent.at(1.0).feedforward_nm, 1.0);
        assert!((intent.at(1.75).feedforward_nm - 0.5).abs() < 1e-12);
        assert_eq!(intent.at(3.0).feedforward_nm, 0.0);
    }

    #[test]
    fn constant_speed_reference_moves_linearly() {
        let input = Intent::ConstantSpeed { speed_rad_s: -0.5 }.at(2.0);
        assert_eq!(input.reference_rad, -1.0);
        assert_eq!(input.reference_rad_s, -0.5);
    }
}
