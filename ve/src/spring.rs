//! A virtual spring to a set point.

use super::{Environment, Step, Tuning};
use haptic_hal::range::{finite, non_negative, OutOfRange};

/// A bilateral spring-damper to a set point: `f = K·(θ − θ_s) + D·θ̇`, pulling and pushing.
///
/// The handle's centring spring, a position servo seen from the hand. Stored energy
/// `K·(θ − θ_s)²/2`. Passive with the spring at the end of the step: the energy is convex, so
/// its change over a step is at most the spring's work `K·(θ' − θ_s)·Δθ`, and the damper
/// dissipates `D·θ̇²·T_ve`. The wave loop is linear and solved in closed form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    set_point_rad: f64,
    stiffness: f64,
    damping: f64,
}

impl Spring {
    /// A spring to `set_point_rad` with stiffness `K` (N·m/rad) and damping `D` (N·m·s/rad).
    ///
    /// # Errors
    /// [`OutOfRange`] for a non-finite set point or a negative or non-finite `K` or `D`.
    pub fn new(set_point_rad: f64, stiffness: f64, damping: f64) -> Result<Self, OutOfRange> {
        Ok(Self {
            set_point_rad: finite("set-point", set_point_rad)?,
            stiffness: non_negative("stiffness", stiffness)?,
            damping: non_negative("damping", damping)?,
        })
    }

    /// The set point `θ_s`, rad.
    #[must_use]
    pub fn set_point_rad(&self) -> f64 {
        self.set_point_rad
    }
}

impl Environment for Spring {
    fn name(&self) -> &'static str {
        "spring"
    }

    fn force(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        let spring_at = position_rad + velocity_rad_s * step.lookahead_s;
        self.stiffness * (spring_at - self.set_point_rad) + self.damping * velocity_rad_s
    }

    /// `ẋ = (w − K·(x − θ_s)) / (b + D + K·lookahead)`.
    fn wave_response(&self, position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        let offset = self.stiffness * (position_rad - self.set_point_rad);
        let velocity = (w - offset) / (b + self.damping + self.stiffness * step.lookahead_s);
        (velocity, w - b * velocity)
    }

    fn stored_energy(&self, position_rad: f64) -> f64 {
        let stretch = position_rad - self.set_point_rad;
        0.5 * self.stiffness * stretch * stretch
    }

    fn marks(&self, mark: &mut dyn FnMut(f64)) {
        mark(self.set_point_rad);
    }

    fn parameter_names(&self) -> &'static [&'static str] {
        &["stiffness_nm_per_rad", "damping_nms_per_rad"]
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        match name {
            "stiffness_nm_per_rad" => Some(self.stiffness),
            "damping_nms_per_rad" => Some(self.damping),
            _ => None,
        }
    }

    /// A softer spring or any damping at once; a stiffer spring only at the set point (where
    /// it stores nothing).
    fn tune(&mut self, name: &str, value: f64, position_rad: f64) -> Result<Tuning, OutOfRange> {
        let storing = position_rad != self.set_point_rad;
        super::tune_spring_damper(&mut self.stiffness, &mut self.damping, storing, name, value)
    }
}
