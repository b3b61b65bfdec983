//! `haptic plot FILE -o fig.png|fig.svg`: the paper's Fig. 6 from a recording.
//!
//! Three panels against time: the handle's penetration into the wall (measured, and the VE's
//! own), the device and VE energies, and the wave variables `u` and `v` on the haptic side.

use super::{open, Failure};
use crate::args::PlotArgs;
use haptic_logger::read::Recording;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// One plotted line.
struct Line {
    label: &'static str,
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

/// At most this many points a line: more than a figure's pixels.
const MAX_POINTS: usize = 4000;

/// `(t, scale·field)` of a topic's messages, thinned to [`MAX_POINTS`].
fn series(
    recording: &Recording,
    topic: &str,
    field: &str,
    offset: f64,
    scale: f64,
    t0: u64,
) -> Vec<(f64, f64)> {
    let all: Vec<(f64, f64)> = recording
        .topic(topic)
        .filter_map(|m| {
            let y = m.value.get(field)?.as_f64()?;
            Some(((m.log_time_ns.saturating_sub(t0)) as f64 * 1e-9, (y - offset) * scale))
        })
        .collect();
    let step = all.len().div_ceil(MAX_POINTS).max(1);
    all.into_iter().step_by(step).collect()
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    lines: &[Line],
    t_end: f64,
) -> Result<(), String> {
    let (mut lo, mut hi) = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)));
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..t_end.max(1e-9), (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    for line in lines {
        let color = line.color;
        chart
            .draw_series(LineSeries::new(line.points.iter().copied(), color.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(line.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, recording: &Recording) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let run = recording.metadata().get("run");
    let parameter = |key: &str| run.and_then(|m| m.get(key)).cloned().unwrap_or_default();
    let surface: f64 = parameter("wall.surface_rad").parse().unwrap_or(core::f64::consts::FRAC_PI_2);
    let t0 = recording.messages().iter().map(|m| m.log_time_ns).min().unwrap_or(0);
    let t_end = recording.messages().iter().map(|m| m.log_time_ns).max().unwrap_or(0).saturating_sub(t0)
        as f64
        * 1e-9;
    let title = format!(
        "{} scheme: T = {} s, n = {}, b = {}, K = {}, D = {}",
        parameter("scheme"),
        parameter("period_s"),
        parameter("n"),
        parameter("b"),
        parameter("wall.stiffness_nm_per_rad"),
        parameter("wall.damping_nms_per_rad"),
    );
    let areas = root.titled(&title, ("sans-serif", 20)).map_err(|e| e.to_string())?.split_evenly((3, 1));
    let blue = RGBColor(31, 119, 180);
    let orange = RGBColor(255, 127, 14);
    panel(
        &areas[0],
        "penetration θ − θ_w",
        "mrad",
        &[
            Line {
                label: "handle (encoder)",
                color: blue,
                points: series(recording, "/handle", "angle_rad", surface, 1e3, t0),
            },
            Line {
                label: "VE",
                color: orange,
                points: series(recording, "/ve", "position_rad", surface, 1e3, t0),
            },
        ],
        t_end,
    )?;
    panel(
        &areas[1],
        "energy",
        "mJ",
        &[
            Line {
                label: "device Σ f·Δθ",
                color: blue,
                points: series(recording, "/energy", "device_j", 0.0, 1e3, t0),
            },
            Line {
                label: "VE Σ ẋ_ve·f_ve·T_ve",
                color: orange,
                points: series(recording, "/energy", "ve_j", 0.0, 1e3, t0),
            },
        ],
        t_end,
    )?;
    panel(
        &areas[2],
        "wave variables (haptic side)",
        "√W",
        &[
            Line { label: "u_l", color: blue, points: series(recording, "/wave", "u_l", 0.0, 1.0, t0) },
            Line { label: "v_l", color: orange, points: series(recording, "/wave", "v_l", 0.0, 1.0, t0) },
        ],
        t_end,
    )?;
    root.present().map_err(|e| e.to_string())
}

/// Draws the figure.
///
/// # Errors
/// [`Failure::BadInput`] for an unreadable recording or an output that is not `.png`/`.svg`;
/// [`Failure::Failed`] if drawing fails.
pub fn plot(args: &PlotArgs) -> Result<(), Failure> {
    let extension = args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(extension.as_deref(), Some("png" | "svg")) {
        return Err(Failure::BadInput(format!(
            "{}: the figure must end in .png or .svg",
            args.output.display()
        )));
    }
    let recording = open(&args.file)?;
    // The font ships inside the binary, so figures look the same on every machine.
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    let size = (1100, 1000);
    let drawn = if extension.as_deref() == Some("png") {
        draw(&BitMapBackend::new(&args.output, size).into_drawing_area(), &recording)
    } else {
        draw(&SVGBackend::new(&args.output, size).into_drawing_area(), &recording)
    };
    drawn.map_err(|e| Failure::Failed(format!("cannot draw {}: {e}", args.output.display())))?;
    println!("{}", args.output.display());
    Ok(())
}
