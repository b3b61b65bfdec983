//! Position sensing: an incremental encoder read in counts, converted to radians.
//!
//! Implementors write [`Encoder::read_counts`] and [`Encoder::counts_per_rev`];
//! [`Encoder::read_angle`] is provided on top of them.

use crate::units::Radians;
use core::f64::consts::TAU;

/// What went wrong reading an encoder, independent of the backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// Both quadrature channels changed at once: counts were lost.
    IllegalTransition,
    /// The counter wrapped or overflowed between reads.
    Overflow,
    /// The sensor did not answer (unplugged, bus error, simulated fault).
    NotResponding,
    /// Any other failure.
    Other,
}

impl core::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::IllegalTransition => "illegal quadrature transition",
            Self::Overflow => "encoder counter overflow",
            Self::NotResponding => "encoder not responding",
            Self::Other => "encoder error",
        })
    }
}

/// An encoder error: any backend error type that can say which [`ErrorKind`] it is.
pub trait Error: core::fmt::Debug {
    /// The backend-independent kind of this error.
    fn kind(&self) -> ErrorKind;
}

impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

/// Names the error type of an encoder.
pub trait ErrorType {
    /// The error this encoder returns.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}

/// An incremental position sensor on the handle's axis.
///
/// Counts are signed and increase with the handle angle θ (counter-clockwise).
pub trait Encoder: ErrorType {
    /// The accumulated position in counts since start (or since the last index pulse).
    ///
    /// # Errors
    /// A backend error, such as an illegal transition or a sensor that does not answer.
    fn read_counts(&mut self) -> Result<i64, Self::Error>;

    /// Counts per revolution of the handle (after any transmission), never zero.
    fn counts_per_rev(&self) -> u32;

    /// The handle angle in radians, from [`read_counts`](Encoder::read_counts).
    ///
    /// ```
    /// use haptic_hal::{Encoder, VirtualClock};
    /// let clock = VirtualClock::new();
    /// let mut handle = haptic_sim::SimHandle::builder().initial_angle_rad(1.0).build(&clock);
    /// let angle = handle.read_angle().unwrap();
    /// let resolution = core::f64::consts::TAU / f64::from(handle.counts_per_rev());
    /// assert!((angle.0 - 1.0).abs() <= resolution);
    /// ```
    ///
    /// # Errors
    /// As for [`read_counts`](Encoder::read_counts).
    fn read_angle(&mut self) -> Result<Radians, Self::Error> {
        let counts = self.read_counts()?;
        Ok(Radians(counts as f64 * TAU / f64::from(self.counts_per_rev())))
    }
}

impl<T: Encoder + ?Sized> Encoder for &mut T {
    fn read_counts(&mut self) -> Result<i64, Self::Error> {
        T::read_counts(self)
    }
    fn counts_per_rev(&self) -> u32 {
        T::counts_per_rev(self)
    }
}
