//! An encoder over a hardware quadrature counter (a timer in encoder mode).
//!
//! Boards decode quadrature in a timer and expose a wrapping 16- or 32-bit count. A HAL's
//! timer type implements [`QuadratureCounter`] in a few lines; [`CounterEncoder`] unwraps the
//! count into an `i64`, assuming it moves less than half its range between reads.
//!
//! ```
//! use haptic_hal::Encoder;
//! use haptic_hal_adapters::counter::{CounterEncoder, QuadratureCounter};
//!
//! struct Timer(u32);
//! impl QuadratureCounter for Timer {
//!     type Error = core::convert::Infallible;
//!     fn count(&mut self) -> Result<u32, Self::Error> { Ok(self.0) }
//!     fn width_bits(&self) -> u32 { 16 }
//! }
//! let mut encoder = CounterEncoder::new(Timer(65_530), 4_000).unwrap();
//! encoder.counter_mut().0 = 4; // wrapped forward by 10
//! assert_eq!(encoder.read_counts().unwrap(), 10);
//! ```

use haptic_hal::encoder::{self, Encoder, ErrorKind};

/// A hardware counter that decodes quadrature.
pub trait QuadratureCounter {
    /// The counter's error.
    type Error: core::fmt::Debug;
    /// The raw count, in `0 .. 2^width_bits()`.
    ///
    /// # Errors
    /// A peripheral error.
    fn count(&mut self) -> Result<u32, Self::Error>;
    /// The counter's width in bits (1 to 32).
    fn width_bits(&self) -> u32;
}

/// The counter failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CounterError<E>(pub E);

impl<E> core::fmt::Display for CounterError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("quadrature counter read failed")
    }
}

impl<E: core::error::Error + 'static> core::error::Error for CounterError<E> {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        Some(&self.0)
    }
}

impl<E: core::fmt::Debug> encoder::Error for CounterError<E> {
    fn kind(&self) -> ErrorKind {
        ErrorKind::NotResponding
    }
}

/// An [`Encoder`] over a wrapping hardware counter.
#[derive(Debug)]
pub struct CounterEncoder<C> {
    counter: C,
    last: u32,
    total: i64,
    counts_per_rev: u32,
}

impl<C: QuadratureCounter> CounterEncoder<C> {
    /// Wraps `counter`; its current count is position zero.
    ///
    /// # Errors
    /// The counter's error.
    pub fn new(mut counter: C, counts_per_rev: u32) -> Result<Self, CounterError<C::Error>> {
        let last = counter.count().map_err(CounterError)?;
        Ok(Self { counter, last, total: 0, counts_per_rev: counts_per_rev.max(1) })
    }

    /// The counter, to reach its registers.
    pub fn counter_mut(&mut self) -> &mut C {
        &mut self.counter
    }

    /// Gives the counter back.
    pub fn release(self) -> C {
        self.counter
    }
}

impl<C: QuadratureCounter> encoder::ErrorType for CounterEncoder<C> {
    type Error = CounterError<C::Error>;
}

impl<C: QuadratureCounter> Encoder for CounterEncoder<C> {
    fn read_counts(&mut self) -> Result<i64, Self::Error> {
        let raw = self.counter.count().map_err(CounterError)?;
        let bits = self.counter.width_bits().clamp(1, 32);
        let modulus = 1_i64 << bits;
        // the shortest signed step from the last count to this one, modulo 2^bits
        let mut delta = (i64::from(raw) - i64::from(self.last)).rem_euclid(modulus);
        if delta >= modulus / 2 {
            delta -= modulus;
        }
        self.last = raw;
        self.total += delta;
        Ok(self.total)
    }
    fn counts_per_rev(&self) -> u32 {
        self.counts_per_rev
    }
}
