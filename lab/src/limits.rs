//! The largest values of the inputs that size memory or time, checked before anything is
//! allocated or started, so that a typo (`--delay-ms 1e12`, `--points 1e11`) is a one-line
//! error naming the flag, not an abort or a run that never ends.
//!
//! | input | limit | why |
//! |---|---|---|
//! | `--delay-ms` | 100 000 control periods (100 s at 1 kHz) | room for every message in flight is reserved up front |
//! | `--ve-cost-ms` | 10 000 ms | the emulated cost of one VE update |
//! | `--duration` | 10⁶ s | |
//! | `initial_angle_rad`, `wall.surface_rad` | ±10⁶ rad | the encoder's counts and f64 resolution (10⁻¹⁰ rad there) |
//! | `--points` | 10⁶ frequencies | one result per frequency is kept |
//! | `--n` of `analyze` | 100 000 | the analyses cost grows with n per frequency or trial |
//! | `--trials` | 10⁶ | |
//! | `--points` × n, 10 × `--trials` × n | 10⁹ | about a minute of analysis |
//! | `LO:HI:COUNT` | 10 000 values per axis | |
//! | a sweep | 100 000 runs | |
//! | `--threads` | 1 024 | |
//! | `--cycles` | 10 000 | |

/// Most control periods a message may spend on the simulated link.
pub const MAX_DELAY_TICKS: u64 = 100_000;
/// Longest emulated cost of one VE update, ms.
pub const MAX_VE_COST_MS: f64 = 10_000.0;
/// Largest start angle or wall surface, rad.
pub const MAX_ANGLE_RAD: f64 = 1e6;
/// Most frequencies of `analyze scattering`.
pub const MAX_POINTS: usize = 1_000_000;
/// Largest rate ratio of `analyze scattering` and `analyze energy`.
pub const MAX_ANALYSIS_N: u32 = 100_000;
/// Most work of one analysis: frequencies × n of `analyze scattering` (1 000 × 10⁶ takes
/// about a minute on one core), 10 × trials × n of `analyze energy` (likewise).
pub const MAX_ANALYSIS_WORK: u64 = 1_000_000_000;
/// Most random input sequences of `analyze energy`.
pub const MAX_TRIALS: usize = 1_000_000;
/// Most values of one `LO:HI:COUNT` axis.
pub const MAX_AXIS_COUNT: usize = 10_000;
/// Most runs of one sweep.
pub const MAX_SWEEP_RUNS: usize = 100_000;
/// Most worker threads.
pub const MAX_THREADS: usize = 1024;
/// Most measured periods per frequency of `analyze impedance`.
pub const MAX_CYCLES: u32 = 10_000;

/// `value` if it is at most `limit`, else a one-line error naming `flag`.
///
/// # Errors
/// `"{flag} = {value} is invalid: must be at most {limit}{why}"`.
pub fn at_most<T: PartialOrd + core::fmt::Display>(
    flag: &str,
    value: T,
    limit: T,
    why: &str,
) -> Result<T, String> {
    if value <= limit {
        Ok(value)
    } else {
        Err(format!("{flag} = {value} is invalid: must be at most {limit}{why}"))
    }
}

/// The worker threads asked for: none (one per core) or from 1 to [`MAX_THREADS`].
///
/// # Errors
/// A one-line message for 0 or more than [`MAX_THREADS`].
pub fn threads(threads: Option<usize>) -> Result<Option<usize>, String> {
    match threads {
        Some(0) => Err("threads = 0 is invalid: must be >= 1".into()),
        Some(t) => at_most("threads", t, MAX_THREADS, "").map(Some),
        None => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_at_the_limit_passes_and_beyond_it_is_named() {
        assert_eq!(at_most("points", 10, 10, ""), Ok(10));
        assert_eq!(
            at_most("points", 11, 10, " (one per frequency)").unwrap_err(),
            "points = 11 is invalid: must be at most 10 (one per frequency)"
        );
        assert_eq!(threads(None), Ok(None));
        assert_eq!(threads(Some(MAX_THREADS)), Ok(Some(MAX_THREADS)));
        assert!(threads(Some(0)).unwrap_err().contains(">= 1"));
        assert!(threads(Some(MAX_THREADS + 1)).unwrap_err().contains("at most 1024"));
    }
}
