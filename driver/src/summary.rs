//! The figures users judge a run by, computed from its recording.

use crate::classify::{classify, StabilityCriteria};
use crate::runner::RunOutcome;
use crate::scheme::SchemeConfig;
use crate::telemetry::Recorder;
use crate::ve::{Environment, VirtualWall};

/// A run's summary: what `haptic run` prints (and `--json` serializes).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Scheme name: `wave`, `conventional` or `single-rate`.
    pub scheme: &'static str,
    /// The verdict of [`classify`].
    pub stable: bool,
    /// The verdict's name (`stable`, `oscillating`, `growing`, `runaway`, `non-finite`).
    pub verdict: &'static str,
    /// Control period T, s.
    pub period_s: f64,
    /// Rate ratio n in effect.
    pub n: u32,
    /// VE period `n·T`, s.
    pub ve_period_s: f64,
    /// Largest measured penetration into the wall, rad.
    pub max_penetration_rad: f64,
    /// Mean measured penetration over the last 0.1 s, rad.
    pub final_penetration_rad: f64,
    /// RMS of the angle about its best line over the last second, rad.
    pub residual_oscillation_rad: f64,
    /// Residual of the last second over that of the second before.
    pub growth_ratio: f64,
    /// Lowest device energy `Σ f·Δθ` during the run, J (≥ 0 for a passive run).
    pub device_energy_min_j: f64,
    /// Device energy at the end, J.
    pub device_energy_final_j: f64,
    /// VE energy `Σ ẋ_ve·f_ve·T_ve` at the end, J.
    pub ve_energy_final_j: f64,
    /// Energy stored or dissipated by controller and rate transitions at the end, J.
    pub transform_energy_final_j: f64,
    /// Energy of the force's zero-order hold (and saturation) at the end, J.
    pub hold_energy_final_j: f64,
    /// The VE's position of the handle minus the measured angle at the end, rad.
    pub position_drift_rad: f64,
    /// How fast that drift grew over the last second, rad/s.
    pub drift_rate_rad_s: f64,
    /// Control steps whose torque hit the motor's limit.
    pub saturated_steps: u64,
    /// Mean torque the hand spends against the device while moving it, N·m (free-space
    /// scenarios only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub free_space_drag_nm: Option<f64>,
    /// Simulated (virtual) time, s.
    pub sim_seconds: f64,
    /// Wall-clock time the run took, s (filled in by the caller).
    pub wall_seconds: f64,
}

impl RunSummary {
    /// Summarizes a recorded run.
    #[must_use]
    pub fn of(
        config: &SchemeConfig,
        wall: &VirtualWall,
        recording: &Recorder,
        outcome: &RunOutcome,
        criteria: &StabilityCriteria,
    ) -> Self {
        let period_s = config.period_s();
        let angles: std::vec::Vec<f64> = recording.ticks.iter().map(|t| t.angle_rad).collect();
        let drift: std::vec::Vec<(f64, f64)> = recording
            .ve
            .iter()
            .filter_map(|ve| {
                let angle = angles.get(usize::try_from(ve.tick).ok()?)?;
                Some((ve.time_ns as f64 * 1e-9, ve.ve.position_rad - angle))
            })
            .collect();
        let stability = classify(&angles, period_s, &drift, criteria);
        let last_100ms = ((0.1 / period_s).round() as usize).clamp(1, angles.len().max(1));
        let tail = &angles[angles.len().saturating_sub(last_100ms)..];
        let final_penetration_rad =
            tail.iter().map(|&x| wall.penetration(x)).sum::<f64>() / tail.len().max(1) as f64;
        let max_penetration_rad = angles
            .iter()
            .fold(0.0_f64, |m, &x| m.max(wall.penetration(x)));
        let energy = outcome.energy.sample();
        let position_drift_rad = recording
            .ve
            .last()
            .map_or(0.0, |ve| ve.ve.position_rad - outcome.final_angle_rad);
        let n = config.effective_n();
        Self {
            scheme: config.kind.name(),
            stable: stability.stable,
            verdict: stability.verdict.name(),
            period_s,
            n,
            ve_period_s: period_s * f64::from(n),
            max_penetration_rad,
            final_penetration_rad,
            residual_oscillation_rad: stability.residual_oscillation_rad,
            growth_ratio: stability.growth_ratio,
            device_energy_min_j: outcome.energy.device_min_j(),
            device_energy_final_j: energy.device_j,
            ve_energy_final_j: energy.ve_j,
            transform_energy_final_j: energy.transform_j,
            hold_energy_final_j: energy.hold_j,
            position_drift_rad,
            drift_rate_rad_s: stability.drift_rate_rad_s,
            saturated_steps: outcome.saturated_ticks,
            free_space_drag_nm: None,
            sim_seconds: outcome.ticks as f64 * period_s,
            wall_seconds: 0.0,
        }
    }
}

/// The mean torque the hand spends along its motion over the second half of the run, N·m:
/// `mean(τ_hand)·sgn(mean(θ̇))`, positive when the device resists being moved. `None`
/// without ground truth (real hardware) or without motion.
#[must_use]
pub fn free_space_drag_nm(recording: &Recorder) -> Option<f64> {
    let half = &recording.ticks[recording.ticks.len() / 2..];
    let truths: std::vec::Vec<_> = half.iter().filter_map(|t| t.truth).collect();
    if truths.is_empty() || truths.len() != half.len() {
        return None;
    }
    let count = truths.len() as f64;
    let torque = truths.iter().map(|t| t.hand_torque_nm).sum::<f64>() / count;
    let velocity = truths.iter().map(|t| t.velocity_rad_s).sum::<f64>() / count;
    (velocity != 0.0).then(|| torque * velocity.signum())
}
