//! Runs on the multi-axis simulated devices: the task-space wave scheme (see
//! `haptic_driver::axes`) on the pantograph or the 3-DOF Cartesian device, against a wall,
//! a sphere or a line fixture placed ahead of the end effector, a hand pushing into it and
//! holding; judged along the direction the hand pushes.
//!
//! - [`scenario`]: what a run is (device, environment, rates, impedance, the push), validated;
//! - [`file`](mod@file): a multi-axis scenario file (`[device] kind = "pantograph"`);
//! - [`run`](mod@run): running it, in virtual or real time, and measuring what the hand feels;
//! - [`remote`](mod@remote): running it against its VE half in another process, and that
//!   VE half;
//! - [`judge`](mod@judge): its recording judged again, step by step, as the run was;
//! - [`sweep`](mod@sweep): a stability map over the period, the rate ratio and `b`.
//!
//! ```
//! use haptic_lab::space::scenario::{SpaceDevice, SpaceScenario};
//!
//! let scenario = SpaceScenario { device: SpaceDevice::Pantograph, duration_s: 3.0, ..SpaceScenario::default() };
//! let report = haptic_lab::space::run::run(&scenario).unwrap();
//! // the hand rests against the wall through the wave scheme: the wall in series with the
//! // VE's steady drift, 1/(1/K + n·T/(2b))
//! assert!((report.felt_stiffness_n_per_m / report.closed_form_n_per_m - 1.0).abs() < 0.01);
//! assert_eq!(report.verdict, "stable");
//! ```

mod drawing;
pub mod file;
pub mod judge;
mod layout;
mod meter;
pub mod remote;
pub mod run;
pub mod scenario;
pub mod sweep;
mod table;
