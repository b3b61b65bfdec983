//! `haptic analyze impedance`: the impedance each scheme renders at the handle, against the
//! commanded wall `D + K/(jω)`, as CSV, JSON and a Bode plot.

use super::{table, Failure};
use crate::args::ImpedanceArgs;
use crate::figures::{captioned, line_chart, render, Figure, Line, Scale, PALETTE};
use haptic_lab::axis;
use haptic_lab::sweep::{impedance as measure, Drive, ImpedancePoint};
use plotters::coord::Shift;
use plotters::prelude::*;

fn bad(e: impl ToString) -> Failure {
    Failure::BadInput(e.to_string())
}

/// |Z| and its phase against frequency, each scheme and the commanded wall.
struct Bode {
    caption: String,
    magnitude: Vec<Line>,
    phase: Vec<Line>,
}

impl Figure for Bode {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let areas = captioned(root, &self.caption)?.split_evenly((2, 1));
        line_chart(
            &areas[0],
            "rendered impedance |Z| = |F/V| at the handle",
            "frequency (Hz)",
            "|Z| (N·m·s/rad)",
            &self.magnitude,
            Scale::LogLog,
        )?;
        line_chart(&areas[1], "phase of Z", "frequency (Hz)", "phase (°)", &self.phase, Scale::LogX)
    }
}

/// Measures and reports the rendered impedance.
///
/// # Errors
/// [`Failure::BadInput`] for an invalid parameter or output path.
pub fn impedance(args: &ImpedanceArgs) -> Result<(), Failure> {
    if args.common.duration.is_some() {
        return Err(bad("duration: analyze impedance sets each run's length from --settle-s and --cycles"));
    }
    if args.common.scenario.is_some() {
        return Err(bad(
            "--scenario: analyze impedance drives the handle itself (a sinusoidal torque: --offset-nm, --amplitude-nm)",
        ));
    }
    args.report.check()?;
    crate::args::refuse_ignored_by_all(&args.scheme, crate::args::given_rates(&args.rates, &args.common))
        .map_err(bad)?;
    let threads = haptic_lab::limits::threads(args.threads).map_err(bad)?;
    let mut base = args.common.scenario().map_err(bad)?;
    args.common.check_scheme_applies(&base, &args.scheme).map_err(bad)?;
    crate::args::refuse_unused_seed(
        args.common.seed,
        base.device.encoder_noise_counts,
        base.link.loss,
        crate::args::SEEDED_BY,
    )
    .map_err(bad)?;
    if base.ve.name() != "wall" {
        return Err(bad(format!(
            "ve = {}: analyze impedance measures the rendering against the commanded wall, K + D·s: it takes the wall only",
            base.ve.name()
        )));
    }
    args.wall.apply(&mut base);
    args.rates.apply(&mut base);
    let frequencies = axis::parse_log("frequencies", &args.frequencies).map_err(bad)?;
    let nyquist_hz = 0.5 / base.period_s;
    if let Some(&above) = frequencies.values.iter().find(|&&f| f >= nyquist_hz) {
        return Err(bad(format!(
            "frequencies: {above} Hz is at or above the control loop's Nyquist frequency, {nyquist_hz} Hz (T = {} s): nothing to measure there",
            base.period_s
        )));
    }
    haptic_hal::range::positive("amplitude-nm", args.amplitude_nm).map_err(bad)?;
    haptic_hal::range::finite("offset-nm", args.offset_nm).map_err(bad)?;
    haptic_hal::range::non_negative("settle-s", args.settle_s).map_err(bad)?;
    if args.cycles == 0 {
        return Err(bad("cycles = 0 is invalid: must be >= 1"));
    }
    haptic_lab::limits::at_most("cycles", args.cycles, haptic_lab::limits::MAX_CYCLES, "").map_err(bad)?;
    let drive = Drive {
        offset_nm: args.offset_nm,
        amplitude_nm: args.amplitude_nm,
        settle_s: args.settle_s,
        cycles: args.cycles,
    };
    let schemes = &args.scheme;
    let how = super::parallelism(threads);
    let points = measure(&base, schemes, &frequencies, drive, how).map_err(bad)?;
    if let Some(path) = &args.report.csv {
        std::fs::write(path, table(&points)?)
            .map_err(|e| bad(format!("cannot write {}: {e}", path.display())))?;
    }
    if let Some(path) = &args.report.plot {
        let curve = |k: usize, label: String, of: &dyn Fn(&ImpedancePoint) -> f64, scheme: Option<&str>| {
            let line = Line::new(
                label,
                PALETTE[k % PALETTE.len()],
                points
                    .iter()
                    .filter(|p| scheme.is_none_or(|s| p.scheme == s))
                    .map(|p| (p.frequency_hz, of(p)))
                    .collect(),
            );
            // the schemes are measured at each frequency; the commanded wall is a formula
            if scheme.is_some() && k > 0 {
                line.with_markers()
            } else {
                line
            }
        };
        let first = points.first().map(|p| p.scheme);
        let mut magnitude =
            vec![curve(0, "commanded D + K/(jω)".into(), &|p| p.commanded_magnitude_nms_per_rad, first)];
        let mut phase = vec![curve(0, "commanded D + K/(jω)".into(), &|p| p.commanded_phase_deg, first)];
        for (k, scheme) in schemes.iter().enumerate() {
            magnitude.push(curve(
                k + 1,
                scheme.name().into(),
                &|p| p.magnitude_nms_per_rad,
                Some(scheme.name()),
            ));
            phase.push(curve(k + 1, scheme.name().into(), &|p| p.phase_deg, Some(scheme.name())));
        }
        let driven = format!(
            "the handle pushed with {} ± {} N·m at each frequency, {} s settling and {} cycles a run",
            args.offset_nm, args.amplitude_nm, args.settle_s, args.cycles
        );
        let caption = super::scenario_caption(&base, Some(&format!("{driven}; markers: measured")));
        render(path, (1100, 960), &Bode { caption, magnitude, phase })?;
    }
    if args.report.json {
        let report = serde_json::json!({
            "stiffness_nm_per_rad": base.wall.stiffness_nm_per_rad,
            "wall_damping_nms_per_rad": base.wall.damping_nms_per_rad,
            "offset_nm": args.offset_nm,
            "amplitude_nm": args.amplitude_nm,
            "points": points,
        });
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.to_string()))?);
    } else {
        println!(
            "rendered impedance at the handle (K = {} N·m/rad, D = {} N·m·s/rad; push {} ± {} N·m)",
            base.wall.stiffness_nm_per_rad, base.wall.damping_nms_per_rad, args.offset_nm, args.amplitude_nm
        );
        println!(
            "{:<13} {:>8} {:>11} {:>8} {:>11} {:>9} {:>11} {:>8}",
            "scheme", "f (Hz)", "|Z|", "phase", "stiffness", "damping", "|Z| cmd", "phase"
        );
        for p in &points {
            let mut notes = Vec::new();
            if !p.in_contact {
                notes.push("left the wall".to_owned());
            }
            if p.saturated_fraction > 0.01 {
                notes.push(format!("saturated {:.0} %", p.saturated_fraction * 100.0));
            }
            if p.device_energy_min_j < -0.1 {
                notes.push(format!("active: {:.2} J", p.device_energy_min_j));
            }
            println!(
                "{:<13} {:>8.3} {:>11.4} {:>8.1} {:>11.2} {:>9.3} {:>11.4} {:>8.1}  {}",
                p.scheme,
                p.frequency_hz,
                p.magnitude_nms_per_rad,
                p.phase_deg,
                p.stiffness_nm_per_rad,
                p.damping_nms_per_rad,
                p.commanded_magnitude_nms_per_rad,
                p.commanded_phase_deg,
                notes.join(", ")
            );
        }
    }
    Ok(())
}
