//! A hand gripping a multi-axis device's end effector, in task space.
//!
//! The grasp is a spring-damper from the end effector to a reference the hand moves along
//! (`f = K·(x_ref − x) + B·(ẋ_ref − ẋ)`), plus a constant push; the hand's own mass is lumped
//! into the end effector's (a rigid grip). The reference starts where the end effector
//! starts and travels at constant velocity for a while, then holds: a push along a
//! direction into a surface is a reference that ends beyond it. A second leg may follow
//! ([`TaskHand::then_sliding`], [`TaskHand::then_circling`]): from a later time, the
//! reference travels again, along another direction or round a circle, then holds; pushed
//! into a surface and then moved along it, the hand slides the end effector over it.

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
    /// The reference's velocity along its second leg, m/s.
    pub slide_velocity_m_s: [f64; T],
    /// When the second leg starts, s.
    pub slide_from_s: f64,
    /// How long it lasts, s (0: no second leg).
    pub slide_s: f64,
    /// The radius of the circle the second leg turns round, m (0: it goes straight).
    pub slide_turn_radius_m: f64,
    /// The unit direction from the second leg's start towards its circle's centre
    /// (across its velocity).
    pub slide_turn_towards: [f64; T],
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
            slide_velocity_m_s: [0.0; T],
            slide_from_s: 0.0,
            slide_s: 0.0,
            slide_turn_radius_m: 0.0,
            slide_turn_towards: [0.0; T],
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

    /// The same hand, its reference then travelling `distance_m` along `direction`
    /// (normalized here) at `speed_m_s` from `from_s` on, then holding again.
    ///
    /// ```
    /// use haptic_sim::task_hand::TaskHand;
    /// // 20 mm along +y in 0.4 s, then from 1 s on 30 mm along +x in 0.6 s
    /// let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.02).then_sliding([1.0, 0.0], 0.05, 0.03, 1.0);
    /// let (x, v) = hand.reference(1.3);
    /// assert!((x[0] - 0.015).abs() < 1e-12 && (x[1] - 0.02).abs() < 1e-12 && v == [0.05, 0.0]);
    /// assert_eq!(hand.reference(5.0).1, [0.0, 0.0]);
    /// ```
    #[must_use]
    pub fn then_sliding(self, direction: [f64; T], speed_m_s: f64, distance_m: f64, from_s: f64) -> Self {
        let leg = Self::pushing(direction, speed_m_s, distance_m);
        Self {
            slide_velocity_m_s: leg.velocity_m_s,
            slide_from_s: from_s,
            slide_s: leg.travel_s,
            slide_turn_radius_m: 0.0,
            slide_turn_towards: [0.0; T],
            ..self
        }
    }

    /// The same hand, its reference then travelling `distance_m` of arc at `speed_m_s` round
    /// the circle of radius `radius_m` whose centre lies `towards` (normalized here) of where
    /// the leg starts, setting off along `direction` (normalized, across `towards`), from
    /// `from_s` on, then holding again. A reference pushed into a ball and circling its
    /// centre slides the end effector round its surface.
    ///
    /// ```
    /// use haptic_sim::task_hand::TaskHand;
    /// // a quarter circle of radius 20 mm round (0, 20 mm), setting off along +x
    /// let quarter = core::f64::consts::FRAC_PI_2 * 0.02;
    /// let hand = TaskHand::holding().then_circling([1.0, 0.0], [0.0, 1.0], 0.02, 0.05, quarter, 0.0);
    /// let (x, v) = hand.reference(quarter / 0.05 - 1e-9);
    /// assert!((x[0] - 0.02).abs() < 1e-9 && (x[1] - 0.02).abs() < 1e-9 && (v[1] - 0.05).abs() < 1e-9);
    /// ```
    #[must_use]
    pub fn then_circling(
        self,
        direction: [f64; T],
        towards: [f64; T],
        radius_m: f64,
        speed_m_s: f64,
        distance_m: f64,
        from_s: f64,
    ) -> Self {
        let towards = Self::pushing(towards, 1.0, 0.0).velocity_m_s;
        Self {
            slide_turn_radius_m: radius_m.max(0.0),
            slide_turn_towards: towards,
            ..self.then_sliding(direction, speed_m_s, distance_m, from_s)
        }
    }

    /// Where the reference is and how fast it moves at `t_s`, relative to the start.
    #[must_use]
    pub fn reference(&self, t_s: f64) -> ([f64; T], [f64; T]) {
        let (first, first_velocity) = leg(&self.velocity_m_s, t_s, self.travel_s);
        if self.slide_s <= 0.0 {
            return (first, first_velocity);
        }
        let (second, second_velocity) = if self.slide_turn_radius_m > 0.0 {
            self.arc(t_s - self.slide_from_s)
        } else {
            leg(&self.slide_velocity_m_s, t_s - self.slide_from_s, self.slide_s)
        };
        (
            core::array::from_fn(|i| first[i] + second[i]),
            core::array::from_fn(|i| first_velocity[i] + second_velocity[i]),
        )
    }

    /// Where the circling leg is and how fast, `t_s` after it started: with `c` towards the
    /// centre, `ê` the start's direction and `ω = s/ρ`, `ρ·(c·(1 − cos ωt) + ê·sin ωt)` at
    /// `s·(c·sin ωt + ê·cos ωt)`.
    fn arc(&self, t_s: f64) -> ([f64; T], [f64; T]) {
        let speed = norm(&self.slide_velocity_m_s);
        let radius = self.slide_turn_radius_m;
        let moving = (0.0..self.slide_s).contains(&t_s);
        let angle = speed / radius * t_s.clamp(0.0, self.slide_s.max(0.0));
        let (sin, cos) = angle.sin_cos();
        let heading = self.slide_velocity_m_s.map(|v| if speed > 0.0 { v / speed } else { 0.0 });
        let c = &self.slide_turn_towards;
        let offset = core::array::from_fn(|i| radius * (c[i] * (1.0 - cos) + heading[i] * sin));
        let velocity =
            if moving { core::array::from_fn(|i| speed * (c[i] * sin + heading[i] * cos)) } else { [0.0; T] };
        (offset, velocity)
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

/// Where a leg travelling at `velocity` for `duration_s` is, and how fast, `t_s` after it
/// started (before it: at its start, still).
fn leg<const T: usize>(velocity: &[f64; T], t_s: f64, duration_s: f64) -> ([f64; T], [f64; T]) {
    let moving = (0.0..duration_s).contains(&t_s);
    let travelled = t_s.clamp(0.0, duration_s.max(0.0));
    (velocity.map(|v| v * travelled), if moving { *velocity } else { [0.0; T] })
}

fn norm<const T: usize>(v: &[f64; T]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circling_reference_stays_on_its_circle_at_its_speed_and_is_continuous() {
        // pushed 20 mm along +y, then 1 s later round the centre 30 mm further on, setting off
        // along +x, 60 mm of arc at 5 cm/s
        let hand = TaskHand::pushing([0.0, 1.0], 0.05, 0.02).then_circling(
            [1.0, 0.0],
            [0.0, 2.0],
            0.03,
            0.05,
            0.06,
            1.4,
        );
        let centre = [0.0, 0.05];
        let (mut previous, dt) = (hand.reference(1.4).0, 1e-4);
        let mut t = 1.4 + dt;
        while t < 2.6 {
            let (x, v) = hand.reference(t);
            let r = ((x[0] - centre[0]).powi(2) + (x[1] - centre[1]).powi(2)).sqrt();
            assert!((r - 0.03).abs() < 1e-12, "off the circle at {t}: {r}");
            assert!((norm(&v) - 0.05).abs() < 1e-12, "speed at {t}");
            // the velocity is the position's derivative
            let moved = [(x[0] - previous[0]) / dt, (x[1] - previous[1]) / dt];
            assert!(norm(&[moved[0] - v[0], moved[1] - v[1]]) < 1e-4, "at {t}: {moved:?} vs {v:?}");
            previous = x;
            t += dt;
        }
        // before the leg, the push's end; after it, held 2 rad round
        assert_eq!(hand.reference(1.0), ([0.0, 0.02], [0.0, 0.0]));
        let (end, still) = hand.reference(3.0);
        let expected = [0.03 * 2f64.sin(), 0.05 - 0.03 * 2f64.cos()];
        assert!(norm(&[end[0] - expected[0], end[1] - expected[1]]) < 1e-12 && still == [0.0, 0.0]);
    }
}
