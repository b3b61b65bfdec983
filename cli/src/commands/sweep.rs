//! `haptic sweep stability` and `haptic sweep zwidth`.

use super::Failure;
use crate::args::{
    given_rates, refuse_ignored_by_all, refuse_ignored_rates, refuse_unused_seed, GivenRates, RenderingArgs,
    StabilityArgs, SweepArgs, SweepOutput, ZwidthArgs, SEEDED_BY,
};
use crate::figures::{
    captioned, heat_map, line_chart, merge_coincident_panels, render, scatter_chart, y_in_prefixed_unit,
    Cell, Figure, Line, Scale, ShadeScale, MERGED_NOTE, NONE_AT, PALETTE,
};
use haptic_driver::scheme::SchemeKind;
use haptic_lab::axis::{self, Axis};
use haptic_lab::scenario::Scenario;
use haptic_lab::sweep::{rendering_map, stability_map, z_width, Parallelism, ZWidthPoint, ZWidthSearch};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;

pub(crate) fn bad(e: impl ToString) -> Failure {
    Failure::BadInput(e.to_string())
}

pub(crate) fn check_output(output: &SweepOutput) -> Result<Parallelism<'static>, Failure> {
    super::check_outputs([output.out.as_path()], output.plot.as_deref())?;
    let threads = haptic_lab::limits::threads(output.threads).map_err(bad)?;
    Ok(super::parallelism(threads))
}

/// Refuses a sweep of more than [`MAX_SWEEP_RUNS`](haptic_lab::limits::MAX_SWEEP_RUNS) runs.
pub(crate) fn runs(count: usize) -> Result<(), Failure> {
    haptic_lab::limits::at_most("the sweep's runs", count, haptic_lab::limits::MAX_SWEEP_RUNS, "")
        .map(drop)
        .map_err(bad)
}

pub(crate) fn write(path: &std::path::Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| bad(format!("cannot write {}: {e}", path.display())))
}

/// The base scenario of a sweep (the config file, the shared flags, the scheme and wall
/// flags) and how to run it, after refusing the flags none of its runs would use: a scheme's
/// own for none of `schemes` (`None`: the base's scheme), `--seed` where neither the base's
/// encoder nor its link's loss (replaced by `grid_losses`, a grid's `--losses`) is random.
pub(crate) fn prepare(
    args: &SweepArgs,
    schemes: Option<&[SchemeKind]>,
    grid_losses: Option<&[f64]>,
) -> Result<(Scenario, Parallelism<'static>), Failure> {
    let how = check_output(&args.output)?;
    let mut base = args.common.scenario().map_err(bad)?;
    args.model.wall.check_applies(&base.ve).map_err(bad)?;
    args.model.apply(&mut base);
    args.common.check_scheme_applies(&base, schemes.unwrap_or(&[base.scheme])).map_err(bad)?;
    let (loss, seeded_by) = match grid_losses {
        Some(losses) => (
            losses.iter().copied().fold(0.0, f64::max),
            "--losses, or `encoder_noise_counts` in a --config file's [device] table",
        ),
        None => (base.link.loss, SEEDED_BY),
    };
    refuse_unused_seed(args.common.seed, base.device.encoder_noise_counts, loss, seeded_by).map_err(bad)?;
    Ok((base, how))
}

/// A heat map of a stability map: stable region outlined, coloured on `scale`.
pub(crate) struct MapFigure<'a> {
    pub(crate) title: String,
    pub(crate) caption: String,
    pub(crate) x: &'a Axis,
    pub(crate) y: &'a Axis,
    /// The unit of `b` on its axis.
    pub(crate) b_unit: &'static str,
    pub(crate) scale: ShadeScale,
    pub(crate) cells: Vec<Cell>,
}

/// The smallest and largest residual oscillation the map's colours tell apart, rad.
const RESIDUAL_RANGE_RAD: (f64, f64) = (1e-5, 1.0);

/// An axis of a map, named with its unit (`b`'s `b_unit`), and its values in that unit (the
/// period in ms).
fn axis_shown(axis: &Axis, b_unit: &str) -> (String, Vec<f64>) {
    match axis.name {
        "b" => (format!("wave impedance b ({b_unit})"), axis.values.clone()),
        "n" => ("rate ratio n = T_ve / T".to_owned(), axis.values.clone()),
        "period" => ("haptic period T (ms)".to_owned(), axis.values.iter().map(|t| t * 1e3).collect()),
        other => (other.to_owned(), axis.values.clone()),
    }
}

impl Figure for MapFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = captioned(root, &self.caption)?;
        let ((x_label, x_values), (y_label, y_values)) =
            (axis_shown(self.x, self.b_unit), axis_shown(self.y, self.b_unit));
        heat_map(&body, &self.title, (&x_label, &x_values), (&y_label, &y_values), &self.cells, &self.scale)
    }
}

/// The axes a stability map is drawn on: x the last range axis (`b` before `n` before the
/// period), y the other (or a single row).
pub(crate) struct MapGrid<'a> {
    x: &'a Axis,
    y: Option<&'a Axis>,
}

/// The one row of a map over a single axis.
static SINGLE_ROW: std::sync::LazyLock<Axis> =
    std::sync::LazyLock::new(|| Axis { name: "", values: vec![0.0] });

impl<'a> MapGrid<'a> {
    /// The grid of a map over `period × n × b`.
    ///
    /// # Errors
    /// [`Failure::BadInput`] if more than two of the axes are ranges.
    pub(crate) fn of(period: &'a Axis, n: &'a Axis, b: &'a Axis) -> Result<Self, Failure> {
        let ranges: Vec<&Axis> = [period, n, b].into_iter().filter(|a| a.is_range()).collect();
        match ranges.as_slice() {
            [] => Ok(Self { x: b, y: None }),
            [only] => Ok(Self { x: only, y: None }),
            [first, second] => Ok(Self { x: second, y: Some(first) }),
            _ => Err(bad("sweep over at most two of --b, --n, --period at once")),
        }
    }

    /// The x and y axes.
    pub(crate) fn axes(&self) -> (&'a Axis, &'a Axis) {
        (self.x, self.y.unwrap_or(&SINGLE_ROW))
    }

    /// The cell of the point at `(period, n, b)`, shaded by `value` on the log scale `range`.
    pub(crate) fn cell(
        &self,
        (period_s, n, b): (f64, u32, f64),
        value: f64,
        range: (f64, f64),
        inside: bool,
    ) -> Cell {
        let index = |axis: &Axis, v: f64| axis.values.iter().position(|&x| x == v).unwrap_or(0);
        let coordinate = |axis: Option<&Axis>| match axis {
            Some(axis) if axis.name == "period" => index(axis, period_s),
            Some(axis) if axis.name == "n" => index(axis, f64::from(n)),
            Some(axis) if axis.name == "b" => index(axis, b),
            _ => 0,
        };
        let (low, high) = (range.0.log10(), range.1.log10());
        Cell {
            column: coordinate(Some(self.x)),
            row: coordinate(self.y),
            // log10 of the value from the range's low end (0) to its high end (1)
            shade: (value.max(range.0).log10() - low) / (high - low),
            inside,
        }
    }
}

/// The period, `n` and `b` axes of a stability map, each its flag's or the base's
/// `defaults` alone.
///
/// # Errors
/// [`Failure::BadInput`] for an axis that does not parse.
pub(crate) fn map_axes(
    args: &StabilityArgs,
    defaults: (f64, u32, f64),
) -> Result<(Axis, Axis, Axis), Failure> {
    let axis_or = |name, text: &Option<String>, default: f64, integers: bool| -> Result<Axis, Failure> {
        match text {
            Some(text) if integers => axis::parse_integers(name, text).map_err(bad),
            Some(text) => axis::parse(name, text).map_err(bad),
            None => Ok(Axis { name, values: vec![default] }),
        }
    };
    Ok((
        axis_or("period", &args.period, defaults.0, false)?,
        axis_or("n", &args.n, f64::from(defaults.1), true)?,
        axis_or("b", &args.b, defaults.2, false)?,
    ))
}

/// Runs a stability map.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid axis or parameter.
pub fn stability(args: &StabilityArgs) -> Result<(), Failure> {
    if let Some(base) = super::space::base(args.sweep.common.config.as_deref(), args.device)? {
        return super::sweep_space::stability(args, base);
    }
    if args.space.is_some() {
        return Err(bad(
            "--space applies to the multi-axis devices (add --device pantograph or --device cartesian)",
        ));
    }
    let (base, how) = prepare(&args.sweep, None, None)?;
    let common = &args.sweep.common;
    let given = GivenRates {
        b: args.b.is_some(),
        damping: common.damping.is_some(),
        drift_compensation: common.drift_compensation.is_some(),
        n: args.n.is_some(),
        downsample: common.downsample.is_some(),
    };
    refuse_ignored_rates(base.scheme, given).map_err(bad)?;
    let output = &args.sweep.output;
    let (period, n, b) = map_axes(args, (base.period_s, base.n, base.b))?;
    let grid = MapGrid::of(&period, &n, &b)?;
    runs(period.values.len() * n.values.len() * b.values.len())?;
    let points = stability_map(&base, &period, &n, &b, how).map_err(bad)?;
    let mut csv = String::from(
        "velocity,drift_compensation,period_s,n,b,stable,verdict,residual_oscillation_rad,max_penetration_rad,steady_penetration_rad,felt_stiffness_nm_per_rad,torque_ripple_sd_nm,saturated_fraction,device_energy_min_j,device_energy_estimate_min_j,device_energy_true_min_j,position_drift_rad,drift_rate_rad_s,passive,generated_energy_j,passivity_tolerance_j,reference_verdict,hand_force_error_rms_nm,hand_force_error_peak_nm,position_error_rms_rad,felt_stiffness_ratio\n",
    );
    let cell = |x: Option<f64>| x.map_or_else(String::new, |x| x.to_string());
    for p in &points {
        let s = &p.summary;
        let fidelity = s.summary.fidelity.as_ref();
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.summary.rates.velocity,
            s.summary.rates.drift_compensation,
            p.period_s,
            p.n,
            p.b,
            s.summary.judgement.stable,
            s.summary.judgement.verdict,
            s.summary.motion.residual_oscillation_rad,
            s.summary.contact.max_penetration_rad,
            s.summary.contact.steady_penetration_rad,
            cell(s.summary.contact.felt_stiffness_nm_per_rad),
            s.summary.force.torque_ripple_sd_nm,
            s.summary.force.saturated_fraction,
            s.summary.energy.device_energy_min_j,
            s.summary.energy.device_energy_estimate_min_j,
            cell(s.summary.energy.device_energy_true_min_j),
            s.summary.drift.position_drift_rad,
            s.summary.drift.drift_rate_rad_s,
            s.summary.passivity.passive,
            s.summary.passivity.generated_energy_j,
            s.summary.passivity.passivity_tolerance_j,
            fidelity.map_or_else(String::new, |f| f.reference_verdict.to_string()),
            cell(fidelity.map(|f| f.hand_force_error_rms_nm)),
            cell(fidelity.map(|f| f.hand_force_error_peak_nm)),
            cell(fidelity.map(|f| f.position_error_rms_rad)),
            cell(fidelity.and_then(|f| f.felt_stiffness_ratio)),
        );
    }
    write(&output.out, &csv)?;
    if let Some(path) = &output.plot {
        let cells = points
            .iter()
            .map(|p| {
                grid.cell(
                    (p.period_s, p.n, p.b),
                    p.summary.summary.motion.residual_oscillation_rad,
                    RESIDUAL_RANGE_RAD,
                    p.summary.summary.judgement.stable,
                )
            })
            .collect();
        let title = format!(
            "{} scheme, stability map: stable cells light and outlined, unstable dark",
            base.scheme.name()
        );
        let caption = super::scenario_caption(&base, None);
        let scale = ShadeScale {
            label: "residual oscillation".to_owned(),
            unit: "rad",
            low: RESIDUAL_RANGE_RAD.0,
            high: RESIDUAL_RANGE_RAD.1,
        };
        let (x, y) = grid.axes();
        let figure = MapFigure { title, caption, x, y, b_unit: "N·m·s/rad", scale, cells };
        render(path, (1100, 820), &figure)?;
    }
    let stable = points.iter().filter(|p| p.summary.summary.judgement.stable).count();
    if output.json {
        let report = serde_json::json!({ "points": points, "stable": stable, "total": points.len() });
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        println!("{stable} of {} points stable; wrote {}", points.len(), output.out.display());
    }
    Ok(())
}

/// Z-width curves, one per scheme and VE integration: the stiffest stable wall commanded,
/// and the stiffest felt.
pub(crate) struct ZWidthFigure {
    pub(crate) caption: String,
    pub(crate) commanded: Vec<Line>,
    pub(crate) felt: Vec<Line>,
    /// The units of the damping and of the stiffness.
    pub(crate) units: (&'static str, &'static str),
}

impl ZWidthFigure {
    /// The figure of `commanded` and `felt`, curves that coincide in both panels drawn once
    /// (their labels joined, and the caption says so).
    pub(crate) fn new(
        mut caption: String,
        commanded: Vec<Line>,
        felt: Vec<Line>,
        units: (&'static str, &'static str),
    ) -> Self {
        let (mut panels, folded) = merge_coincident_panels(vec![commanded, felt]);
        if folded {
            caption = format!("{caption}\n{MERGED_NOTE}");
        }
        let felt = panels.pop().unwrap_or_default();
        let commanded = panels.pop().unwrap_or_default();
        Self { caption, commanded, felt, units }
    }
}

impl Figure for ZWidthFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let areas = captioned(root, &self.caption)?.split_evenly((1, 2));
        let (damping, stiffness) = self.units;
        let damping_label = format!("wall damping D ({damping})");
        line_chart(
            &areas[0],
            "Z-width: stiffest stable wall, as commanded",
            &damping_label,
            &format!("K ({stiffness})"),
            &self.commanded,
            Scale::LogY,
        )?;
        line_chart(
            &areas[1],
            "stiffest wall felt in a stable run",
            &damping_label,
            &format!("felt stiffness ({stiffness})"),
            &self.felt,
            Scale::LogY,
        )
    }
}

/// The damping axis and the stiffness search of a Z-width command, its bounds the flags' or
/// `defaults`.
///
/// # Errors
/// [`Failure::BadInput`] for an axis that does not parse or bounds out of order.
pub(crate) fn z_search(args: &ZwidthArgs, defaults: (f64, f64)) -> Result<(Axis, ZWidthSearch), Failure> {
    let damping = axis::parse("wall-damping", &args.wall_damping).map_err(bad)?;
    let min = args.min_stiffness.unwrap_or(defaults.0);
    let max = args.max_stiffness.unwrap_or(defaults.1);
    let min = haptic_hal::range::positive("min-stiffness", min).map_err(bad)?;
    let max = haptic_hal::range::positive("max-stiffness", max).map_err(bad)?;
    if min >= max {
        return Err(bad(format!("min-stiffness = {min} is invalid: must be < max-stiffness = {max}")));
    }
    Ok((damping, ZWidthSearch { min_stiffness: min, max_stiffness: max, ..ZWidthSearch::default() }))
}

/// A Z-width point's figures in words: the stiffest stable `limit` (and whether it is the
/// search's), the stiffest `felt` (at the commanded stiffness), in `unit`.
pub(crate) fn z_limit(
    (limit, at_search_limit): (f64, bool),
    felt: (Option<f64>, Option<f64>),
    unit: &str,
) -> String {
    format!(
        "K_max = {limit:>9.2}{unit}{}  felt up to {}",
        if at_search_limit { " (search limit)" } else { "" },
        match felt {
            (Some(felt), Some(k)) => format!("{felt:.1}{unit} (at K = {k:.1})"),
            _ => "—".to_owned(),
        }
    )
}

/// Runs the Z-width search.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid axis or parameter.
pub fn zwidth(args: &ZwidthArgs) -> Result<(), Failure> {
    if let Some(base) = super::space::base(args.common.config.as_deref(), args.device)? {
        return super::sweep_space::zwidth(args, base);
    }
    if args.space.is_some() {
        return Err(bad(
            "--space applies to the multi-axis devices (add --device pantograph or --device cartesian)",
        ));
    }
    let how = check_output(&args.output)?;
    refuse_ignored_by_all(&args.scheme, given_rates(&args.rates, &args.common)).map_err(bad)?;
    let mut base = args.common.scenario().map_err(bad)?;
    args.common.check_scheme_applies(&base, &args.scheme).map_err(bad)?;
    refuse_unused_seed(args.common.seed, base.device.encoder_noise_counts, base.link.loss, SEEDED_BY)
        .map_err(bad)?;
    if base.ve.name() != "wall" {
        return Err(bad(format!(
            "ve = {}: sweep zwidth searches the wall's stiffness (--ve wall)",
            base.ve.name()
        )));
    }
    args.rates.apply(&mut base);
    let defaults = ZWidthSearch::default();
    let (damping, search) = z_search(args, (defaults.min_stiffness, defaults.max_stiffness))?;
    let (min, max) = (search.min_stiffness, search.max_stiffness);
    let (schemes, integrations) = (&args.scheme, &args.ve_integration);
    let points = z_width(&base, schemes, integrations, &damping, search, how).map_err(bad)?;
    let csv = super::table(&points)?;
    write(&args.output.out, &csv)?;
    if let Some(path) = &args.output.plot {
        let mut curves = Vec::new();
        for scheme in schemes {
            for integration in integrations {
                curves.push((scheme.name(), integration.name()));
            }
        }
        let line =
            |k: usize, &(scheme, integration): &(&str, &str), value: &dyn Fn(&ZWidthPoint) -> Option<f64>| {
                Line::new(
                    format!("{scheme}, {integration} VE"),
                    PALETTE[k % PALETTE.len()],
                    points
                        .iter()
                        .filter(|p| p.scheme == scheme && p.ve_integration == integration)
                        .filter_map(|p| Some((p.wall_damping, value(p)?)))
                        .collect(),
                )
                .with_markers()
            };
        let commanded =
            curves.iter().enumerate().map(|(k, c)| line(k, c, &|p| Some(p.max_stable_stiffness))).collect();
        let felt = curves.iter().enumerate().map(|(k, c)| line(k, c, &|p| p.max_felt_stiffness)).collect();
        let caption = format!(
            "{}\nstiffness searched from {min} to {max} N·m/rad; each marker one damping searched",
            super::scenario_caption(&base, None)
        );
        let figure = ZWidthFigure::new(caption, commanded, felt, ("N·m·s/rad", "N·m/rad"));
        render(path, (1500, 660), &figure)?;
    }
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&points).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        for p in &points {
            let limit = (p.max_stable_stiffness, p.at_search_limit);
            let felt = z_limit(limit, (p.max_felt_stiffness, p.commanded_at_max_felt), "");
            println!("{:<13} {:<9} D = {:<6} {felt}", p.scheme, p.ve_integration, p.wall_damping);
        }
    }
    Ok(())
}

/// The rendering trade-off: ripple against felt stiffness, one line per velocity estimator
/// (and b), through the drift compensations in the order given.
pub(crate) struct RenderingFigure {
    pub(crate) title: String,
    pub(crate) caption: String,
    /// The axes' labels (felt stiffness, ripple), with their units.
    pub(crate) labels: (String, String),
    pub(crate) lines: Vec<Line>,
}

impl Figure for RenderingFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        scatter_chart(
            &captioned(root, &self.caption)?,
            &self.title,
            &self.labels.0,
            &self.labels.1,
            &self.lines,
            Scale::LogY,
        )
    }
}

/// A rendering sweep's run, as its figure shows it.
pub(crate) struct RenderedRun<'a> {
    /// The velocity estimator, as given.
    pub(crate) estimator: &'a str,
    /// The wave impedance.
    pub(crate) b: f64,
    /// The drift compensation, as given.
    pub(crate) compensation: &'a str,
    /// Felt stiffness and ripple, for a stable run in contact (`None`: left out).
    pub(crate) felt_and_ripple: Option<(f64, f64)>,
}

/// The rendering figure's lines: one per estimator (and `b`, if more than one, in
/// `b_unit`), a dot per stable run, its shape the run's drift compensation.
pub(crate) fn rendering_lines(
    runs: &[RenderedRun<'_>],
    estimators: &[String],
    b: &[f64],
    b_unit: &str,
) -> Vec<Line> {
    let mut lines = Vec::new();
    for (k, estimator) in estimators.iter().enumerate() {
        for (j, &impedance) in b.iter().enumerate() {
            let (dots, compensations): (Vec<(f64, f64)>, Vec<String>) = runs
                .iter()
                .filter(|r| r.b == impedance && r.estimator == estimator)
                .filter_map(|r| {
                    Some((
                        (r.felt_and_ripple?.0, r.felt_and_ripple?.1.max(NONE_AT)),
                        r.compensation.to_owned(),
                    ))
                })
                .unzip();
            let name = if b.len() > 1 {
                format!("{estimator}, b = {impedance} {b_unit}")
            } else {
                estimator.clone()
            };
            lines.push(
                Line::new(name, PALETTE[(k * b.len() + j) % PALETTE.len()], dots)
                    .with_categories(compensations),
            );
        }
    }
    lines
}

/// Refuses `--velocity` and `--drift-compensation` (a rendering sweep takes lists), and empty
/// lists.
fn rendering_lists(args: &RenderingArgs) -> Result<(), Failure> {
    let common = &args.sweep.common;
    if common.velocity.is_some() || common.drift_compensation.is_some() {
        return Err(bad("sweep rendering takes --estimators and --compensations (lists), not --velocity or --drift-compensation"));
    }
    if args.estimators.is_empty() {
        return Err(bad("--estimators must name at least one"));
    }
    Ok(())
}

/// Runs the rendering sweep.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid list, axis or parameter.
pub fn rendering(args: &RenderingArgs) -> Result<(), Failure> {
    rendering_lists(args)?;
    if let Some(base) = super::space::base(args.sweep.common.config.as_deref(), args.device)? {
        return super::sweep_space::rendering(args, base);
    }
    if args.space.is_some() {
        return Err(bad(
            "--space applies to the multi-axis devices (add --device pantograph or --device cartesian)",
        ));
    }
    let (base, how) = prepare(&args.sweep, None, None)?;
    let compensations = args.compensations(base.scheme).map_err(bad)?;
    let common = &args.sweep.common;
    let given = GivenRates {
        b: args.b.is_some(),
        damping: common.damping.is_some(),
        downsample: common.downsample.is_some(),
        ..GivenRates::default()
    };
    refuse_ignored_rates(base.scheme, given).map_err(bad)?;
    let output = &args.sweep.output;
    let b = match &args.b {
        Some(text) => axis::parse("b", text).map_err(bad)?,
        None => Axis { name: "b", values: vec![base.b] },
    };
    runs(args.estimators.len() * compensations.len() * b.values.len())?;
    let points = rendering_map(&base, &args.estimators, &compensations, &b, how).map_err(bad)?;
    write(&output.out, &super::table(&points)?)?;
    if let Some(path) = &output.plot {
        let rendered: Vec<RenderedRun<'_>> = points
            .iter()
            .map(|p| {
                let summary = &p.summary.summary;
                let felt = summary.contact.felt_stiffness_nm_per_rad.filter(|_| summary.judgement.stable);
                RenderedRun {
                    estimator: &p.velocity,
                    b: p.b,
                    compensation: &p.drift_compensation,
                    felt_and_ripple: felt.map(|k| (k, summary.force.torque_ripple_sd_nm)),
                }
            })
            .collect();
        let estimators: Vec<String> = args.estimators.iter().map(ToString::to_string).collect();
        let mut lines = rendering_lines(&rendered, &estimators, &b.values, "N·m·s/rad");
        let ripple = y_in_prefixed_unit(&mut lines, "torque ripple SD in steady contact", "N·m");
        let title = format!(
            "{} scheme, K = {} N·m/rad, {} s: what the hand feels, each drift compensation (stable runs in contact)",
            base.scheme.name(),
            base.wall.stiffness_nm_per_rad,
            base.duration_s,
        );
        let caption = format!(
            "{}\neach dot one run: colour the estimator, shape the drift compensation; unstable runs and runs out of contact left out",
            super::scenario_caption(&base, None)
        );
        let labels = ("felt stiffness (N·m/rad)".to_owned(), ripple);
        render(path, (1300, 820), &RenderingFigure { title, caption, labels, lines })?;
    }
    if output.json {
        println!("{}", serde_json::to_string_pretty(&points).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        println!(
            "{:<22} {:<16} {:>5} {:<12} {:>9} {:>9} {:>9} {:>10}",
            "velocity", "compensation", "b", "verdict", "felt", "ripple", "drift", "E_true min"
        );
        for p in &points {
            let s = &p.summary;
            println!(
                "{:<22} {:<16} {:>5} {:<12} {:>9} {:>9.4} {:>8.3}m {:>10}",
                p.velocity,
                p.drift_compensation,
                p.b,
                s.summary.judgement.verdict,
                s.summary
                    .contact
                    .felt_stiffness_nm_per_rad
                    .map_or_else(|| "—".to_owned(), |k| format!("{k:.1}")),
                s.summary.force.torque_ripple_sd_nm,
                s.summary.drift.position_drift_rad * 1e3,
                s.summary
                    .energy
                    .device_energy_true_min_j
                    .map_or_else(|| "—".to_owned(), |e| format!("{:.4}", e)),
            );
        }
    }
    Ok(())
}
