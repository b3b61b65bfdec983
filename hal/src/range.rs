//! Parameters out of their valid range, named as the user wrote them.
//!
//! Every crate of the workspace validates its parameters with these checks, so a bad value
//! anywhere (a negative impedance, a zero rate ratio, a NaN inertia) reads the same:
//! `b = -1.5 is invalid: must be finite and > 0`. A choice given by a name none of its
//! values goes by (a scheme, a downsampling rule) is an [`UnknownName`]:
//! `expected one of: wave, conventional, single-rate`.

/// A parameter outside its valid range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfRange {
    /// The parameter's name (`b`, `n`, `device.inertia_kgm2`, ...).
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// What the value must be.
    pub requirement: &'static str,
    /// Whether `value` is the parameter's (false: a setting that is not a number, such as an
    /// integration or a compensation, whose name says what was chosen; `value` is then 0).
    pub numeric: bool,
}

impl OutOfRange {
    /// An error for parameter `name` with `value`, which must be `requirement`.
    #[must_use]
    pub const fn new(name: &'static str, value: f64, requirement: &'static str) -> Self {
        Self { name, value, requirement, numeric: true }
    }

    /// An error for a setting that is not a number, `name` saying what was chosen
    /// (`ve_integration = "explicit"`), which must be `requirement`.
    #[must_use]
    pub const fn setting(name: &'static str, requirement: &'static str) -> Self {
        Self { name, value: 0.0, requirement, numeric: false }
    }
}

impl core::fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if !self.numeric {
            return write!(f, "{} is invalid: must be {}", self.name, self.requirement);
        }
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

/// A name none of a choice's values goes by: the error of the `FromStr` of the choices the
/// command line and the configuration files name (schemes, downsampling rules, ...).
///
/// It lists the names it expected, in the order of `expected`, spelled by their `Display`:
///
/// ```
/// use core::fmt;
/// use haptic_hal::range::UnknownName;
///
/// #[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// enum Side { Left, Right }
///
/// impl fmt::Display for Side {
///     fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
///         f.pad(match self { Self::Left => "left", Self::Right => "right" })
///     }
/// }
///
/// const SIDES: [Side; 2] = [Side::Left, Side::Right];
/// let error = UnknownName::new(&SIDES);
/// assert_eq!(error.to_string(), "expected one of: left, right");
/// assert_eq!(error.expected(), &SIDES);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownName<T: 'static> {
    expected: &'static [T],
}

impl<T> UnknownName<T> {
    /// An error for a name that is none of `expected`'s.
    #[must_use]
    pub const fn new(expected: &'static [T]) -> Self {
        Self { expected }
    }

    /// The values whose names were expected.
    #[must_use]
    pub const fn expected(&self) -> &'static [T] {
        self.expected
    }
}

impl<T: core::fmt::Display> core::fmt::Display for UnknownName<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("expected one of: ")?;
        for (i, value) in self.expected.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{value}")?;
        }
        Ok(())
    }
}

impl<T: core::fmt::Display + core::fmt::Debug> core::error::Error for UnknownName<T> {}

/// Gives a fieldless enum its names: `ALL` (every value, in the order listed), `name()`, and
/// the `Display` and `FromStr` that spell and read them, with [`UnknownName`] as the error.
/// The command line, the configuration files and the summaries then share one spelling.
///
/// ```
/// #[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// enum Side {
///     Left,
///     Right,
/// }
/// haptic_hal::names!(Side { Left => "left", Right => "right" });
///
/// assert_eq!(Side::ALL, [Side::Left, Side::Right]);
/// assert_eq!("right".parse::<Side>(), Ok(Side::Right));
/// assert_eq!(Side::Left.to_string(), "left");
/// assert_eq!("up".parse::<Side>().unwrap_err().to_string(), "expected one of: left, right");
/// ```
#[macro_export]
macro_rules! names {
    ($ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every value, in the order the command line lists them.
            pub const ALL: [Self; [$($name),+].len()] = [$(Self::$variant),+];

            /// The name used on the command line, in configuration files and in summaries
            /// (its `Display`, what its `FromStr` reads).
            #[must_use]
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$variant => $name,)+
                }
            }
        }

        impl core::fmt::Display for $ty {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.pad(self.name())
            }
        }

        impl core::str::FromStr for $ty {
            type Err = $crate::range::UnknownName<Self>;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::ALL.into_iter().find(|value| value.name() == s).ok_or($crate::range::UnknownName::new(&Self::ALL))
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::string::ToString;

    #[test]
    fn a_number_and_a_setting_read_as_what_was_given() {
        assert_eq!(
            OutOfRange::new("b", -1.5, "finite and > 0").to_string(),
            "b = -1.5 is invalid: must be finite and > 0"
        );
        assert_eq!(
            OutOfRange::new("b", f64::NAN, "finite").to_string(),
            "b = NaN is invalid: must be finite"
        );
        assert_eq!(
            OutOfRange::setting("ve_integration = \"explicit\"", "implicit here").to_string(),
            "ve_integration = \"explicit\" is invalid: must be implicit here"
        );
        assert_eq!(OutOfRange::setting("a", "b"), OutOfRange::setting("a", "b"));
    }
}
