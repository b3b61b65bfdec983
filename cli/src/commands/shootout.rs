//! `haptic sweep shootout`: every scheme over wall stiffness, rate ratio, delay and loss.

use super::sweep::{bad, prepare, runs, write};
use super::Failure;
use crate::args::{refuse_ignored_by_all, GivenRates, ShootoutArgs};
use crate::figures::{
    captioned, render, scatter_chart, y_in_prefixed_unit, Figure, Line, Scale, NONE_AT, PALETTE,
};
use haptic_lab::shootout::{shootout as run_grid, Grid, Point};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;

/// The power-path schemes' damper unless `--damping` says otherwise: the paper's comparison.
pub(crate) const DAMPING_NMS_PER_RAD: f64 = 2.0;

/// Felt stiffness against the drag in free space (the trade-off between a stiff wall and a
/// light free space), one colour a scheme, stable and passive runs.
struct ShootoutFigure {
    title: String,
    caption: String,
    /// The drag axis's label, in the lines' unit.
    drag: String,
    lines: Vec<Line>,
}

impl Figure for ShootoutFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        scatter_chart(
            &captioned(root, &self.caption)?,
            &self.title,
            "felt stiffness (N·m/rad)",
            &self.drag,
            &self.lines,
            Scale::LogLog,
        )
    }
}

/// Whether a point held the wall: stable in both runs, never below the passivity tolerance
/// in truth.
fn held(p: &Point) -> bool {
    let tolerance = p.wall.summary.passivity.passivity_tolerance_j;
    p.wall.summary.judgement.stable
        && p.free_space.summary.judgement.stable
        && p.lowest_true_j().is_some_and(|e| e >= -tolerance)
}

fn cell(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "—".to_owned(), |v| format!("{v:.digits$}"))
}

/// The Markdown table: one row a scheme and condition.
fn markdown(points: &[Point]) -> String {
    let mut text = String::from(
        "| scheme | K, N·m/rad | n | delay, ms | loss | verdict | felt, N·m/rad | ripple SD, N·m | force spike, N·m | drag, N·m | lowest true E, mJ |\n\
         |---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|\n",
    );
    for p in points {
        let verdict = if p.free_space.summary.judgement.stable {
            p.wall.summary.judgement.verdict.name().to_owned()
        } else {
            format!(
                "{} (free space {})",
                p.wall.summary.judgement.verdict, p.free_space.summary.judgement.verdict
            )
        };
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {verdict} | {} | {:.3} | {} | {} | {} |",
            p.scheme,
            p.stiffness_nm_per_rad,
            p.n,
            p.delay_ms,
            p.loss,
            cell(p.felt_nm_per_rad(), 1),
            p.wall.summary.force.torque_ripple_sd_nm,
            cell(p.force_spike_nm(), 3),
            cell(p.drag_nm(), 3),
            cell(p.lowest_true_j().map(|e| e * 1e3), 1),
        );
    }
    text
}

/// The median of `values` (`None` if empty).
fn median(mut values: Vec<f64>) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied()
}

/// Runs the shoot-out.
///
/// # Errors
/// [`Failure::BadInput`] for a flag the grid replaces, an empty list or an invalid point.
pub fn shootout(args: &ShootoutArgs) -> Result<(), Failure> {
    let (common, model) = (&args.sweep.common, &args.sweep.model);
    let replaced = [
        ("--scheme", "--schemes", model.scheme.is_some()),
        ("--stiffness", "--stiffnesses", model.wall.stiffness.is_some()),
        ("--delay-ms", "--delays-ms", common.delay_ms.is_some()),
        ("--loss", "--losses", common.loss.is_some()),
    ];
    if let Some((flag, list, _)) = replaced.iter().find(|(_, _, given)| *given) {
        return Err(bad(format!("sweep shootout takes {list} (a list), not {flag}")));
    }
    if common.scenario.is_some() {
        return Err(bad(
            "--scenario: sweep shootout runs each condition twice, the paper's push and free space",
        ));
    }
    let grid = Grid {
        schemes: args.schemes.clone(),
        stiffness_nm_per_rad: args.stiffnesses.clone(),
        n: args.ratios.clone(),
        delay_ms: args.delays_ms.clone(),
        loss: args.losses.clone(),
    };
    if grid.runs() == 0 {
        return Err(bad("schemes, stiffnesses, ratios, delays-ms and losses must each name at least one"));
    }
    super::check_outputs(args.markdown.as_deref(), None)?;
    let given = GivenRates {
        damping: common.damping.is_some(),
        drift_compensation: common.drift_compensation.is_some(),
        downsample: common.downsample.is_some(),
        ..GivenRates::default()
    };
    refuse_ignored_by_all(&grid.schemes, given).map_err(bad)?;
    let (mut base, how) = prepare(&args.sweep, Some(&grid.schemes), Some(&grid.loss))?;
    if common.damping.is_none() {
        base.damping_nms_per_rad = DAMPING_NMS_PER_RAD;
    }
    runs(grid.runs())?;
    let points = run_grid(&base, &grid, how).map_err(bad)?;
    let output = &args.sweep.output;
    write(&output.out, &super::table(&points)?)?;
    if let Some(path) = &args.markdown {
        write(path, &markdown(&points))?;
    }
    if let Some(path) = &output.plot {
        let lines = grid
            .schemes
            .iter()
            .enumerate()
            .map(|(k, &scheme)| {
                let held_runs: Vec<_> = points.iter().filter(|p| p.scheme == scheme && held(p)).collect();
                let dots = held_runs
                    .iter()
                    .filter_map(|p| Some((p.felt_nm_per_rad()?, p.drag_nm()?.max(NONE_AT))))
                    .collect::<Vec<_>>();
                // a scheme without a dot says why, not left as a legend entry without dots
                let label = match (held_runs.len(), dots.len()) {
                    (0, _) => format!("{} (no run held)", scheme.name()),
                    (held, 0) => format!("{} ({held} held, no stiffness measured)", scheme.name()),
                    _ => scheme.name().to_owned(),
                };
                Line::new(label, PALETTE[k % PALETTE.len()], dots)
            })
            .collect();
        let title = format!(
            "every scheme on the paper's wall, {} conditions: the wall's stiffness against free space's drag (runs that held)",
            points.len() / grid.schemes.len().max(1)
        );
        let caption = format!(
            "{}\neach dot one condition (K × n × delay × loss) a scheme held stable and passive; the power-path schemes over B = {} N·m·s/rad",
            super::scenario_caption(&base, None),
            base.damping_nms_per_rad
        );
        let mut lines: Vec<Line> = lines;
        let drag = y_in_prefixed_unit(&mut lines, "drag in free space at 0.5 rad/s", "N·m");
        render(path, (1300, 820), &ShootoutFigure { title, caption, drag, lines })?;
    }
    if output.json {
        println!("{}", serde_json::to_string_pretty(&points).map_err(|e| Failure::Failed(e.to_string()))?);
        return Ok(());
    }
    let conditions = points.len() / grid.schemes.len().max(1);
    println!(
        "{:<18} {:>9}  {:>12}  {:>12}  {:>12}  {:>12}  {:>12}",
        "scheme", "held", "felt median", "felt max", "spike median", "drag median", "lowest E mJ"
    );
    for &scheme in &grid.schemes {
        let own: Vec<&Point> = points.iter().filter(|p| p.scheme == scheme).collect();
        let good: Vec<&&Point> = own.iter().filter(|p| held(p)).collect();
        let felt: Vec<f64> = good.iter().filter_map(|p| p.felt_nm_per_rad()).collect();
        let felt_max = felt.iter().copied().fold(None, |m: Option<f64>, k| Some(m.map_or(k, |m| m.max(k))));
        let lowest = own.iter().filter_map(|p| p.lowest_true_j()).fold(f64::INFINITY, f64::min);
        println!(
            "{:<18} {:>9}  {:>12}  {:>12}  {:>12}  {:>12}  {:>12}",
            scheme.name(),
            format!("{}/{conditions}", good.len()),
            cell(median(felt), 1),
            cell(felt_max, 1),
            cell(median(good.iter().filter_map(|p| p.force_spike_nm()).collect()), 3),
            cell(median(good.iter().filter_map(|p| p.drag_nm()).collect()), 3),
            cell(lowest.is_finite().then_some(lowest * 1e3), 1),
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use haptic_driver::scheme::SchemeKind;

    #[test]
    fn the_median_is_the_middle_value() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![]), None);
        assert_eq!(cell(None, 1), "—");
        assert_eq!(cell(Some(1.25), 1), "1.2");
    }

    #[test]
    fn every_scheme_is_in_the_default_list() {
        let args = <crate::args::Cli as clap::Parser>::try_parse_from([
            "haptic", "sweep", "shootout", "--out", "x.csv",
        ])
        .unwrap();
        let crate::args::Command::Sweep(crate::args::SweepCommand::Shootout(args)) = args.command else {
            panic!("parsed as another command")
        };
        let mut listed = args.schemes.clone();
        listed.sort_by_key(|s| s.name());
        let mut all = SchemeKind::ALL.to_vec();
        all.sort_by_key(|s| s.name());
        assert_eq!(listed, all);
    }
}
