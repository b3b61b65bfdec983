//! Why a run stopped early: the one error every runner reports, whatever ended the run (a
//! device, the controller's checks, the link).

use crate::link::LinkFault;
use crate::safety::Trip;
use haptic_hal::{encoder, motor};

/// Why a run stopped early. The motor has been disabled in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunError {
    /// The encoder failed at control step `tick`.
    Encoder {
        /// Control step.
        tick: u64,
        /// What failed.
        kind: encoder::ErrorKind,
    },
    /// The motor failed at control step `tick`.
    Motor {
        /// Control step.
        tick: u64,
        /// What failed.
        kind: motor::ErrorKind,
    },
    /// The controller produced a non-finite force at control step `tick`.
    NonFiniteForce {
        /// Control step.
        tick: u64,
    },
    /// The VE answered a non-finite number at control step `tick` (refused: not used,
    /// accounted or recorded).
    NonFiniteVe {
        /// Control step.
        tick: u64,
    },
    /// The velocity watchdog tripped at control step `tick`.
    Watchdog {
        /// Control step.
        tick: u64,
        /// The velocity estimate that tripped it, rad/s.
        velocity_rad_s: f64,
    },
    /// The device's safety layer tripped at control step `tick` (see [`crate::safety`]).
    Tripped {
        /// Control step.
        tick: u64,
        /// The breach.
        trip: Trip,
    },
    /// The link to the other half failed at control step `tick` (see [`LinkFault`]).
    Link {
        /// Control step.
        tick: u64,
        /// What failed.
        fault: LinkFault,
    },
}

impl core::fmt::Display for RunError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Encoder { tick, kind } => write!(f, "{kind} at control step {tick}"),
            Self::Motor { tick, kind } => write!(f, "{kind} at control step {tick}"),
            Self::NonFiniteForce { tick } => write!(f, "non-finite force at control step {tick}"),
            Self::NonFiniteVe { tick } => {
                write!(f, "the VE answered a non-finite value at control step {tick}")
            }
            Self::Watchdog { tick, velocity_rad_s } => {
                write!(f, "velocity watchdog tripped at control step {tick} ({velocity_rad_s:.2} rad/s)")
            }
            Self::Tripped { tick, trip } => write!(f, "safety trip at control step {tick}: {trip}"),
            // a hello refused or unanswered happens before the first step
            Self::Link { fault: fault @ (LinkFault::Refused(_) | LinkFault::NoAnswer { .. }), .. } => {
                write!(f, "{fault}")
            }
            Self::Link { tick, fault } => write!(f, "{fault} at control step {tick}"),
        }
    }
}

impl core::error::Error for RunError {}
