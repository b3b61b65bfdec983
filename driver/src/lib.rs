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
//! * [`drift`]: passive drift compensation (an energy tank pays for pulling the VE to the
//!   handle);
//! * [`velocity`]: the haptic side's velocity estimators (backward difference, low-pass,
//!   adaptive window);
//! * [`scheme`]: the wave scheme, the conventional multirate baseline, and the single-rate
//!   reference, each as a haptic half and a VE half;
//! * [`energy`]: the paper's energy measures, decomposed so the balance closes;
//! * [`runner`]: the deterministic virtual-time runner, generic over the hal traits;
//! * [`telemetry`], [`classify`], `summary`: what a run reports and how "stable" is decided:
//!   the energy three ways (measured, quantization-aware estimate, true), the force ripple and
//!   saturation, the wall as the hand feels it.
//!
//! ```
//! use haptic_driver::classify::StabilityCriteria;
//! use haptic_driver::runner::{RunOutcome, VirtualTimeRunner};
//! use haptic_driver::scheme::{HapticHalf, SchemeConfig, SchemeVisitor, VeHalf};
//! use haptic_driver::summary::SummarySink;
//! use haptic_driver::ve::VirtualWall;
//! use haptic_hal::VirtualClock;
//! use haptic_sim::SimHandle;
//!
//! /// Runs whichever halves the configuration selects on a simulated handle.
//! struct OnSim<'a>(&'a VirtualClock, VirtualTimeRunner, &'a mut SummarySink);
//! impl SchemeVisitor for OnSim<'_> {
//!     type Output = RunOutcome;
//!     fn visit<H: HapticHalf, V: VeHalf<Up = H::Up, Down = H::Down>>(self, mut h: H, mut v: V) -> RunOutcome {
//!         let mut handle = SimHandle::builder()
//!             .initial_angle_rad(core::f64::consts::FRAC_PI_2 - 0.2) // 0.2 rad outside the wall
//!             .build(self.0);
//!         self.1.run(&mut handle, self.0, &mut h, &mut v, self.2).unwrap()
//!     }
//! }
//!
//! let (config, wall) = (SchemeConfig::paper(), VirtualWall::paper());
//! let clock = VirtualClock::new();
//! let runner = VirtualTimeRunner::for_duration(config.period_ns, 3.0);
//! let mut summary = SummarySink::new(&config, &wall, runner.ticks());
//! let outcome = config.build(wall, OnSim(&clock, runner, &mut summary));
//! let _ = outcome;
//! let figures = summary.finish(&StabilityCriteria::default());
//! assert!(figures.stable);
//! assert_eq!(figures.basis, "true"); // the simulator knows its true angle
//! assert!(figures.device_energy_true_min_j.unwrap() >= -1e-12);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
pub mod analysis;
pub mod classify;
pub mod drift;
pub mod energy;
pub mod faults;
pub mod link;
pub mod rate;
#[cfg(feature = "std")]
pub mod realtime;
pub mod remote;
pub mod runner;
pub mod scheme;
#[cfg(feature = "std")]
pub mod spectrum;
#[cfg(feature = "std")]
pub mod summary;
pub mod telemetry;
pub mod tuning;
pub mod ve;
pub mod velocity;
mod watch;
pub mod wave;

pub use haptic_hal::OutOfRange;
