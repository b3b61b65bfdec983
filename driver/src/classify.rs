//! What "stable" means, in one place: `haptic run`, sweeps and tests all call [`classify`].
//!
//! A run is classified from the measured (encoder) angle alone, sampled every control
//! period, so the same criterion applies to recordings from real hardware.
//!
//! # Definitions
//! * **Window**: the last second of the run (or the last half, if the run is shorter than
//!   two seconds); the **previous window** is the same length just before it.
//! * **Residual oscillation** (`residual_oscillation_rad`): the RMS of the angle about its
//!   least-squares straight line over the window. A resting contact has only encoder
//!   quantization (about 0.3 counts RMS); a constant-speed motion is a straight line and
//!   has none either; chatter and limit cycles show up in full.
//! * **Growth ratio**: residual oscillation of the window divided by that of the previous
//!   window (floored at [`StabilityCriteria::growth_floor_rad`]).
//! * **Drift rate** (`drift_rate_rad_s`): the least-squares slope, over the window, of the
//!   position drift (the VE's position of the handle minus the measured angle, at each VE
//!   update). Wave variables are known to let the two separate by a bounded amount; a drift
//!   that keeps growing means the handle sinks through the wall while the VE thinks it
//!   rests on it.
//! * **Stable** iff every sample is finite, the angle never left the start by more than
//!   [`StabilityCriteria::max_excursion_rad`], the residual oscillation is at most
//!   [`StabilityCriteria::max_residual_rad`], the oscillation is not growing (growth
//!   ratio at most [`StabilityCriteria::max_growth_ratio`], unless the residual is below the
//!   growth floor), the drift rate is at most [`StabilityCriteria::max_drift_rate_rad_s`]
//!   in magnitude, and the device never gave the operator more than
//!   [`StabilityCriteria::max_generated_j`] beyond what it took (`min E_dev`, when known). A diverging run either grows (caught by the ratio), has already saturated
//!   into a large limit cycle (caught by the residual bound), or creeps away from the VE
//!   (caught by the drift rate); and a wall that kicks the hand away and lets it come back
//!   slowly, which looks calm in the last second, has handed out energy (caught by the
//!   energy bound). So a diverging run cannot be reported stable.

use libm::sqrt;

/// Thresholds of the stability classification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityCriteria {
    /// Largest residual oscillation of a stable run, rad. Default 0.01 (0.57°, ≈64 counts
    /// of the default encoder): well above quantization and the paper-downsampler chatter
    /// of a few mrad, well below any limit cycle.
    pub max_residual_rad: f64,
    /// Largest growth ratio of a stable run. Default 1.5.
    pub max_growth_ratio: f64,
    /// Oscillation below this is not tested for growth, rad. Default 5e-4 (≈3 counts).
    pub growth_floor_rad: f64,
    /// Largest excursion from the start angle, rad. Default π.
    pub max_excursion_rad: f64,
    /// Largest magnitude of the drift rate, rad/s. Default 0.01 (a wall giving way by
    /// 0.6° per second is not holding).
    pub max_drift_rate_rad_s: f64,
    /// Most energy the device may have given the operator beyond what it received
    /// (`−min E_dev`), J. Default 0.1: about the kinetic energy of the paper experiment's
    /// impact, and far above rounding and encoder-quantization effects over a few seconds.
    pub max_generated_j: f64,
}

impl Default for StabilityCriteria {
    fn default() -> Self {
        Self {
            max_residual_rad: 0.01,
            max_growth_ratio: 1.5,
            growth_floor_rad: 5e-4,
            max_excursion_rad: core::f64::consts::PI,
            max_drift_rate_rad_s: 0.01,
            max_generated_j: 0.1,
        }
    }
}

/// Why a run was classified as it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Bounded, not growing, small residual oscillation.
    Stable,
    /// A sample was NaN or infinite.
    NonFinite,
    /// The handle left the start by more than the allowed excursion.
    Runaway,
    /// The residual oscillation exceeds the bound.
    Oscillating,
    /// The oscillation grows from one window to the next.
    Growing,
    /// The handle and the VE's idea of it keep separating.
    Drifting,
    /// The device gave the operator more energy than it received (beyond the bound).
    Active,
    /// Fewer than four samples: nothing to judge.
    TooShort,
}

impl Verdict {
    /// A short name for summaries.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Stable => "stable",
            Self::NonFinite => "non-finite",
            Self::Runaway => "runaway",
            Self::Oscillating => "oscillating",
            Self::Growing => "growing",
            Self::Drifting => "drifting",
            Self::Active => "active",
            Self::TooShort => "too-short",
        }
    }
}

/// The classification of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stability {
    /// `verdict == Verdict::Stable`.
    pub stable: bool,
    /// The reason.
    pub verdict: Verdict,
    /// RMS about the best straight line over the last window, rad.
    pub residual_oscillation_rad: f64,
    /// Residual of the last window over that of the previous one.
    pub growth_ratio: f64,
    /// Largest distance from the start angle, rad.
    pub max_excursion_rad: f64,
    /// Slope of the position drift over the last window, rad/s (0 without VE samples).
    pub drift_rate_rad_s: f64,
}

/// Least-squares line through `(t, y)` points: `(slope, rms of the residuals)`.
fn line_fit(points: impl Iterator<Item = (f64, f64)> + Clone) -> (f64, f64) {
    let (mut n, mut st, mut sy) = (0.0, 0.0, 0.0);
    for (t, y) in points.clone() {
        n += 1.0;
        st += t;
        sy += y;
    }
    if n < 2.0 {
        return (0.0, 0.0);
    }
    let (mt, my) = (st / n, sy / n);
    let (mut sty, mut stt) = (0.0, 0.0);
    for (t, y) in points.clone() {
        sty += (t - mt) * (y - my);
        stt += (t - mt) * (t - mt);
    }
    let slope = if stt > 0.0 { sty / stt } else { 0.0 };
    let sum_sq: f64 = points.map(|(t, y)| (y - my - slope * (t - mt)) * (y - my - slope * (t - mt))).sum();
    (slope, sqrt(sum_sq / n))
}

/// RMS of `samples` about their least-squares line (index as abscissa).
#[must_use]
pub fn detrended_rms(samples: &[f64]) -> f64 {
    line_fit(samples.iter().enumerate().map(|(i, &y)| (i as f64, y))).1
}

/// What the classification needs of a run; it can be gathered in one pass without keeping
/// the run (see `summary::SummarySink`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trace<'a> {
    /// Angle samples in the whole run.
    pub samples: usize,
    /// The last angles, rad: at least the last two seconds (or the whole run).
    pub tail_rad: &'a [f64],
    /// Largest distance of any angle from the first, rad.
    pub max_excursion_rad: f64,
    /// Whether every angle and drift sample was finite.
    pub all_finite: bool,
    /// Position drift samples `(time_s, drift_rad)`, at least those of the last second.
    pub drift: &'a [(f64, f64)],
    /// Control period, s.
    pub period_s: f64,
    /// The lowest device energy of the run, J (0 when unknown).
    pub device_energy_min_j: f64,
}

/// Classifies a run from its measured angles, one per control period `period_s`, and its
/// position drift samples `(time_s, drift_rad)` (one per VE update; may be empty), when its
/// energy is not known (the energy bound is then not applied).
#[must_use]
pub fn classify(
    angles_rad: &[f64],
    period_s: f64,
    drift: &[(f64, f64)],
    criteria: &StabilityCriteria,
) -> Stability {
    let start = angles_rad.first().copied().unwrap_or(0.0);
    let trace = Trace {
        samples: angles_rad.len(),
        tail_rad: angles_rad,
        max_excursion_rad: angles_rad.iter().fold(0.0_f64, |m, &x| m.max((x - start).abs())),
        all_finite: angles_rad.iter().chain(drift.iter().map(|(_, d)| d)).all(|x| x.is_finite()),
        drift,
        period_s,
        device_energy_min_j: 0.0,
    };
    classify_trace(&trace, criteria)
}

/// Classifies a run from its [`Trace`].
#[must_use]
pub fn classify_trace(trace: &Trace<'_>, criteria: &StabilityCriteria) -> Stability {
    let mut result = Stability {
        stable: false,
        verdict: Verdict::TooShort,
        residual_oscillation_rad: 0.0,
        growth_ratio: 0.0,
        max_excursion_rad: trace.max_excursion_rad,
        drift_rate_rad_s: 0.0,
    };
    if trace.samples < 4 {
        return result;
    }
    if !trace.all_finite || !trace.max_excursion_rad.is_finite() {
        result.verdict = Verdict::NonFinite;
        result.residual_oscillation_rad = f64::INFINITY;
        result.max_excursion_rad = f64::INFINITY;
        return result;
    }
    let one_second = libm::round(1.0 / trace.period_s).max(2.0) as usize;
    let window = one_second.min(trace.samples / 2).min(trace.tail_rad.len() / 2);
    let len = trace.tail_rad.len();
    let last = detrended_rms(&trace.tail_rad[len - window..]);
    let previous = detrended_rms(&trace.tail_rad[len - 2 * window..len - window]);
    result.residual_oscillation_rad = last;
    result.growth_ratio = last / previous.max(criteria.growth_floor_rad);
    let window_start_s = (trace.samples - window) as f64 * trace.period_s;
    let recent = trace.drift.iter().copied().filter(|&(t, _)| t >= window_start_s);
    if recent.clone().count() >= 3 {
        result.drift_rate_rad_s = line_fit(recent).0;
    }
    result.verdict = if result.max_excursion_rad > criteria.max_excursion_rad {
        Verdict::Runaway
    } else if last > criteria.max_residual_rad {
        Verdict::Oscillating
    } else if last > criteria.growth_floor_rad && result.growth_ratio > criteria.max_growth_ratio {
        Verdict::Growing
    } else if result.drift_rate_rad_s.abs() > criteria.max_drift_rate_rad_s {
        Verdict::Drifting
    } else if -trace.device_energy_min_j > criteria.max_generated_j {
        Verdict::Active
    } else {
        Verdict::Stable
    };
    result.stable = result.verdict == Verdict::Stable;
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(f: impl Fn(f64) -> f64) -> std::vec::Vec<f64> {
        (0..3000).map(|k| f(f64::from(k) * 1e-3)).collect()
    }

    #[test]
    fn a_straight_line_has_no_residual() {
        let s = classify(&series(|t| 0.3 - 0.5 * t), 1e-3, &[], &StabilityCriteria::default());
        assert!(s.stable && s.residual_oscillation_rad < 1e-12, "{s:?}");
    }

    #[test]
    fn a_growing_oscillation_is_unstable_even_while_small() {
        let s = classify(
            &series(|t| 1e-5 * (2.0 * t).exp() * (60.0 * t).sin()),
            1e-3,
            &[],
            &StabilityCriteria::default(),
        );
        assert_eq!(s.verdict, Verdict::Growing, "{s:?}");
    }

    #[test]
    fn a_large_limit_cycle_is_unstable() {
        let s =
            classify(&series(|t| 1.5 + 0.05 * (40.0 * t).sin()), 1e-3, &[], &StabilityCriteria::default());
        assert_eq!(s.verdict, Verdict::Oscillating, "{s:?}");
    }

    #[test]
    fn nan_is_never_stable() {
        let mut x = series(|_| 1.0);
        x[10] = f64::NAN;
        assert_eq!(classify(&x, 1e-3, &[], &StabilityCriteria::default()).verdict, Verdict::NonFinite);
    }

    #[test]
    fn a_handle_creeping_away_from_the_ve_is_unstable() {
        let angles = series(|t| 1.6 + 0.03 * t);
        let drift: std::vec::Vec<(f64, f64)> =
            (0..60).map(|m| (f64::from(m) * 0.05, -0.03 * f64::from(m) * 0.05)).collect();
        let s = classify(&angles, 1e-3, &drift, &StabilityCriteria::default());
        assert_eq!(s.verdict, Verdict::Drifting, "{s:?}");
        assert!((s.drift_rate_rad_s + 0.03).abs() < 1e-9);
    }

    #[test]
    fn a_runaway_is_unstable() {
        let s = classify(&series(|t| 4.0 * t), 1e-3, &[], &StabilityCriteria::default());
        assert_eq!(s.verdict, Verdict::Runaway);
    }
}
