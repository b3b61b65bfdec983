//! A flat wall in the plane or in space: a half-space with normal stiffness and damping, and
//! Coulomb friction along its surface.

use super::{finite_point, friction, unit, Contact, Matrix, SpatialEnvironment, Vector};
use crate::Step;
use haptic_hal::range::{non_negative, OutOfRange};

/// The half-space `nᵀ·(x − p) < 0` behind a plane through `p` with unit normal `n` (pointing
/// out, into free space): inside, at depth `d = −nᵀ·(x − p)`, it pushes back along `n` with
/// `φ = K·d + D·ḋ` (never pulling, `φ ≥ 0`). Its surface is frictionless unless made
/// otherwise by [`with_friction`](Self::with_friction). The one-axis
/// [`VirtualWall`](crate::VirtualWall) is its `N = 1` case with `n = −1`.
///
/// ```
/// use haptic_ve::space::{HalfSpace, SpatialEnvironment, Vector};
/// use haptic_ve::{Integration, Step};
/// // the floor y < 0 of the plane, 1000 N/m
/// let floor = HalfSpace::new(Vector::<2>::zeros(), Vector::<2>::new(0.0, 1.0), 1000.0, 0.0).unwrap();
/// let step = Step::new(0.05, Integration::Explicit);
/// let f = floor.force(&Vector::<2>::new(0.3, -0.01), &Vector::<2>::zeros(), step);
/// assert!((f - Vector::<2>::new(0.0, -10.0)).norm() < 1e-12); // the port pushes down on it
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSpace<const N: usize> {
    point: Vector<N>,
    normal: Vector<N>,
    stiffness: f64,
    damping: f64,
    friction: f64,
}

/// At most this many alternations of the normal and the tangential solve in a wave update
/// with friction under a coupled impedance (an isotropic one needs two).
const CONTACT_SWEEPS: u32 = 50;

impl<const N: usize> HalfSpace<N> {
    /// The wall through `point_m` with outward `normal` (normalized here), stiffness
    /// `stiffness_n_per_m` and damping `damping_ns_per_m` along it.
    ///
    /// # Errors
    /// [`OutOfRange`] for a non-finite point, a zero or non-finite normal, or a negative or
    /// non-finite stiffness or damping.
    pub fn new(
        point_m: Vector<N>,
        normal: Vector<N>,
        stiffness_n_per_m: f64,
        damping_ns_per_m: f64,
    ) -> Result<Self, OutOfRange> {
        finite_point("wall-point", &point_m)?;
        Ok(Self {
            point: point_m,
            normal: unit("wall-normal", &normal)?,
            stiffness: non_negative("stiffness", stiffness_n_per_m)?,
            damping: non_negative("wall-damping", damping_ns_per_m)?,
            friction: 0.0,
        })
    }

    /// The same wall with Coulomb friction of coefficient `coefficient` along its surface:
    /// pressed with the push `φ`, the port sticks while the traction that holds it is within
    /// `μ·φ`, and slides against `μ·φ` otherwise (exactly, in a wave update: see
    /// [`wave_response`](SpatialEnvironment::wave_response)). Friction stores nothing; it only
    /// takes energy in.
    ///
    /// ```
    /// use haptic_ve::space::{HalfSpace, Matrix, SpatialEnvironment, Vector};
    /// use haptic_ve::{Integration, Step};
    /// let floor = HalfSpace::new(Vector::<2>::zeros(), Vector::<2>::new(0.0, 1.0), 1000.0, 0.0)
    ///     .unwrap()
    ///     .with_friction(0.5)
    ///     .unwrap();
    /// // 10 mm in and sliding along +x: 10 N down, 5 N of friction against the slide
    /// let f = floor.force(&Vector::<2>::new(0.0, -0.01), &Vector::<2>::new(0.1, 0.0), Step::new(0.0, Integration::Explicit));
    /// assert!((f - Vector::<2>::new(5.0, -10.0)).norm() < 1e-12);
    /// // a wave pressing down (φ = 3.3 N) and pulling sideways with less than μ·φ: it sticks
    /// let b = Matrix::<2>::from_diagonal_element(10.0);
    /// let step = Step::new(0.05, Integration::Implicit);
    /// let (v, f) = floor.wave_response(&Vector::<2>::new(0.0, -0.01), &Vector::<2>::new(0.5, -2.0), &b, step);
    /// assert!(v.x.abs() < 1e-12 && (f.x - 0.5).abs() < 1e-12);
    /// // pulling with more: it slides, held back by μ·φ
    /// let (v, f) = floor.wave_response(&Vector::<2>::new(0.0, -0.01), &Vector::<2>::new(3.0, -2.0), &b, step);
    /// assert!(v.x > 0.0 && (f.x / -f.y - 0.5).abs() < 1e-12);
    /// ```
    ///
    /// # Errors
    /// [`OutOfRange`] for a negative or non-finite coefficient.
    pub fn with_friction(self, coefficient: f64) -> Result<Self, OutOfRange> {
        Ok(Self { friction: non_negative("friction", coefficient)?, ..self })
    }

    /// The coefficient of Coulomb friction along the surface (0: frictionless).
    #[must_use]
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// The outward unit normal.
    #[must_use]
    pub fn normal(&self) -> &Vector<N> {
        &self.normal
    }

    /// How far `position_m` is inside, m (negative outside).
    #[must_use]
    pub fn depth(&self, position_m: &Vector<N>) -> f64 {
        -self.normal.dot(&(position_m - self.point))
    }

    /// The frictionless wave response (see [`wave_response`](SpatialEnvironment::wave_response))
    /// through `b_inverse = B⁻¹`.
    fn frictionless_response(
        &self,
        position_m: &Vector<N>,
        w: &Vector<N>,
        b_inverse: &Matrix<N>,
        step: Step,
    ) -> (Vector<N>, Vector<N>) {
        let dt_s = step.lookahead_s;
        let free = b_inverse * w;
        let depth = self.depth(position_m);
        let free_rate = -self.normal.dot(&free);
        if self.push(depth + free_rate * dt_s, free_rate) == 0.0 {
            return (free, Vector::zeros());
        }
        let compliance = self.normal.dot(&(b_inverse * self.normal));
        let solve = |push: f64| {
            let velocity = free + b_inverse * self.normal * push;
            (velocity, -self.normal * push)
        };
        let a = self.stiffness * depth;
        let c = self.damping + self.stiffness * dt_s;
        let push = (a + c * free_rate) / (1.0 + c * compliance);
        let rate = free_rate - compliance * push;
        if depth + rate * dt_s > 0.0 && push >= 0.0 {
            return solve(push);
        }
        if dt_s <= 0.0 {
            return solve(push.max(0.0));
        }
        // on the surface at the end of the step: ḋ = −d/Δt
        solve((free_rate + depth / dt_s) / compliance)
    }

    /// The normal push `φ ≥ 0` at depth `depth` (at the end of the step) and depth rate.
    fn push(&self, depth: f64, depth_rate: f64) -> f64 {
        if depth > 0.0 {
            (self.stiffness * depth + self.damping * depth_rate).max(0.0)
        } else {
            0.0
        }
    }
}

impl<const N: usize> SpatialEnvironment<N> for HalfSpace<N> {
    fn name(&self) -> &'static str {
        "half-space"
    }

    fn force(&self, position_m: &Vector<N>, velocity_m_s: &Vector<N>, step: Step) -> Vector<N> {
        let rate = -self.normal.dot(velocity_m_s);
        let depth = self.depth(position_m) + rate * step.lookahead_s;
        let push = self.push(depth, rate);
        // the port pushes into the wall (−φ·n) and, sliding, along its slide (μ·φ)
        friction::sliding(&self.normal, velocity_m_s, self.friction * push) - self.normal * push
    }

    fn stored_energy(&self, position_m: &Vector<N>) -> f64 {
        let depth = self.depth(position_m).max(0.0);
        0.5 * self.stiffness * depth * depth
    }

    /// Exact: with `f = −φ·n`, `B·ẋ + f = w` gives `ẋ = B⁻¹(w + φ·n)`, so the depth rate
    /// `ḋ = ḋ_free − s·φ` with `s = nᵀB⁻¹n` and `ḋ_free = −nᵀB⁻¹w`; in contact
    /// `φ = K·(d + ḋ·Δt) + D·ḋ`, one linear equation in `φ`. Where its solution would pull
    /// (or leave the wall within the step), the port ends the step on the surface.
    ///
    /// With friction, `f = −φ·n + f_t`: the traction `f_t` for a push `φ` is solved exactly
    /// (sticking, or sliding on the rim of the disc `μ·φ`), and the push for a traction as
    /// above with `w − f_t`, alternately until the push no longer changes. Under an isotropic
    /// `B` the traction does not move the port along `n`, and two solves are exact; under a
    /// coupled one the alternation converges to rounding within a few. The port's velocity is
    /// always `B⁻¹(w − f)`, so the balance is exact whatever the alternation stopped at.
    fn wave_response(
        &self,
        position_m: &Vector<N>,
        w: &Vector<N>,
        b: &Matrix<N>,
        step: Step,
    ) -> (Vector<N>, Vector<N>) {
        let Some(compliance) = b.try_inverse() else {
            return (Vector::from_element(f64::NAN), Vector::from_element(f64::NAN));
        };
        let (velocity, force) = self.frictionless_response(position_m, w, &compliance, step);
        if self.friction == 0.0 || force == Vector::<N>::zeros() {
            return (velocity, force);
        }
        let mut push = -self.normal.dot(&force);
        let mut traction = Vector::<N>::zeros();
        for _ in 0..CONTACT_SWEEPS {
            traction = friction::traction(
                &self.normal,
                &compliance,
                &(w + self.normal * push),
                self.friction * push,
            );
            let (_, force) = self.frictionless_response(position_m, &(w - traction), &compliance, step);
            let next = -self.normal.dot(&force);
            let settled = (next - push).abs() <= 1e-13 * push.abs().max(1e-300);
            push = next;
            if settled {
                break;
            }
        }
        // the traction for the push the loop ended at, on its disc
        let traction = if traction.norm() > self.friction * push {
            traction * (self.friction * push / traction.norm())
        } else {
            traction
        };
        let force = traction - self.normal * push;
        (compliance * (w - force), force)
    }
    fn contact(&self, position_m: &Vector<N>) -> Option<Contact<N>> {
        let depth_m = self.depth(position_m);
        (depth_m > 0.0).then_some(Contact { normal: self.normal, depth_m })
    }

    fn surface_stiffness(&self) -> Option<f64> {
        Some(self.stiffness)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Environment, Integration, VirtualWall};

    #[test]
    fn bad_walls_are_refused_by_name() {
        extern crate std;
        use std::string::ToString;
        let (p, n) = (Vector::<2>::zeros(), Vector::<2>::new(0.0, 1.0));
        let refused = |r: Result<HalfSpace<2>, OutOfRange>| r.unwrap_err().to_string();
        assert!(refused(HalfSpace::new(Vector::<2>::new(f64::NAN, 0.0), n, 1.0, 0.0)).contains("wall-point"));
        assert!(refused(HalfSpace::new(p, Vector::<2>::zeros(), 1.0, 0.0)).contains("wall-normal"));
        assert!(refused(HalfSpace::new(p, Vector::<2>::new(f64::INFINITY, 0.0), 1.0, 0.0))
            .contains("wall-normal"));
        assert!(refused(HalfSpace::new(p, n, -1.0, 0.0)).contains("stiffness"));
        assert!(refused(HalfSpace::new(p, n, 1.0, f64::NAN)).contains("wall-damping"));
        assert_eq!(HalfSpace::new(p, Vector::<2>::new(0.0, 3.0), 1.0, 0.0).unwrap().normal(), &n);
    }

    #[test]
    fn one_axis_is_the_virtual_wall() {
        let wall = VirtualWall::paper();
        let space = HalfSpace::new(
            Vector::<1>::new(wall.surface_rad()),
            Vector::<1>::new(-1.0),
            wall.stiffness(),
            wall.damping(),
        )
        .unwrap();
        let b = 1.5;
        for integration in [Integration::Implicit, Integration::Explicit] {
            let step = Step::new(0.05, integration);
            for x in [1.5, 1.57, 1.58, 1.6, 1.7] {
                for w in [-3.0, -0.5, 0.0, 0.2, 1.0, 4.0] {
                    let (v1, f1) = wall.wave_response(x, w, b, step);
                    let (v, f) = space.wave_response(
                        &Vector::<1>::new(x),
                        &Vector::<1>::new(w),
                        &Matrix::<1>::new(b),
                        step,
                    );
                    assert!(
                        (v[0] - v1).abs() < 1e-12 * (1.0 + v1.abs()),
                        "velocity at x={x} w={w}: {} vs {v1}",
                        v[0]
                    );
                    assert!(
                        (f[0] - f1).abs() < 1e-12 * (1.0 + f1.abs()),
                        "force at x={x} w={w}: {} vs {f1}",
                        f[0]
                    );
                }
            }
        }
    }

    #[test]
    fn the_wave_response_balances_and_matches_the_force_law_under_a_coupled_impedance() {
        let wall =
            HalfSpace::new(Vector::<2>::new(0.0, 0.16), Vector::<2>::new(0.3, -1.0), 2000.0, 3.0).unwrap();
        let b = Matrix::<2>::new(8.0, 2.5, 2.5, 5.0);
        let step = Step::new(0.05, Integration::Implicit);
        for (x, w) in [
            ([0.0, 0.165], [0.0, 0.0]),
            ([0.01, 0.17], [1.0, -2.0]),
            ([0.0, 0.15], [0.5, 3.0]),
            ([0.0, 0.161], [0.0, -5.0]),
        ] {
            let (x, w) = (Vector::<2>::from(x), Vector::<2>::from(w));
            let (v, f) = wall.wave_response(&x, &w, &b, step);
            assert!((b * v + f - w).norm() < 1e-9 * (1.0 + w.norm()), "balance at {x:?}, {w:?}");
            // the force is along the normal, never pulling
            assert!(f.dot(wall.normal()) <= 1e-12);
            assert!((f - wall.normal() * f.dot(wall.normal())).norm() < 1e-12);
            let end_depth = wall.depth(&(x + v * step.lookahead_s));
            if end_depth.abs() > 1e-12 {
                let expected = wall.force(&x, &v, step);
                assert!(
                    (f - expected).norm() < 1e-9 * (1.0 + f.norm()),
                    "at {x:?}, {w:?}: {f:?} vs {expected:?}"
                );
            }
        }
    }

    #[test]
    fn with_friction_the_wave_response_balances_sticks_or_slides_and_only_takes_energy_in() {
        // a tilted wall in space under a coupled impedance: the push obeys the wall's law at
        // the end of the step, the traction is on the disc μ·φ (on its rim along the slide,
        // or holding the port still), and the surface takes in μ·φ·|ẋ_t| ≥ 0
        let normal = Vector::<3>::new(0.3, -1.0, 0.2);
        let wall = HalfSpace::new(Vector::<3>::new(0.0, 0.16, 0.0), normal, 2000.0, 3.0)
            .unwrap()
            .with_friction(0.6)
            .unwrap();
        let n = *wall.normal();
        let b = Matrix::<3>::new(8.0, 2.5, 1.0, 2.5, 5.0, -0.5, 1.0, -0.5, 6.0);
        let step = Step::new(0.05, Integration::Implicit);
        let (mut stuck, mut slid) = (0, 0);
        for (x, w) in [
            ([0.0, 0.165, 0.0], [0.3, 1.0, 0.0]),
            ([0.01, 0.17, 0.0], [1.0, 2.0, -3.0]),
            ([0.0, 0.163, 0.01], [-4.0, 3.0, 2.0]),
            ([0.0, 0.161, 0.0], [0.1, 0.5, 0.1]),
            ([0.02, 0.18, -0.01], [6.0, 1.0, 0.0]),
            ([0.02, 0.18, -0.01], [6.0, 8.0, 0.0]),
            ([0.0, 0.17, 0.0], [-1.0, 4.0, 5.0]),
        ] {
            let (x, w) = (Vector::<3>::from(x), Vector::<3>::from(w));
            let (v, f) = wall.wave_response(&x, &w, &b, step);
            assert!((b * v + f - w).norm() < 1e-9 * (1.0 + w.norm()), "balance at {x:?}, {w:?}");
            let push = -f.dot(&n);
            let traction = f + n * push;
            let end_depth = wall.depth(&(x + v * step.lookahead_s));
            if push == 0.0 {
                assert_eq!(f, Vector::<3>::zeros(), "pulled off: nothing at {x:?}, {w:?}");
                continue;
            }
            let law = wall.stiffness * end_depth + wall.damping * -n.dot(&v);
            assert!((push - law).abs() < 1e-9 * (1.0 + push), "push {push} vs the law's {law}");
            assert!(traction.norm() <= 0.6 * push * (1.0 + 1e-12), "outside the disc");
            let slide = v + n * -n.dot(&v);
            assert!(slide.dot(&traction) >= 0.0, "the surface gave out energy");
            if slide.norm() < 1e-9 {
                stuck += 1;
            } else {
                slid += 1;
                assert!((traction.norm() / (0.6 * push) - 1.0).abs() < 1e-9, "sliding inside the rim");
                assert!((f - wall.force(&x, &v, step)).norm() < 1e-9 * (1.0 + f.norm()), "the force law");
            }
        }
        assert!(stuck > 0 && slid > 0, "stuck {stuck}, slid {slid}");
        // a frictionless wall is the same wall with friction 0
        let plain = HalfSpace::new(Vector::<3>::new(0.0, 0.16, 0.0), normal, 2000.0, 3.0).unwrap();
        assert_eq!(plain, plain.with_friction(0.0).unwrap());
        extern crate std;
        use std::string::ToString;
        assert!(plain.with_friction(-0.1).unwrap_err().to_string().contains("friction"));
    }
}
