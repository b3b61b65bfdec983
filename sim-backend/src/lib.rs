//! A simulated one-degree-of-freedom haptic handle, gripped by a simulated hand.
//!
//! [`SimHandle`] implements the `haptic-hal` traits ([`Encoder`](haptic_hal::Encoder),
//! [`Motor`](haptic_hal::Motor), [`GroundTruth`](haptic_hal::GroundTruth)), so a controller
//! written against them cannot tell it from hardware.
//!
//! # The model
//! One rigid body rotating about the handle axis, angle θ (rad), carrying the device's
//! inertia and the hand's (lumped, since the grasp is rigid by default):
//!
//! `(J_dev + J_hand)·θ̈ = τ_motor + τ_hand − B_dev·θ̇ − F_c·sgn(θ̇)`
//!
//! * `τ_motor` is the last command, saturated at the torque limit and held (zero-order
//!   hold) until the next command, as a real current-controlled motor does.
//! * `τ_hand = τ_intent(t) + K_hand·(θ_ref(t) − θ) + B_hand·(θ̇_ref(t) − θ̇)`: the hand is a
//!   muscle torque plus the arm's impedance. Push intents have no reference motion (the hand
//!   impedance is then a damper to the body, `θ̇_ref = 0`, and `K_hand` is unused); the
//!   constant-speed intent tracks `θ_ref(t) = θ_0 + s·t` through the grasp stiffness.
//! * Coulomb friction `F_c` sticks when the other torques cannot break it loose.
//!
//! The body is integrated lazily up to the injected clock's time whenever it is read or
//! commanded, in sub-steps (default 0.1 ms, ten per 1 ms control period). Each sub-step is the
//! *exact* solution of the linear part of the dynamics for inputs held over the sub-step
//! (a matrix exponential computed once at build time), so the integrator is unconditionally
//! stable and adds no numerical damping. When the inputs are constant across many sub-steps
//! and the dynamics are first order in velocity (no grasp spring), the sub-steps are composed
//! into one exact step: the same solution, computed once.
//!
//! [`Integrator::Composed`] goes further for the other intents: handle and grasping hand are a
//! linear system between friction events, so each control period is one precomputed exact map
//! of the coupled system, the intent's forcing (a ramp, the grasp spring pulled along a
//! reference at constant speed, a sinusoid) integrated exactly rather than sampled per
//! sub-step. A period in which the velocity changes sign or starts at rest (stick or slip to
//! decide) or an intent's breakpoint falls is taken in exact sub-steps, deciding stick and
//! slip at each as the sub-stepped model does. Against a fine Runge–Kutta reference, 60 s
//! without an event stay within 1e-12 rad (the sub-stepped model: 3e-5 to 5e-4 rad, the
//! intent's sampling), see `tests/composed.rs`.
//!
//! The encoder quantizes the true angle (`floor(θ·cpr/2π)`, default 40 000 counts per
//! revolution at the handle), optionally with seeded Gaussian noise. Everything is
//! deterministic for a given seed.
//!
//! ```
//! use haptic_hal::{Encoder, Motor, NewtonMeters, VirtualClock, GroundTruth};
//! use haptic_sim::{Intent, SimHandle};
//!
//! let clock = VirtualClock::new();
//! let mut handle = SimHandle::builder()
//!     .intent(Intent::ConstantPush { torque_nm: 0.1 })
//!     .build(&clock);
//! handle.enable().unwrap();
//! handle.set_torque(NewtonMeters(0.0)).unwrap();
//! clock.advance_ns(10_000_000); // 10 ms of free acceleration under the hand's push
//! let angle = handle.read_angle().unwrap();
//! assert!(angle.0 > 0.0);
//! assert!(handle.truth().unwrap().velocity_rad_s > 0.0);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cartesian;
mod dynamics;
mod forced;
pub mod hand;
mod handle;
pub mod linkage;
mod noise;
pub mod pantograph;
pub mod params;
pub mod task_hand;

pub use hand::Intent;
pub use handle::{Integrator, SimBuilder, SimHandle};
pub use params::{DeviceParams, HandParams};
