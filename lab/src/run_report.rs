//! What `haptic run` (and a sweep's point, and `inspect`'s judgement) reports: the run's
//! figures, and how the runner that produced them and its I/O did.

use haptic_analysis::summary::RunSummary;
use haptic_realtime::TimingStats;

/// A run's figures and its runner's statistics (`--json` prints one flat object: the
/// summary's fields, then these).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunReport {
    /// The figures the run is judged by.
    #[serde(flatten)]
    pub summary: RunSummary,
    /// What the link, the recorder and the live view lost or dropped.
    #[serde(flatten)]
    pub io: IoStats,
    /// How a real-time run kept time (absent in virtual time).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<TimingStats>,
    /// Simulated (virtual) time, s.
    pub sim_seconds: f64,
    /// Wall-clock time the run took, s.
    pub wall_seconds: f64,
}

/// What the link, the recorder and the live view lost or dropped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct IoStats {
    /// Messages the link lost, haptic → VE.
    pub lost_up: u64,
    /// Messages the link lost, VE → haptic.
    pub lost_down: u64,
    /// Telemetry records the recorder dropped because it fell behind (real time only).
    pub recording_dropped: u64,
    /// Records the live view dropped because its queue was full (absent without `--live`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub live_dropped: Option<u64>,
}

impl RunReport {
    /// The report of a run with `summary`'s figures, before its runner's statistics are
    /// filled in: nothing lost, no timing, no wall-clock time.
    #[must_use]
    pub fn new(summary: RunSummary) -> Self {
        let sim_seconds = summary.end.steps as f64 * summary.rates.period_s;
        Self { summary, io: IoStats::default(), timing: None, sim_seconds, wall_seconds: 0.0 }
    }
}
