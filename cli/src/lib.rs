//! The `haptic` command over [`haptic_lab`]: its arguments and how they override a scenario
//! file, the subcommands, the readable reports and the figures. The scenarios, runs, sweeps
//! and judging are the lab's; integration tests use this crate for the command line itself.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod args;
pub mod commands;
pub mod figures;
pub mod help;
pub mod progress;
pub mod report;
