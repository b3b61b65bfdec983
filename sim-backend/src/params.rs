//! Physical parameters of the simulated device and hand, with documented defaults.
//!
//! The defaults model the paper's experimental device (Sec. V-A): an aluminium handle on
//! the output axis of a wire (capstan) transmission, driven by a DC motor with an optical
//! encoder on the motor axis, gripped by a human hand.

/// Mechanical parameters of the handle, its transmission and its motor, at the handle axis.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DeviceParams {
    /// Rotational inertia of handle, capstan and reflected motor rotor, kg·m².
    ///
    /// Default 1.0e-3: a 60 g, 12 cm aluminium handle is about 3e-4 kg·m² about its end,
    /// and a small DC motor rotor (≈7e-6 kg·m²) seen through a 10:1 capstan adds ≈7e-4.
    pub inertia_kgm2: f64,
    /// Viscous friction of bearings and motor, N·m·s/rad. Default 2e-3.
    pub viscous_nms_per_rad: f64,
    /// Coulomb (dry) friction of transmission and brushes, N·m. Default 5e-3.
    pub coulomb_nm: f64,
    /// Largest torque the motor applies at the handle, N·m. Default 2.0 (a ≈0.2 N·m motor
    /// through the 10:1 capstan), four times the default push.
    pub torque_limit_nm: f64,
    /// Encoder counts per handle revolution. Default 40 000 (a 1 000-line encoder read x4 on
    /// the motor axis, through the 10:1 capstan).
    pub counts_per_rev: u32,
    /// Standard deviation of Gaussian encoder noise, counts. Default 0 (none).
    pub encoder_noise_counts: f64,
    /// The fastest the handle may turn under the motor's power, rad/s: the controller's
    /// safety layer ends a run whose handle stays faster. Default 100: the no-load speed of
    /// a small DC motor (about 10 000 rpm) through the 10:1 capstan. The undamped
    /// conventional baseline's published runaways reach 71.5 rad/s on this device.
    pub speed_limit_rad_s: f64,
}

impl Default for DeviceParams {
    fn default() -> Self {
        Self {
            inertia_kgm2: 1.0e-3,
            viscous_nms_per_rad: 2.0e-3,
            coulomb_nm: 5.0e-3,
            torque_limit_nm: 2.0,
            counts_per_rev: 40_000,
            encoder_noise_counts: 0.0,
            speed_limit_rad_s: 100.0,
        }
    }
}

/// The hand gripping the handle: inertia added to the handle, and the arm's impedance.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct HandParams {
    /// Inertia of the gripping hand about the handle axis, kg·m². Default 5e-4 (fingers and
    /// palm, ≈0.2 kg at an effective 5 cm from the axis).
    pub inertia_kgm2: f64,
    /// Viscous damping of the arm, N·m·s/rad. Default 0.03: a light grip, the hard case
    /// for stability (a firm grip damps several times more).
    pub damping_nms_per_rad: f64,
    /// Stiffness with which the hand tracks a reference motion, N·m/rad. Used only by
    /// intents that have one (constant-speed motion). Default 5.0, a relaxed wrist.
    pub stiffness_nm_per_rad: f64,
}

impl Default for HandParams {
    fn default() -> Self {
        Self { inertia_kgm2: 5.0e-4, damping_nms_per_rad: 0.03, stiffness_nm_per_rad: 5.0 }
    }
}

use haptic_hal::range::{non_negative, positive};
use haptic_hal::OutOfRange;

impl DeviceParams {
    /// Checks every field's physical range.
    ///
    /// # Errors
    /// The first field out of range.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        positive("device.inertia_kgm2", self.inertia_kgm2)?;
        non_negative("device.viscous_nms_per_rad", self.viscous_nms_per_rad)?;
        non_negative("device.coulomb_nm", self.coulomb_nm)?;
        positive("device.torque_limit_nm", self.torque_limit_nm)?;
        positive("device.counts_per_rev", f64::from(self.counts_per_rev))?;
        non_negative("device.encoder_noise_counts", self.encoder_noise_counts)?;
        positive("device.speed_limit_rad_s", self.speed_limit_rad_s)?;
        Ok(())
    }
}

impl HandParams {
    /// Checks every field's physical range.
    ///
    /// # Errors
    /// The first field out of range.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        non_negative("hand.inertia_kgm2", self.inertia_kgm2)?;
        non_negative("hand.damping_nms_per_rad", self.damping_nms_per_rad)?;
        non_negative("hand.stiffness_nm_per_rad", self.stiffness_nm_per_rad)?;
        Ok(())
    }
}
