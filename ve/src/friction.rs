//! A viscous and Coulomb friction field.

use super::{Environment, Step, Tuning};
use haptic_hal::range::{non_negative, OutOfRange};

/// Friction everywhere: `f = D·θ̇ + F_c·sgn(θ̇)`, a knob turning in grease.
///
/// Stores nothing and takes `f·θ̇ = D·θ̇² + F_c·|θ̇| ≥ 0`: passive under either integration.
/// Through the wave port the loop `b·ẋ + D·ẋ + F_c·sgn(ẋ) = w` is solved in closed form, the
/// handle's port held still while `|w| ≤ F_c` (sticking, `f = w`). Through the power port the
/// sampled velocity's sign decides, which is where friction chatters when sampled slowly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionField {
    viscous: f64,
    coulomb_nm: f64,
}

impl FrictionField {
    /// A field with viscous coefficient `D` (N·m·s/rad) and Coulomb level `F_c` (N·m).
    ///
    /// # Errors
    /// [`OutOfRange`] for a negative or non-finite coefficient.
    pub fn new(viscous_nms_per_rad: f64, coulomb_nm: f64) -> Result<Self, OutOfRange> {
        Ok(Self {
            viscous: non_negative("viscous", viscous_nms_per_rad)?,
            coulomb_nm: non_negative("coulomb", coulomb_nm)?,
        })
    }
}

impl Environment for FrictionField {
    fn name(&self) -> &'static str {
        "friction"
    }

    fn force(&self, _position_rad: f64, velocity_rad_s: f64, _step: Step) -> f64 {
        let sign = if velocity_rad_s > 0.0 {
            1.0
        } else if velocity_rad_s < 0.0 {
            -1.0
        } else {
            0.0
        };
        self.viscous * velocity_rad_s + self.coulomb_nm * sign
    }

    fn wave_response(&self, _position_rad: f64, w: f64, b: f64, _step: Step) -> (f64, f64) {
        if w.abs() <= self.coulomb_nm {
            return (0.0, w);
        }
        let velocity = (w - self.coulomb_nm * w.signum()) / (b + self.viscous);
        (velocity, w - b * velocity)
    }

    fn stored_energy(&self, _position_rad: f64) -> f64 {
        0.0
    }

    fn parameter_names(&self) -> &'static [&'static str] {
        &["viscous_nms_per_rad", "coulomb_nm"]
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        match name {
            "viscous_nms_per_rad" => Some(self.viscous),
            "coulomb_nm" => Some(self.coulomb_nm),
            _ => None,
        }
    }

    /// Any time: friction stores nothing, so any non-negative level keeps it passive.
    fn tune(&mut self, name: &str, value: f64, _position_rad: f64) -> Result<Tuning, OutOfRange> {
        match name {
            "viscous_nms_per_rad" => self.viscous = non_negative("viscous", value)?,
            "coulomb_nm" => self.coulomb_nm = non_negative("coulomb", value)?,
            _ => return Err(OutOfRange::new("parameter", value, "viscous_nms_per_rad or coulomb_nm")),
        }
        Ok(Tuning::Applied)
    }
}
