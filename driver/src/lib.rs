//! The multirate wave transform haptic controller, and everything around it.
//!
//! A fast haptic loop (period T, e.g. 1 ms) renders a virtual environment updated slowly
//! (period `T_ve = n·T`, e.g. 50 ms). The rate transitions between them generate energy
//! when they act on power variables (velocity, force) and are passive when they act on wave
//! variables: downsample `u`, hold `v`. This crate implements
//!
//! * [`wave`]: the wave transform (paper eqs. 8–10);
//! * [`rate`]: the downsampler (the paper's first-sample rule and a passive mean) and the
//!   hold upsampler;
//! * [`ve`]: the paper's virtual wall, with the wave loop solved exactly;
//! * [`scheme`]: the wave scheme, the conventional multirate baseline, and the single-rate
//!   reference, each as a haptic half and a VE half;
//! * [`energy`]: the paper's energy measures, decomposed so the balance closes;
//! * [`runner`]: the deterministic virtual-time runner, generic over the hal traits;
//! * [`telemetry`], [`classify`], `summary`: what a run reports and how "stable" is decided.
//!
//! ```
//! use haptic_driver::{runner::VirtualTimeRunner, scheme::SchemeConfig, telemetry::Recorder,
//!     ve::VirtualWall, classify::StabilityCriteria, summary::RunSummary};
//! use haptic_driver::scheme::{HapticHalf, SchemeVisitor, VeHalf};
//! use haptic_hal::VirtualClock;
//! use haptic_sim::SimHandle;
//!
//! struct Run<'a>(&'a VirtualClock, VirtualTimeRunner);
//! impl SchemeVisitor for Run<'_> {
//!     type Output = (Recorder, haptic_driver::runner::RunOutcome);
//!     fn visit<H: HapticHalf, V: VeHalf<Up = H::Up, Down = H::Down>>(self, mut h: H, mut v: V) -> Self::Output {
//!         let mut handle = SimHandle::builder()
//!             .initial_angle_rad(core::f64::consts::FRAC_PI_2 - 0.2)
//!             .build(self.0);
//!         let mut rec = Recorder::default();
//!         let outcome = self.1.run(&mut handle, self.0, &mut h, &mut v, &mut rec).unwrap();
//!         (rec, outcome)
//!     }
//! }
//!
//! let config = SchemeConfig::paper();
//! let clock = VirtualClock::new();
//! let runner = VirtualTimeRunner::for_duration(config.period_ns, 3.0);
//! let (recording, outcome) = config.build(VirtualWall::paper(), Run(&clock, runner));
//! let summary = RunSummary::of(&config, &VirtualWall::paper(), &recording, &outcome,
//!     &StabilityCriteria::default());
//! assert!(summary.stable);
//! assert!(summary.device_energy_min_j >= -1e-12);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod classify;
pub mod energy;
pub mod rate;
pub mod runner;
pub mod scheme;
#[cfg(feature = "std")]
pub mod summary;
pub mod telemetry;
pub mod ve;
pub mod wave;

pub use haptic_hal::OutOfRange;
