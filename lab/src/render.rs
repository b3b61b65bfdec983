//! How the wall is rendered on the haptic side, as written on the command line and in TOML:
//! the velocity estimator (`--velocity`, `velocity = "..."`) and the wave VE's drift
//! compensation (`--drift-compensation`, `drift_compensation = "..."`).

use haptic_driver::drift::DriftCompensation;
use haptic_driver::velocity::VelocityFilter;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The velocity estimator: `backward`, `lowpass:HZ`, `foaw[:WINDOW[:NOISE_RAD]]`.
///
/// The adaptive window's noise bound defaults to one count of the device's encoder, its
/// window to [`VelocityChoice::FOAW_WINDOW`] periods.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum VelocityChoice {
    /// The backward difference (the paper's).
    #[default]
    Backward,
    /// A first-order low-pass on the backward difference at this cutoff, Hz.
    LowPass(f64),
    /// First-order adaptive windowing.
    Foaw {
        /// The longest window, control periods.
        window: u32,
        /// The noise bound, rad (default: one encoder count).
        noise_rad: Option<f64>,
    },
}

impl VelocityChoice {
    /// The adaptive window's default longest window, control periods.
    pub const FOAW_WINDOW: u32 = 32;

    /// The driver's filter, with one encoder count of `count_rad` as the default noise bound.
    #[must_use]
    pub fn filter(self, count_rad: f64) -> VelocityFilter {
        match self {
            Self::Backward => VelocityFilter::Backward,
            Self::LowPass(cutoff_hz) => VelocityFilter::LowPass { cutoff_hz },
            Self::Foaw { window, noise_rad } => {
                VelocityFilter::Foaw { max_window: window, noise_rad: noise_rad.unwrap_or(count_rad) }
            }
        }
    }
}

/// Splits `KIND[:A[:B]]` into the kind and up to two fields.
fn fields(text: &str) -> Result<(&str, Option<&str>, Option<&str>), String> {
    let mut fields = text.split(':');
    let kind = fields.next().unwrap_or_default();
    let (first, second) = (fields.next(), fields.next());
    if fields.next().is_some() {
        return Err(format!("too many fields in '{text}'"));
    }
    Ok((kind, first, second))
}

/// Reads and writes a type as its command-line text in TOML and JSON.
macro_rules! as_text {
    ($type:ty) => {
        impl TryFrom<String> for $type {
            type Error = String;
            fn try_from(text: String) -> Result<Self, String> {
                text.parse()
            }
        }

        impl From<$type> for String {
            fn from(choice: $type) -> Self {
                choice.to_string()
            }
        }
    };
}

as_text!(VelocityChoice);
as_text!(DriftChoice);

/// Parses the `:`-separated number `field` of `text`, naming `what` if it is not one.
fn number<T: FromStr>(field: Option<&str>, what: &str, text: &str) -> Result<Option<T>, String> {
    field.map(|f| f.parse().map_err(|_| format!("'{f}' in '{text}' is not {what}"))).transpose()
}

impl FromStr for VelocityChoice {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let (kind, first, second) = fields(text)?;
        let choice = match kind {
            "backward" if first.is_none() => Self::Backward,
            "lowpass" => Self::LowPass(
                number(first, "a cutoff in Hz", text)?.ok_or("lowpass needs a cutoff: lowpass:HZ")?,
            ),
            "foaw" => Self::Foaw {
                window: number(first, "a window in periods", text)?.unwrap_or(Self::FOAW_WINDOW),
                noise_rad: number(second, "a noise bound in rad", text)?,
            },
            _ => {
                return Err(format!(
                    "unknown velocity estimator '{text}' (backward, lowpass:HZ, foaw[:WINDOW[:NOISE_RAD]])"
                ))
            }
        };
        if matches!(choice, Self::LowPass(_)) && second.is_some() {
            return Err(format!("too many fields in '{text}'"));
        }
        Ok(choice)
    }
}

impl fmt::Display for VelocityChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Backward => write!(f, "backward"),
            Self::LowPass(hz) => write!(f, "lowpass:{hz}"),
            Self::Foaw { window, noise_rad: None } => write!(f, "foaw:{window}"),
            Self::Foaw { window, noise_rad: Some(d) } => write!(f, "foaw:{window}:{d}"),
        }
    }
}

/// The drift compensation: `off` or `tank[:GAIN[:CAPACITY_J]]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct DriftChoice(pub DriftCompensation);

impl FromStr for DriftChoice {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let (kind, first, second) = fields(text)?;
        match kind {
            "off" if first.is_none() => Ok(Self(DriftCompensation::Off)),
            "tank" => {
                let DriftCompensation::Tank { gain, capacity_j } = DriftCompensation::TANK else {
                    unreachable!("the default tank is a tank")
                };
                Ok(Self(DriftCompensation::Tank {
                    gain: number(first, "a gain", text)?.unwrap_or(gain),
                    capacity_j: number(second, "a capacity in J", text)?.unwrap_or(capacity_j),
                }))
            }
            _ => Err(format!("unknown drift compensation '{text}' (off, tank[:GAIN[:CAPACITY_J]])")),
        }
    }
}

impl fmt::Display for DriftChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0.label())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form_parses_and_prints_back() {
        for text in ["backward", "lowpass:40", "foaw:32", "foaw:16:0.0002"] {
            let choice: VelocityChoice = text.parse().unwrap();
            assert_eq!(choice.to_string(), text);
        }
        assert_eq!(
            "foaw".parse::<VelocityChoice>().unwrap(),
            VelocityChoice::Foaw { window: 32, noise_rad: None }
        );
        for text in ["off", "tank:0.5:0.1"] {
            assert_eq!(text.parse::<DriftChoice>().unwrap().to_string(), text);
        }
        assert_eq!("tank".parse::<DriftChoice>().unwrap().0, DriftCompensation::TANK);
    }

    #[test]
    fn a_bad_form_says_what_is_wrong() {
        for (text, says) in [
            ("lowpass", "needs a cutoff"),
            ("lowpass:x", "not a cutoff"),
            ("lowpass:40:1", "too many"),
            ("foaw:1.5", "not a window"),
            ("kalman", "unknown velocity estimator"),
            ("backward:3", "unknown velocity estimator"),
        ] {
            let error = text.parse::<VelocityChoice>().unwrap_err();
            assert!(error.contains(says), "{text}: {error}");
        }
        for (text, says) in [("tank:x", "not a gain"), ("on", "unknown drift"), ("tank:1:2:3", "too many")] {
            let error = text.parse::<DriftChoice>().unwrap_err();
            assert!(error.contains(says), "{text}: {error}");
        }
    }
}
