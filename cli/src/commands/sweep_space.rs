//! `haptic sweep stability|zwidth|rendering --device pantograph|cartesian`: the stability map
//! of a multi-axis scenario over the period, `n` and `b` (N·s/m), its Z-width, and its
//! rendering trade-off over the velocity estimators, drift compensations and `b`, each run
//! judged as `haptic run --device` judges it.

use super::space::with_flags;
use super::sweep::{
    bad, check_output, map_axes, rendering_lines, runs, write, z_limit, z_search, MapFigure, MapGrid,
    RenderedRun, RenderingFigure, ZWidthFigure,
};
use super::Failure;
use crate::args::{set, ModelArgs, RenderingArgs, StabilityArgs, SweepArgs, ZwidthArgs};
use crate::figures::{render, y_in_prefixed_unit, Line, ShadeScale, PALETTE};
use haptic_driver::scheme::SchemeKind;
use haptic_lab::axis::{self, Axis};
use haptic_lab::space::scenario::{Space, SpaceDevice, SpaceScenario, SpaceVe};
use haptic_lab::space::sweep::{rendering_map, stability_map, z_width, SpaceMapPoint, SpaceZWidthPoint};
use haptic_lab::sweep::Parallelism;
use std::fmt::Write as _;

/// The smallest and largest settled spread of the end effector's depth the map's colours
/// tell apart, m (the verdict's `moving` starts at 0.1 mm).
const SPREAD_RANGE_M: (f64, f64) = (1e-6, 1e-2);

/// Refuses the rapier table: its engine's contacts have no stiffness to search, and a map of
/// its runs would step the engine a hundred times per point.
fn not_boxes(base: &SpaceScenario) -> Result<(), Failure> {
    if base.ve == SpaceVe::Boxes {
        return Err(Failure::BadInput(
            "--ve boxes is not swept: the engine's contacts have no stiffness to search (run it with haptic run)"
                .into(),
        ));
    }
    Ok(())
}

/// `base` with a sweep's flags and `--space` over it (not the table), and how to run its
/// points.
fn swept(
    sweep: &SweepArgs,
    space: Option<Space>,
    base: SpaceScenario,
) -> Result<(SpaceScenario, Parallelism<'static>), Failure> {
    let how = check_output(&sweep.output)?;
    let refused = [("--scheme (other than wave)", false)];
    let mut base = with_flags(base, (&sweep.model, &sweep.common), &refused)?;
    not_boxes(&base)?;
    set(&mut base.space, space);
    Ok((base, how))
}

/// Runs the multi-axis stability map `args` describe over `base`.
///
/// # Errors
/// [`Failure::BadInput`] for a flag that does not apply, an invalid axis or parameter.
pub fn stability(args: &StabilityArgs, base: SpaceScenario) -> Result<(), Failure> {
    let sweep = &args.sweep;
    let (base, how) = swept(sweep, args.space, base)?;
    match base.device {
        SpaceDevice::Pantograph => base.config::<2>().map(drop),
        SpaceDevice::Cartesian => base.config::<3>().map(drop),
    }
    .map_err(bad)?;
    let (period, n, b) = map_axes(args, (base.period_s, base.n, base.b_ns_per_m))?;
    let grid = MapGrid::of(&period, &n, &b)?;
    runs(period.values.len() * n.values.len() * b.values.len())?;
    let points = stability_map(&base, (&period, &n, &b), how).map_err(bad)?;
    write(&sweep.output.out, &csv(&base, &points))?;
    if let Some(path) = &sweep.output.plot {
        let cells = points
            .iter()
            .map(|p| {
                let spread = p.report.as_ref().map_or(f64::INFINITY, |r| r.settled_spread_m);
                grid.cell((p.period_s, p.n, p.b_ns_per_m), spread, SPREAD_RANGE_M, p.verdict() == "stable")
            })
            .collect();
        let title = format!(
            "{} against a {}, {} space: stable cells light and outlined, the others dark",
            base.device, base.ve, base.space
        );
        let caption = format!(
            "wave scheme, K = {} N/m, D = {} N·s/m, friction {}, {} s; the hand pushes {} mm at {} mm/s, slides {} mm; velocity {}, drift compensation {}",
            base.stiffness_n_per_m,
            base.damping_ns_per_m,
            base.friction,
            base.duration_s,
            base.push_m * 1e3,
            base.push_speed_m_s * 1e3,
            base.slide_m * 1e3,
            base.velocity,
            base.drift
        );
        let scale = ShadeScale {
            label: "settled spread of the depth".to_owned(),
            unit: "m",
            low: SPREAD_RANGE_M.0,
            high: SPREAD_RANGE_M.1,
        };
        let (x, y) = grid.axes();
        let figure = MapFigure { title, caption, x, y, b_unit: "N·s/m", scale, cells };
        render(path, (1100, 820), &figure)?;
    }
    let stable = points.iter().filter(|p| p.verdict() == "stable").count();
    if sweep.output.json {
        let report = serde_json::json!({ "points": points, "stable": stable, "total": points.len() });
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        println!("{stable} of {} points stable; wrote {}", points.len(), sweep.output.out.display());
    }
    Ok(())
}

/// Runs the multi-axis Z-width search `args` describe over `base`.
///
/// # Errors
/// [`Failure::BadInput`] for a flag that does not apply, an invalid axis or parameter.
pub fn zwidth(args: &ZwidthArgs, base: SpaceScenario) -> Result<(), Failure> {
    let how = check_output(&args.output)?;
    let other_scheme = args.scheme.iter().any(|&scheme| scheme != SchemeKind::Wave);
    let refused = [("--scheme (other than wave)", other_scheme)];
    let mut base = with_flags(base, (&ModelArgs::default(), &args.common), &refused)?;
    not_boxes(&base)?;
    set(&mut base.space, args.space);
    set(&mut base.b_ns_per_m, args.rates.b);
    set(&mut base.n, args.rates.n);
    set(&mut base.period_s, args.rates.period);
    let (damping, search) = z_search(args, (100.0, 1e5))?;
    let points = z_width(&base, &args.ve_integration, &damping, search, how).map_err(bad)?;
    write(&args.output.out, &super::table(&points)?)?;
    if let Some(path) = &args.output.plot {
        let line = |k: usize, integration: &str, value: &dyn Fn(&SpaceZWidthPoint) -> Option<f64>| {
            Line::new(
                format!("wave, {integration} VE"),
                PALETTE[k % PALETTE.len()],
                points
                    .iter()
                    .filter(|p| p.ve_integration == integration)
                    .filter_map(|p| Some((p.wall_damping_ns_per_m, value(p)?)))
                    .collect(),
            )
            .with_markers()
        };
        let names: Vec<&str> = args.ve_integration.iter().map(|i| i.name()).collect();
        let commanded = names
            .iter()
            .enumerate()
            .map(|(k, i)| line(k, i, &|p| Some(p.max_stable_stiffness_n_per_m)))
            .collect();
        let felt =
            names.iter().enumerate().map(|(k, i)| line(k, i, &|p| p.max_felt_stiffness_n_per_m)).collect();
        let caption = format!(
            "{} against a {}, {} space, b = {} N·s/m, n = {}, {} s\nstiffness searched from {} to {} N/m; each marker one damping searched",
            base.device, base.ve, base.space, base.b_ns_per_m, base.n, base.duration_s, search.min_stiffness, search.max_stiffness
        );
        let figure = ZWidthFigure::new(caption, commanded, felt, ("N·s/m", "N/m"));
        render(path, (1500, 660), &figure)?;
    }
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&points).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        for p in &points {
            let limit = (p.max_stable_stiffness_n_per_m, p.at_search_limit);
            let felt = (p.max_felt_stiffness_n_per_m, p.commanded_at_max_felt_n_per_m);
            println!(
                "{:<9} D = {:<6} {}",
                p.ve_integration,
                p.wall_damping_ns_per_m,
                z_limit(limit, felt, " N/m")
            );
        }
    }
    Ok(())
}

/// The map of `base` as CSV, a row per point (a failed run's figures empty, its reason in
/// the last column).
fn csv(base: &SpaceScenario, points: &[SpaceMapPoint]) -> String {
    let mut out = String::from(
        "device,ve,space,period_s,n,b_ns_per_m,stiffness_n_per_m,verdict,felt_stiffness_n_per_m,closed_form_n_per_m,push_n,sideways_n,force_ripple_sd_n,force_ripple_peak_to_peak_n,max_depth_m,settled_spread_m,min_true_energy_j,saturated_ticks,stops,min_manipulability,felt_friction,failure\n",
    );
    for p in points {
        let mut row = vec![
            base.device.to_string(),
            base.ve.to_string(),
            base.space.to_string(),
            p.period_s.to_string(),
            p.n.to_string(),
            p.b_ns_per_m.to_string(),
            base.stiffness_n_per_m.to_string(),
            p.verdict().to_owned(),
        ];
        match &p.report {
            Ok(r) => {
                let figures = [
                    r.felt_stiffness_n_per_m,
                    r.closed_form_n_per_m,
                    r.push_n,
                    r.sideways_n,
                    r.force_ripple_sd_n,
                    r.force_ripple_peak_to_peak_n,
                    r.max_depth_m,
                    r.settled_spread_m,
                    r.min_true_energy_j,
                ];
                row.extend(figures.iter().map(f64::to_string));
                row.extend([
                    r.saturated_ticks.to_string(),
                    r.stops.to_string(),
                    r.min_manipulability.to_string(),
                ]);
                row.push(
                    r.slide
                        .and_then(|slide| slide.felt_friction)
                        .map_or_else(String::new, |mu| mu.to_string()),
                );
                row.push(String::new());
            }
            Err(why) => {
                row.extend(std::iter::repeat_n(String::new(), 13));
                row.push(format!("\"{}\"", why.replace('"', "'")));
            }
        }
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}

/// Runs the multi-axis rendering sweep `args` describe over `base` (the lists checked by the
/// caller).
///
/// # Errors
/// [`Failure::BadInput`] for a flag that does not apply, an invalid axis or parameter.
pub fn rendering(args: &RenderingArgs, base: SpaceScenario) -> Result<(), Failure> {
    let sweep = &args.sweep;
    let (base, how) = swept(sweep, args.space, base)?;
    let b = match &args.b {
        Some(text) => axis::parse("b", text).map_err(bad)?,
        None => Axis { name: "b", values: vec![base.b_ns_per_m] },
    };
    let compensations = args.compensations(SchemeKind::Wave).map_err(bad)?;
    runs(args.estimators.len() * compensations.len() * b.values.len())?;
    let points = rendering_map(&base, &args.estimators, &compensations, &b, how).map_err(bad)?;
    let mut csv = String::from(
        "velocity,drift_compensation,b_ns_per_m,verdict,felt_stiffness_n_per_m,closed_form_n_per_m,force_ripple_sd_n,force_ripple_peak_to_peak_n,max_depth_m,min_true_energy_j\n",
    );
    for p in &points {
        let _ = write!(csv, "{},{},{},", p.velocity, p.drift_compensation, p.b_ns_per_m);
        let _ = match &p.report {
            Ok(r) => writeln!(
                csv,
                "{},{},{},{},{},{},{}",
                r.verdict,
                r.felt_stiffness_n_per_m,
                r.closed_form_n_per_m,
                r.force_ripple_sd_n,
                r.force_ripple_peak_to_peak_n,
                r.max_depth_m,
                r.min_true_energy_j
            ),
            Err(_) => writeln!(csv, "failed,,,,,,"),
        };
    }
    write(&sweep.output.out, &csv)?;
    if let Some(path) = &sweep.output.plot {
        let rendered: Vec<RenderedRun<'_>> = points
            .iter()
            .map(|p| RenderedRun {
                estimator: &p.velocity,
                b: p.b_ns_per_m,
                compensation: &p.drift_compensation,
                felt_and_ripple: p
                    .report
                    .as_ref()
                    .ok()
                    .filter(|r| r.verdict == "stable" && r.max_depth_m > 0.0)
                    .map(|r| (r.felt_stiffness_n_per_m, r.force_ripple_sd_n)),
            })
            .collect();
        let estimators: Vec<String> = args.estimators.iter().map(ToString::to_string).collect();
        let mut lines = rendering_lines(&rendered, &estimators, &b.values, "N·s/m");
        let title = format!(
            "{} against a {}, {} space, K = {} N/m, {} s: what the hand feels, each drift compensation (stable runs)",
            base.device, base.ve, base.space, base.stiffness_n_per_m, base.duration_s
        );
        let caption = format!(
            "wave scheme, T = {} ms, n = {}, b = {} N·s/m unless swept; surface friction {}; the hand pushes {} mm at {} mm/s, slides {} mm\neach dot one run: colour the estimator, shape the drift compensation; unstable runs left out",
            base.period_s * 1e3,
            base.n,
            base.b_ns_per_m,
            base.friction,
            base.push_m * 1e3,
            base.push_speed_m_s * 1e3,
            base.slide_m * 1e3
        );
        let ripple = y_in_prefixed_unit(&mut lines, "force ripple SD, settled", "N");
        let labels = ("felt stiffness along the push (N/m)".to_owned(), ripple);
        render(path, (1300, 820), &RenderingFigure { title, caption, labels, lines })?;
    }
    if sweep.output.json {
        println!("{}", serde_json::to_string_pretty(&points).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        println!(
            "{:<22} {:<16} {:>5} {:<12} {:>9} {:>9} {:>10}",
            "velocity", "compensation", "b", "verdict", "felt N/m", "ripple N", "E_true min"
        );
        for p in &points {
            let (verdict, felt, ripple, energy) = match &p.report {
                Ok(r) => (
                    r.verdict,
                    format!("{:.1}", r.felt_stiffness_n_per_m),
                    format!("{:.4}", r.force_ripple_sd_n),
                    format!("{:.4}", r.min_true_energy_j),
                ),
                Err(_) => ("failed", "—".into(), "—".into(), "—".into()),
            };
            println!(
                "{:<22} {:<16} {:>5} {:<12} {:>9} {:>9} {:>10}",
                p.velocity, p.drift_compensation, p.b_ns_per_m, verdict, felt, ripple, energy
            );
        }
    }
    Ok(())
}
