//! `haptic analyze scattering` and `haptic analyze energy`.

use super::Failure;
use crate::args::{DownsampleArg, EnergyArgs, ScatteringArgs, VariablesArg};
use crate::figures::{is_figure, line_chart, render, Figure, Line, PALETTE};
use haptic_driver::analysis::energy_audit::{audit, Block};
use haptic_driver::analysis::scattering::{Path as Method, Supremum, Sweep, Variables};
use haptic_driver::rate::{DownsampleRule, RateRatio};
use haptic_driver::wave::WaveImpedance;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::json;
use std::fmt::Write as _;

/// `sup λ_max ≤ 1 + TOLERANCE` counts as passive.
const TOLERANCE: f64 = 1e-9;
/// Largest n for which the dense cross-check runs by default.
const DENSE_MAX_N: u32 = 64;
/// The dense cross-check (O(n³) per frequency) runs on at most this many of the frequencies.
const DENSE_POINTS: usize = 200;

fn supremum_json(s: &Supremum) -> serde_json::Value {
    json!({
        "sup_lambda_max": if s.value.is_finite() { json!(s.value) } else { json!(null) },
        "at_omega_rad_s": if s.omega.is_finite() { json!(s.omega) } else { json!(null) },
        "singular_frequencies": s.singular,
    })
}

/// Fig. 2: λ_max against ω for several VE periods.
struct Fig2 {
    title: String,
    lines: Vec<Line>,
}

impl Figure for Fig2 {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        line_chart(root, &self.title, "ω (rad/s)", "λ_max(S*S)", &self.lines, true)
    }
}

/// Runs the scattering analysis.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid parameter or output path.
pub fn scattering(args: &ScatteringArgs) -> Result<(), Failure> {
    let bad = |e: String| Failure::BadInput(e);
    let n = RateRatio::new(args.n).map_err(|e| bad(e.to_string()))?;
    let period = haptic_hal::range::positive("period", args.period).map_err(|e| bad(e.to_string()))?;
    let variables = match args.scheme {
        VariablesArg::Power => Variables::Power,
        VariablesArg::Wave => {
            Variables::Wave { b: WaveImpedance::new(args.b).map_err(|e| bad(e.to_string()))?.b() }
        }
    };
    if args.points == 0 {
        return Err(bad("points = 0 is invalid: must be >= 1".into()));
    }
    let omega_max = args.omega_max.unwrap_or(std::f64::consts::PI / period);
    haptic_hal::range::positive("omega-max", omega_max).map_err(|e| bad(e.to_string()))?;
    if let Some(plot) = &args.plot {
        if !is_figure(plot) {
            return Err(bad(format!("{}: the figure must end in .png or .svg", plot.display())));
        }
    }
    let n_usize = n.get() as usize;
    let block = Sweep::run(variables, n_usize, period, args.points, omega_max, Method::Block);
    let stride = args.points.div_ceil(DENSE_POINTS);
    let dense = (!args.no_dense && args.n <= DENSE_MAX_N)
        .then(|| Sweep::run_every(variables, n_usize, period, args.points, omega_max, Method::Dense, stride));
    let sup = block.supremum();
    let passive = sup.singular == 0 && sup.value <= 1.0 + TOLERANCE;
    let disagreement = dense.as_ref().map(|d| block.max_disagreement(d));
    if let Some(path) = &args.csv {
        let mut text = String::from("omega_rad_s,lambda_block,lambda_dense\n");
        let cell = |l: Option<f64>| l.map_or_else(String::new, |l| l.to_string());
        for (k, s) in block.samples.iter().enumerate() {
            let d =
                dense.as_ref().filter(|_| k % stride == 0).and_then(|d| d.samples.get(k / stride)?.lambda);
            let _ = writeln!(text, "{},{},{}", s.omega, cell(s.lambda), cell(d));
        }
        std::fs::write(path, text).map_err(|e| bad(format!("cannot write {}: {e}", path.display())))?;
    }
    if let Some(path) = &args.plot {
        let mut ratios = vec![2, 5, 10, 50];
        if !ratios.contains(&args.n) {
            ratios.push(args.n);
        }
        let lines = ratios
            .iter()
            .enumerate()
            .map(|(k, &ratio)| {
                let sweep =
                    Sweep::run(variables, ratio as usize, period, args.points, omega_max, Method::Block);
                Line {
                    label: format!("T_ve = {} ms (n = {ratio})", period * f64::from(ratio) * 1e3),
                    color: PALETTE[k % PALETTE.len()],
                    points: sweep.samples.iter().filter_map(|s| Some((s.omega, s.lambda?))).collect(),
                }
            })
            .collect();
        let name = match args.scheme {
            VariablesArg::Power => "power variables".to_owned(),
            VariablesArg::Wave => format!("wave variables, b = {}", args.b),
        };
        let title = format!("Norm of the scattering matrix, {name} (T = {} s)", period);
        render(path, (1000, 650), &Fig2 { title, lines }).map_err(Failure::Failed)?;
    }
    let scheme = match args.scheme {
        VariablesArg::Power => "power",
        VariablesArg::Wave => "wave",
    };
    if args.json {
        let report = json!({
            "scheme": scheme,
            "n": args.n,
            "period_s": period,
            "ve_period_s": period * f64::from(args.n),
            "b": matches!(args.scheme, VariablesArg::Wave).then_some(args.b),
            "points": args.points,
            "omega_max_rad_s": omega_max,
            "tolerance": TOLERANCE,
            "block": supremum_json(&sup),
            "dense": dense.as_ref().map(|d| {
                let mut v = supremum_json(&d.supremum());
                v["points"] = json!(d.samples.len());
                v
            }),
            "max_disagreement": disagreement,
            "passive": passive,
        });
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        println!("rate transitions on {scheme} variables, n = {}, T = {period} s, {} frequencies up to {omega_max:.1} rad/s", args.n, args.points);
        println!("  sup λ_max(S*S) = {:.12} at ω = {:.3} rad/s (block path)", sup.value, sup.omega);
        if sup.singular > 0 {
            println!("  unbounded at {} frequencies (I + H singular: some e^(-jωiT) = -1)", sup.singular);
        }
        if let (Some(d), Some(dense)) = (disagreement, &dense) {
            println!("  dense path agrees to {d:.2e} at {} of the frequencies", dense.samples.len());
        }
        println!("  {}", if passive { "passive" } else { "NOT passive (generates energy)" });
    }
    Ok(())
}

/// Runs the time-domain energy audit.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid rate ratio.
pub fn energy(args: &EnergyArgs) -> Result<(), Failure> {
    let n = RateRatio::new(args.n).map_err(|e| Failure::BadInput(e.to_string()))?;
    let rules: Vec<DownsampleRule> = match args.downsample {
        Some(DownsampleArg::First) => vec![DownsampleRule::First],
        Some(DownsampleArg::Mean) => vec![DownsampleRule::Mean],
        None => vec![DownsampleRule::Mean, DownsampleRule::First],
    };
    let mut rows = Vec::new();
    for block in [Block::Wave, Block::Power] {
        for &rule in &rules {
            let finding = audit(block, rule, n, args.trials, args.seed);
            rows.push(json!({
                "variables": if block == Block::Wave { "wave" } else { "power" },
                "downsample": if rule == DownsampleRule::First { "first" } else { "mean" },
                "min_absorbed_energy_t": finding.min_absorbed,
                "worst_input": finding.input,
                "inputs": finding.inputs,
                "passive": finding.min_absorbed >= -1e-12,
            }));
        }
    }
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
