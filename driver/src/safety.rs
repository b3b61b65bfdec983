//! The device's own limits, which no command can override: a safety layer on the device's
//! side of the link, always on, in every runner (virtual time, real time, a board's loop,
//! `haptic device`), whatever the VE or the link does.
//!
//! Two levels, kept apart:
//!
//! * **Clamping** is the motor's torque saturation ([`Motor::torque_limit`]). Normal runs
//!   reach it (the paper's run saturates for 3 steps, the undamped conventional baseline for
//!   seconds); it is not a fault.
//! * **A trip** ends the run within the control step that sees a sustained breach: no
//!   torque is commanded in that step, the torque is set to zero and the runner's
//!   [`Core::finish`](crate::runner::Core::finish) disables the motor (the safe state is
//!   *torque off*: the handle coasts, braked only by its own friction and the hand); the run
//!   ends with [`RunError::Tripped`](crate::error::RunError::Tripped) naming the [`Trip`].
//!
//! A trip fires on any of three breaches:
//!
//! 1. **Speed**: the handle's velocity estimate beyond the device's speed limit for longer
//!    than [`SafetyLimits::sustain_s`] (a single noisy estimate does not trip).
//! 2. **Device energy**: the passivity observer of the device's port
//!    ([`PassivityObserver`](crate::observer::PassivityObserver), on the encoder's
//!    quantization-aware estimate, what hardware can measure) below
//!    `−`[`SafetyLimits::energy_budget_j`]: the device has handed the hand that much more
//!    energy than it took from it.
//! 3. **The wave channel's account**: the VE may return no more wave energy than it was
//!    sent. The haptic half counts `Σ u_r²/2·T_ve` sent up and `Σ v_r²/2·T_ve` received
//!    ([`HapticHalf::channel_excess_j`](crate::scheme::HapticHalf::channel_excess_j)); a
//!    passive VE keeps the difference below the energy it stored at the start. An answer
//!    that takes it beyond [`SafetyLimits::channel_budget_j`] trips the run at the step it
//!    arrives, before its force reaches the motor. This bounds `v_r` by passivity, by what
//!    the VE may return given what it received, not by the torque it causes at rest.
//!
//! The limits come from the device ([`SafetyLimits::for_device`]) and can be tightened
//! ([`SafetyLimits::tightened`]), never loosened past them.
//!
//! ```
//! use haptic_driver::safety::{Safety, SafetyLimits, Trip};
//! let limits = SafetyLimits::for_device(30.0);
//! let mut safety = Safety::new(limits, 1e-3);
//! // a noisy estimate above the limit for a few steps does not trip
//! for _ in 0..5 {
//!     assert_eq!(safety.check(31.0, 0.0, 0.0), Ok(()));
//! }
//! assert_eq!(safety.check(0.0, 0.0, 0.0), Ok(()));
//! // a VE answer far beyond what it was sent trips at once
//! assert!(matches!(safety.check(0.0, 0.0, 1e6), Err(Trip::Channel { .. })));
//! ```
//!
//! [`Motor::torque_limit`]: haptic_hal::Motor::torque_limit

use haptic_hal::range::positive;
use haptic_hal::OutOfRange;

/// The energy the device may hand out beyond what it took in over about the last
/// [`ENERGY_WINDOW_S`] before it trips, by default, J: the simulated device's full power
/// (2 N·m at 100 rad/s) for one second.
///
/// Deliberately loose: the project publishes the undamped conventional baseline running away
/// on purpose (README, the environments' table), which hands out up to 84 J per window on the
/// simulated device, and none of its published runs may trip. A lab tightens it for its
/// device (`[safety] energy_budget_j`); the speed and wave-channel limits catch a hostile VE
/// long before this one.
pub const ENERGY_BUDGET_J: f64 = 200.0;

/// The wave energy a VE may return beyond what it was sent before the run trips, by
/// default, J: twice the most any published run reaches (the paper's explicit VE, which
/// generates energy by construction, returns 24.8 J more than it was sent in its 5-s golden
/// run), and far above what an environment stores at the start (20 mJ for the paper's wall
/// 20 mrad deep). One answer `v_r = 50` (`v_r²/2·T_ve` = 62.5 J at T_ve = 50 ms) trips it.
pub const CHANNEL_BUDGET_J: f64 = 50.0;

/// The window over which the device energy's observer is judged, s: the safety layer trips
/// on the energy the device handed out beyond what it took in over about the last second
/// (a leaky sum with this time constant), so that an interface generating a little energy
/// for a long time (the undamped conventional baseline, an encoder's noise) is told from
/// one handing out much at once.
pub const ENERGY_WINDOW_S: f64 = 1.0;

/// How long the handle may stay beyond the speed limit before the run trips, by default, s.
pub const SUSTAIN_S: f64 = 0.02;

/// What the device allows: the thresholds of a trip.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SafetyLimits {
    /// The handle speed beyond which, held for [`sustain_s`](Self::sustain_s), the run
    /// trips, rad/s (infinite: the device states none).
    pub velocity_rad_s: f64,
    /// How long the speed may stay beyond the limit, s.
    pub sustain_s: f64,
    /// The energy the device may hand out beyond what it took in, J.
    pub energy_budget_j: f64,
    /// The wave energy the VE may return beyond what it was sent, J.
    pub channel_budget_j: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self::for_device(f64::INFINITY)
    }
}

/// A tightening that would loosen one of the device's limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loosened {
    /// The limit's name, as in a configuration file (`safety.velocity_rad_s`).
    pub name: &'static str,
    /// What was asked for.
    pub requested: f64,
    /// The device's own limit.
    pub device: f64,
}

impl core::fmt::Display for Loosened {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} = {} is looser than the device's own limit {}: safety limits can only be tightened",
            self.name, self.requested, self.device
        )
    }
}

impl core::error::Error for Loosened {}

impl SafetyLimits {
    /// The limits of a device whose handle may move at most `velocity_rad_s` under its own
    /// power, with the default budgets and sustain.
    #[must_use]
    pub const fn for_device(velocity_rad_s: f64) -> Self {
        Self {
            velocity_rad_s,
            sustain_s: SUSTAIN_S,
            energy_budget_j: ENERGY_BUDGET_J,
            channel_budget_j: CHANNEL_BUDGET_J,
        }
    }

    /// Checks that every limit is a positive number (the speed may be infinite).
    ///
    /// # Errors
    /// [`OutOfRange`] naming the first bad one.
    pub fn validate(self) -> Result<Self, OutOfRange> {
        if self.velocity_rad_s.is_nan() || self.velocity_rad_s <= 0.0 {
            return Err(OutOfRange::new("safety.velocity_rad_s", self.velocity_rad_s, "> 0"));
        }
        positive("safety.sustain_s", self.sustain_s)?;
        positive("safety.energy_budget_j", self.energy_budget_j)?;
        positive("safety.channel_budget_j", self.channel_budget_j)?;
        Ok(self)
    }

    /// These limits tightened to `requested`: each of its limits at most the device's own.
    ///
    /// # Errors
    /// [`Loosened`] naming the first limit `requested` would loosen.
    pub fn tightened(self, requested: Self) -> Result<Self, Loosened> {
        for (name, requested, device) in [
            ("safety.velocity_rad_s", requested.velocity_rad_s, self.velocity_rad_s),
            ("safety.sustain_s", requested.sustain_s, self.sustain_s),
            ("safety.energy_budget_j", requested.energy_budget_j, self.energy_budget_j),
            ("safety.channel_budget_j", requested.channel_budget_j, self.channel_budget_j),
        ] {
            if requested.is_nan() || requested > device {
                return Err(Loosened { name, requested, device });
            }
        }
        Ok(requested)
    }
}

/// Why the safety layer tripped a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Trip {
    /// Index 0: the handle stayed beyond the speed limit.
    Velocity {
        /// The velocity estimate at the trip, rad/s.
        velocity_rad_s: f64,
        /// The limit, rad/s.
        limit_rad_s: f64,
    },
    /// Index 1: the device handed out more energy than the budget beyond what it took in.
    Energy {
        /// The device energy's estimate at the trip, J (negative).
        energy_j: f64,
        /// The budget, J.
        budget_j: f64,
    },
    /// Index 2: the VE returned more wave energy than it was sent, beyond the budget.
    Channel {
        /// Wave energy returned beyond what was sent, J.
        excess_j: f64,
        /// The budget, J.
        budget_j: f64,
    },
}

impl core::fmt::Display for Trip {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::Velocity { velocity_rad_s, limit_rad_s } => write!(
                f,
                "the handle stayed at {velocity_rad_s:.1} rad/s, beyond the device's limit of {limit_rad_s} rad/s"
            ),
            Self::Energy { energy_j, budget_j } => write!(
                f,
                "the device handed out {:.3} J more than it took in (budget {budget_j} J)",
                -energy_j
            ),
            Self::Channel { excess_j, budget_j } => write!(
                f,
                "the VE returned {excess_j:.3e} J of wave energy beyond what it was sent (budget {budget_j} J)"
            ),
        }
    }
}

/// How close a run came to each trip: the extremes of what the safety layer checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyMargins {
    /// The largest velocity estimate's magnitude, rad/s (a single noisy step included).
    pub peak_velocity_rad_s: f64,
    /// The lowest device energy's estimate, J.
    pub lowest_energy_j: f64,
    /// The lowest of the energy that flowed into the device over the last window, J.
    pub lowest_recent_energy_j: f64,
    /// The most wave energy the VE had returned beyond what it was sent, J.
    pub peak_channel_excess_j: f64,
}

impl Default for SafetyMargins {
    fn default() -> Self {
        Self {
            peak_velocity_rad_s: 0.0,
            lowest_energy_j: 0.0,
            lowest_recent_energy_j: 0.0,
            peak_channel_excess_j: f64::NEG_INFINITY,
        }
    }
}

/// The safety layer's state during a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Safety {
    limits: SafetyLimits,
    sustain_ticks: u64,
    over_ticks: u64,
    /// The device energy's estimate at the last check, J.
    last_energy_j: f64,
    /// The energy that flowed into the device over the last window, J: a leaky sum of the
    /// observer's steps, forgetting with the window's time constant.
    recent_j: f64,
    /// `1 − T/window`: what the leaky sum keeps of itself per step.
    keep: f64,
    margins: SafetyMargins,
}

impl Safety {
    /// The layer for `limits` at control period `period_s`.
    #[must_use]
    pub fn new(limits: SafetyLimits, period_s: f64) -> Self {
        // a breach lasts `over_ticks` steps; more than `sustain_ticks` trips
        let sustain_ticks = (limits.sustain_s / period_s + 0.5) as u64;
        let keep = (1.0 - period_s / ENERGY_WINDOW_S).max(0.0);
        Self {
            limits,
            sustain_ticks,
            over_ticks: 0,
            last_energy_j: 0.0,
            recent_j: 0.0,
            keep,
            margins: SafetyMargins::default(),
        }
    }

    /// How close the run has come to each trip so far.
    #[must_use]
    pub fn margins(&self) -> SafetyMargins {
        self.margins
    }

    /// The limits it enforces.
    #[must_use]
    pub fn limits(&self) -> SafetyLimits {
        self.limits
    }

    /// One control step's check: the velocity estimate, the device energy's estimate and the
    /// wave energy the VE returned beyond what it was sent.
    ///
    /// # Errors
    /// The [`Trip`] the step breached.
    #[inline]
    pub fn check(&mut self, velocity_rad_s: f64, energy_j: f64, channel_excess_j: f64) -> Result<(), Trip> {
        self.recent_j = self.recent_j * self.keep + (energy_j - self.last_energy_j);
        self.last_energy_j = energy_j;
        let recent_j = self.recent_j;
        let margins = &mut self.margins;
        margins.peak_velocity_rad_s = margins.peak_velocity_rad_s.max(velocity_rad_s.abs());
        margins.lowest_energy_j = margins.lowest_energy_j.min(energy_j);
        margins.lowest_recent_energy_j = margins.lowest_recent_energy_j.min(recent_j);
        margins.peak_channel_excess_j = margins.peak_channel_excess_j.max(channel_excess_j);
        let limits = &self.limits;
        if channel_excess_j > limits.channel_budget_j {
            return Err(Trip::Channel { excess_j: channel_excess_j, budget_j: limits.channel_budget_j });
        }
        if recent_j < -limits.energy_budget_j {
            return Err(Trip::Energy { energy_j: recent_j, budget_j: limits.energy_budget_j });
        }
        if velocity_rad_s.abs() > limits.velocity_rad_s {
            self.over_ticks += 1;
            if self.over_ticks > self.sustain_ticks {
                return Err(Trip::Velocity { velocity_rad_s, limit_rad_s: limits.velocity_rad_s });
            }
        } else {
            self.over_ticks = 0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_speed_breach_trips_only_when_sustained_beyond_the_window() {
        let limits = SafetyLimits { sustain_s: 0.005, ..SafetyLimits::for_device(10.0) };
        let mut safety = Safety::new(limits, 1e-3);
        for _ in 0..5 {
            assert_eq!(safety.check(-10.5, 0.0, 0.0), Ok(()));
        }
        assert_eq!(safety.check(9.0, 0.0, 0.0), Ok(()), "back under the limit: the count restarts");
        for _ in 0..5 {
            assert_eq!(safety.check(10.5, 0.0, 0.0), Ok(()));
        }
        assert_eq!(
            safety.check(10.5, 0.0, 0.0),
            Err(Trip::Velocity { velocity_rad_s: 10.5, limit_rad_s: 10.0 })
        );
        // exactly at the limit is allowed
        let mut at = Safety::new(limits, 1e-3);
        assert!((0..100).all(|_| at.check(10.0, 0.0, 0.0).is_ok()));
    }

    #[test]
    fn the_energy_and_channel_budgets_trip_at_once_and_only_beyond_them() {
        let limits = SafetyLimits { energy_budget_j: 1.0, channel_budget_j: 2.0, ..SafetyLimits::default() };
        let mut safety = Safety::new(limits, 1e-3);
        assert_eq!(safety.check(0.0, -1.0, 2.0), Ok(()), "the budgets themselves");
        assert_eq!(safety.check(0.0, 0.0, 2.5), Err(Trip::Channel { excess_j: 2.5, budget_j: 2.0 }));
        // 1.5 J handed out at once trips; the same over 10 s (a slow leak) does not, nor 5 J
        // over a minute
        let mut at_once = Safety::new(limits, 1e-3);
        assert!(matches!(at_once.check(0.0, -1.5, 0.0), Err(Trip::Energy { budget_j: 1.0, .. })));
        for (total_j, steps) in [(-1.5, 10_000), (-5.0, 60_000)] {
            let mut slowly = Safety::new(limits, 1e-3);
            let leak = (1..=steps).map(|k| slowly.check(0.0, total_j * f64::from(k) / f64::from(steps), 0.0));
            assert!(leak.into_iter().all(|r| r.is_ok()), "{total_j} J over {steps} steps");
            assert!(slowly.margins().lowest_energy_j <= total_j + 1e-9);
            // what the window holds: the leak's power times the window, about
            let recent = slowly.margins().lowest_recent_energy_j;
            let expected = total_j / (f64::from(steps) * 1e-3) * ENERGY_WINDOW_S;
            assert!((recent - expected).abs() < 0.01 * expected.abs(), "{recent} against {expected}");
        }
        // energy taken in first is handed back without a trip
        let mut spring = Safety::new(limits, 1e-3);
        assert_eq!(spring.check(0.0, 3.0, 0.0), Ok(()));
        assert_eq!(spring.check(0.0, 0.5, 0.0), Ok(()));
        // NaN never passes for a breach, and never hides one: the core refuses NaN first
        assert_eq!(safety.check(f64::INFINITY, 0.0, 0.0), Ok(()), "one step is not sustained");
    }

    #[test]
    fn limits_tighten_but_never_loosen_and_validate_by_name() {
        let device = SafetyLimits::for_device(40.0);
        let tighter = SafetyLimits { velocity_rad_s: 20.0, energy_budget_j: 0.5, ..device };
        assert_eq!(device.tightened(tighter), Ok(tighter));
        let looser = SafetyLimits { velocity_rad_s: 80.0, ..device };
        let error = device.tightened(looser).unwrap_err();
        assert_eq!(error, Loosened { name: "safety.velocity_rad_s", requested: 80.0, device: 40.0 });
        assert!(std::format!("{error}").contains("can only be tightened"));
        let nan = SafetyLimits { channel_budget_j: f64::NAN, ..device };
        assert_eq!(device.tightened(nan).unwrap_err().name, "safety.channel_budget_j");
        assert_eq!(SafetyLimits::default().validate(), Ok(SafetyLimits::default()));
        for (bad, name) in [
            (SafetyLimits { velocity_rad_s: 0.0, ..device }, "safety.velocity_rad_s"),
            (SafetyLimits { sustain_s: -1.0, ..device }, "safety.sustain_s"),
            (SafetyLimits { energy_budget_j: f64::INFINITY, ..device }, "safety.energy_budget_j"),
            (SafetyLimits { channel_budget_j: 0.0, ..device }, "safety.channel_budget_j"),
        ] {
            assert_eq!(bad.validate().unwrap_err().name, name);
        }
    }

    #[test]
    fn trips_say_what_and_how_far() {
        let velocity = Trip::Velocity { velocity_rad_s: 78.04, limit_rad_s: 40.0 };
        assert_eq!(
            std::format!("{velocity}"),
            "the handle stayed at 78.0 rad/s, beyond the device's limit of 40 rad/s"
        );
        let energy = Trip::Energy { energy_j: -5.5, budget_j: 5.0 };
        assert_eq!(
            std::format!("{energy}"),
            "the device handed out 5.500 J more than it took in (budget 5 J)"
        );
        let channel = Trip::Channel { excess_j: 2.5e10, budget_j: 25.0 };
        assert!(std::format!("{channel}").contains("2.500e10 J"));
    }
}
