//! A stability map of a multi-axis scenario: its runs over a grid of the control period, the
//! rate ratio and the wave impedance, in parallel, each judged as `haptic run --device`
//! judges it ([`super::run`]).

use super::run::{run, SpaceReport};
use super::scenario::{SpaceDevice, SpaceScenario};
use crate::axis::Axis;
use crate::sweep::{parallel, Parallelism};
use serde::Serialize;

/// One point of a multi-axis stability map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpaceMapPoint {
    /// The control period `T`, s.
    pub period_s: f64,
    /// The rate ratio `n`.
    pub n: u32,
    /// The wave impedance, N·s/m.
    pub b_ns_per_m: f64,
    /// The run's report, or why it stopped (the device left its workspace, a non-finite
    /// force: `failed` in the map).
    pub report: Result<SpaceReport, String>,
}

impl SpaceMapPoint {
    /// The point's verdict: the run's, or `failed`.
    #[must_use]
    pub fn verdict(&self) -> &'static str {
        self.report.as_ref().map_or("failed", |r| r.verdict)
    }
}

/// The stability map of `base` over `period × n × b` (each axis may be one value).
///
/// # Errors
/// A one-line message if a grid point is not a valid scenario (checked before any run).
pub fn stability_map(
    base: &SpaceScenario,
    (period, n, b): (&Axis, &Axis, &Axis),
    how: Parallelism<'_>,
) -> Result<Vec<SpaceMapPoint>, String> {
    let mut scenarios = Vec::new();
    for &period_s in &period.values {
        for &ratio in &n.values {
            for &b_ns_per_m in &b.values {
                scenarios.push(SpaceScenario { period_s, n: ratio as u32, b_ns_per_m, ..*base });
            }
        }
    }
    for s in &scenarios {
        let valid = match s.device {
            SpaceDevice::Pantograph => s.config::<2>().map(drop),
            SpaceDevice::Cartesian => s.config::<3>().map(drop),
        };
        valid.map_err(|e| e.to_string())?;
    }
    let reports = parallel(&scenarios, how, |s| run(s).map_err(|e| e.to_string()));
    Ok(scenarios
        .iter()
        .zip(reports)
        .map(|(s, report)| SpaceMapPoint { period_s: s.period_s, n: s.n, b_ns_per_m: s.b_ns_per_m, report })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_map_runs_every_point_and_names_a_bad_one() {
        let base = SpaceScenario { duration_s: 2.0, ..SpaceScenario::default() };
        let axis = |name, values: &[f64]| Axis { name, values: values.to_vec() };
        let (period, n, b) = (axis("period", &[1e-3]), axis("n", &[5.0, 50.0]), axis("b", &[10.0]));
        let points = stability_map(&base, (&period, &n, &b), Parallelism::default()).unwrap();
        assert_eq!(points.iter().map(|p| p.n).collect::<Vec<_>>(), [5, 50]);
        // each point is the run it names
        let alone = run(&SpaceScenario { n: 50, ..base }).unwrap();
        assert_eq!(points[1].report.as_ref().unwrap(), &alone);
        let bad = stability_map(&base, (&period, &axis("n", &[0.0]), &b), Parallelism::default());
        assert!(bad.unwrap_err().starts_with("n = 0"));
    }
}
