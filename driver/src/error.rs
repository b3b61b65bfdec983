//! Configuration errors: a parameter out of range, named as the user wrote it.

/// A parameter outside its valid range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError {
    /// The parameter's name (`b`, `n`, `period`, ...).
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// What the value must be.
    pub requirement: &'static str,
}

impl ConfigError {
    /// An error for parameter `name` with `value`, which must be `requirement`.
    #[must_use]
    pub const fn new(name: &'static str, value: f64, requirement: &'static str) -> Self {
        Self {
            name,
            value,
            requirement,
        }
    }
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} = {} is invalid: must be {}",
            self.name, self.value, self.requirement
        )
    }
}

impl core::error::Error for ConfigError {}

/// Checks that `value` is finite and `>= 0`.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::new(name, value, "finite and >= 0"))
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::new(name, value, "finite"))
    }
}
