//! `haptic plot FILE -o fig.png|fig.svg`: the paper's Fig. 6 from a recording (a multi-axis
//! recording gets its own figure, in `axes.rs`).
//!
//! Four panels against time: the handle's penetration into the wall (measured, and the VE's
//! own), the device energy (measured, estimated, true) and the VE's, the wave variables `u`
//! and `v` on the haptic side, and the force the hand feels, with the summary's ripple,
//! saturation and felt stiffness in its title. Panels only for the channels the run recorded;
//! each axis in SI units with the prefix its range needs.

mod axes;

use super::{open, Failure};
use crate::args::PlotArgs;
use crate::figures::units::{si_prefix, significant};
use crate::figures::{
    captioned, is_figure, legend_width, line_chart_in, render, Figure, Layout, Line, Scale, PALETTE,
};
use crate::progress::Working;
use haptic_logger::read::Recording;
use plotters::coord::Shift;
use plotters::prelude::*;

/// At most this many points a line: more than a figure's pixels.
const MAX_POINTS: usize = 4000;

struct Fig6<'a>(&'a Recording);

/// The panels of Fig. 6, top to bottom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Panel {
    /// The handle's penetration into the wall, measured and the VE's own.
    Penetration,
    /// Device and VE energies.
    Energy,
    /// The wave variables on the haptic side.
    Waves,
    /// The force the hand feels.
    Force,
}

/// The panels a recording has data for, given which topics carry messages: a run without wave
/// variables (the conventional scheme) gets no wave panel.
fn panels(has_messages: impl Fn(&str) -> bool) -> Vec<Panel> {
    [
        (Panel::Penetration, "/handle"),
        (Panel::Energy, "/energy"),
        (Panel::Waves, "/wave"),
        (Panel::Force, "/handle"),
    ]
    .into_iter()
    .filter(|(_, topic)| has_messages(topic))
    .map(|(panel, _)| panel)
    .collect()
}

/// `lines` rescaled by the SI prefix of their largest magnitude; the axis label `quantity (unit)`
/// with the prefix.
fn prefixed(mut lines: Vec<Line>, quantity: &str, unit: &str) -> (Vec<Line>, String) {
    let largest =
        lines.iter().flat_map(|l| &l.points).map(|p| p.1.abs()).filter(|v| v.is_finite()).fold(0.0, f64::max);
    let prefix = si_prefix(largest);
    for point in lines.iter_mut().flat_map(|l| l.points.iter_mut()) {
        point.1 *= prefix.factor;
    }
    (lines, format!("{quantity} ({}{unit})", prefix.symbol))
}

/// `points` thinned to at most about `limit`: each run of consecutive points kept as its lowest
/// and its highest, in time order, so spikes and the ripple's envelope survive the thinning.
fn envelope(points: &[(f64, f64)], limit: usize) -> Vec<(f64, f64)> {
    if points.len() <= limit {
        return points.to_vec();
    }
    let bucket = points.len().div_ceil((limit / 2).max(1));
    let mut kept = Vec::with_capacity(limit + 2);
    for chunk in points.chunks(bucket) {
        let by_y = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let (Some(low), Some(high)) = (chunk.iter().min_by(by_y), chunk.iter().max_by(by_y)) else {
            continue;
        };
        if low.0 <= high.0 {
            kept.extend([*low, *high]);
        } else {
            kept.extend([*high, *low]);
        }
    }
    kept
}

/// `(t, scale·(y − offset))` of a topic's messages, `y` what `value` takes from each (a field,
/// or an element of an array field), thinned to [`MAX_POINTS`] by [`envelope`].
fn series(
    recording: &Recording,
    topic: &str,
    value: impl Fn(&serde_json::Value) -> Option<f64>,
    (offset, scale): (f64, f64),
    t0: u64,
) -> Vec<(f64, f64)> {
    let all: Vec<(f64, f64)> = recording
        .topic(topic)
        .filter_map(|m| {
            Some((m.log_time_ns.saturating_sub(t0) as f64 * 1e-9, (value(&m.value)? - offset) * scale))
        })
        .collect();
    envelope(&all, MAX_POINTS)
}

/// A parameter of the run, from the recording's metadata record `run`.
fn run_parameter(recording: &Recording, key: &str) -> Option<String> {
    recording.metadata().get("run").and_then(|m| m.get(key)).cloned()
}

/// A line of `points`, or nothing if there are none (the recording has no values of it).
fn line_of(label: &str, color: usize, points: Vec<(f64, f64)>) -> Option<Line> {
    (!points.is_empty()).then(|| Line::new(label, PALETTE[color], points))
}

/// The energy panel's lines: the device's (measured, estimated, true) and the VE's.
fn energy_lines(recording: &Recording, t0: u64) -> Vec<Line> {
    [
        ("device Σ f·Δθ, measured", 0, "device_j"),
        ("device, estimate", 2, "device_estimate_j"),
        ("device, true", 3, "device_true_j"),
        ("VE Σ ẋ_ve·f_ve·T_ve", 1, "ve_j"),
    ]
    .into_iter()
    .filter_map(|(label, color, field)| {
        line_of(label, color, series(recording, "/energy", |v| v.get(field)?.as_f64(), (0.0, 1.0), t0))
    })
    .collect()
}

impl Fig6<'_> {
    /// A line of a field, or nothing if the recording has no values of it.
    fn line(
        &self,
        label: &str,
        color: usize,
        (topic, field): (&str, &str),
        offset: f64,
        scale: f64,
        t0: u64,
    ) -> Option<Line> {
        line_of(label, color, series(self.0, topic, |v| v.get(field)?.as_f64(), (offset, scale), t0))
    }

    fn panels(&self) -> Vec<Panel> {
        panels(|topic| self.0.has_messages(topic))
    }

    fn parameter(&self, key: &str) -> String {
        run_parameter(self.0, key).unwrap_or_default()
    }

    /// The figure's title: the scheme and its parameters, with units.
    fn title(&self) -> String {
        let p = |key: &str| self.parameter(key);
        let ms =
            |key: &str| p(key).parse::<f64>().map_or_else(|_| "?".to_owned(), |s| significant(s * 1e3, 4));
        let rates = match p("n").parse::<f64>() {
            Ok(n) => format!(
                "T = {} ms, n = {n} (T_ve = {} ms)",
                ms("period_s"),
                p("period_s").parse::<f64>().map_or_else(|_| "?".to_owned(), |t| significant(t * n * 1e3, 4))
            ),
            Err(_) => format!("T = {} ms", ms("period_s")),
        };
        let coupling = if p("scheme").starts_with("wave") {
            format!("b = {} N·m·s/rad", p("b"))
        } else {
            format!("damper B = {} N·m·s/rad", p("damping_nms_per_rad"))
        };
        let environment = if self.has_surface() {
            format!(
                "wall K = {} N·m/rad, D = {} N·m·s/rad",
                p("wall.stiffness_nm_per_rad"),
                p("wall.damping_nms_per_rad")
            )
        } else {
            format!("VE {}", p("ve.kind"))
        };
        format!("{} scheme: {rates}, {coupling}; {environment}", p("scheme"))
    }

    /// Whether the run's environment has the wall's surface to measure a penetration from
    /// (the wall, and the block's face; a recording that does not name its environment is
    /// of the wall).
    fn has_surface(&self) -> bool {
        matches!(self.parameter("ve.kind").as_str(), "" | "wall" | "block")
    }

    /// The caption: the scenario the run is.
    fn caption(&self) -> String {
        let p = |key: &str| self.parameter(key);
        format!(
            "scenario {}, VE {}, {} s, seed {}; velocity estimator {}, drift compensation {}; time from the run's start",
            p("scenario"),
            p("ve.kind"),
            p("duration_s"),
            p("seed"),
            p("velocity"),
            p("drift_compensation"),
        )
    }

    /// The force panel's title, with the summary's ripple, saturation and felt stiffness.
    fn force_title(&self) -> String {
        let summary = self.0.metadata().get("summary");
        let figure = |key: &str| summary.and_then(|m| m.get(key)).and_then(|v| v.parse::<f64>().ok());
        let mut title = "force the hand feels (−torque)".to_owned();
        if let (Some(sd), Some(p2p)) =
            (figure("torque_ripple_sd_nm"), figure("torque_ripple_peak_to_peak_nm"))
        {
            title += &format!(": ripple SD {sd:.3} N·m, peak-to-peak {p2p:.3} N·m");
            if let Some(f) = figure("ripple_frequency_hz") {
                title += &format!(" at {f:.0} Hz");
            }
        }
        if let Some(fraction) = figure("saturated_fraction") {
            title += &format!(", {:.2} % saturated", fraction * 100.0);
        }
        if let Some(felt) = figure("felt_stiffness_nm_per_rad") {
            title += &format!(", felt {felt:.1} N·m/rad");
        }
        title
    }
}

impl Figure for Fig6<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let surface: f64 = self.parameter("wall.surface_rad").parse().unwrap_or(core::f64::consts::FRAC_PI_2);
        let (position_title, position, offset) = if self.has_surface() {
            ("penetration into the wall θ − θ_w", "penetration", surface)
        } else {
            ("the handle's angle θ", "angle", 0.0)
        };
        let t0 = self.0.log_times_ns().min().unwrap_or(0);
        let titled = root.titled(&self.title(), ("sans-serif", 19)).map_err(|e| e.to_string())?;
        let body = captioned(&titled, &self.caption())?;
        let panels = self.panels();
        let areas = body.split_evenly((panels.len().max(1), 1));
        let mut charts = Vec::new();
        for panel in &panels {
            let keep = |lines: Vec<Option<Line>>| lines.into_iter().flatten().collect::<Vec<_>>();
            let (title, quantity, unit, lines) = match panel {
                Panel::Penetration => (
                    position_title,
                    position,
                    "rad",
                    keep(vec![
                        self.line("handle (encoder)", 0, ("/handle", "angle_rad"), offset, 1.0, t0),
                        self.line("VE", 1, ("/ve", "position_rad"), offset, 1.0, t0),
                    ]),
                ),
                Panel::Energy => {
                    ("energy put into the device and the VE", "energy", "J", energy_lines(self.0, t0))
                }
                Panel::Waves => (
                    "wave variables (haptic side)",
                    "u, v",
                    "√W",
                    keep(vec![
                        self.line("u_l (to the VE)", 0, ("/wave", "u_l"), 0.0, 1.0, t0),
                        self.line("v_l (from the VE)", 1, ("/wave", "v_l"), 0.0, 1.0, t0),
                    ]),
                ),
                Panel::Force => (
                    "",
                    "torque",
                    "N·m",
                    keep(vec![self.line("displayed force", 0, ("/handle", "torque_nm"), 0.0, -1.0, t0)]),
                ),
            };
            let title = if *panel == Panel::Force { self.force_title() } else { title.to_owned() };
            let (lines, y_label) = prefixed(lines, quantity, unit);
            charts.push((title, y_label, lines));
        }
        // one time axis and one legend width for all panels, so they line up
        let (width, _) = body.dim_in_pixel();
        let end_s = self.0.log_times_ns().max().unwrap_or(t0).saturating_sub(t0) as f64 * 1e-9;
        let layout = Layout {
            x_range: Some((0.0, end_s.max(1e-3))),
            legend_px: charts.iter().map(|(_, _, lines)| legend_width(lines, width)).max(),
        };
        for ((title, y_label, lines), area) in charts.iter().zip(&areas) {
            line_chart_in(area, (title, "time (s)", y_label), lines, Scale::Linear, layout)?;
        }
        Ok(())
    }
}

/// Draws the figure.
///
/// # Errors
/// [`Failure::BadInput`] for an unreadable recording or an output that is not `.png`/`.svg`;
/// [`Failure::Failed`] if drawing fails.
pub fn plot(args: &PlotArgs) -> Result<(), Failure> {
    if !is_figure(&args.output) {
        return Err(Failure::BadInput(format!(
            "{}: the figure must end in .png or .svg",
            args.output.display()
        )));
    }
    let working = Working::start(&format!("plotting {}", args.file.display()));
    let recording = open(&args.file)?;
    if recording.has_messages(haptic_logger::axes::JOINTS.topic) {
        let figure = axes::AxesFigure::of(&recording);
        let height = 120 + 300 * figure.panels() as u32;
        render(&args.output, (1100, height), &figure)?;
    } else {
        let figure = Fig6(&recording);
        let height = 120 + 300 * figure.panels().len() as u32;
        render(&args.output, (1100, height), &figure)?;
    }
    working.done();
    println!("{}", args.output.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_without_wave_variables_gets_no_wave_panel() {
        let conventional = panels(|topic| topic != "/wave");
        assert_eq!(conventional, [Panel::Penetration, Panel::Energy, Panel::Force]);
        let wave = panels(|_| true);
        assert_eq!(wave, [Panel::Penetration, Panel::Energy, Panel::Waves, Panel::Force]);
    }

    #[test]
    fn thinning_keeps_every_spike() {
        let points: Vec<(f64, f64)> = (0..10_000)
            .map(|k| {
                (
                    f64::from(k),
                    if k == 4321 {
                        9.0
                    } else if k == 777 {
                        -5.0
                    } else {
                        0.0
                    },
                )
            })
            .collect();
        let thinned = envelope(&points, 400);
        assert!(thinned.len() <= 402, "{}", thinned.len());
        assert!(thinned.contains(&(4321.0, 9.0)) && thinned.contains(&(777.0, -5.0)));
        assert!(thinned.windows(2).all(|w| w[0].0 <= w[1].0), "in time order");
        assert_eq!(envelope(&points[..10], 400), points[..10].to_vec());
    }

    #[test]
    fn energies_take_the_prefix_of_their_range() {
        let joules = vec![Line::new("e", PALETTE[0], vec![(0.0, 500.0), (1.0, -20.0)])];
        let (lines, label) = prefixed(joules, "energy", "J");
        assert_eq!(label, "energy (J)");
        assert_eq!(lines[0].points[0].1, 500.0);
        let millijoules = vec![Line::new("e", PALETTE[0], vec![(0.0, 0.5), (1.0, -0.02)])];
        let (lines, label) = prefixed(millijoules, "energy", "J");
        assert_eq!(label, "energy (mJ)");
        assert!((lines[0].points[0].1 - 500.0).abs() < 1e-9);
    }
}
