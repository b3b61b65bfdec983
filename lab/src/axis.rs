//! Sweep axes on the command line: a single value `X`, or `LO:HI:COUNT` evenly spaced.

/// A parsed axis: the values to visit, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The parameter's name, for messages.
    pub name: &'static str,
    /// The values.
    pub values: Vec<f64>,
}

impl Axis {
    /// Whether the axis has more than one value.
    #[must_use]
    pub fn is_range(&self) -> bool {
        self.values.len() > 1
    }
}

/// Parses `X` or `LO:HI:COUNT` for parameter `name`.
///
/// # Errors
/// A one-line message for a non-numeric or non-finite bound, `LO > HI`, a zero count or one
/// above [`MAX_AXIS_COUNT`](crate::limits::MAX_AXIS_COUNT), or `LO != HI` with a count of one.
pub fn parse(name: &'static str, text: &str) -> Result<Axis, String> {
    let number = |part: &str| -> Result<f64, String> {
        let value: f64 = part.trim().parse().map_err(|_| format!("{name}: '{part}' is not a number"))?;
        if value.is_finite() {
            Ok(value)
        } else {
            Err(format!("{name}: '{part}' is not finite"))
        }
    };
    let parts: Vec<&str> = text.split(':').collect();
    let values = match parts.as_slice() {
        [one] => vec![number(one)?],
        [lo, hi, count] => {
            let (lo, hi) = (number(lo)?, number(hi)?);
            let count: usize =
                count.trim().parse().map_err(|_| format!("{name}: count '{count}' is not a whole number"))?;
            if count == 0 {
                return Err(format!("{name}: the range {text} is empty (COUNT = 0)"));
            }
            if count > crate::limits::MAX_AXIS_COUNT {
                return Err(format!(
                    "{name}: COUNT = {count} in {text} is invalid: must be at most {}",
                    crate::limits::MAX_AXIS_COUNT
                ));
            }
            if lo > hi {
                return Err(format!("{name}: LO > HI in {text}"));
            }
            if count == 1 && lo != hi {
                return Err(format!("{name}: one value cannot span {lo} to {hi}"));
            }
            if count == 1 {
                vec![lo]
            } else {
                (0..count).map(|k| lo + (hi - lo) * k as f64 / (count - 1) as f64).collect()
            }
        }
        _ => return Err(format!("{name}: '{text}' is neither a value nor LO:HI:COUNT")),
    };
    Ok(Axis { name, values })
}

/// Parses `X` or `LO:HI:COUNT` with the values spaced evenly on a log scale (frequencies).
///
/// # Errors
/// As [`parse`], and for a bound that is not positive.
pub fn parse_log(name: &'static str, text: &str) -> Result<Axis, String> {
    let linear = parse(name, text)?;
    let (lo, hi) = (linear.values[0], linear.values[linear.values.len() - 1]);
    if lo <= 0.0 {
        return Err(format!("{name}: {lo} is not positive (the values are spaced on a log scale)"));
    }
    let count = linear.values.len();
    let values = if count == 1 {
        vec![lo]
    } else {
        (0..count).map(|k| lo * (hi / lo).powf(k as f64 / (count - 1) as f64)).collect()
    };
    Ok(Axis { name, values })
}

/// Parses an integer axis (the rate ratio): `N` or `LO:HI:COUNT` with integer bounds; the
/// values between them are rounded, and must stay distinct.
///
/// # Errors
/// As [`parse`], and for a value or bound that is not an integer from 1 to `u32::MAX`, or
/// values that collide after rounding.
pub fn parse_integers(name: &'static str, text: &str) -> Result<Axis, String> {
    let mut axis = parse(name, text)?;
    let bounds = [axis.values[0], axis.values[axis.values.len() - 1]];
    if let Some(bound) = bounds.into_iter().find(|b| b.fract() != 0.0 || *b < 1.0 || *b > f64::from(u32::MAX))
    {
        return Err(format!("{name}: {bound} is not an integer from 1 to {}", u32::MAX));
    }
    for value in &mut axis.values {
        *value = value.round();
    }
    if axis.values.windows(2).any(|w| w[0] == w[1]) {
        return Err(format!("{name}: {text} has more values than integers"));
    }
    Ok(axis)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_single_values() {
        assert_eq!(parse("b", "0.5:2:4").unwrap().values, vec![0.5, 1.0, 1.5, 2.0]);
        assert_eq!(parse("b", "1.5").unwrap().values, vec![1.5]);
        assert_eq!(parse_integers("n", "10:50:5").unwrap().values, vec![10.0, 20.0, 30.0, 40.0, 50.0]);
    }

    #[test]
    fn bad_axes_say_why() {
        for (text, needle) in [
            ("2:1:3", "LO > HI"),
            ("1:2:0", "empty"),
            ("a:2:3", "not a number"),
            ("1:nan:3", "not finite"),
            ("1:2", "neither"),
            ("1:2:x", "whole number"),
            ("1:2:1", "cannot span"),
        ] {
            let error = parse("b", text).unwrap_err();
            assert!(error.contains(needle), "{text}: {error}");
        }
        assert!(parse("b", "1:2:10001").unwrap_err().contains("at most 10000"), "COUNT is bounded");
        assert_eq!(parse("b", "1:2:10000").unwrap().values.len(), 10_000);
        assert!(parse_integers("n", "0:3:4").unwrap_err().contains("from 1"));
        assert!(parse_integers("n", "5.5:100:3").unwrap_err().contains("5.5 is not an integer"));
        assert!(parse_integers("n", "5:100.5:3").unwrap_err().contains("100.5 is not an integer"));
        assert!(parse_integers("n", "5e9").unwrap_err().contains("not an integer"));
        assert_eq!(
            parse_integers("n", "5:100:3").unwrap().values,
            vec![5.0, 53.0, 100.0],
            "between: rounded"
        );
        assert!(parse_integers("n", "1:2:5").unwrap_err().contains("more values"));
    }
}
