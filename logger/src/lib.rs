//! MCAP energy traces of haptic runs, readable by Foxglove and any MCAP reader.
//!
//! Not written yet: this crate will own the recording format (channels, schemas derived
//! from the driver's telemetry types, Foxglove conventions) and the writer thread that
//! takes [`haptic_driver::telemetry::TelemetrySink`] records off the control loop through a
//! bounded channel. Until then, runs are summarized in memory by the driver's
//! `telemetry::Recorder`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
