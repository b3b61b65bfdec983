//! The operating system's monotonic clock, as a [`Clock`] for the simulated device.

extern crate std;

use super::Clock;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The monotonic clock of the operating system, from an origin set once.
///
/// A clock made with [`new`](Self::new) starts at once. One made with
/// [`at_first_step`](Self::at_first_step) reads zero until [`start`](Self::start) (the
/// real-time runners start it at their first control step, after the VE is connected), so a
/// simulated device on it, its hand's intent and its faults, begin with the loop: no free motion
/// while the loop was still connecting.
#[derive(Debug, Default)]
pub struct MonotonicClock {
    origin: OnceLock<Instant>,
}

impl MonotonicClock {
    /// A clock whose zero is now.
    #[must_use]
    pub fn new() -> Self {
        let clock = Self::at_first_step();
        clock.start();
        clock
    }

    /// A clock that reads zero until [`start`](Self::start) is called.
    #[must_use]
    pub fn at_first_step() -> Self {
        Self { origin: OnceLock::new() }
    }

    /// Starts the clock now, if it has not started yet; returns its origin.
    pub fn start(&self) -> Instant {
        *self.origin.get_or_init(Instant::now)
    }

    /// Whether the clock has started.
    #[must_use]
    pub fn started(&self) -> bool {
        self.origin.get().is_some()
    }

    /// The instant `t_ns` after the origin (starting the clock if it had not started).
    #[must_use]
    pub fn instant(&self, t_ns: u64) -> Instant {
        self.start() + Duration::from_nanos(t_ns)
    }
}

impl Clock for MonotonicClock {
    fn now_ns(&self) -> u64 {
        self.origin.get().map_or(0, |origin| u64::try_from(origin.elapsed().as_nanos()).unwrap_or(u64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clock_at_its_first_step_stands_still_until_started() {
        let clock = MonotonicClock::at_first_step();
        std::thread::sleep(Duration::from_millis(5));
        assert_eq!(clock.now_ns(), 0);
        assert!(!clock.started());
        let origin = clock.start();
        assert!(clock.started());
        std::thread::sleep(Duration::from_millis(2));
        let now = clock.now_ns();
        assert!((2_000_000..1_000_000_000).contains(&now), "{now}");
        // a second start keeps the origin
        assert_eq!(clock.start(), origin);
        assert_eq!(clock.instant(1_000), origin + Duration::from_micros(1));
    }

    #[test]
    fn a_new_clock_runs_at_once() {
        let clock = MonotonicClock::new();
        std::thread::sleep(Duration::from_millis(2));
        assert!(clock.now_ns() >= 2_000_000);
    }
}
