//! The paper's wall (Sec. V-A): a unilateral spring-damper.

use super::{ContactModel, Environment, EnvironmentState, Step, Tuning};
use haptic_hal::range::{finite, non_negative, OutOfRange};

/// A unilateral spring-damper wall: `f = K·(θ − θ_w) + D·θ̇` while `θ > θ_w`, else 0.
///
/// Deviation from the paper, on purpose: the force is clamped at zero, so the wall pushes
/// and never pulls. The paper's formula pulls (a "sticky" wall) when the handle leaves fast
/// enough that `D·θ̇ < −K·(θ − θ_w)`; the clamp keeps the wall passive and makes
/// `b·ẋ + f(ẋ)` non-decreasing in `ẋ`, so the wave loop has exactly one solution.
///
/// Passive with the spring evaluated at the end of the step: the stored energy
/// `E(p) = K·max(p, 0)²/2` is convex, so `E(p') − E(p) ≤ K·p'·(p' − p)`, the spring's work
/// over the step, and the damper and the clamp only take energy out.
///
/// ```
/// use haptic_ve::{Environment, Integration, Step, VirtualWall};
/// let wall = VirtualWall::paper();
/// let explicit = Step::new(0.05, Integration::Explicit);
/// assert_eq!(wall.force(1.0, 5.0, explicit), 0.0);                   // outside: no force
/// let inside = wall.surface_rad() + 0.01;
/// assert!((wall.force(inside, 0.0, explicit) - 1.0).abs() < 1e-12); // 100 N·m/rad × 10 mrad
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualWall {
    surface_rad: f64,
    stiffness: f64,
    damping: f64,
}

impl VirtualWall {
    /// A wall at `surface_rad` with stiffness `K` (N·m/rad) and damping `D` (N·m·s/rad).
    ///
    /// # Errors
    /// [`OutOfRange`] for a non-finite surface or a negative or non-finite `K` or `D`.
    pub fn new(surface_rad: f64, stiffness: f64, damping: f64) -> Result<Self, OutOfRange> {
        Ok(Self {
            surface_rad: finite("wall-surface", surface_rad)?,
            stiffness: non_negative("stiffness", stiffness)?,
            damping: non_negative("wall-damping", damping)?,
        })
    }

    /// The paper's wall: `θ_w = 90°`, `K = 100 N·m/rad`, `D = 0.5 N·m·s/rad`.
    #[must_use]
    pub fn paper() -> Self {
        Self { surface_rad: core::f64::consts::FRAC_PI_2, stiffness: 100.0, damping: 0.5 }
    }

    /// The surface angle `θ_w`, rad.
    #[must_use]
    pub fn surface_rad(&self) -> f64 {
        self.surface_rad
    }

    /// The stiffness `K`, N·m/rad.
    #[must_use]
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The damping `D`, N·m·s/rad.
    #[must_use]
    pub fn damping(&self) -> f64 {
        self.damping
    }

    fn contact_force(&self, penetration: f64, velocity: f64) -> f64 {
        if penetration > 0.0 {
            (self.stiffness * penetration + self.damping * velocity).max(0.0)
        } else {
            0.0
        }
    }
}

impl Environment for VirtualWall {
    fn name(&self) -> &'static str {
        "wall"
    }

    /// `K·p + D·ẋ` (not below zero) at the penetration `p` of `x + ẋ·lookahead`.
    fn force(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        let spring_at = position_rad + velocity_rad_s * step.lookahead_s;
        self.contact_force(spring_at - self.surface_rad, velocity_rad_s)
    }

    /// Solves the wave loop exactly, branch by branch.
    ///
    /// With `p(ẋ) = x + ẋ·dt − θ_w` the end-of-step penetration, the force is piecewise affine
    /// in `ẋ`: zero (outside, or clamped), or `a + c·ẋ` with `a = K·(x − θ_w)`,
    /// `c = D + K·dt` (in contact). `g(ẋ) = b·ẋ + f(ẋ)` is non-decreasing, so:
    /// 1. try free motion `ẋ = w/b`; it is the answer if the force there is zero;
    /// 2. else try contact `ẋ = (w − a)/(b + c)`; the answer if it penetrates with `f ≥ 0`;
    /// 3. else `w` falls in the jump of `f` at the surface (the damper switching on), and the
    ///    answer is the velocity that ends the step exactly on the surface, with
    ///    `f = w − b·ẋ`, which lies inside the jump.
    fn wave_response(&self, position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        let dt_s = step.lookahead_s;
        let depth = position_rad - self.surface_rad;
        let free = w / b;
        if self.contact_force(depth + free * dt_s, free) == 0.0 {
            return (free, 0.0);
        }
        let a = self.stiffness * depth;
        let c = self.damping + self.stiffness * dt_s;
        let contact = (w - a) / (b + c);
        let force = a + c * contact;
        if depth + contact * dt_s > 0.0 && force >= 0.0 {
            return (contact, force);
        }
        if dt_s <= 0.0 {
            // explicit: inside, f is continuous in ẋ (no jump), so the contact solution holds;
            // only rounding can put its force a hair below zero
            return (contact, force.max(0.0));
        }
        let on_surface = -depth / dt_s;
        (on_surface, w - b * on_surface)
    }

    fn penetration(&self, position_rad: f64) -> f64 {
        (position_rad - self.surface_rad).max(0.0)
    }

    /// The spring's `K·p²/2` at penetration `p`.
    fn stored_energy(&self, position_rad: f64) -> f64 {
        let p = self.penetration(position_rad);
        0.5 * self.stiffness * p * p
    }

    fn surface_stiffness(&self) -> Option<f64> {
        Some(self.stiffness)
    }

    fn contact_model(&self) -> Option<ContactModel> {
        Some(ContactModel {
            surface_rad: self.surface_rad,
            stiffness_nm_per_rad: self.stiffness,
            damping_nms_per_rad: self.damping,
        })
    }

    fn state(&self) -> EnvironmentState {
        EnvironmentState { surface_rad: Some(self.surface_rad), ..EnvironmentState::default() }
    }

    fn parameter_names(&self) -> &'static [&'static str] {
        &[STIFFNESS, DAMPING]
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        match name {
            STIFFNESS => Some(self.stiffness),
            DAMPING => Some(self.damping),
            _ => None,
        }
    }

    /// `K` and `D`, each `≥ 0`. A softer spring or any damper takes effect at once (lowering
    /// `K` in contact releases stored energy as dissipation, a damper only dissipates); a
    /// stiffer spring only out of contact, where it stores nothing, so it never hands the
    /// hand energy it did not put in.
    fn tune(&mut self, name: &str, value: f64, position_rad: f64) -> Result<Tuning, OutOfRange> {
        let storing = self.penetration(position_rad) > 0.0;
        super::tune_spring_damper(&mut self.stiffness, &mut self.damping, storing, name, value)
    }
}

/// The wall's tunable stiffness, N·m/rad.
const STIFFNESS: &str = "stiffness_nm_per_rad";
/// The wall's tunable damping, N·m·s/rad.
const DAMPING: &str = "damping_nms_per_rad";

#[cfg(test)]
mod tests {
    use super::*;

    /// `b·ẋ + f(x + ẋ·dt, ẋ) = w` holds at the returned solution, or the solution is on the
    /// surface with a force inside the damper's jump.
    fn check(wall: &VirtualWall, x: f64, w: f64, b: f64, dt: f64) {
        let step = Step { duration_s: 0.05, lookahead_s: dt };
        let (v, f) = wall.wave_response(x, w, b, step);
        assert!((b * v + f - w).abs() < 1e-9 * (1.0 + w.abs()), "balance at x={x} w={w}");
        let end = x + v * dt - wall.surface_rad();
        if end.abs() > 1e-12 {
            let expected = wall.force(x, v, step);
            assert!(
                (f - expected).abs() < 1e-9 * (1.0 + f.abs()),
                "branch at x={x} w={w}: {f} vs {expected}"
            );
        } else {
            assert!(f >= -1e-12 && f <= wall.damping() * v.max(0.0) + 1e-9, "jump at x={x} w={w}");
        }
    }

    #[test]
    fn wave_response_solves_the_loop_on_every_branch() {
        let wall = VirtualWall::paper();
        let s = wall.surface_rad();
        for &x in &[s - 0.2, s - 0.01, s - 1e-4, s, s + 1e-4, s + 0.01, s + 0.05] {
            for i in -40..=40 {
                check(&wall, x, f64::from(i) * 0.1, 1.5, 0.05);
                check(&wall, x, f64::from(i) * 0.1, 0.2, 0.001);
                check(&wall, x, f64::from(i) * 0.1, 1.5, 0.0);
            }
        }
    }
}
