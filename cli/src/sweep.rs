//! Many runs at once: stability maps over a grid of parameters, and Z-width by bisection.
//!
//! Runs are independent and deterministic, so they are spread over threads with rayon and
//! collected in grid order: the results are identical whatever the thread count. Every
//! point is classified by the same [`classify`](haptic_driver::classify::classify) that
//! `haptic run` uses.

use crate::axis::Axis;
use crate::scenario::{Resolved, Scenario};
use crate::simulate::run_summarized;
use haptic_driver::scheme::SchemeKind;
use haptic_driver::summary::RunSummary;
use haptic_driver::telemetry::NullSink;
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;

/// How many threads, and whether to show progress.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Parallelism {
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

/// One point of a stability map.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MapPoint {
    /// Control period T, s.
    pub period_s: f64,
    /// Rate ratio n.
    pub n: u32,
    /// Wave impedance b, N·m·s/rad.
    pub b: f64,
    /// The run's summary.
    pub summary: RunSummary,
}

fn run(resolved: &Resolved) -> RunSummary {
    match run_summarized(resolved, NullSink, &AtomicBool::new(false)) {
        Ok((_, summary)) => summary,
        Err(e) => unreachable!("the simulated device does not fault: {e}"),
    }
}

/// Runs `jobs` in parallel, in order.
fn parallel<T: Sync, R: Send>(jobs: &[T], how: Parallelism, work: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
    let bar = if how.progress { ProgressBar::new(jobs.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let compute = || jobs.par_iter().progress_with(bar.clone()).map(&work).collect();
    let results = match how.threads {
        Some(threads) => match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(pool) => pool.install(compute),
            Err(_) => compute(),
        },
        None => compute(),
    };
    bar.finish_and_clear();
    results
}

/// Resolves every scenario first, so a bad point is reported before any run.
fn resolve_all(scenarios: &[Scenario]) -> Result<Vec<Resolved>, String> {
    scenarios.iter().map(|s| s.resolve().map_err(|e| e.to_string())).collect()
}

/// The stability map of `base` over the grid `period × n × b` (each axis may be one value).
///
/// # Errors
/// A one-line message if any grid point is not a valid scenario.
pub fn stability_map(
    base: &Scenario,
    period: &Axis,
    n: &Axis,
    b: &Axis,
    how: Parallelism,
) -> Result<Vec<MapPoint>, String> {
    let mut scenarios = Vec::new();
    for &t in &period.values {
        for &ratio in &n.values {
            for &impedance in &b.values {
                scenarios.push(Scenario { period_s: t, n: ratio as u32, b: impedance, ..base.clone() });
            }
        }
    }
    let resolved = resolve_all(&scenarios)?;
    let summaries = parallel(&resolved, how, run);
    Ok(scenarios
        .iter()
        .zip(summaries)
        .map(|(s, summary)| MapPoint { period_s: s.period_s, n: s.n, b: s.b, summary })
        .collect())
}

/// The Z-width search: the stiffest wall a scheme renders stably, for each wall damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZWidthSearch {
    /// Lowest stiffness tried, N·m/rad.
    pub min_stiffness: f64,
    /// Highest stiffness tried, N·m/rad.
    pub max_stiffness: f64,
    /// Bisection steps (on a log scale).
    pub steps: u32,
}

impl Default for ZWidthSearch {
    fn default() -> Self {
        Self { min_stiffness: 10.0, max_stiffness: 1e4, steps: 14 }
    }
}

/// One point of a Z-width curve.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ZWidthPoint {
    /// Scheme name.
    pub scheme: &'static str,
    /// Wall damping D, N·m·s/rad.
    pub wall_damping: f64,
    /// The largest stiffness found stable, N·m/rad (0 if even the lowest is not).
    pub max_stable_stiffness: f64,
    /// Whether the highest stiffness tried was still stable (the true limit is above).
    pub at_search_limit: bool,
}

/// The largest stable stiffness of `base` for each scheme and wall damping, by bisection on
/// `log K` (assuming stability is lost once, as K grows).
///
/// # Errors
/// A one-line message if the scenario is invalid at the search's bounds.
pub fn z_width(
    base: &Scenario,
    schemes: &[SchemeKind],
    wall_damping: &Axis,
    search: ZWidthSearch,
    how: Parallelism,
) -> Result<Vec<ZWidthPoint>, String> {
    let at = |scheme: SchemeKind, damping: f64, stiffness: f64| {
        let mut s = Scenario { scheme, ..base.clone() };
        s.wall.damping_nms_per_rad = damping;
        s.wall.stiffness_nm_per_rad = stiffness;
        s
    };
    let mut jobs = Vec::new();
    for &scheme in schemes {
        for &damping in &wall_damping.values {
            resolve_all(&[
                at(scheme, damping, search.min_stiffness),
                at(scheme, damping, search.max_stiffness),
            ])?;
            jobs.push((scheme, damping));
        }
    }
    let stable = |scheme, damping, stiffness| {
        let resolved =
            at(scheme, damping, stiffness).resolve().unwrap_or_else(|e| unreachable!("checked: {e}"));
        run(&resolved).stable
    };
    Ok(parallel(&jobs, how, |&(scheme, damping)| {
        let (mut lo, mut hi) = (search.min_stiffness.ln(), search.max_stiffness.ln());
        let point = |k: f64, limit| ZWidthPoint {
            scheme: scheme.name(),
            wall_damping: damping,
            max_stable_stiffness: k,
            at_search_limit: limit,
        };
        if stable(scheme, damping, search.max_stiffness) {
            return point(search.max_stiffness, true);
        }
        if !stable(scheme, damping, search.min_stiffness) {
            return point(0.0, false);
        }
        for _ in 0..search.steps {
            let mid = 0.5 * (lo + hi);
            if stable(scheme, damping, mid.exp()) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        point(lo.exp(), false)
    }))
}
