//! The figures users judge a run by, gathered while it runs.
//!
//! [`SummarySink`] keeps only what the figures need (the last two seconds of angles, the
//! last second of drift, running extremes and sums), with every buffer reserved up front, so
//! a run of any length is summarized in constant memory without allocating in the loop.

use crate::classify::{classify_trace, StabilityCriteria, Trace};
use crate::runner::RunOutcome;
use crate::scheme::SchemeConfig;
use crate::telemetry::{TelemetrySink, TickSample, VeSample};
use crate::ve::{Environment, VirtualWall};
use std::collections::VecDeque;

/// A run's summary: what `haptic run` prints (and `--json` serializes).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Scheme name: `wave`, `conventional` or `single-rate`.
    pub scheme: &'static str,
    /// The verdict of [`classify`](crate::classify::classify).
    pub stable: bool,
    /// The verdict's name (`stable`, `oscillating`, `growing`, `drifting`, `active`,
    /// `runaway`, `non-finite`).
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
    /// Mean torque the hand spends along its motion over the second half of the run, N·m:
    /// `mean(τ_hand)·sgn(mean(θ̇))`, positive when the device resists being moved (free-space
    /// scenarios; needs ground truth).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub free_space_drag_nm: Option<f64>,
    /// Whether the run was stopped before its end.
    pub interrupted: bool,
    /// Messages the link lost, haptic → VE (filled in by the caller).
    pub lost_up: u64,
    /// Messages the link lost, VE → haptic (filled in by the caller).
    pub lost_down: u64,
    /// Telemetry records the recorder dropped because it fell behind (real time only; filled
    /// in by the caller).
    pub recording_dropped: u64,
    /// How a real-time run kept time (filled in by the caller; absent in virtual time).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<crate::realtime::TimingStats>,
    /// Simulated (virtual) time, s.
    pub sim_seconds: f64,
    /// Wall-clock time the run took, s (filled in by the caller).
    pub wall_seconds: f64,
}

/// A sink that gathers a [`RunSummary`] while the run goes.
#[derive(Clone, Debug)]
pub struct SummarySink {
    wall: VirtualWall,
    period_s: f64,
    one_second: usize,
    samples: usize,
    tail: VecDeque<f64>,
    start_rad: Option<f64>,
    max_excursion_rad: f64,
    all_finite: bool,
    max_penetration_rad: f64,
    drift: VecDeque<(f64, f64)>,
    pending_ve_rad: Option<(u64, f64)>,
    last_ve_position_rad: Option<f64>,
    drag_from_tick: u64,
    drag_sums: (f64, f64, u64),
    truth_missing: bool,
}

impl SummarySink {
    /// A sink for a run of `ticks` control steps of `config` against `wall`.
    #[must_use]
    pub fn new(config: &SchemeConfig, wall: VirtualWall, ticks: u64) -> Self {
        let period_s = config.period_s();
        let one_second = libm::round(1.0 / period_s).max(2.0) as usize;
        Self {
            wall,
            period_s,
            one_second,
            samples: 0,
            tail: VecDeque::with_capacity(2 * one_second),
            start_rad: None,
            max_excursion_rad: 0.0,
            all_finite: true,
            max_penetration_rad: 0.0,
            drift: VecDeque::with_capacity(one_second + 1),
            pending_ve_rad: None,
            last_ve_position_rad: None,
            drag_from_tick: ticks / 2,
            drag_sums: (0.0, 0.0, 0),
            truth_missing: false,
        }
    }

    /// The summary, once the run is over.
    #[must_use]
    pub fn finish(
        &mut self,
        config: &SchemeConfig,
        outcome: &RunOutcome,
        criteria: &StabilityCriteria,
    ) -> RunSummary {
        let tail = self.tail.make_contiguous();
        let drift = self.drift.make_contiguous();
        let stability = classify_trace(
            &Trace {
                samples: self.samples,
                tail_rad: tail,
                max_excursion_rad: self.max_excursion_rad,
                all_finite: self.all_finite,
                drift,
                period_s: self.period_s,
                device_energy_min_j: outcome.energy.device_min_j(),
            },
            criteria,
        );
        let last_100ms = (libm::round(0.1 / self.period_s) as usize).clamp(1, tail.len().max(1));
        let recent = &tail[tail.len().saturating_sub(last_100ms)..];
        let final_penetration_rad =
            recent.iter().map(|&x| self.wall.penetration(x)).sum::<f64>() / recent.len().max(1) as f64;
        let energy = outcome.energy.sample();
        let (torque, velocity, count) = self.drag_sums;
        let n = config.effective_n();
        RunSummary {
            scheme: config.kind.name(),
            stable: stability.stable,
            verdict: stability.verdict.name(),
            period_s: self.period_s,
            n,
            ve_period_s: self.period_s * f64::from(n),
            max_penetration_rad: self.max_penetration_rad,
            final_penetration_rad,
            residual_oscillation_rad: stability.residual_oscillation_rad,
            growth_ratio: stability.growth_ratio,
            device_energy_min_j: outcome.energy.device_min_j(),
            device_energy_final_j: energy.device_j,
            ve_energy_final_j: energy.ve_j,
            transform_energy_final_j: energy.transform_j,
            hold_energy_final_j: energy.hold_j,
            position_drift_rad: self.last_ve_position_rad.map_or(0.0, |x| x - outcome.final_angle_rad),
            drift_rate_rad_s: stability.drift_rate_rad_s,
            saturated_steps: outcome.saturated_ticks,
            free_space_drag_nm: (count > 0 && !self.truth_missing && velocity != 0.0)
                .then(|| torque / count as f64 * velocity.signum()),
            interrupted: outcome.interrupted,
            lost_up: 0,
            lost_down: 0,
            recording_dropped: 0,
            timing: None,
            sim_seconds: outcome.ticks as f64 * self.period_s,
            wall_seconds: 0.0,
        }
    }
}

impl TelemetrySink for SummarySink {
    fn tick(&mut self, sample: &TickSample) {
        let angle = sample.angle_rad;
        self.samples += 1;
        if self.tail.len() == 2 * self.one_second {
            self.tail.pop_front();
        }
        self.tail.push_back(angle);
        let start = *self.start_rad.get_or_insert(angle);
        self.max_excursion_rad = self.max_excursion_rad.max((angle - start).abs());
        self.all_finite &= angle.is_finite();
        self.max_penetration_rad = self.max_penetration_rad.max(self.wall.penetration(angle));
        if let Some((tick, position)) = self.pending_ve_rad.take() {
            if tick == sample.tick {
                let time_s = sample.time_ns as f64 * 1e-9;
                if self.drift.len() == self.drift.capacity() {
                    self.drift.pop_front();
                }
                self.drift.push_back((time_s, position - angle));
                self.all_finite &= position.is_finite();
            }
        }
        if sample.tick >= self.drag_from_tick {
            match sample.truth {
                Some(truth) => {
                    self.drag_sums.0 += truth.hand_torque_nm;
                    self.drag_sums.1 += truth.velocity_rad_s;
                    self.drag_sums.2 += 1;
                }
                None => self.truth_missing = true,
            }
        }
    }

    fn ve(&mut self, sample: &VeSample) {
        self.pending_ve_rad = Some((sample.tick, sample.ve.position_rad));
        self.last_ve_position_rad = Some(sample.ve.position_rad);
    }
}
