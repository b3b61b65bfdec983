//! `haptic plot FILE -o fig.png|fig.svg`: the paper's Fig. 6 from a recording.
//!
//! Four panels against time: the handle's penetration into the wall (measured, and the VE's
//! own), the device energy (measured, estimated, true) and the VE's, the wave variables `u`
//! and `v` on the haptic side, and the force the hand feels, with the summary's ripple,
//! saturation and felt stiffness in its title.

use super::{open, Failure};
use crate::args::PlotArgs;
use crate::figures::{is_figure, line_chart, render, Figure, Line, Scale, PALETTE};
use haptic_logger::read::Recording;
use plotters::coord::Shift;
use plotters::prelude::*;

/// At most this many points a line: more than a figure's pixels.
const MAX_POINTS: usize = 4000;

struct Fig6<'a>(&'a Recording);

impl Fig6<'_> {
    /// `(t, scale·(field − offset))` of a topic's messages, thinned to [`MAX_POINTS`].
    fn series(&self, topic: &str, field: &str, offset: f64, scale: f64, t0: u64) -> Vec<(f64, f64)> {
        let all: Vec<(f64, f64)> = self
            .0
            .topic(topic)
            .filter_map(|m| {
                let y = m.value.get(field)?.as_f64()?;
                Some((m.log_time_ns.saturating_sub(t0) as f64 * 1e-9, (y - offset) * scale))
            })
            .collect();
        let step = all.len().div_ceil(MAX_POINTS).max(1);
        all.into_iter().step_by(step).collect()
    }

    fn line(
        &self,
        label: &str,
        color: usize,
        (topic, field): (&str, &str),
        offset: f64,
        scale: f64,
        t0: u64,
    ) -> Line {
        Line {
            label: label.into(),
            color: PALETTE[color],
            points: self.series(topic, field, offset, scale, t0),
        }
    }
}

impl Figure for Fig6<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let run = self.0.metadata().get("run");
        let parameter = |key: &str| run.and_then(|m| m.get(key)).cloned().unwrap_or_default();
        let surface: f64 = parameter("wall.surface_rad").parse().unwrap_or(core::f64::consts::FRAC_PI_2);
        let t0 = self.0.messages().iter().map(|m| m.log_time_ns).min().unwrap_or(0);
        let title = format!(
            "{} scheme: T = {} s, n = {}, b = {}, K = {}, D = {}",
            parameter("scheme"),
            parameter("period_s"),
            parameter("n"),
            parameter("b"),
            parameter("wall.stiffness_nm_per_rad"),
            parameter("wall.damping_nms_per_rad"),
        );
        let areas = root.titled(&title, ("sans-serif", 20)).map_err(|e| e.to_string())?.split_evenly((4, 1));
        let penetration = [
            self.line("handle (encoder)", 0, ("/handle", "angle_rad"), surface, 1e3, t0),
            self.line("VE", 1, ("/ve", "position_rad"), surface, 1e3, t0),
        ];
        line_chart(&areas[0], "penetration θ − θ_w", "time (s)", "mrad", &penetration, Scale::Linear)?;
        let energy = [
            self.line("device Σ f·Δθ, measured", 0, ("/energy", "device_j"), 0.0, 1e3, t0),
            self.line("device, estimate", 2, ("/energy", "device_estimate_j"), 0.0, 1e3, t0),
            self.line("device, true", 3, ("/energy", "device_true_j"), 0.0, 1e3, t0),
            self.line("VE Σ ẋ_ve·f_ve·T_ve", 1, ("/energy", "ve_j"), 0.0, 1e3, t0),
        ];
        line_chart(&areas[1], "energy", "time (s)", "mJ", &energy, Scale::Linear)?;
        let waves = [
            self.line("u_l", 0, ("/wave", "u_l"), 0.0, 1.0, t0),
            self.line("v_l", 1, ("/wave", "v_l"), 0.0, 1.0, t0),
        ];
        line_chart(&areas[2], "wave variables (haptic side)", "time (s)", "√W", &waves, Scale::Linear)?;
        let summary = self.0.metadata().get("summary");
        let figure = |key: &str| summary.and_then(|m| m.get(key)).and_then(|v| v.parse::<f64>().ok());
        let mut caption = "force the hand feels (−torque)".to_owned();
        if let (Some(sd), Some(p2p)) =
            (figure("torque_ripple_sd_nm"), figure("torque_ripple_peak_to_peak_nm"))
        {
            caption += &format!(": ripple SD {sd:.3} N·m, peak-to-peak {p2p:.3} N·m");
            if let Some(f) = figure("ripple_frequency_hz") {
                caption += &format!(" at {f:.0} Hz");
            }
        }
        if let Some(fraction) = figure("saturated_fraction") {
            caption += &format!(", {:.2} % saturated", fraction * 100.0);
        }
        if let Some(felt) = figure("felt_stiffness_nm_per_rad") {
            caption += &format!(", felt {felt:.1} N·m/rad");
        }
        let force = [self.line("displayed force", 0, ("/handle", "torque_nm"), 0.0, -1.0, t0)];
        line_chart(&areas[3], &caption, "time (s)", "N·m", &force, Scale::Linear)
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
    let recording = open(&args.file)?;
    render(&args.output, (1100, 1300), &Fig6(&recording)).map_err(Failure::Failed)?;
    println!("{}", args.output.display());
    Ok(())
}
