//! The library behind the `haptic` command: scenarios, argument parsing, and running a
//! scenario on the simulated handle. Integration tests and benchmarks use it directly.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod args;
pub mod axis;
pub mod commands;
pub mod environment;
pub mod figures;
pub mod fuzzing;
pub mod judge;
pub mod limits;
pub mod remote;
pub mod render;
pub mod report;
pub mod run_report;
pub mod scenario;
pub mod simulate;
pub mod sweep;
pub mod ve_config;
mod visit;
