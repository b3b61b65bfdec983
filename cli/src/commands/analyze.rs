//! `haptic analyze scattering` and `haptic analyze energy`.

use super::Failure;
use crate::args::{EnergyArgs, ModelArg, ScatteringArgs};
use crate::figures::units::significant;
use crate::figures::{
    captioned, line_chart, merge_coincident, render, Figure, Line, Scale, MERGED_NOTE, PALETTE,
};
use crate::progress::Working;
use haptic_analysis::passivity::energy_audit::{audit_counted, inputs_of, Block};
use haptic_analysis::passivity::scattering::{Model, Path as Method, Setup, Supremum, Sweep, Variables};
use haptic_driver::rate::{DownsampleRule, RateRatio};
use haptic_driver::wave::WaveImpedance;
use haptic_lab::limits;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// `sup λ_max ≤ 1 + TOLERANCE` counts as passive.
const TOLERANCE: f64 = 1e-9;
/// Largest n for which the dense cross-check runs by default.
const DENSE_MAX_N: u32 = 64;
/// The dense cross-check (O(n³) per frequency) runs on at most this many of the frequencies.
const DENSE_POINTS: usize = 200;

/// `analyze scattering --json`: the analysis and its verdict.
#[derive(Serialize)]
struct ScatteringReport {
    scheme: &'static str,
    model: &'static str,
    downsample: Option<&'static str>,
    n: u32,
    period_s: f64,
    ve_period_s: f64,
    b: Option<f64>,
    points: usize,
    omega_max_rad_s: f64,
    tolerance: f64,
    block: SupremumReport,
    dense: Option<SupremumReport>,
    max_disagreement: Option<f64>,
    passive: bool,
}

/// A sweep's supremum, in a [`ScatteringReport`].
#[derive(Serialize)]
struct SupremumReport {
    sup_lambda_max: Option<f64>,
    at_omega_rad_s: Option<f64>,
    unbounded: bool,
    pole_count: u64,
    lowest_poles_rad_s: Vec<f64>,
    /// The frequencies the sweep evaluated (the dense cross-check's only).
    #[serde(skip_serializing_if = "Option::is_none")]
    points: Option<usize>,
}

impl SupremumReport {
    fn new(s: &Supremum, points: Option<usize>) -> Self {
        Self {
            sup_lambda_max: s.value,
            at_omega_rad_s: s.value.map(|_| s.omega),
            unbounded: s.value.is_none(),
            pole_count: s.pole_count,
            lowest_poles_rad_s: s.poles.clone(),
            points,
        }
    }
}

/// Fig. 2: λ_max against ω for several VE periods.
struct Fig2 {
    title: String,
    caption: String,
    lines: Vec<Line>,
}

impl Figure for Fig2 {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = captioned(root, &self.caption)?;
        line_chart(
            &body,
            &self.title,
            "frequency ω (rad/s)",
            "λ_max(S*S) (dimensionless)",
            &self.lines,
            Scale::LogY,
        )
    }
}

/// Runs the scattering analysis.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid parameter or output path.
pub fn scattering(args: &ScatteringArgs) -> Result<(), Failure> {
    let (setup, omega_max) = scattering_setup(args)?;
    let ratios = plotted_ratios(args.n);
    // the bar counts the frequencies evaluated (the sweep's, the cross-check's weighed by
    // their cost, the figure's)
    let points = args.points as u64;
    let dense = Findings::dense_stride(args).map_or(0, |stride| points.div_ceil(stride as u64));
    let plotted = if args.report.plot.is_some() { ratios.len() as u64 * points } else { 0 };
    let total = points + dense * Findings::dense_weight(args.n) + plotted;
    let count = Arc::new(AtomicU64::new(0));
    let working = Working::counting("the frequencies", total, Arc::clone(&count));
    let evaluated = |weight| {
        count.fetch_add(weight, Ordering::Relaxed);
    };
    let found = Findings::sweep(setup, args, omega_max, &evaluated);
    if let Some(path) = &args.report.csv {
        write_csv(path, &found)?;
    }
    let model_name = model_name(setup.model);
    if let Some(path) = &args.report.plot {
        plot(path, args, (setup, omega_max), &ratios, model_name, &evaluated)?;
    }
    working.done();
    if args.report.json {
        let report = json_report(args, setup, omega_max, &found);
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        print_summary(args, setup, omega_max, model_name, &found);
    }
    Ok(())
}

/// What the analysis evaluates, and up to which frequency, from the validated arguments.
fn scattering_setup(args: &ScatteringArgs) -> Result<(Setup, f64), Failure> {
    let bad = |e: String| Failure::BadInput(e);
    let n = RateRatio::new(args.n).map_err(|e| bad(e.to_string()))?;
    let period = haptic_hal::range::positive("period", args.period).map_err(|e| bad(e.to_string()))?;
    let variables = match (args.variables, args.b) {
        (Block::Power, Some(_)) => {
            return Err(bad("--b is the wave impedance: it applies to --variables wave".into()))
        }
        (Block::Power, None) => Variables::Power,
        (Block::Wave, _) => {
            Variables::Wave { b: WaveImpedance::new(args.b()).map_err(|e| bad(e.to_string()))?.b() }
        }
    };
    if args.points == 0 {
        return Err(bad("points = 0 is invalid: must be >= 1".into()));
    }
    limits::at_most("points", args.points, limits::MAX_POINTS, "").map_err(bad)?;
    limits::at_most("n", args.n, limits::MAX_ANALYSIS_N, " for the analysis").map_err(bad)?;
    let work = args.points as u64 * u64::from(args.n);
    limits::at_most("points × n", work, limits::MAX_ANALYSIS_WORK, " (about a minute)").map_err(bad)?;
    if args.no_dense && args.n > DENSE_MAX_N {
        return Err(bad(format!(
            "--no-dense: the dense cross-check is done for n <= {DENSE_MAX_N} only, and n = {} skips it already",
            args.n
        )));
    }
    let model = match (args.model, args.downsample) {
        (ModelArg::Paper, Some(_)) => {
            return Err(bad(
                "--downsample applies to --model implemented (the paper's lifted model has its own rule)"
                    .into(),
            ))
        }
        (ModelArg::Paper, None) => Model::Paper,
        (ModelArg::Implemented, rule) => Model::Implemented(rule.unwrap_or(DownsampleRule::Mean)),
    };
    let omega_max = args.omega_max.unwrap_or(std::f64::consts::PI / (period * f64::from(args.n)));
    haptic_hal::range::positive("omega-max", omega_max).map_err(|e| bad(e.to_string()))?;
    args.report.check()?;
    Ok((Setup { variables, model, n: n.get() as usize, period_s: period }, omega_max))
}

/// The sweeps and what they found.
struct Findings {
    /// The block path, at every frequency.
    block: Sweep,
    /// The dense cross-check, at every `stride`-th frequency (skipped for a large n).
    dense: Option<Sweep>,
    stride: usize,
    sup: Supremum,
    passive: bool,
    /// The largest difference between the two paths.
    disagreement: Option<f64>,
}

impl Findings {
    /// Whether the dense cross-check runs, and on every how many frequencies.
    fn dense_stride(args: &ScatteringArgs) -> Option<usize> {
        (!args.no_dense && args.n <= DENSE_MAX_N).then(|| args.points.div_ceil(DENSE_POINTS))
    }

    /// What one frequency of the dense cross-check costs in the block path's: O(n³)
    /// against O(n), measured about 0.4 n² (n = 50: 6.7 µs a block frequency, n = 64: 13 ms a
    /// dense one, release build).
    fn dense_weight(n: u32) -> u64 {
        (u64::from(n).pow(2) * 2 / 5).max(1)
    }

    /// The sweeps of `args`, `evaluated(w)` called after each frequency with its weight in
    /// block frequencies.
    fn sweep(setup: Setup, args: &ScatteringArgs, omega_max: f64, evaluated: &impl Fn(u64)) -> Self {
        let block =
            Sweep::run_every_counted(setup, args.points, omega_max, Method::Block, 1, || evaluated(1));
        let stride = args.points.div_ceil(DENSE_POINTS);
        let weight = Self::dense_weight(args.n);
        let dense = Self::dense_stride(args).map(|stride| {
            Sweep::run_every_counted(setup, args.points, omega_max, Method::Dense, stride, || {
                evaluated(weight)
            })
        });
        let sup = block.supremum();
        let passive = sup.value.is_some_and(|v| v <= 1.0 + TOLERANCE);
        let disagreement = dense.as_ref().map(|d| block.max_disagreement(d));
        Self { block, dense, stride, sup, passive, disagreement }
    }
}

/// `--csv`: λ_max at each frequency, by both paths.
fn write_csv(path: &Path, found: &Findings) -> Result<(), Failure> {
    let (dense, stride) = (&found.dense, found.stride);
    let mut text = String::from("omega_rad_s,lambda_block,lambda_dense\n");
    let cell = |l: Option<f64>| l.map_or_else(String::new, |l| l.to_string());
    for (k, s) in found.block.samples.iter().enumerate() {
        let d = dense.as_ref().filter(|_| k % stride == 0).and_then(|d| d.samples.get(k / stride)?.lambda);
        let _ = writeln!(text, "{},{},{}", s.omega, cell(s.lambda), cell(d));
    }
    std::fs::write(path, text).map_err(|e| Failure::BadInput(format!("cannot write {}: {e}", path.display())))
}

/// The model's name in the summary and the figure's title.
fn model_name(model: Model) -> &'static str {
    match model {
        Model::Paper => "the paper's lifted model",
        Model::Implemented(DownsampleRule::First) => "as implemented, first-sample rule",
        Model::Implemented(DownsampleRule::Mean) => "as implemented, mean rule",
        Model::Implemented(DownsampleRule::Lowpass) => "as implemented, anti-aliasing low-pass rule",
    }
}

/// The variables' name in the summary and the report.
/// The rate ratios Fig. 2 draws: 2, 5, 10, 50 and `n`.
fn plotted_ratios(n: u32) -> Vec<u32> {
    let mut ratios = vec![2, 5, 10, 50];
    if !ratios.contains(&n) {
        ratios.push(n);
    }
    ratios
}

/// `--plot`: Fig. 2, λ_max against ω (up to `omega_max`) for each of `ratios`, `evaluated(1)`
/// called after each frequency.
fn plot(
    path: &Path,
    args: &ScatteringArgs,
    (setup, omega_max): (Setup, f64),
    ratios: &[u32],
    model_name: &str,
    evaluated: &impl Fn(u64),
) -> Result<(), Failure> {
    let period = setup.period_s;
    let lines = ratios
        .iter()
        .enumerate()
        .map(|(k, &ratio)| {
            let at = Setup { n: ratio as usize, ..setup };
            let sweep =
                Sweep::run_every_counted(at, args.points, omega_max, Method::Block, 1, || evaluated(1));
            // each curve up to its first pole: beyond it the grid only samples spikes
            let pole = at.poles(omega_max, 1).first().copied().unwrap_or(f64::INFINITY);
            Line::new(
                format!("T_ve = {} ms (n = {ratio})", period * f64::from(ratio) * 1e3),
                PALETTE[k % PALETTE.len()],
                sweep
                    .samples
                    .iter()
                    .filter(|s| s.omega < pole)
                    .filter_map(|s| Some((s.omega, s.lambda?)))
                    .collect(),
            )
        })
        .collect();
    let (lines, merged) = merge_coincident(lines);
    let name = match args.variables {
        Block::Power => "power variables".to_owned(),
        Block::Wave => format!("wave variables, b = {} N·m·s/rad", args.b()),
    };
    let title = format!("Norm of the scattering matrix, {name}, {model_name}");
    let mut caption = format!(
        "T = {} ms, {} points up to ω = {} rad/s; each curve up to its first pole; λ_max ≤ 1: passive",
        period * 1e3,
        args.points,
        significant(omega_max, 4)
    );
    if merged {
        caption = format!("{caption}\n{MERGED_NOTE}");
    }
    render(path, (1100, 700), &Fig2 { title, caption, lines })
}

/// `--json`: the report.
fn json_report(args: &ScatteringArgs, setup: Setup, omega_max: f64, found: &Findings) -> ScatteringReport {
    let period = setup.period_s;
    let (model, downsample) = match setup.model {
        Model::Paper => ("paper", None),
        Model::Implemented(rule) => ("implemented", Some(rule.name())),
    };
    ScatteringReport {
        scheme: args.variables.name(),
        model,
        downsample,
        n: args.n,
        period_s: period,
        ve_period_s: period * f64::from(args.n),
        b: (args.variables == Block::Wave).then_some(args.b()),
        points: args.points,
        omega_max_rad_s: omega_max,
        tolerance: TOLERANCE,
        block: SupremumReport::new(&found.sup, None),
        dense: found.dense.as_ref().map(|d| SupremumReport::new(&d.supremum(), Some(d.samples.len()))),
        max_disagreement: found.disagreement,
        passive: found.passive,
    }
}

/// The readable summary.
fn print_summary(args: &ScatteringArgs, setup: Setup, omega_max: f64, model_name: &str, found: &Findings) {
    let (scheme, period, sup) = (args.variables.name(), setup.period_s, &found.sup);
    println!(
        "rate transitions on {scheme} variables ({model_name}), n = {}, T = {period} s, {} frequencies up to {omega_max:.1} rad/s",
        args.n, args.points
    );
    match sup.value {
        Some(value) => println!("  sup λ_max(S*S) = {value:.12} at ω = {:.3} rad/s (block path, refined)", sup.omega),
        None => println!(
            "  sup λ_max(S*S) unbounded: {} poles in range, with multiplicity (I + H singular where e^(-jωiT) = -1), the lowest at ω = {} rad/s",
            sup.pole_count,
            sup.poles.iter().map(|w| format!("{w:.3}")).collect::<Vec<_>>().join(", ")
        ),
    }
    if let (Some(d), Some(dense)) = (found.disagreement, &found.dense) {
        println!("  dense path agrees to {d:.2e} at {} of the frequencies", dense.samples.len());
    }
    println!("  {}", if found.passive { "passive" } else { "NOT passive (generates energy)" });
    if setup.model == Model::Implemented(DownsampleRule::Lowpass) && args.variables == Block::Wave {
        println!(
            "  (the filter alone, which aliases a little; the rule also keeps an energy account, outside this linear map, that holds it passive in time)"
        );
    }
}

/// Runs the time-domain energy audit.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid rate ratio.
pub fn energy(args: &EnergyArgs) -> Result<(), Failure> {
    let n = RateRatio::new(args.n).map_err(|e| Failure::BadInput(e.to_string()))?;
    limits::at_most("n", args.n, limits::MAX_ANALYSIS_N, " for the analysis").map_err(Failure::BadInput)?;
    limits::at_most("trials", args.trials, limits::MAX_TRIALS, "").map_err(Failure::BadInput)?;
    let work = args.trials as u64 * u64::from(args.n) * 10;
    limits::at_most("10 × trials × n", work, limits::MAX_ANALYSIS_WORK, " (about a minute)")
        .map_err(Failure::BadInput)?;
    let rules: Vec<DownsampleRule> = match args.downsample {
        Some(rule) => vec![rule],
        None => vec![DownsampleRule::Mean, DownsampleRule::First],
    };
    let count = Arc::new(AtomicU64::new(0));
    let total = (2 * rules.len() * inputs_of(args.trials)) as u64;
    let working = Working::counting("the inputs", total, Arc::clone(&count));
    let mut rows = Vec::new();
    for block in [Block::Wave, Block::Power] {
        for &rule in &rules {
            let finding = audit_counted(block, rule, n, args.trials, args.seed, || {
                count.fetch_add(1, Ordering::Relaxed);
            });
            rows.push(json!({
                "variables": block.name(),
                "downsample": rule.name(),
                "min_absorbed_energy_t": finding.min_absorbed,
                "worst_input": finding.input,
                "inputs": finding.inputs,
                "passive": finding.min_absorbed >= -1e-12,
            }));
        }
    }
    working.done();
    if args.json {
        let report = json!({ "n": args.n, "trials": args.trials, "seed": args.seed, "audits": rows });
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        println!(
            "energy the rate-transition block absorbs (in units of T; < 0 means it generated energy), n = {}",
            args.n
        );
        for row in &rows {
            println!(
                "  {:<5} {:<5} min {:>12.6}  {:<12} worst: {}",
                row["variables"].as_str().unwrap_or(""),
                row["downsample"].as_str().unwrap_or(""),
                row["min_absorbed_energy_t"].as_f64().unwrap_or(f64::NAN),
                if row["passive"] == true { "passive" } else { "ACTIVE" },
                row["worst_input"].as_str().unwrap_or(""),
            );
        }
    }
    Ok(())
}
