//! x4 quadrature decoding of two input pins, by polling.
//!
//! Each poll reads channels A and B. Between two polls the pair may move one step along the
//! Gray sequence `00 → 10 → 11 → 01 → 00` (counts up: A leads B) or back (counts down); if
//! both channels changed, a step was missed and the direction is unknown: the count is left
//! alone, the transition is counted, and the poll reports
//! [`QuadratureError::IllegalTransition`]. Poll faster than the highest count rate: at 1 kHz
//! a 4 000-count encoder follows up to 1.57 rad/s, a 400-count one up to 15.7 rad/s.
//!
//! ```
//! use embedded_hal_mock::eh1::digital::{Mock, State::{High, Low}, Transaction as T};
//! use haptic_hal::Encoder;
//! use haptic_hal_adapters::quadrature::QuadratureEncoder;
//!
//! let mut a = Mock::new(&[T::get(Low), T::get(High), T::get(High)]);
//! let mut b = Mock::new(&[T::get(Low), T::get(Low), T::get(High)]);
//! let mut encoder = QuadratureEncoder::new(a.clone(), b.clone(), 400).unwrap();
//! assert_eq!(encoder.read_counts().unwrap(), 1); // 00 → 10
//! assert_eq!(encoder.read_counts().unwrap(), 2); // 10 → 11
//! a.done();
//! b.done();
//! ```

use core::convert::Infallible;
use embedded_hal::digital::{self, InputPin};
use haptic_hal::encoder::{self, Encoder, ErrorKind};

/// An index pin that is never asserted, for encoders without one.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoIndex;

impl digital::ErrorType for NoIndex {
    type Error = Infallible;
}

impl InputPin for NoIndex {
    fn is_high(&mut self) -> Result<bool, Infallible> {
        Ok(false)
    }
    fn is_low(&mut self) -> Result<bool, Infallible> {
        Ok(true)
    }
}

/// A quadrature read failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuadratureError<EA, EB, EI> {
    /// Channel A's pin failed.
    PinA(EA),
    /// Channel B's pin failed.
    PinB(EB),
    /// The index pin failed.
    Index(EI),
    /// Both channels changed since the last poll: at least one count was lost.
    IllegalTransition,
}

impl<EA, EB, EI> core::fmt::Display for QuadratureError<EA, EB, EI> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::PinA(_) => "quadrature channel A pin failed",
            Self::PinB(_) => "quadrature channel B pin failed",
            Self::Index(_) => "quadrature index pin failed",
            Self::IllegalTransition => "illegal quadrature transition (both channels changed): counts lost",
        })
    }
}

impl<EA, EB, EI> core::error::Error for QuadratureError<EA, EB, EI>
where
    EA: core::error::Error + 'static,
    EB: core::error::Error + 'static,
    EI: core::error::Error + 'static,
{
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::PinA(e) => Some(e),
            Self::PinB(e) => Some(e),
            Self::Index(e) => Some(e),
            Self::IllegalTransition => None,
        }
    }
}

impl<EA: core::fmt::Debug, EB: core::fmt::Debug, EI: core::fmt::Debug> encoder::Error
    for QuadratureError<EA, EB, EI>
{
    fn kind(&self) -> ErrorKind {
        match self {
            Self::IllegalTransition => ErrorKind::IllegalTransition,
            _ => ErrorKind::NotResponding,
        }
    }
}

/// Position in the Gray sequence `00, 10, 11, 01` of the state `(A << 1) | B`.
const PHASE: [i8; 4] = [0, 3, 1, 2];

/// A polled x4 quadrature decoder over two input pins and an optional index pin.
#[derive(Debug)]
pub struct QuadratureEncoder<A, B, I = NoIndex> {
    a: A,
    b: B,
    index: I,
    state: u8,
    index_high: bool,
    count: i64,
    illegal: u32,
    counts_per_rev: u32,
}

type Error<A, B, I> = QuadratureError<
    <A as digital::ErrorType>::Error,
    <B as digital::ErrorType>::Error,
    <I as digital::ErrorType>::Error,
>;

impl<A: InputPin, B: InputPin> QuadratureEncoder<A, B, NoIndex> {
    /// A decoder without an index pin; reads the pins once to learn the starting state.
    /// `counts_per_rev` is after x4 decoding (four times the encoder's lines), at the handle.
    ///
    /// # Errors
    /// A pin error.
    pub fn new(a: A, b: B, counts_per_rev: u32) -> Result<Self, Error<A, B, NoIndex>> {
        Self::with_index(a, b, NoIndex, counts_per_rev)
    }
}

impl<A: InputPin, B: InputPin, I: InputPin> QuadratureEncoder<A, B, I> {
    /// A decoder whose count returns to zero on each rising edge of `index`.
    ///
    /// # Errors
    /// A pin error.
    pub fn with_index(mut a: A, mut b: B, mut index: I, counts_per_rev: u32) -> Result<Self, Error<A, B, I>> {
        let state = read_state(&mut a, &mut b)?;
        let index_high = index.is_high().map_err(QuadratureError::Index)?;
        Ok(Self {
            a,
            b,
            index,
            state,
            index_high,
            count: 0,
            illegal: 0,
            counts_per_rev: counts_per_rev.max(1),
        })
    }

    /// Reads the pins once and updates the count.
    ///
    /// # Errors
    /// A pin error, or [`QuadratureError::IllegalTransition`] (the count is then unchanged).
    pub fn poll(&mut self) -> Result<i64, Error<A, B, I>> {
        let state = read_state(&mut self.a, &mut self.b)?;
        let step = (PHASE[state as usize] - PHASE[self.state as usize]).rem_euclid(4);
        self.state = state;
        let index_high = self.index.is_high().map_err(QuadratureError::Index)?;
        let rising = index_high && !self.index_high;
        self.index_high = index_high;
        match step {
            0 => {}
            1 => self.count += 1,
            3 => self.count -= 1,
            _ => {
                self.illegal += 1;
                return Err(QuadratureError::IllegalTransition);
            }
        }
        if rising {
            self.count = 0;
        }
        Ok(self.count)
    }

    /// Illegal transitions seen so far.
    #[must_use]
    pub fn illegal_transitions(&self) -> u32 {
        self.illegal
    }

    /// Gives the pins back.
    pub fn release(self) -> (A, B, I) {
        (self.a, self.b, self.index)
    }
}

fn read_state<A: InputPin, B: InputPin, EI>(
    a: &mut A,
    b: &mut B,
) -> Result<u8, QuadratureError<A::Error, B::Error, EI>> {
    let high_a = a.is_high().map_err(QuadratureError::PinA)?;
    let high_b = b.is_high().map_err(QuadratureError::PinB)?;
    Ok((u8::from(high_a) << 1) | u8::from(high_b))
}

impl<A: InputPin, B: InputPin, I: InputPin> encoder::ErrorType for QuadratureEncoder<A, B, I> {
    type Error = Error<A, B, I>;
}

impl<A: InputPin, B: InputPin, I: InputPin> Encoder for QuadratureEncoder<A, B, I> {
    fn read_counts(&mut self) -> Result<i64, Self::Error> {
        self.poll()
    }
    fn counts_per_rev(&self) -> u32 {
        self.counts_per_rev
    }
}
