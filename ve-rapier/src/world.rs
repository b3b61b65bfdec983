//! The lever-and-boxes world and its coupling to the schemes' ports.

use crate::engine::{self, wrap};
use haptic_hal::range::{non_negative, positive, OutOfRange};
use haptic_ve::{Environment, EnvironmentState, Integration, PlanarBodies, PlanarBody, Step};
use rapier2d_f64::prelude::*;
use serde::{Deserialize, Serialize};

/// The lever's length, m (the simulated handle's, about 12 cm).
const LEVER_LENGTH_M: f64 = 0.12;
/// Half the lever's thickness, m.
const LEVER_HALF_WIDTH_M: f64 = 0.0075;
/// Boxes per column of the stack.
const COLUMN: u32 = 3;
/// The shelf's top, m above the pivot.
const SHELF_TOP_M: f64 = 0.06;
/// Gravity, m/s².
const GRAVITY_M_S2: f64 = 9.81;
/// The settling before a run: steps and their length, s.
const SETTLE_STEPS: u32 = 40;
const SETTLE_STEP_S: f64 = 0.05;

/// The world's parameters (`[ve]` with `kind = "rapier-boxes"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoxesParams {
    /// How many boxes, stacked in columns of three leftwards from the lever. Default 3.
    pub boxes: u32,
    /// Each box's mass, kg. Default 0.5.
    pub box_mass_kg: f64,
    /// Each box's edge, m. Default 0.06.
    pub box_size_m: f64,
    /// Friction coefficient of every contact. Default 0.5.
    pub friction: f64,
    /// The lever's inertia about the pivot, kg·m². Default 2e-4.
    pub lever_inertia_kg_m2: f64,
    /// Stiffness of the virtual coupling through the power port, N·m/rad. Default 100.
    pub coupling_stiffness_nm_per_rad: f64,
    /// Damping of the virtual coupling, N·m·s/rad. Default 0.5.
    pub coupling_damping_nms_per_rad: f64,
    /// Solver sub-steps per engine step. Default 16 (fewer let the stack sag and the
    /// contacts add energy at 50-ms steps, as the README's measurements of the rapier VE show).
    pub substeps: u32,
}

impl Default for BoxesParams {
    /// Three 0.5-kg boxes of 3 cm in one column: pushing them along the shelf takes
    /// `μ·m·g·3 = 7.4 N`, 0.74 N·m at the lever's mid-length, more than the paper's 0.5 N·m
    /// push, so the stack renders a wall made of physics.
    fn default() -> Self {
        Self {
            boxes: 3,
            box_mass_kg: 0.5,
            box_size_m: 0.06,
            friction: 0.5,
            lever_inertia_kg_m2: 2e-4,
            coupling_stiffness_nm_per_rad: 100.0,
            coupling_damping_nms_per_rad: 0.5,
            substeps: 16,
        }
    }
}

impl BoxesParams {
    fn validate(self) -> Result<Self, OutOfRange> {
        if !(1..=10_000).contains(&self.boxes) {
            return Err(OutOfRange::new("boxes", f64::from(self.boxes), "from 1 to 10000"));
        }
        if !(1..=64).contains(&self.substeps) {
            return Err(OutOfRange::new("rapier substeps", f64::from(self.substeps), "from 1 to 64"));
        }
        positive("box-mass", self.box_mass_kg)?;
        positive("box-size", self.box_size_m)?;
        if self.box_size_m > 1.0 {
            return Err(OutOfRange::new("box-size", self.box_size_m, "at most 1 m"));
        }
        non_negative("friction", self.friction)?;
        positive("lever-inertia", self.lever_inertia_kg_m2)?;
        non_negative("coupling-stiffness", self.coupling_stiffness_nm_per_rad)?;
        non_negative("coupling-damping", self.coupling_damping_nms_per_rad)?;
        Ok(self)
    }
}

/// A lever among boxes in a rapier2d world: see the crate's documentation.
pub struct Boxes {
    params: BoxesParams,
    world: PhysicsWorld,
    lever: RigidBodyHandle,
    boxes: Vec<RigidBodyHandle>,
    /// The lever's angle, unwrapped, rad.
    lever_rad: f64,
    /// Each box's height at the start, m (its potential energy is counted from there).
    heights_m: Vec<f64>,
    shelf: PlanarBody,
}

impl core::fmt::Debug for Boxes {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Boxes")
            .field("params", &self.params)
            .field("lever_rad", &self.lever_rad)
            .field("boxes", &self.boxes.len())
            .finish_non_exhaustive()
    }
}

impl Clone for Boxes {
    fn clone(&self) -> Self {
        Self {
            params: self.params,
            world: engine::copy(&self.world),
            lever: self.lever,
            boxes: self.boxes.clone(),
            lever_rad: self.lever_rad,
            heights_m: self.heights_m.clone(),
            shelf: self.shelf,
        }
    }
}

impl Boxes {
    /// The world with `params`, the lever at the paper's wall angle.
    ///
    /// # Errors
    /// [`OutOfRange`] naming the first invalid parameter.
    pub fn new(params: BoxesParams) -> Result<Self, OutOfRange> {
        Ok(Self::build(params.validate()?, core::f64::consts::FRAC_PI_2))
    }

    fn build(params: BoxesParams, lever_rad: f64) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -GRAVITY_M_S2);
        world.integration_parameters.num_solver_iterations = params.substeps as usize;
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        // the shelf, on the ground body: the lever's joint disables its contacts with it
        let size = params.box_size_m;
        let columns = params.boxes.div_ceil(COLUMN);
        let shelf_half_length = 0.5 * (f64::from(columns) * size * 1.5 + 0.5);
        let shelf_centre = Vector::new(-shelf_half_length, SHELF_TOP_M - 0.005);
        world.insert_collider(
            ColliderBuilder::cuboid(shelf_half_length, 0.005)
                .translation(shelf_centre)
                .friction(params.friction),
            Some(ground),
        );
        let inertia = params.lever_inertia_kg_m2;
        let lever = world.insert_body(
            RigidBodyBuilder::dynamic()
                .rotation(lever_rad)
                .gravity_scale(0.0)
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(Vector::ZERO, 1.0, inertia)),
        );
        world.insert_collider(
            ColliderBuilder::cuboid(LEVER_LENGTH_M / 2.0, LEVER_HALF_WIDTH_M)
                .translation(Vector::new(LEVER_LENGTH_M / 2.0, 0.0))
                .density(0.0)
                .friction(params.friction),
            Some(lever),
        );
        let joint = RevoluteJointBuilder::new()
            .local_anchor1(Vector::ZERO)
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false);
        world.insert_impulse_joint(ground, lever, joint);
        let half = size / 2.0;
        let mut boxes = Vec::with_capacity(params.boxes as usize);
        let mut heights_m = Vec::with_capacity(params.boxes as usize);
        for k in 0..params.boxes {
            let (column, level) = (k / COLUMN, k % COLUMN);
            let x = -LEVER_HALF_WIDTH_M - 0.001 - half - f64::from(column) * (size + 0.002);
            let y = SHELF_TOP_M + half + f64::from(level) * size;
            let (handle, _) = world.insert(
                RigidBodyBuilder::dynamic().translation(Vector::new(x, y)).can_sleep(false),
                ColliderBuilder::cuboid(half, half)
                    .mass(params.box_mass_kg)
                    .friction(params.friction)
                    .restitution(0.0),
            );
            boxes.push(handle);
            heights_m.push(y);
        }
        // let the stack settle into its contacts before the run: the potential energy is
        // counted from the settled heights, so settling is not booked as dissipation
        world.integration_parameters.dt = SETTLE_STEP_S;
        for _ in 0..SETTLE_STEPS {
            world.step();
        }
        for (height, &h) in heights_m.iter_mut().zip(&boxes) {
            *height = world.bodies[h].translation().y;
        }
        let lever_rad = lever_rad + wrap(world.bodies[lever].rotation().angle() - lever_rad);
        let shelf = PlanarBody {
            x_m: shelf_centre.x as f32,
            y_m: shelf_centre.y as f32,
            angle_rad: 0.0,
            half_width_m: shelf_half_length as f32,
            half_height_m: 0.005,
        };
        Self { params, world, lever, boxes, lever_rad, heights_m, shelf }
    }

    /// The lever's angle, rad (unwrapped).
    #[must_use]
    pub fn lever_rad(&self) -> f64 {
        self.lever_rad
    }

    /// The lever's angular velocity, rad/s.
    #[must_use]
    pub fn lever_velocity_rad_s(&self) -> f64 {
        self.world.bodies[self.lever].angvel()
    }

    /// How many boxes the world holds.
    #[must_use]
    pub fn box_count(&self) -> usize {
        self.boxes.len()
    }

    /// Steps the engine once over `step` with the torque `torque_nm` on the lever, and
    /// follows the lever's angle.
    fn step_engine(&mut self, torque_nm: f64, step: Step) {
        self.world.integration_parameters.dt = step.duration_s;
        let lever = &mut self.world.bodies[self.lever];
        lever.reset_torques(true);
        lever.add_torque(torque_nm, true);
        let before = lever.rotation().angle();
        self.world.step();
        let lever = &mut self.world.bodies[self.lever];
        lever.reset_torques(false);
        let turned = lever.rotation().angle() - before;
        self.lever_rad += wrap(turned);
    }

    /// The lever's angular velocity after a trial step (on a copy) under `torque_nm`.
    fn trial_velocity(&self, torque_nm: f64, step: Step) -> f64 {
        let mut trial = self.clone();
        trial.step_engine(torque_nm, step);
        trial.lever_velocity_rad_s()
    }

    /// The lever's velocity `ω'` at the end of a step in which it is driven by the torque
    /// `a − c·ω'` (the wave port: `w − b·ω'`; the power port's coupling: its spring and damper
    /// at the lever's end-of-step state): the root of `h(ω) = ω_end(a − c·ω) − ω`, which
    /// falls with slope at most −1 for `c ≥ 0` (the lever turns no slower under more torque),
    /// found by the Illinois method on the bracket `[ω₀, ω₀ + h(ω₀)]` that this slope
    /// guarantees.
    fn driven_velocity(&self, a: f64, c: f64, step: Step) -> f64 {
        let h = |omega: f64| self.trial_velocity(a - c * omega, step) - omega;
        let a = self.lever_velocity_rad_s();
        let ha = h(a);
        if ha == 0.0 || !ha.is_finite() {
            return a;
        }
        let ((mut a, mut ha), c) = ((a, ha), a + ha);
        let (mut c, mut hc) = (c, h(c));
        let tolerance = |omega: f64| 1e-12 * (1.0 + omega.abs());
        for _ in 0..MAX_PORT_ITERATIONS {
            if hc.abs() <= tolerance(c) || !hc.is_finite() || (c - a).abs() <= tolerance(c) {
                break;
            }
            let next = (a * hc - c * ha) / (hc - ha);
            let h_next = h(next);
            if h_next * hc < 0.0 {
                (a, ha) = (c, hc);
            } else {
                // the same end again: halve the other's weight (Illinois)
                ha *= 0.5;
            }
            (c, hc) = (next, h_next);
        }
        c
    }

    /// The virtual coupling's torque on the lever as `a − c·ω'` in the lever's end-of-step
    /// velocity: the damper `D_c·(θ̇ − ω')` always, the spring `K_c·(θ + θ̇·T − θ_l − ω'·T)` at
    /// the end of the step when implicit, `K_c·(θ − θ_l)` at its start when explicit.
    fn coupling(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> (f64, f64) {
        let (k, d) = (self.params.coupling_stiffness_nm_per_rad, self.params.coupling_damping_nms_per_rad);
        let spring_at = position_rad + velocity_rad_s * step.lookahead_s;
        let a = k * (spring_at - self.lever_rad) + d * velocity_rad_s;
        (a, d + k * step.lookahead_s)
    }
}

/// Most trial steps one port solution takes (each is a copy and a step of the world).
const MAX_PORT_ITERATIONS: u32 = 60;

impl Environment for Boxes {
    fn name(&self) -> &'static str {
        "rapier-boxes"
    }

    /// The virtual coupling's force over a trial step (on a copy of the world).
    fn force(&self, position_rad: f64, velocity_rad_s: f64, step: Step) -> f64 {
        let (a, c) = self.coupling(position_rad, velocity_rad_s, step);
        a - c * self.driven_velocity(a, c, step)
    }

    /// Steps the engine with the coupling's force on the lever.
    fn advance(&mut self, _position_rad: f64, _velocity_rad_s: f64, force_nm: f64, step: Step) {
        self.step_engine(force_nm, step);
    }

    /// A trial step on a copy of the world.
    fn wave_response(&self, position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        self.clone().wave_step(position_rad, w, b, step)
    }

    /// The port's torque `f = w − b·ω'` on the lever for one engine step, `ω'` the lever's
    /// velocity at its end (found on trial steps); `ẋ = ω'`.
    fn wave_step(&mut self, _position_rad: f64, w: f64, b: f64, step: Step) -> (f64, f64) {
        let velocity = self.driven_velocity(w, b, step);
        let force = w - b * velocity;
        self.step_engine(force, step);
        (velocity, force)
    }

    /// Refused: the wave step drives the engine's lever and ignores the position it is given,
    /// and the stored energy ignores it too, so a correction would move nothing the hand
    /// feels and cost nothing (moving the engine's lever instead would push it into the boxes,
    /// whose contact energy the engine does not report).
    fn drift_correction(&self, _integration: Integration) -> Result<(), &'static str> {
        Err("off with --ve rapier-boxes: the engine integrates its own lever, so a correction \
             of the VE's position would move nothing and cost nothing")
    }

    /// Kinetic energy of the lever and the boxes, plus the boxes' potential energy relative
    /// to the start (the power port's coupling spring is not counted: it stores at most
    /// `K_c·Δθ²/2` of the last step's stretch).
    fn stored_energy(&self, _position_rad: f64) -> f64 {
        let bodies = &self.world.bodies;
        let lever_velocity = self.lever_velocity_rad_s();
        let lever = 0.5 * self.params.lever_inertia_kg_m2 * lever_velocity * lever_velocity;
        let boxes: f64 = self
            .boxes
            .iter()
            .zip(&self.heights_m)
            .map(|(&h, &y0)| {
                let body = &bodies[h];
                body.kinetic_energy() + body.mass() * GRAVITY_M_S2 * (body.translation().y - y0)
            })
            .sum();
        lever + boxes
    }

    fn state(&self) -> EnvironmentState {
        EnvironmentState {
            body_rad: Some(self.lever_rad),
            body_velocity_rad_s: Some(self.lever_velocity_rad_s()),
            ..EnvironmentState::default()
        }
    }

    fn bodies(&self, bodies: &mut PlanarBodies) {
        engine::show(&self.world, self.shelf, &self.boxes, self.params.box_size_m, bodies);
    }

    /// Rebuilds the world at rest, the lever at `position_rad`.
    fn reset(&mut self, position_rad: f64) {
        *self = Self::build(self.params, position_rad);
    }
}
