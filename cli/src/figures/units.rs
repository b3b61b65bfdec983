//! Numbers on axes: SI prefixes chosen for a range, tick labels to a few significant digits.

/// An SI prefix: values in the base unit are multiplied by `factor` to be shown with `symbol`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prefix {
    /// What a base-unit value is multiplied by (1e3 for milli).
    pub factor: f64,
    /// The prefix's symbol (`"m"`, `"µ"`, `""`, `"k"`…).
    pub symbol: &'static str,
}

const PREFIXES: [(i32, &str); 7] = [(9, "G"), (6, "M"), (3, "k"), (0, ""), (-3, "m"), (-6, "µ"), (-9, "n")];

/// The prefix that shows `largest` (the largest magnitude on an axis, base unit) as a number
/// from 1 to 999: 0.5 J → mJ, 500 J → J, 2e-5 → µ. Zero or a non-finite value: no prefix.
#[must_use]
pub fn si_prefix(largest: f64) -> Prefix {
    let magnitude = largest.abs();
    let (exponent, symbol) = if magnitude.is_finite() && magnitude > 0.0 {
        let decade = magnitude.log10().floor() as i32;
        // the largest prefix not above the value, within G … n
        PREFIXES.iter().copied().find(|&(e, _)| e <= decade).unwrap_or(PREFIXES[PREFIXES.len() - 1])
    } else {
        (0, "")
    };
    Prefix { factor: 10f64.powi(-exponent), symbol }
}

/// `value` in `unit` with the SI prefix that reads it best, to three significant digits:
/// 1e-5 rad → "10 µrad", 0.1 → "100 mrad", 1 → "1 rad".
#[must_use]
pub fn prefixed(value: f64, unit: &str) -> String {
    let prefix = si_prefix(value);
    format!("{} {}{unit}", significant(value * prefix.factor, 3), prefix.symbol)
}

/// `value` to `digits` significant digits, trailing zeros dropped: 0.763_157 → "0.763",
/// 2.5 → "2.5", 100 → "100".
#[must_use]
pub fn significant(value: f64, digits: i32) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let decimals = (digits - 1 - value.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{value:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

/// A tick label on a linear axis spanning `span` with about `ticks` ticks: as many decimals as
/// the tick step needs (50, not 50.0; 0.25 for a step of 0.05 … 0.25).
#[must_use]
pub fn linear_tick(value: f64, span: f64, ticks: usize) -> String {
    let step = span.abs() / ticks.max(1) as f64;
    let decimals = if step.is_finite() && step > 0.0 { (-step.log10().floor()).max(0.0) as usize } else { 1 };
    // no "-0"
    let value = if value.abs() < step * 1e-6 { 0.0 } else { value };
    format!("{value:.decimals$}")
}

/// The ticks of a logarithmic axis over `[lo, hi]`: labelled ones at 1, 2 and 5 of each decade
/// (only the decades when the axis spans more than four), and grid lines at 1 … 9.
#[must_use]
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut bold, mut light) = (Vec::new(), Vec::new());
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return (bold, light);
    }
    let wide = (hi / lo).log10() > 4.0;
    let first = lo.log10().floor() as i32;
    let last = hi.log10().ceil() as i32;
    let within = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    for decade in first..=last {
        for mantissa in 1..=9 {
            let v = f64::from(mantissa) * 10f64.powi(decade);
            if !within(v) {
                continue;
            }
            if mantissa == 1 || (!wide && (mantissa == 2 || mantissa == 5)) {
                bold.push(v);
            } else {
                light.push(v);
            }
        }
    }
    (bold, light)
}

/// A tick label on a logarithmic axis: the value if its leading digit is 1, 2 or 5, else
/// nothing, so the labels of the 3, 4, 6 … 9 ticks do not crowd each decade.
#[must_use]
pub fn log_tick(value: f64) -> String {
    if !(value.is_finite() && value > 0.0) {
        return String::new();
    }
    let exponent = value.log10().floor();
    let mantissa = value / 10f64.powf(exponent);
    if ![1.0, 2.0, 5.0, 10.0].iter().any(|m| (mantissa - m).abs() < 1e-6 * m) {
        return String::new();
    }
    if (1e-3..1e5).contains(&value) {
        significant(value, 3)
    } else {
        // far from 1, a power of ten reads better than its zeros: 1e-13, 2e6
        let (mantissa, exponent) = if mantissa > 9.5 { (1.0, exponent + 1.0) } else { (mantissa, exponent) };
        format!("{}e{}", mantissa.round(), exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_tick_far_from_one_is_a_power_of_ten() {
        assert_eq!(log_tick(1e-13), "1e-13");
        assert_eq!(log_tick(2e6), "2e6");
        assert_eq!(log_tick(5e-4), "5e-4");
        assert_eq!(log_tick(0.01), "0.01");
        assert_eq!(log_tick(20_000.0), "20000");
        assert_eq!(log_tick(3e-7), "");
    }

    #[test]
    fn a_prefix_shows_the_range_as_one_to_999() {
        assert_eq!(si_prefix(500.0).symbol, "");
        assert_eq!(si_prefix(0.5).symbol, "m");
        assert_eq!(si_prefix(0.5).factor, 1e3);
        assert_eq!(si_prefix(-0.002).symbol, "m");
        assert_eq!(si_prefix(1.0).symbol, "");
        assert_eq!(si_prefix(0.999).symbol, "m");
        assert_eq!(si_prefix(2e-5).symbol, "µ");
        assert_eq!(si_prefix(1500.0).symbol, "k");
        assert_eq!(si_prefix(0.0).symbol, "");
        assert_eq!(si_prefix(f64::NAN).symbol, "");
        assert_eq!(si_prefix(1e-15).symbol, "n", "below the table: its smallest");
        for value in [3e-8, 0.004, 0.7, 9.0, 42.0, 500.0, 7e4] {
            let shown = value * si_prefix(value).factor;
            assert!((1.0..1000.0).contains(&shown), "{value} shown as {shown}");
        }
    }

    #[test]
    fn ticks_keep_three_significant_digits() {
        assert_eq!(significant(0.763_157_9, 3), "0.763");
        assert_eq!(significant(2.5, 3), "2.5");
        assert_eq!(significant(100.0, 3), "100");
        assert_eq!(significant(12_345.0, 3), "12345");
        assert_eq!(significant(0.001_234_5, 3), "0.00123");
        assert_eq!(significant(-1.857_142, 3), "-1.86");
    }

    #[test]
    fn linear_ticks_have_the_decimals_of_their_step() {
        assert_eq!(linear_tick(50.0, 250.0, 6), "50");
        assert_eq!(linear_tick(-200.0, 250.0, 6), "-200");
        assert_eq!(linear_tick(0.5, 3.0, 6), "0.5");
        assert_eq!(linear_tick(0.005, 0.03, 6), "0.005");
        assert_eq!(linear_tick(-1e-17, 3.0, 6), "0.0");
    }

    #[test]
    fn log_axes_tick_one_two_five_of_every_decade() {
        let (bold, light) = log_ticks(0.1, 10.0);
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9 * y)
        };
        assert!(close(&bold, &[0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0]), "{bold:?}");
        assert_eq!(light.len(), 12);
        let (bold, _) = log_ticks(1e-5, 1.0);
        assert!(close(&bold, &[1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0]), "{bold:?}");
        assert!(log_ticks(0.0, 1.0).0.is_empty());
    }

    #[test]
    fn log_ticks_label_only_one_two_five() {
        assert_eq!(log_tick(1.0), "1");
        assert_eq!(log_tick(2.0), "2");
        assert_eq!(log_tick(50.0), "50");
        assert_eq!(log_tick(0.1), "0.1");
        assert_eq!(log_tick(4.0), "");
        assert_eq!(log_tick(7.0), "");
        assert_eq!(log_tick(30.0), "");
        assert_eq!(log_tick(0.0), "");
    }
}
