//! Drift compensation for an `N`-axis port: the one-axis tank's rules ([`crate::drift`]) on
//! vectors, for the VE halves ([`TaskVe`](super::TaskVe), [`JointVe`](super::JointVe)).
//!
//! Wave variables carry no position, so the VE's port drifts from the device's as on one
//! axis: at rest against a wall by `T_ve/2·B⁻¹·f` along the push (the felt stiffness is the
//! wall in series with it), and round a curved surface by an angle, which turns the normal
//! the VE pushes along against the motion (a drag). With a [`DriftTank`], every slow `u_r`
//! carries the device's measured position when it was sent (the end effector's in task
//! space, the joint angles per joint), and after each update:
//!
//! 1. what the environment dissipated is credited to the tank (its port work less the change
//!    of its stored energy);
//! 2. an update that overdraws it is made up: the outgoing wave `v_r` shrunk along itself so
//!    that `(|u_r|² − |v_r'|²)/2·T_ve` covers the deficit, then, if `v_r' = 0` is not
//!    enough, the port moved back along the update's step as far as the stored energy this
//!    releases covers the rest;
//! 3. the port moves by `gain·(x_device − x_ve)`, as far as the level pays for the energy the
//!    move stores.
//!
//! Hence, as on one axis, `Σ port work = ΔE_stored + level + discarded ≥ −E_0` with
//! `level ≥ 0`: the VE with its compensation is passive at its port, whatever the
//! corrections do. Per joint the positions are joint angles and the energy stored at `q` is
//! the environment's at `fk(q)` (none at a pose the linkage cannot reach: such a move is
//! never affordable).

use super::Vector;
use crate::drift::DriftTank;

/// What [`DriftTank::make_up_axes`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxesMadeUp<const N: usize> {
    /// The outgoing wave the VE emits, `v_r` shrunk as far as needed.
    pub v_r: Vector<N>,
    /// The VE's position, moved back along the update's step as far as needed.
    pub position: Vector<N>,
    /// The energy taken from the outgoing wave, `(|v_r|² − |v_r'|²)/2·T_ve`, J.
    pub absorbed_j: f64,
}

impl DriftTank {
    /// [`make_up`](Self::make_up) on an `N`-axis port whose stored energy at a position is
    /// `stored` (J): an overdrawn level is made up from the outgoing wave `v_r` (shrunk along
    /// itself; `half_period_s` is `T_ve/2`), then by moving the position from `after` back
    /// towards `before`. An update that is not overdrawn is left as it is.
    pub fn make_up_axes<const N: usize>(
        &mut self,
        stored: impl Fn(&Vector<N>) -> f64,
        v_r: Vector<N>,
        half_period_s: f64,
        (before, after): (&Vector<N>, &Vector<N>),
    ) -> AxesMadeUp<N> {
        let mut made = AxesMadeUp { v_r, position: *after, absorbed_j: 0.0 };
        if !self.is_overdrawn() {
            return made;
        }
        let emitted_j = v_r.norm_squared() * half_period_s;
        if emitted_j.is_finite() && emitted_j > 0.0 {
            let kept_j = emitted_j + self.level_j();
            made.v_r = if kept_j > 0.0 { v_r * libm::sqrt(kept_j / emitted_j) } else { Vector::zeros() };
            made.absorbed_j = emitted_j - made.v_r.norm_squared() * half_period_s;
            self.absorb(made.absorbed_j);
        }
        let finite = |x: &Vector<N>| x.iter().all(|c| c.is_finite());
        if !(self.is_overdrawn() && finite(before) && finite(after)) {
            return made;
        }
        let stored_after = stored(after);
        let step = before - after;
        let at = |fraction: f64| if fraction >= 1.0 { *before } else { after + step * fraction };
        let fraction = self.release(|fraction| stored_after - stored(&at(fraction)));
        made.position = at(fraction);
        made
    }

    /// [`correct`](Self::correct) on an `N`-axis port whose stored energy at a position is
    /// `stored` (J): `position` moved towards `target` by the gain, as far as the tank pays
    /// for the energy the move stores.
    pub fn correct_axes<const N: usize>(
        &mut self,
        stored: impl Fn(&Vector<N>) -> f64,
        position: &Vector<N>,
        target: &Vector<N>,
    ) -> Vector<N> {
        let step = (target - position) * self.gain();
        let finite = step.iter().chain(position.iter()).all(|c| c.is_finite());
        if !finite || step == Vector::<N>::zeros() {
            return *position;
        }
        let before = stored(position);
        let fraction = self.afford(|fraction| stored(&(position + step * fraction)) - before);
        position + step * fraction
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drift::DriftCompensation;

    /// A wall `y < 0` of 1 000 N/m: what it stores at `x`.
    fn floor(x: &Vector<2>) -> f64 {
        let depth = (-x.y).max(0.0);
        500.0 * depth * depth
    }

    fn tank(level_j: f64) -> DriftTank {
        let mut tank = DriftTank::new(DriftCompensation::Tank { gain: 0.5, capacity_j: 1.0 }).unwrap();
        tank.credit(level_j, 0.0, 0.0);
        tank
    }

    #[test]
    fn a_correction_moves_as_far_as_the_level_pays_and_spends_what_it_stores() {
        // the device 10 mm in, the VE's port 2 mm in: half the way is 6 mm in, storing 16 mJ
        let (device, port) = (Vector::<2>::new(0.01, -0.01), Vector::<2>::new(0.0, -0.002));
        let mut rich = tank(0.1);
        let moved = rich.correct_axes(floor, &port, &device);
        assert!((moved - Vector::<2>::new(0.005, -0.006)).norm() < 1e-15, "{moved:?}");
        assert!((rich.level_j() - (0.1 - (floor(&moved) - floor(&port)))).abs() < 1e-15);
        // 5 mJ pays for part of the way only, and the level ends at zero
        let mut poor = tank(0.005);
        let part = poor.correct_axes(floor, &port, &device);
        assert!(part.y < port.y && part.y > moved.y, "{part:?}");
        assert!((floor(&part) - floor(&port) - 0.005).abs() < 1e-9 && poor.level_j().abs() < 1e-9);
        // out of the wall costs nothing, and refills the tank
        let mut empty = tank(0.0);
        let out = empty.correct_axes(floor, &device, &port);
        assert!((out - Vector::<2>::new(0.005, -0.006)).norm() < 1e-15 && empty.level_j() > 0.0);
    }

    #[test]
    fn an_overdrawn_level_is_made_up_from_the_wave_then_from_the_position() {
        // 1 mJ overdrawn, the wave carrying 4 mJ out: the wave alone pays, along itself
        let mut owing = tank(-0.001);
        let v_r = Vector::<2>::new(0.3, -0.4);
        let half = 0.016; // |v|²·T/2 = 0.25·0.016 = 4 mJ
        let step = (&Vector::<2>::zeros(), &Vector::<2>::new(0.0, -0.01));
        let made = owing.make_up_axes(floor, v_r, half, step);
        assert!((made.absorbed_j - 0.001).abs() < 1e-15 && owing.level_j().abs() < 1e-15);
        assert!((made.v_r.normalize() - v_r.normalize()).norm() < 1e-12 && made.position == *step.1);
        // 10 mJ overdrawn: the wave is emptied, and the port moves back to release the rest
        let mut deep = tank(-0.01);
        let made = deep.make_up_axes(floor, v_r, half, step);
        assert_eq!(made.v_r, Vector::<2>::zeros());
        assert!(made.position.y > step.1.y && made.position.y < 0.0, "{made:?}");
        assert!(deep.level_j() >= 0.0 && deep.level_j() < 1e-9, "{}", deep.level_j());
        // not overdrawn: nothing changes
        let mut fine = tank(0.002);
        assert_eq!(
            fine.make_up_axes(floor, v_r, half, step),
            AxesMadeUp { v_r, position: *step.1, absorbed_j: 0.0 }
        );
    }

    /// Passive at its port with its compensation: over random waves, random device positions
    /// to pull towards, a coupled impedance and a rough tilted wall (or a rough ball), in task
    /// space and per joint, the work into the VE's port is at least the energy it stores, and
    /// the tank never goes below zero. Fails with the correction unpaid (the level not
    /// charged): the pulls into the wall then store energy nobody put in.
    mod passivity {
        use crate::axes::{AxesConfig, AxesVe, Impedance, JointVe, Matrix, TaskVe, Vector};
        use crate::drift::DriftCompensation;
        use haptic_hal::kinematics::{FiveBar, Kinematics};
        use haptic_ve::space::{Ball, HalfSpace, SpatialEnvironment};
        use proptest::prelude::*;

        fn config() -> AxesConfig<2> {
            let b = Matrix::<2>::new(12.0, 3.0, 3.0, 8.0);
            AxesConfig { impedance: Impedance::new(b).unwrap(), ..AxesConfig::paper(10.0).unwrap() }
        }

        fn wall() -> HalfSpace<2> {
            HalfSpace::new(Vector::<2>::new(0.0, 0.1), Vector::<2>::new(0.2, -1.0), 2000.0, 2.0)
                .unwrap()
                .with_friction(0.4)
                .unwrap()
        }

        /// Runs `ve` through `steps`, each a wave and a pull towards a position `at(pull)`;
        /// the work in less the energy stored at the end (≥ 0 is passive), and the lowest level.
        fn run<V: AxesVe<2>>(
            mut ve: V,
            start: Vector<2>,
            steps: &[([f64; 2], [f64; 2])],
            stored: impl Fn(&V) -> f64,
            level: impl Fn(&V) -> Option<f64>,
        ) -> (f64, f64) {
            ve.start(start);
            let stored_start = stored(&ve);
            let (mut work_j, mut lowest_j) = (0.0, f64::INFINITY);
            for (u, pull) in steps {
                let update = ve.step(&Vector::<2>::from(*u), &(start + Vector::<2>::from(*pull)));
                work_j += update.work_j;
                lowest_j = lowest_j.min(level(&ve).unwrap());
            }
            (work_j - (stored(&ve) - stored_start), lowest_j)
        }

        proptest! {
            #[test]
            fn in_task_space(steps in prop::collection::vec(([-3.0..3.0f64, -3.0..3.0], [-0.03..0.03f64, -0.03..0.03]), 1..80)) {
                let tank = DriftCompensation::Tank { gain: 0.5, capacity_j: 0.05 };
                for round in [false, true] {
                    let start = Vector::<2>::new(0.0, 0.095);
                    let (margin, lowest) = if round {
                        let ball = Ball::new(Vector::<2>::new(0.0, 0.14), 0.04, 2000.0, 2.0).unwrap().with_friction(0.4).unwrap();
                        let ve = TaskVe::new(ball, &config()).with_drift_compensation(tank);
                        run(ve, start, &steps, |ve| ball.stored_energy(ve.position_m()), TaskVe::tank_level_j)
                    } else {
                        let ve = TaskVe::new(wall(), &config()).with_drift_compensation(tank);
                        run(ve, start, &steps, |ve| wall().stored_energy(ve.position_m()), TaskVe::tank_level_j)
                    };
                    prop_assert!(margin > -1e-9, "the VE gave out {:.3e} J", -margin);
                    prop_assert!(lowest >= -1e-9, "the tank went to {lowest:.3e} J");
                }
            }

            #[test]
            fn per_joint(steps in prop::collection::vec(([-0.2..0.2f64, -0.2..0.2], [-0.2..0.2f64, -0.2..0.2]), 1..80)) {
                let linkage = FiveBar::haply_like();
                let tank = DriftCompensation::Tank { gain: 0.5, capacity_j: 0.05 };
                let b_q = Matrix::<2>::new(0.05, 0.01, 0.01, 0.04);
                let config = AxesConfig { impedance: Impedance::new(b_q).unwrap(), ..AxesConfig::paper(1.0).unwrap() };
                let start = Vector::<2>::from(linkage.home());
                let ve = JointVe::new(linkage, wall(), &config).with_drift_compensation(tank);
                let stored = |ve: &JointVe<2, FiveBar, HalfSpace<2>>| {
                    linkage.forward(&(*ve.angles_rad()).into()).map_or(f64::NAN, |x| wall().stored_energy(&x.into()))
                };
                let (margin, lowest) = run(ve, start, &steps, stored, JointVe::tank_level_j);
                prop_assert!(margin > -1e-9, "the VE gave out {:.3e} J", -margin);
                prop_assert!(lowest >= -1e-9, "the tank went to {lowest:.3e} J");
            }
        }
    }
}
