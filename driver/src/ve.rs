//! The virtual environment: the paper's spring-damper wall (Sec. V-A), and where the VE
//! evaluates its spring during an update.

use haptic_hal::range::{finite, non_negative, OutOfRange};

/// Where a VE update evaluates the environment's spring: at the end of the VE step
/// (implicit, backward Euler) or at its start (explicit, forward Euler).
///
/// The choice moves the comparison between schemes as much as the rate transitions do. An
/// implicit spring `K·(x + ẋ·T_ve)` dissipates `K·Δx²/2` per update (a damper `K·T_ve` in
/// disguise: 5 N·m·s/rad for the paper's wall), an explicit one `K·x` generates as much. The
/// schemes' defaults keep their history: the wave VE solves its loop implicitly (passive by
/// construction), the conventional VE evaluates the paper's `K(θ − θ_w) + D·θ̇` at the
/// sample it receives (explicit). `haptic sweep zwidth` reports both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "std", serde(rename_all = "kebab-case"))]
pub enum Integration {
    /// The spring at the end of the VE step.
    Implicit,
    /// The spring at the start of the VE step.
    Explicit,
}

impl Integration {
    /// The name used on the command line and in summaries.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Implicit => "implicit",
            Self::Explicit => "explicit",
        }
    }

    /// How far ahead of the sample the spring is evaluated, s, in a VE step of `period_s`.
    #[must_use]
    pub fn lookahead(self, period_s: f64) -> f64 {
        match self {
            Self::Implicit => period_s,
            Self::Explicit => 0.0,
        }
    }
}

/// A virtual environment as the two kinds of rate-transition scheme see it.
pub trait Environment {
    /// The reaction force (N·m) at a sampled position and velocity: what a power-variable
    /// scheme (conventional, single-rate) computes each VE update.
    fn force(&self, position_rad: f64, velocity_rad_s: f64) -> f64;

    /// The velocity and force the environment takes on when driven through a wave port:
    /// the solution `ẋ` of `b·ẋ + f(x + ẋ·dt, ẋ) = w`, where `w = √(2b)·u_r` and the force
    /// is evaluated `dt` into the step (`dt = T_ve`: at its end, implicit; `dt = 0`: at its
    /// start, explicit).
    fn wave_response(&self, position_rad: f64, w: f64, b: f64, dt_s: f64) -> (f64, f64);

    /// How far the position is inside the environment's surface, rad (zero outside).
    fn penetration(&self, position_rad: f64) -> f64;

    /// The energy the environment stores at a position, J (its potential; zero at rest in
    /// free space).
    fn stored_energy(&self, position_rad: f64) -> f64;
}

/// A unilateral spring-damper wall: `f = K·(θ − θ_w) + D·θ̇` while `θ > θ_w`, else 0.
///
/// Deviation from the paper, on purpose: the force is clamped at zero, so the wall pushes
/// and never pulls. The paper's formula pulls (a "sticky" wall) when the handle leaves fast
/// enough that `D·θ̇ < −K·(θ − θ_w)`; the clamp keeps the wall passive and makes
/// `b·ẋ + f(ẋ)` non-decreasing in `ẋ`, so the wave loop has exactly one solution.
///
/// ```
/// use haptic_driver::ve::{Environment, VirtualWall};
/// let wall = VirtualWall::paper();
/// assert_eq!(wall.force(1.0, 5.0), 0.0);                      // outside: no force
/// let inside = wall.surface_rad() + 0.01;
/// assert!((wall.force(inside, 0.0) - 1.0).abs() < 1e-12);    // 100 N·m/rad × 10 mrad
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
    fn force(&self, position_rad: f64, velocity_rad_s: f64) -> f64 {
        self.contact_force(position_rad - self.surface_rad, velocity_rad_s)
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
    fn wave_response(&self, position_rad: f64, w: f64, b: f64, dt_s: f64) -> (f64, f64) {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `b·ẋ + f(x + ẋ·dt, ẋ) = w` holds at the returned solution, or the solution is on the
    /// surface with a force inside the damper's jump.
    fn check(wall: &VirtualWall, x: f64, w: f64, b: f64, dt: f64) {
        let (v, f) = wall.wave_response(x, w, b, dt);
        assert!((b * v + f - w).abs() < 1e-9 * (1.0 + w.abs()), "balance at x={x} w={w}");
        let end = x + v * dt - wall.surface_rad();
        if end.abs() > 1e-12 {
            let expected = wall.force(x + v * dt, v);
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
