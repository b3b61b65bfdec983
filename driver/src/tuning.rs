//! Tuning an environment while it runs: requests (from a live Foxglove client, say) are
//! polled at each VE update and applied there, only as far as that keeps the environment
//! passive (see [`Environment::tune`]); a change that has to
//! wait is retried at every update until it can be made. Each request and each change comes
//! out in the update's [`VeOutput::tuned`], so the recording says what changed and when.

use crate::scheme::{Tuned, VeHalf, VeOutput};
use haptic_hal::range::OutOfRange;
use haptic_ve::{Environment, Tuning};

/// Where tuning requests come from. `poll` must not block (it runs at the VE's rate, on the
/// VE's thread in real time).
pub trait TuningSource {
    /// Calls `request` with each parameter and value asked for since the last poll.
    fn poll(&self, request: &mut dyn FnMut(&str, f64));
}

impl<T: TuningSource + ?Sized> TuningSource for &T {
    fn poll(&self, request: &mut dyn FnMut(&str, f64)) {
        T::poll(self, request);
    }
}

impl<T: TuningSource> TuningSource for Option<T> {
    fn poll(&self, request: &mut dyn FnMut(&str, f64)) {
        if let Some(source) = self {
            source.poll(request);
        }
    }
}

#[cfg(feature = "alloc")]
impl<T: TuningSource + ?Sized> TuningSource for alloc::sync::Arc<T> {
    fn poll(&self, request: &mut dyn FnMut(&str, f64)) {
        T::poll(self, request);
    }
}

/// The most tuning requests waiting at once (later ones replace a waiting one of the same
/// parameter, or are dropped).
pub const MAX_WAITING: usize = 8;

/// A VE half whose environment is tuned from `S` between updates.
#[derive(Clone, Copy, Debug)]
pub struct TunedVe<V, S> {
    inner: V,
    source: S,
    waiting: [Option<(&'static str, f64)>; MAX_WAITING],
    /// Notices not yet reported (one goes out with each update).
    notices: [Option<Tuned>; MAX_WAITING],
}

impl<V: VeHalf, S: TuningSource> TunedVe<V, S> {
    /// `inner`, tuned from `source`.
    pub fn new(inner: V, source: S) -> Self {
        Self { inner, source, waiting: [None; MAX_WAITING], notices: [None; MAX_WAITING] }
    }

    fn notice(&mut self, tuned: Tuned) {
        if let Some(slot) = self.notices.iter_mut().find(|n| n.is_none()) {
            *slot = Some(tuned);
        }
    }

    /// Tries `name = value` now; keeps it waiting if it has to.
    fn attempt(&mut self, name: &'static str, value: f64, first: bool) -> Result<(), OutOfRange> {
        let Some((environment, position_rad)) = self.inner.tunable_environment() else {
            return Ok(());
        };
        match environment.tune(name, value, position_rad)? {
            Tuning::Applied => self.notice(Tuned { name, value, applied: true }),
            Tuning::Deferred => {
                let slot = self.waiting.iter().position(|w| w.is_some_and(|(n, _)| n == name));
                let slot = slot.or_else(|| self.waiting.iter().position(Option::is_none));
                if let Some(slot) = slot {
                    self.waiting[slot] = Some((name, value));
                }
                if first {
                    self.notice(Tuned { name, value, applied: false });
                }
            }
        }
        Ok(())
    }
}

impl<V: VeHalf, S: TuningSource> VeHalf for TunedVe<V, S> {
    type Up = V::Up;
    type Down = V::Down;

    fn start(&mut self, position_rad: f64) {
        self.inner.start(position_rad);
    }

    fn step(&mut self, message: V::Up) -> (V::Down, VeOutput) {
        for slot in 0..MAX_WAITING {
            if let Some((name, value)) = self.waiting[slot].take() {
                let _ = self.attempt(name, value, false);
            }
        }
        let mut requests: [Option<(&'static str, f64)>; MAX_WAITING] = [None; MAX_WAITING];
        let names = self.inner.tunable_environment().map_or(&[][..], |(e, _)| e.parameter_names());
        let mut count = 0;
        self.source.poll(&mut |name, value| {
            // only the environment's own parameters: the name is its static one
            if let (Some(&known), true) = (names.iter().find(|n| **n == name), count < MAX_WAITING) {
                requests[count] = Some((known, value));
                count += 1;
            }
        });
        for (name, value) in requests.into_iter().flatten() {
            let _ = self.attempt(name, value, true);
        }
        let (down, mut out) = self.inner.step(message);
        if let Some(first) = self.notices.iter().position(Option::is_some) {
            out.tuned = self.notices[first].take();
        }
        (down, out)
    }

    fn period_s(&self) -> f64 {
        self.inner.period_s()
    }

    fn tunable_environment(&mut self) -> Option<(&mut dyn Environment, f64)> {
        self.inner.tunable_environment()
    }
}
