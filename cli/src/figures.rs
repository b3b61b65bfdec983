//! Figures: line charts (linear or log y) and heat maps, as PNG or SVG by file extension.
//! The font ships inside the binary, so figures look the same on every machine.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;

/// One plotted line.
pub struct Line {
    /// Legend label.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// `(x, y)` points; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
}

/// A qualitative palette (matplotlib's tab10).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Something that draws itself on any plotters backend.
pub trait Figure {
    /// Draws on `root`.
    ///
    /// # Errors
    /// A drawing failure, as text.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Renders `figure` into `path` (`.png` or `.svg`) at `size` pixels.
///
/// # Errors
/// A one-line message for another extension or a drawing failure.
pub fn render(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<(), String> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    if is_figure(path) {
        // the backends report a file they cannot create only as a debug string, after drawing
        std::fs::File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    }
    let drawn = match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            figure.draw(&root).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            root.fill(&WHITE).map_err(|e| e.to_string())?;
            figure.draw(&root).and_then(|()| root.present().map_err(|e| e.to_string()))
        }
        _ => return Err(format!("{}: a figure must end in .png or .svg", path.display())),
    };
    drawn.map_err(|e| format!("cannot draw {}: {e}", path.display()))
}

/// Whether `path` names a figure this module can draw.
#[must_use]
pub fn is_figure(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(),
        Some("png" | "svg")
    )
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

/// The scales of a line chart's axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Both linear.
    Linear,
    /// Logarithmic y.
    LogY,
    /// Logarithmic x.
    LogX,
    /// Both logarithmic.
    LogLog,
}

/// A line chart on `area`; on a logarithmic axis non-positive values are skipped.
///
/// # Errors
/// A drawing failure.
pub fn line_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    scale: Scale,
) -> Result<(), String> {
    chart(area, (title, x_label, y_label), lines, scale, false)
}

/// The same as [`line_chart`], each line's points drawn as dots, unjoined.
///
/// # Errors
/// A drawing failure.
pub fn scatter_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    scale: Scale,
) -> Result<(), String> {
    chart(area, (title, x_label, y_label), lines, scale, true)
}

fn chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (title, x_label, y_label): (&str, &str, &str),
    lines: &[Line],
    scale: Scale,
    dots: bool,
) -> Result<(), String> {
    let (log_x, log_y) = match scale {
        Scale::Linear => (false, false),
        Scale::LogY => (false, true),
        Scale::LogX => (true, false),
        Scale::LogLog => (true, true),
    };
    let keep =
        |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!log_y || y > 0.0) && (!log_x || x > 0.0);
    let (x_lo, x_hi) = range(lines.iter().flat_map(|l| l.points.iter().filter(|p| keep(p)).map(|p| p.0)));
    let (y_lo, y_hi) = range(lines.iter().flat_map(|l| l.points.iter().filter(|p| keep(p)).map(|p| p.1)));
    let x_range = x_lo..x_hi.max(x_lo + 1e-12);
    let mut builder = ChartBuilder::on(area);
    builder.caption(title, ("sans-serif", 18)).margin(8).x_label_area_size(36).y_label_area_size(70);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .x_labels(8)
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| e.to_string())?;
            for line in lines {
                let color = line.color;
                let points = line.points.iter().copied().filter(keep);
                let drawn = if dots {
                    chart.draw_series(points.map(|p| Circle::new(p, 5, color.filled())))
                } else {
                    chart.draw_series(LineSeries::new(points, color.stroke_width(2)))
                };
                drawn
                    .map_err(|e| e.to_string())?
                    .label(line.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .position(if dots {
                    SeriesLabelPosition::UpperLeft
                } else {
                    SeriesLabelPosition::MiddleRight
                })
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| e.to_string())
        }};
    }
    let log_range = |lo: f64, hi: f64| (lo * 0.8)..(hi * 1.25).max(lo * 1.01);
    let pad = ((y_hi - y_lo) * 0.08).max(1e-9);
    let linear_y = (y_lo - pad)..(y_hi + pad);
    match (log_x, log_y) {
        (false, true) => draw!(builder
            .build_cartesian_2d(x_range, log_range(y_lo, y_hi).log_scale())
            .map_err(|e| e.to_string())?),
        (false, false) => draw!(builder.build_cartesian_2d(x_range, linear_y).map_err(|e| e.to_string())?),
        (true, true) => draw!(builder
            .build_cartesian_2d(log_range(x_lo, x_hi).log_scale(), log_range(y_lo, y_hi).log_scale())
            .map_err(|e| e.to_string())?),
        (true, false) => draw!(builder
            .build_cartesian_2d(log_range(x_lo, x_hi).log_scale(), linear_y)
            .map_err(|e| e.to_string())?),
    }
}

/// One cell of a heat map.
pub struct Cell {
    /// Column (x index).
    pub column: usize,
    /// Row (y index).
    pub row: usize,
    /// Colour value, 0 to 1.
    pub shade: f64,
    /// Whether the cell belongs to the outlined region.
    pub inside: bool,
}

/// A heat map over an `x_values × y_values` grid with the `inside` region outlined in black.
///
/// # Errors
/// A drawing failure.
pub fn heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    (x_label, x_values): (&str, &[f64]),
    (y_label, y_values): (&str, &[f64]),
    cells: &[Cell],
) -> Result<(), String> {
    let (columns, rows) = (x_values.len(), y_values.len());
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..columns as f64, 0.0..rows as f64)
        .map_err(|e| e.to_string())?;
    let label = |values: &[f64], v: f64| {
        let i = (v.floor() as usize).min(values.len().saturating_sub(1));
        values.get(i).map_or_else(String::new, |x| {
            format!("{x:.4}").trim_end_matches('0').trim_end_matches('.').to_owned()
        })
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(columns.min(12))
        .y_labels(rows.min(12))
        .x_label_formatter(&|v| label(x_values, *v))
        .y_label_formatter(&|v| label(y_values, *v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    let color = |shade: f64| {
        let s = shade.clamp(0.0, 1.0);
        RGBColor((40.0 + 200.0 * s) as u8, (180.0 - 150.0 * s) as u8, (90.0 - 60.0 * s) as u8)
    };
    chart
        .draw_series(cells.iter().map(|c| {
            let (x, y) = (c.column as f64, c.row as f64);
            Rectangle::new([(x, y), (x + 1.0, y + 1.0)], color(c.shade).filled())
        }))
        .map_err(|e| e.to_string())?;
    // outline: every edge between an inside cell and an outside one (or the border)
    let inside = |column: isize, row: isize| {
        column >= 0
            && row >= 0
            && cells.iter().any(|c| c.column as isize == column && c.row as isize == row && c.inside)
    };
    let mut edges = Vec::new();
    for c in cells.iter().filter(|c| c.inside) {
        let (i, j) = (c.column as isize, c.row as isize);
        let (x, y) = (c.column as f64, c.row as f64);
        if !inside(i - 1, j) {
            edges.push([(x, y), (x, y + 1.0)]);
        }
        if !inside(i + 1, j) {
            edges.push([(x + 1.0, y), (x + 1.0, y + 1.0)]);
        }
        if !inside(i, j - 1) {
            edges.push([(x, y), (x + 1.0, y)]);
        }
        if !inside(i, j + 1) {
            edges.push([(x, y + 1.0), (x + 1.0, y + 1.0)]);
        }
    }
    chart
        .draw_series(edges.into_iter().map(|e| PathElement::new(e.to_vec(), BLACK.stroke_width(3))))
        .map_err(|e| e.to_string())?;
    Ok(())
}
