//! Time as integer nanoseconds, read through an injected clock.
//!
//! The controller never asks the operating system for the time: a runner owns a clock and
//! the device reads the same one. In virtual time that clock is a [`VirtualClock`] the
//! runner advances by exactly one control period per step, so runs are bit-for-bit
//! deterministic; in real time it is a monotonic clock.

use core::cell::Cell;

#[cfg(feature = "std")]
mod monotonic;
#[cfg(feature = "std")]
pub use monotonic::MonotonicClock;

/// A source of the current time in nanoseconds since an arbitrary origin (the run's start).
pub trait Clock {
    /// The current time in nanoseconds. Never decreases.
    fn now_ns(&self) -> u64;
}

impl<C: Clock + ?Sized> Clock for &C {
    fn now_ns(&self) -> u64 {
        (**self).now_ns()
    }
}

/// A clock that only moves when told to: the time base of the virtual-time runner.
///
/// It lives in a [`Cell`], so a runner and a simulated device can share it by reference on
/// one thread without locks or allocation.
///
/// ```
/// use haptic_hal::{Clock, VirtualClock};
/// let clock = VirtualClock::new();
/// clock.advance_ns(1_000_000);
/// assert_eq!(clock.now_ns(), 1_000_000);
/// ```
#[derive(Debug, Default)]
pub struct VirtualClock {
    now_ns: Cell<u64>,
}

impl VirtualClock {
    /// A clock at time zero.
    #[must_use]
    pub const fn new() -> Self {
        Self { now_ns: Cell::new(0) }
    }

    /// Moves the clock to `t_ns`.
    ///
    /// # Panics
    /// Panics if `t_ns` is earlier than the current time: time never runs backwards.
    pub fn set_ns(&self, t_ns: u64) {
        assert!(t_ns >= self.now_ns.get(), "VirtualClock moved backwards");
        self.now_ns.set(t_ns);
    }

    /// Moves the clock forward by `dt_ns`.
    pub fn advance_ns(&self, dt_ns: u64) {
        self.now_ns.set(self.now_ns.get() + dt_ns);
    }
}

impl Clock for VirtualClock {
    fn now_ns(&self) -> u64 {
        self.now_ns.get()
    }
}
