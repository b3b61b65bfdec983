//! A hand gripping a multi-axis device's end effector, in task space.
//!
//! The grasp is a spring-damper from the end effector to a reference the hand moves along
//! (`f = K·(x_ref − x) + B·(ẋ_ref − ẋ)`), plus a constant push; the hand's own mass is lumped
//! into the end effector's (a rigid grip). The reference starts where the end effector
//! starts and travels at constant velocity for a while, then holds: a push along a
//! direction into a surface is a reference that ends beyond it.

/// How the hand moves and grips, in task space (`T` coordinates, metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskHand<const T: usize> {
    /// Grasp stiffness, N/m (the same along every direction).
    pub stiffness_n_per_m: f64,
    /// Grasp damping, N·s/m.
    pub damping_ns_per_m: f64,
    /// The hand's mass, kg, carried by the end effector.
    pub mass_kg: f64,
    /// The reference's velocity while it travels, m/s.
    pub velocity_m_s: [f64; T],
    /// How long the reference travels, s (then it holds).
    pub travel_s: f64,
    /// A constant force the hand adds, N.
    pub push_n: [f64; T],
}

impl<const T: usize> TaskHand<T> {
    /// A relaxed grip (200 N/m, 2 N·s/m, 0.1 kg) that holds the end effector where it starts.
    #[must_use]
    pub fn holding() -> Self {
        Self {
            stiffness_n_per_m: 200.0,
            damping_ns_per_m: 2.0,
            mass_kg: 0.1,
            velocity_m_s: [0.0; T],
            travel_s: 0.0,
            push_n: [0.0; T],
        }
    }

    /// The same grip, its reference moving `distance_m` along `direction` (normalized
    /// here) at `speed_m_s`, then holding.
    #[must_use]
    pub fn pushing(direction: [f64; T], speed_m_s: f64, distance_m: f64) -> Self {
        let norm = norm(&direction);
        let unit = if norm > 0.0 { direction.map(|d| d / norm) } else { [0.0; T] };
        Self {
            velocity_m_s: unit.map(|d| d * speed_m_s),
            travel_s: if speed_m_s > 0.0 { distance_m / speed_m_s } else { 0.0 },
            ..Self::holding()
        }
    }

    /// Where the reference is and how fast it moves at `t_s`, relative to the start.
    #[must_use]
    pub fn reference(&self, t_s: f64) -> ([f64; T], [f64; T]) {
        let moving = t_s < self.travel_s;
        let travelled = t_s.clamp(0.0, self.travel_s);
        (self.velocity_m_s.map(|v| v * travelled), if moving { self.velocity_m_s } else { [0.0; T] })
    }

    /// The force the hand applies at `t_s` to an end effector at `x` moving at `x_dot`, from
    /// a start at `start`, N.
    #[must_use]
    pub fn force(&self, t_s: f64, start: &[f64; T], x: &[f64; T], x_dot: &[f64; T]) -> [f64; T] {
        let (offset, velocity) = self.reference(t_s);
        core::array::from_fn(|i| {
            self.push_n[i]
                + self.stiffness_n_per_m * (start[i] + offset[i] - x[i])
                + self.damping_ns_per_m * (velocity[i] - x_dot[i])
        })
    }

    /// The energy stored in the grasp spring, J.
    #[must_use]
    pub fn stored_energy(&self, t_s: f64, start: &[f64; T], x: &[f64; T]) -> f64 {
        let (offset, _) = self.reference(t_s);
        let stretch: [f64; T] = core::array::from_fn(|i| start[i] + offset[i] - x[i]);
        0.5 * self.stiffness_n_per_m * norm(&stretch).powi(2)
    }
}

fn norm<const T: usize>(v: &[f64; T]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
