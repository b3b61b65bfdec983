//! Virtual environments: the API the schemes are generic over, a generic solver for the wave
//! port's algebraic loop, and a library of passive 1-DOF environments.
//!
//! # The two causalities
//! A VE update lasts `T_ve` ([`Step::duration_s`]). The schemes pose it in one of two ways:
//!
//! * **Power** (conventional, single-rate): the VE receives a sampled position and velocity of
//!   the handle and answers with a force ([`Environment::power_step`]).
//! * **Wave** (the paper): the VE sees the wave port of eq. 9, a force source `w = √(2b)·u_r`
//!   behind the impedance `b`, and must find the port's velocity `ẋ` and force `f` with
//!   `b·ẋ + f = w` at the end of the step; `v_r` follows from `f` ([`Environment::wave_step`]).
//!
//! An environment implements [`Environment::force`], a *trial* step: the force it would
//! answer if the port moved from `x` at `ẋ` over the step, without changing its state; and
//! [`Environment::advance`], which commits a step once its velocity and force are known. The
//! wave loop is then solved by [`solve::wave_port`] (monotone root finding on trial steps);
//! environments that know their structure override [`Environment::wave_response`] with the
//! exact solution (the wall, the spring, the friction field). An environment that cannot run
//! a trial step cheaply (a physics engine) overrides [`Environment::wave_step`] and
//! [`Environment::power_step`] instead.
//!
//! # Energy
//! Every environment reports the energy it stores ([`Environment::stored_energy`]), so the
//! run's ledger shows `E_ve = ΔE_stored + dissipated`: an environment is passive at its port
//! when, over any sequence of updates, the work into its port `Σ ẋ·f·T_ve` is at least the
//! change of its stored energy. Each environment's documentation says why it is (with the
//! spring evaluated at the end of the step, [`Integration::Implicit`]); property tests check
//! it under random wave and power inputs.
//!
//! # The library
//! [`VirtualWall`] (the paper's, default), [`Detents`], [`Block`], [`FrictionField`],
//! [`Spring`]; [`Library`] holds any of them behind one statically dispatched type.

#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod block;
mod detents;
mod friction;
mod library;
pub mod solve;
pub mod space;
mod spring;
mod wall;

pub use block::{Block, BlockParams};
pub use detents::Detents;
pub use friction::FrictionField;
pub use library::{Library, Never};
pub use spring::Spring;
pub use wall::VirtualWall;

use haptic_hal::range::OutOfRange;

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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Integration {
    /// The spring at the end of the VE step.
    Implicit,
    /// The spring at the start of the VE step.
    Explicit,
}

haptic_hal::names!(Integration { Implicit => "implicit", Explicit => "explicit" });

impl Integration {
    /// How far ahead of the sample the spring is evaluated, s, in a VE step of `period_s`.
    #[must_use]
    pub fn lookahead(self, period_s: f64) -> f64 {
        match self {
            Self::Implicit => period_s,
            Self::Explicit => 0.0,
        }
    }
}

/// One VE update as a scheme poses it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// How long the update lasts, `T_ve`, s.
    pub duration_s: f64,
    /// How far into the update the environment evaluates the port's position, s: the whole
    /// step for [`Integration::Implicit`], zero for [`Integration::Explicit`].
    pub lookahead_s: f64,
}

impl Step {
    /// An update of `duration_s`, its spring evaluated as `integration` says.
    #[must_use]
    pub fn new(duration_s: f64, integration: Integration) -> Self {
        Self { duration_s, lookahead_s: integration.lookahead(duration_s) }
    }

    /// Whether the environment is evaluated at the end of the step.
    #[must_use]
    pub fn is_implicit(&self) -> bool {
        self.lookahead_s > 0.0
    }
}

/// The most planar bodies [`PlanarBodies`] holds (a physics engine's first ones).
pub const MAX_BODIES: usize = 16;

/// A body in the plane of the handle, for the scene: its centre, orientation and size.
///
/// The plane's origin is the handle's pivot; `x` points along the handle at angle zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanarBody {
    /// Centre, m.
    pub x_m: f32,
    /// Centre, m.
    pub y_m: f32,
    /// Orientation about the pivot's axis, rad.
    pub angle_rad: f32,
    /// Half its extent along its own x axis, m.
    pub half_width_m: f32,
    /// Half its extent along its own y axis, m.
    pub half_height_m: f32,
}

/// The bodies in the plane an environment shows (a physics engine's), the first
/// [`MAX_BODIES`], for the scene: held in place, without allocating.
///
/// ```
/// use haptic_ve::{PlanarBodies, PlanarBody};
///
/// let mut bodies = PlanarBodies::new();
/// assert!(bodies.push(PlanarBody { x_m: 0.1, ..PlanarBody::default() }));
/// assert_eq!(bodies.as_slice().len(), 1);
/// bodies.clear();
/// assert!(bodies.as_slice().is_empty());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct PlanarBodies {
    bodies: [PlanarBody; MAX_BODIES],
    count: u8,
}

impl PlanarBodies {
    /// None.
    #[must_use]
    pub const fn new() -> Self {
        const ORIGIN: PlanarBody =
            PlanarBody { x_m: 0.0, y_m: 0.0, angle_rad: 0.0, half_width_m: 0.0, half_height_m: 0.0 };
        Self { bodies: [ORIGIN; MAX_BODIES], count: 0 }
    }

    /// The bodies `environment` shows now ([`Environment::bodies`] into new storage).
    #[must_use]
    pub fn of<E: Environment + ?Sized>(environment: &E) -> Self {
        let mut bodies = Self::new();
        environment.bodies(&mut bodies);
        bodies
    }

    /// The bodies held, in the order pushed.
    #[must_use]
    pub fn as_slice(&self) -> &[PlanarBody] {
        &self.bodies[..usize::from(self.count)]
    }

    /// Forgets every body (the storage is not cleared: only the count).
    pub fn clear(&mut self) {
        self.count = 0;
    }

    /// Adds `body`; `false` (and nothing added) once [`MAX_BODIES`] are held.
    pub fn push(&mut self, body: PlanarBody) -> bool {
        let Some(slot) = self.bodies.get_mut(usize::from(self.count)) else { return false };
        *slot = body;
        self.count += 1;
        true
    }
}

impl Default for PlanarBodies {
    fn default() -> Self {
        Self::new()
    }
}

/// Equal when they hold the same bodies (what lies beyond the count is not compared).
impl PartialEq for PlanarBodies {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

/// What an environment shows of itself after an update, for the recording and the scene
/// (its planar bodies, if it has any, come apart: [`Environment::bodies`]).
///
/// Serialized (feature `serde`) as `surface_rad`, `body_rad` and `body_velocity_rad_s`, in
/// that order (a wire carries them).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EnvironmentState {
    /// The angle of the surface the handle meets from below, rad, if the environment has one
    /// (the wall's `θ_w`, the block's face).
    pub surface_rad: Option<f64>,
    /// The environment's own body on the handle's arc, if it has one (the block): angle, rad.
    pub body_rad: Option<f64>,
    /// Its velocity, rad/s.
    pub body_velocity_rad_s: Option<f64>,
}

/// A surface the handle meets from below, as an environment describes its contact for a
/// local rendering ([`Environment::contact_model`]): with `p = θ − surface_rad` the
/// penetration and `θ̇` the velocity, the force is `max(0, K·p + D·θ̇)` for `p > 0`, else 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactModel {
    /// The surface's angle, rad.
    pub surface_rad: f64,
    /// Its spring `K`, N·m/rad.
    pub stiffness_nm_per_rad: f64,
    /// Its damper `D`, N·m·s/rad.
    pub damping_nms_per_rad: f64,
}

/// A virtual environment, as both kinds of rate-transition scheme see it.
///
/// Implement [`force`](Self::force) (a trial step), [`stored_energy`](Self::stored_energy),
/// and, for an environment with state of its own, [`advance`](Self::advance); the schemes
/// call only [`power_step`](Self::power_step) and [`wave_step`](Self::wave_step), whose
/// defaults are built from those.
///
/// ```
/// use haptic_ve::{Environment, Integration, Spring, Step};
/// // a spring to 1 rad, K = 2 N·m/rad, no damper, through the paper's wave port
/// let mut spring = Spring::new(1.0, 2.0, 0.0).unwrap();
/// let step = Step::new(0.05, Integration::Implicit);
/// let (b, w) = (1.5, 0.3);
/// let (velocity, force) = spring.wave_step(0.0, w, b, step);
/// assert!((b * velocity + force - w).abs() < 1e-12);
/// ```
pub trait Environment {
    /// A short name for summaries and recordings (`wall`, `block`, ...).
    fn name(&self) -> &'static str {
        "custom"
    }

    /// The force at the port, N·m, if it moved from `position_rad` at `velocity_rad_s` for
    /// `step`, evaluated `step.lookahead_s` into it; the environment's state is unchanged.
    fn force(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64;

    /// The energy the environment stores with the port at `position_rad`, J (zero at rest in
    /// free space).
    fn stored_energy(&self, position_rad: f64) -> f64;

    /// Commits a step in which the port moved from `position_rad` at `velocity_rad_s` under
    /// `force_nm`. Stateless environments keep the default, which does nothing.
    fn advance(&mut self, position_rad: f64, velocity_rad_s: f64, force_nm: f64, step: Step) {
        let _ = (position_rad, velocity_rad_s, force_nm, step);
    }

    /// The velocity and force `(ẋ, f)` the port takes on when driven through a wave port
    /// (`b·ẋ + f = w`, `w = √(2b)·u_r`), without committing. Default: [`solve::wave_port`]
    /// on trial steps.
    fn wave_response(&self, position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        solve::wave_port(|velocity| self.force(position_rad, velocity, step), w, b)
    }

    /// A power-causality update: the force at the sampled position and velocity, committed.
    fn power_step(&mut self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        let force = self.force(position_rad, velocity_rad_s, step);
        self.advance(position_rad, velocity_rad_s, force, step);
        force
    }

    /// A wave-causality update: the port's `(ẋ, f)` with `b·ẋ + f = w`, committed.
    fn wave_step(&mut self, position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        let (velocity, force) = self.wave_response(position_rad, w, b, step);
        self.advance(position_rad, velocity, force, step);
        (velocity, force)
    }

    /// Whether a wave VE may correct the port's position towards the handle's with this
    /// environment evaluated as `integration` says (the driver's drift compensation), and if
    /// not, why: the requirement a configuration must meet, worded for the command line
    /// (`off with --ve NAME: reason`).
    ///
    /// A correction moves the position the environment is given, and pays the change of
    /// [`stored_energy`](Self::stored_energy) it causes from what the environment dissipated.
    /// That is honest only if the environment's answers and stored energy follow that
    /// position, and if whatever energy an update generates can be taken back at the port (a
    /// smaller outgoing wave, or the port moved back along the update's step). The default
    /// accepts: right for an environment whose only state is the port's position (it has no
    /// [`advance`](Self::advance) of its own: what an update generates is stored at the
    /// position it reached, and moving back releases it), and for one that is passive under
    /// `integration`. An environment with state of its own that an update may drive beyond
    /// that (a body integrated explicitly, a physics engine with its own copy of the port)
    /// refuses.
    ///
    /// # Errors
    /// The requirement, when the environment cannot be corrected honestly.
    fn drift_correction(&self, integration: Integration) -> Result<(), &'static str> {
        let _ = integration;
        Ok(())
    }

    /// How far the port at `position_rad` is inside the environment's surface, rad (zero
    /// outside, and for environments without one).
    fn penetration(&self, position_rad: f64) -> f64 {
        let _ = position_rad;
        0.0
    }

    /// The environment's contact as a model the haptic side can render at its own rate (the
    /// model-mediated scheme), if it can be described so: a surface the handle meets from
    /// below, with the spring and damper it pushes back with. `None` (the default) for an
    /// environment whose force is not that (a field, a body of its own, a physics engine).
    fn contact_model(&self) -> Option<ContactModel> {
        None
    }

    /// The stiffness of the environment's surface, N·m/rad, if it has one (for the felt
    /// stiffness and the through-wall verdict).
    fn surface_stiffness(&self) -> Option<f64> {
        None
    }

    /// What the environment shows of itself now.
    fn state(&self) -> EnvironmentState {
        EnvironmentState::default()
    }

    /// Writes the bodies in the plane the environment shows now (a physics engine's) over
    /// `bodies`, for the scene: none, unless the environment has some. Called after each
    /// update, in place (the bodies are large beside the rest of an update's output).
    fn bodies(&self, bodies: &mut PlanarBodies) {
        bodies.clear();
    }

    /// Calls `mark` with each fixed angle worth drawing in the scene (detents, a set point).
    fn marks(&self, mark: &mut dyn FnMut(f64)) {
        let _ = mark;
    }

    /// Resets any state of its own to rest (a new run), the port at `position_rad`.
    fn reset(&mut self, position_rad: f64) {
        let _ = position_rad;
    }

    /// The parameters that may be tuned during a run (live, from Foxglove).
    fn parameter_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// A tunable parameter's value now.
    fn parameter(&self, name: &str) -> Option<f64> {
        let _ = name;
        None
    }

    /// Sets a tunable parameter, if doing it now keeps the environment passive with the port
    /// at `position_rad`; else says to try again at a later update.
    ///
    /// # Errors
    /// [`OutOfRange`] for an unknown parameter or an invalid value.
    fn tune(&mut self, name: &str, value: f64, position_rad: f64) -> Result<Tuning, OutOfRange> {
        let _ = (name, position_rad);
        Err(OutOfRange::new("parameter", value, "one the environment can tune"))
    }
}

/// Tunes a spring-damper's `stiffness_nm_per_rad` or `damping_nms_per_rad` (the wall, the
/// spring, the block's contact): a softer spring or any damping at once, a stiffer spring
/// only when it stores nothing now (`storing` false), so it never hands out energy that was
/// not put in.
pub(crate) fn tune_spring_damper(
    stiffness: &mut f64,
    damping: &mut f64,
    storing: bool,
    name: &str,
    value: f64,
) -> Result<Tuning, OutOfRange> {
    match name {
        "stiffness_nm_per_rad" => {
            let k = haptic_hal::range::non_negative("stiffness", value)?;
            if k > *stiffness && storing {
                return Ok(Tuning::Deferred);
            }
            *stiffness = k;
        }
        "damping_nms_per_rad" => *damping = haptic_hal::range::non_negative("damping", value)?,
        _ => return Err(OutOfRange::new("parameter", value, "stiffness_nm_per_rad or damping_nms_per_rad")),
    }
    Ok(Tuning::Applied)
}

/// What became of a request to tune a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tuning {
    /// Set, from this update on.
    Applied,
    /// Not yet: it would add energy now (a stiffer wall in contact); try at a later update.
    Deferred,
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn planar_bodies_hold_at_most_their_capacity_and_compare_by_the_bodies_held() {
        let body = |x_m| PlanarBody { x_m, ..PlanarBody::default() };
        let mut bodies = PlanarBodies::new();
        for k in 0..MAX_BODIES {
            assert!(bodies.push(body(k as f32)), "body {k}");
        }
        assert!(!bodies.push(body(99.0)), "full");
        assert_eq!(bodies.as_slice().len(), MAX_BODIES);
        assert_eq!(bodies.as_slice()[MAX_BODIES - 1].x_m, (MAX_BODIES - 1) as f32);
        // what lies beyond the count is not compared
        let mut two = PlanarBodies::new();
        assert!(two.push(body(0.0)) && two.push(body(1.0)));
        bodies.clear();
        assert!(bodies.push(body(0.0)) && bodies.push(body(1.0)));
        assert_eq!(bodies, two);
        assert!(two.push(body(2.0)));
        assert_ne!(bodies, two);
        // an environment without bodies clears what it is given
        VirtualWall::paper().bodies(&mut two);
        assert!(two.as_slice().is_empty());
        assert_eq!(PlanarBodies::of(&VirtualWall::paper()), PlanarBodies::new());
    }

    #[test]
    fn an_integration_parses_from_its_name_and_displays_it() {
        for integration in Integration::ALL {
            assert_eq!(integration.to_string(), integration.name());
            assert_eq!(integration.name().parse::<Integration>(), Ok(integration));
        }
        assert_eq!(Integration::ALL.map(Integration::name), ["implicit", "explicit"]);
        for wrong in ["", "x", "Implicit", "backward"] {
            let error = wrong.parse::<Integration>().unwrap_err();
            assert_eq!(error.to_string(), "expected one of: implicit, explicit", "{wrong:?}");
        }
    }
}
