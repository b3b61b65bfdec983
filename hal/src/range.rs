//! Parameters out of their valid range, named as the user wrote them.
//!
//! Every crate of the workspace validates its parameters with these checks, so a bad value
//! anywhere (a negative impedance, a zero rate ratio, a NaN inertia) reads the same:
//! `b = -1.5 is invalid: must be finite and > 0`.

/// A parameter outside its valid range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfRange {
    /// The parameter's name (`b`, `n`, `device.inertia_kgm2`, ...).
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// What the value must be.
    pub requirement: &'static str,
}

impl OutOfRange {
    /// An error for parameter `name` with `value`, which must be `requirement`.
    #[must_use]
    pub const fn new(name: &'static str, value: f64, requirement: &'static str) -> Self {
        Self { name, value, requirement }
    }
}

impl core::fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} = ", self.name)?;
        let magnitude = self.value.abs();
        if magnitude.is_finite() && magnitude != 0.0 && !(1e-4..1e6).contains(&magnitude) {
            write!(f, "{:e}", self.value)?; // 1e300, 1e-9: not 300 digits
        } else {
            write!(f, "{}", self.value)?;
        }
        write!(f, " is invalid: must be {}", self.requirement)
    }
}

impl core::error::Error for OutOfRange {}

/// `value` if it is finite and strictly positive.
///
/// ```
/// use haptic_hal::range::positive;
/// assert_eq!(positive("b", 1.5), Ok(1.5));
/// assert_eq!(positive("b", 0.0).unwrap_err().to_string(), "b = 0 is invalid: must be finite and > 0");
/// assert_eq!(positive("b", -1e300).unwrap_err().to_string(), "b = -1e300 is invalid: must be finite and > 0");
/// ```
///
/// # Errors
/// [`OutOfRange`] otherwise.
pub fn positive(name: &'static str, value: f64) -> Result<f64, OutOfRange> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(OutOfRange::new(name, value, "finite and > 0"))
    }
}

/// `value` if it is finite and not negative.
///
/// # Errors
/// [`OutOfRange`] otherwise.
pub fn non_negative(name: &'static str, value: f64) -> Result<f64, OutOfRange> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(OutOfRange::new(name, value, "finite and >= 0"))
    }
}

/// `value` if it is finite.
///
/// # Errors
/// [`OutOfRange`] otherwise.
pub fn finite(name: &'static str, value: f64) -> Result<f64, OutOfRange> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(OutOfRange::new(name, value, "finite"))
    }
}
