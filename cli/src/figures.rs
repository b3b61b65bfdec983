//! Figures: line charts (linear or log y) and heat maps, as PNG or SVG by file extension.
//! The font ships inside the binary, so figures look the same on every machine. Every line is
//! clipped to its panel, legends sit in a strip beside the data, and a caption line under a
//! figure states its scenario.

mod map;
pub mod units;

pub use map::{cell_colour, heat_map, luminance, Cell, ShadeScale};
use units::{linear_tick, log_tick, log_ticks};

use crate::commands::Failure;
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
    /// Whether each point is marked (a measured point) as well as joined.
    pub markers: bool,
    /// The category of each point (empty: none), in the order of `points`: each category is
    /// drawn as its own marker shape, which the legend names.
    pub categories: Vec<String>,
}

impl Line {
    /// A line through `points`, unmarked, without categories.
    #[must_use]
    pub fn new(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self { label: label.into(), color, points, markers: false, categories: Vec::new() }
    }

    /// The same line with each point marked.
    #[must_use]
    pub fn with_markers(self) -> Self {
        Self { markers: true, ..self }
    }

    /// The same line with a category for each point.
    #[must_use]
    pub fn with_categories(self, categories: Vec<String>) -> Self {
        Self { categories, ..self }
    }
}

/// The padding each side of a linear axis whose data are one value (`lo` ≈ `hi`), so that its
/// range and ticks read as numbers: a tenth of the value (1 for zero); `None` for a range.
fn single_value_padding(lo: f64, hi: f64) -> Option<f64> {
    let size = lo.abs().max(hi.abs());
    (hi - lo <= 1e-9 * size).then_some(if size > 0.0 { 0.1 * size } else { 1.0 })
}

/// Where a figure on a logarithmic axis draws a run whose value is zero (no ripple, no drag),
/// in the quantity's base unit: the axis's label says so.
pub const NONE_AT: f64 = 1e-4;

/// `lines`' y values (in `unit`, [`NONE_AT`] standing for none) rescaled to the SI prefix
/// their largest reads best in (0.1 N·m: mN·m), and the axis's label for them:
/// `"{quantity} ({prefix}{unit}; {NONE_AT in it}: none)"`.
pub fn y_in_prefixed_unit(lines: &mut [Line], quantity: &str, unit: &str) -> String {
    let largest =
        lines.iter().flat_map(|l| &l.points).map(|p| p.1.abs()).filter(|y| y.is_finite()).fold(0.0, f64::max);
    let prefix = units::si_prefix(largest);
    for line in lines.iter_mut() {
        for point in &mut line.points {
            point.1 *= prefix.factor;
        }
    }
    let none = log_tick(NONE_AT * prefix.factor);
    format!("{quantity} ({}{unit}; {none}: none)", prefix.symbol)
}

/// What a caption says when [`merge_coincident`] folded curves.
pub const MERGED_NOTE: &str = "curves that coincide at every point are drawn once, their labels joined";

/// `lines` with each line identical to an earlier one (same points, to 1e-9 relative) folded
/// into it, its label added below the first (`= …`), so coinciding curves are not mistaken for
/// one; and whether any were folded.
#[must_use]
pub fn merge_coincident(lines: Vec<Line>) -> (Vec<Line>, bool) {
    let (mut panels, merged) = merge_coincident_panels(vec![lines]);
    (panels.pop().unwrap_or_default(), merged)
}

/// [`merge_coincident`] over panels that draw the same curves (one line each, in the same
/// order): the `k`-th curve is folded into an earlier one where it coincides with it in every
/// panel (and is drawn in one at least), so the panels' legends stay the same.
#[must_use]
pub fn merge_coincident_panels(panels: Vec<Vec<Line>>) -> (Vec<Vec<Line>>, bool) {
    let same = |a: &Line, b: &Line| {
        a.points.len() == b.points.len()
            && a.points.iter().zip(&b.points).all(|(p, q)| {
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300);
                close(p.0, q.0) && close(p.1, q.1)
            })
    };
    let curves = panels.iter().map(Vec::len).min().unwrap_or(0);
    // the earlier curve each one folds into, if any
    let mut into: Vec<Option<usize>> = vec![None; curves];
    for k in 0..curves {
        into[k] = (0..k).find(|&j| {
            into[j].is_none()
                && panels.iter().all(|lines| same(&lines[j], &lines[k]))
                && panels.iter().any(|lines| !lines[k].points.is_empty())
        });
    }
    let merged = into.iter().any(Option::is_some);
    let panels = panels
        .into_iter()
        .map(|lines| {
            let mut kept: Vec<(usize, Line)> = Vec::new();
            for (k, line) in lines.into_iter().enumerate() {
                match into.get(k).copied().flatten() {
                    Some(j) => {
                        if let Some((_, earlier)) = kept.iter_mut().find(|(i, _)| *i == j) {
                            earlier.label = format!("{}\n= {}", earlier.label, line.label);
                        }
                    }
                    None => kept.push((k, line)),
                }
            }
            kept.into_iter().map(|(_, line)| line).collect()
        })
        .collect();
    (panels, merged)
}

/// A qualitative palette (matplotlib's tab10).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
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
/// [`Failure::BadInput`] for another extension or a file that cannot be created (the
/// user's to fix), [`Failure::Failed`] for a drawing failure.
pub fn render(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<(), Failure> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    if !is_figure(path) {
        return Err(Failure::BadInput(format!("{}: a figure must end in .png or .svg", path.display())));
    }
    // the backends report a file they cannot create only as a debug string, after drawing
    std::fs::File::create(path)
        .map_err(|e| Failure::BadInput(format!("cannot create {}: {e}", path.display())))?;
    let svg = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let drawn = if svg {
        let root = SVGBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| e.to_string())
            .and_then(|()| figure.draw(&root))
            .and_then(|()| root.present().map_err(|e| e.to_string()))
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| e.to_string())
            .and_then(|()| figure.draw(&root))
            .and_then(|()| root.present().map_err(|e| e.to_string()))
    };
    drawn.map_err(|e| Failure::Failed(format!("cannot draw {}: {e}", path.display())))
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

/// How a panel lines up with others in a figure: panels stacked over one time axis share its
/// range and their legend strips' width, so their plots start and end at the same pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Layout {
    /// The x range (default: the data's).
    pub x_range: Option<(f64, f64)>,
    /// The legend strip's width, px (default: as the labels need; none for a single line).
    pub legend_px: Option<u32>,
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
    chart(area, (title, x_label, y_label), lines, scale, false, Layout::default())
}

/// [`line_chart`] laid out by `layout`.
///
/// # Errors
/// A drawing failure.
pub fn line_chart_in<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (title, x_label, y_label): (&str, &str, &str),
    lines: &[Line],
    scale: Scale,
    layout: Layout,
) -> Result<(), String> {
    chart(area, (title, x_label, y_label), lines, scale, false, layout)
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
    chart(area, (title, x_label, y_label), lines, scale, true, Layout::default())
}

/// Writes `caption` (one line of text per `\n`) under a figure and returns the area above it.
///
/// # Errors
/// A drawing failure.
pub fn captioned<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    caption: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    let lines: Vec<&str> = caption.lines().collect();
    let (_, height) = root.dim_in_pixel();
    let (figure, strip) = root.split_vertically(height.saturating_sub(8 + 18 * lines.len() as u32));
    let style = ("sans-serif", 14).into_font().color(&RGBColor(60, 60, 60));
    for (k, line) in lines.iter().enumerate() {
        strip.draw_text(line, &style, (12, 2 + 18 * k as i32)).map_err(|e| e.to_string())?;
    }
    Ok(figure)
}

/// The pieces of `points` inside `[x, y]` (in the axes' own, possibly logarithmic, coordinates):
/// each segment cut where it leaves the box (Liang–Barsky), so no line runs outside its panel.
fn clip(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    (log_x, log_y): (bool, bool),
) -> Vec<Vec<(f64, f64)>> {
    let to =
        |(px, py): (f64, f64)| (if log_x { px.log10() } else { px }, if log_y { py.log10() } else { py });
    let from = |(px, py): (f64, f64)| {
        (if log_x { 10f64.powf(px) } else { px }, if log_y { 10f64.powf(py) } else { py })
    };
    let (x0, x1) = (to((x.0, 1.0)).0, to((x.1, 1.0)).0);
    let (y0, y1) = (to((1.0, y.0)).1, to((1.0, y.1)).1);
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for pair in points.windows(2) {
        let (a, b) = (to(pair[0]), to(pair[1]));
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        let mut visible = true;
        for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
        if !visible || t0 > t1 {
            if !current.is_empty() {
                pieces.push(std::mem::take(&mut current));
            }
            continue;
        }
        let start = from((a.0 + t0 * dx, a.1 + t0 * dy));
        let end = from((a.0 + t1 * dx, a.1 + t1 * dy));
        if t0 > 0.0 && !current.is_empty() {
            pieces.push(std::mem::take(&mut current));
        }
        if current.is_empty() {
            current.push(start);
        }
        current.push(end);
        if t1 < 1.0 {
            pieces.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        pieces.push(current);
    }
    if points.len() == 1 {
        let (px, py) = to(points[0]);
        if (x0..=x1).contains(&px) && (y0..=y1).contains(&py) {
            pieces.push(vec![points[0]]);
        }
    }
    pieces
}

/// The range of a logarithmic axis over `[lo, hi]`: at least one whole decade, so the axis
/// has ticks to read, padded a little otherwise.
fn log_range(lo: f64, hi: f64) -> std::ops::Range<f64> {
    let (lo, hi) = (lo * 0.8, hi * 1.25);
    if hi / lo < 10.0 {
        10f64.powf(lo.log10().floor())..10f64.powf(hi.log10().ceil())
    } else {
        lo..hi
    }
}

/// Width of the legend strip for `lines`, px, in an area `area_width` wide: none for a single line (the panel's title names it).
pub fn legend_width(lines: &[Line], area_width: u32) -> u32 {
    if lines.iter().filter(|l| !l.label.is_empty()).count()
        + lines.iter().filter(|l| l.label.contains('\n')).count()
        < 2
    {
        return 0;
    }
    let longest = lines
        .iter()
        .flat_map(|l| l.label.lines().chain(l.categories.iter().map(String::as_str)))
        .map(|t| t.chars().count())
        .max()
        .unwrap_or(0);
    (44 + 8 * longest as u32).min(area_width * 2 / 5)
}

/// The legend, one entry a line, top-down from `top` pixels in `strip`.
fn legend<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    lines: &[Line],
    categories: &[String],
    top: i32,
    dots: bool,
) -> Result<(), String> {
    let style: TextStyle = ("sans-serif", 13).into_font().into();
    let mut y = top;
    for line in lines.iter().filter(|l| !l.label.is_empty()) {
        let color = line.color;
        if !dots {
            strip
                .draw(&PathElement::new(vec![(6, y + 7), (28, y + 7)], color.stroke_width(2)))
                .map_err(|e| e.to_string())?;
        }
        if dots || line.markers {
            strip.draw(&marker((17, y + 7), 0, color)).map_err(|e| e.to_string())?;
        }
        for text in line.label.lines() {
            strip.draw_text(text, &style, (34, y)).map_err(|e| e.to_string())?;
            y += 17;
        }
        y += 5;
    }
    // then each category's marker, in grey
    if !categories.is_empty() {
        y += 12;
    }
    for (shape, category) in categories.iter().enumerate() {
        strip.draw(&marker((17, y + 7), shape, RGBColor(90, 90, 90))).map_err(|e| e.to_string())?;
        strip.draw_text(category, &style, (34, y)).map_err(|e| e.to_string())?;
        y += 20;
    }
    Ok(())
}

/// How many marker shapes there are; more categories than this reuse them.
const SHAPES: usize = 7;

/// The categories of `lines`' points, each once, in the order first met.
fn categories(lines: &[Line]) -> Vec<String> {
    let mut seen: Vec<String> = Vec::new();
    for category in lines.iter().flat_map(|l| &l.categories) {
        if !seen.contains(category) {
            seen.push(category.clone());
        }
    }
    seen
}

/// A marker at `at` of shape `shape` (circle, triangle, square, diamond, cross, ring, hollow
/// square, then again).
fn marker<'a, DB: DrawingBackend + 'a, C: Clone + 'a>(
    at: C,
    shape: usize,
    color: RGBColor,
) -> DynElement<'a, DB, C> {
    let (fill, stroke) = (color.filled(), color.stroke_width(2));
    let e = EmptyElement::at(at);
    match shape % SHAPES {
        0 => (e + Circle::new((0, 0), 5, fill)).into_dyn(),
        1 => (e + TriangleMarker::new((0, 0), 7, fill)).into_dyn(),
        2 => (e + Rectangle::new([(-4, -4), (4, 4)], fill)).into_dyn(),
        3 => (e + Polygon::new(vec![(0, -6), (6, 0), (0, 6), (-6, 0)], fill)).into_dyn(),
        4 => (e + Cross::new((0, 0), 5, stroke)).into_dyn(),
        5 => (e + Circle::new((0, 0), 5, stroke)).into_dyn(),
        _ => (e + Rectangle::new([(-4, -4), (4, 4)], stroke)).into_dyn(),
    }
}

/// Above this many reversals of direction a line is jagged (drawn 1 px wide).
const JAGGED: usize = 100;

/// How often a line turns from rising to falling or back.
fn reversals(points: &[(f64, f64)]) -> usize {
    let slopes: Vec<f64> = points.windows(2).map(|w| w[1].1 - w[0].1).filter(|d| *d != 0.0).collect();
    slopes.windows(2).filter(|w| w[0].signum() != w[1].signum()).count()
}

fn chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (title, x_label, y_label): (&str, &str, &str),
    lines: &[Line],
    scale: Scale,
    dots: bool,
    layout: Layout,
) -> Result<(), String> {
    let (log_x, log_y) = match scale {
        Scale::Linear => (false, false),
        Scale::LogY => (false, true),
        Scale::LogX => (true, false),
        Scale::LogLog => (true, true),
    };
    let keep =
        |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!log_y || y > 0.0) && (!log_x || x > 0.0);
    let (x_lo, x_hi) = layout.x_range.unwrap_or_else(|| {
        range(lines.iter().flat_map(|l| l.points.iter().filter(|p| keep(p)).map(|p| p.0)))
    });
    let (y_lo, y_hi) = range(lines.iter().flat_map(|l| l.points.iter().filter(|p| keep(p)).map(|p| p.1)));
    let categories = categories(lines);
    let (width, _) = area.dim_in_pixel();
    let strip_px = layout.legend_px.unwrap_or_else(|| legend_width(lines, width)).min(width / 2);
    let (plot_area, strip) = area.split_horizontally(width - strip_px);
    let mut builder = ChartBuilder::on(&plot_area);
    // a long title shrinks to fit its panel rather than run off it
    let title_px =
        17f64.min(f64::from(width - strip_px) / (0.5 * title.chars().count().max(1) as f64)).max(10.0);
    builder.caption(title, ("sans-serif", title_px)).margin(8).x_label_area_size(40).y_label_area_size(72);
    macro_rules! draw {
        ($chart:expr, $x:expr, $y:expr) => {{
            let mut chart = $chart;
            let (x_box, y_box) = ($x, $y);
            let mut mesh = chart.configure_mesh();
            mesh.x_desc(x_label)
                .y_desc(y_label)
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .max_light_lines(2);
            let x_tick = |v: &f64| linear_tick(*v, x_box.1 - x_box.0, 8);
            let y_tick = |v: &f64| linear_tick(*v, y_box.1 - y_box.0, 6);
            if log_x {
                mesh.x_labels(40).x_label_formatter(&|v: &f64| log_tick(*v));
            } else {
                mesh.x_labels(8).x_label_formatter(&x_tick);
            }
            if log_y {
                mesh.y_labels(40).y_label_formatter(&|v: &f64| log_tick(*v));
            } else {
                mesh.y_labels(6).y_label_formatter(&y_tick);
            }
            mesh.draw().map_err(|e| e.to_string())?;
            for line in lines {
                let color = line.color;
                let points: Vec<(f64, f64)> = line.points.iter().copied().filter(keep).collect();
                if !dots {
                    // plotters joins wide strokes with unbounded mitres: a dense, jagged series
                    // drawn 2 px wide grows spikes far outside its panel, so it is drawn 1 px wide
                    let width = if reversals(&points) > JAGGED { 1 } else { 2 };
                    for piece in clip(&points, x_box, y_box, (log_x, log_y)) {
                        chart
                            .draw_series(LineSeries::new(piece, color.stroke_width(width)))
                            .map_err(|e| e.to_string())?;
                    }
                }
                let inside = |&(x, y): &(f64, f64)| {
                    (x_box.0..=x_box.1).contains(&x) && (y_box.0..=y_box.1).contains(&y)
                };
                if dots || line.markers {
                    let shape_of = |k: usize| {
                        line.categories
                            .get(k)
                            .and_then(|c| categories.iter().position(|known| known == c))
                            .unwrap_or(0)
                    };
                    for (k, &p) in points.iter().enumerate().filter(|(_, p)| inside(p)) {
                        chart
                            .plotting_area()
                            .draw(&marker(p, shape_of(k), color))
                            .map_err(|e| e.to_string())?;
                    }
                }
            }
            legend(&strip, lines, &categories, 44, dots)
        }};
    }
    let pad = single_value_padding(y_lo, y_hi).unwrap_or_else(|| ((y_hi - y_lo) * 0.08).max(1e-9));
    let linear_y = (y_lo - pad)..(y_hi + pad);
    // dots need room on both sides; a time axis does not; one value, room to read its ticks
    let x_pad = match single_value_padding(x_lo, x_hi) {
        Some(pad) if layout.x_range.is_none() => pad,
        _ if dots && layout.x_range.is_none() => ((x_hi - x_lo) * 0.06).max(1e-9),
        _ => 0.0,
    };
    let linear_x = (x_lo - x_pad)..(x_hi + x_pad).max(x_lo + 1e-12);
    let bounds = |r: &std::ops::Range<f64>| (r.start, r.end);
    let (x_range, y_range) = (
        if log_x { log_range(x_lo, x_hi) } else { linear_x },
        if log_y { log_range(y_lo, y_hi) } else { linear_y },
    );
    let (x_box, y_box) = (bounds(&x_range), bounds(&y_range));
    // a logarithmic axis with its ticks at 1, 2, 5 of each decade (plotters' own are irregular)
    let log = |r: std::ops::Range<f64>| {
        let (bold, light) = log_ticks(r.start, r.end);
        r.log_scale().with_key_points(bold).with_light_points(light)
    };
    match (log_x, log_y) {
        (false, true) => {
            draw!(builder.build_cartesian_2d(x_range, log(y_range)).map_err(|e| e.to_string())?, x_box, y_box)
        }
        (false, false) => {
            draw!(builder.build_cartesian_2d(x_range, y_range).map_err(|e| e.to_string())?, x_box, y_box)
        }
        (true, true) => draw!(
            builder.build_cartesian_2d(log(x_range), log(y_range)).map_err(|e| e.to_string())?,
            x_box,
            y_box
        ),
        (true, false) => {
            draw!(builder.build_cartesian_2d(log(x_range), y_range).map_err(|e| e.to_string())?, x_box, y_box)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_leaving_its_panel_is_cut_at_the_border() {
        // up through the top (y = 1) at x = 0.5 and back down at x = 1.5
        let points = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0)];
        let pieces = clip(&points, (0.0, 2.0), (0.0, 1.0), (false, false));
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert_eq!(pieces[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(pieces[1], vec![(1.5, 1.0), (2.0, 0.0)]);
        for &(x, y) in pieces.iter().flatten() {
            assert!((0.0..=2.0).contains(&x) && (0.0..=1.0).contains(&y));
        }
        // wholly inside: one piece, untouched
        assert_eq!(clip(&points, (0.0, 2.0), (0.0, 2.0), (false, false)), vec![points.to_vec()]);
        // wholly outside: nothing
        assert!(clip(&points, (0.0, 2.0), (5.0, 6.0), (false, false)).is_empty());
    }

    #[test]
    fn identical_curves_are_drawn_once_with_both_labels() {
        let flat = |label: &str| Line::new(label, PALETTE[0], vec![(1.0, 1.0), (2.0, 1.0)]);
        let other = Line::new("c", PALETTE[1], vec![(1.0, 1.0), (2.0, 0.5)]);
        let (lines, merged) = merge_coincident(vec![flat("a"), other, flat("b")]);
        assert!(merged);
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[0].label, "a\n= b");
        assert_eq!(lines[1].label, "c");
        let (lines, merged) = merge_coincident(vec![
            flat("a"),
            Line::new("c", PALETTE[1], vec![(1.0, 1.0), (2.0, 1.0 + 1e-6)]),
        ]);
        assert!(!merged && lines.len() == 2);
    }

    #[test]
    fn curves_fold_only_where_they_coincide_in_every_panel() {
        let line = |label: &str, points: &[(f64, f64)]| Line::new(label, PALETTE[0], points.to_vec());
        let up = [(0.0, 1.0), (1.0, 2.0)];
        // a and b coincide in both panels (b's second one empty like a's); c only in the first
        let first = vec![line("a", &up), line("b", &up), line("c", &up)];
        let second = vec![line("a", &[]), line("b", &[]), line("c", &up)];
        let (panels, merged) = merge_coincident_panels(vec![first, second]);
        assert!(merged);
        for lines in &panels {
            let labels: Vec<&str> = lines.iter().map(|l| l.label.as_str()).collect();
            assert_eq!(labels, ["a\n= b", "c"]);
        }
        // curves drawn in no panel are not folded (nothing would show they coincide)
        let (panels, merged) = merge_coincident_panels(vec![vec![line("a", &[]), line("b", &[])]]);
        assert!(!merged && panels[0].len() == 2);
    }

    #[test]
    fn values_are_shown_in_the_prefix_their_largest_reads_best_in() {
        let mut lines = vec![Line::new("a", PALETTE[0], vec![(1.0, 0.02), (2.0, NONE_AT)])];
        let label = y_in_prefixed_unit(&mut lines, "ripple", "N·m");
        assert_eq!(label, "ripple (mN·m; 0.1: none)");
        assert!((lines[0].points[0].1 - 20.0).abs() < 1e-12 && (lines[0].points[1].1 - 0.1).abs() < 1e-12);
        let mut lines = vec![Line::new("a", PALETTE[0], vec![(1.0, 2.0)])];
        assert_eq!(y_in_prefixed_unit(&mut lines, "drag", "N·m"), "drag (N·m; 1e-4: none)");
        assert_eq!(lines[0].points[0].1, 2.0);
    }

    #[test]
    fn an_axis_over_one_value_is_widened_to_read_its_ticks() {
        assert_eq!(single_value_padding(1.0, 1.0), Some(0.1));
        assert_eq!(single_value_padding(0.0, 0.0), Some(1.0));
        assert_eq!(single_value_padding(-2.0, -2.0 + 1e-12), Some(0.2));
        assert_eq!(single_value_padding(0.0, 1.0), None);
    }

    #[test]
    fn a_log_axis_spans_at_least_a_decade() {
        let flat = log_range(1.0, 1.0);
        assert!(flat.start <= 0.1 + 1e-12 && flat.end >= 10.0 - 1e-9, "{flat:?}");
        // a value just above a decade is not drawn on the axis's edge
        let edge = log_range(1.000_001, 1.000_001);
        assert!(edge.start <= 0.1 + 1e-12 && edge.end >= 10.0 - 1e-9, "{edge:?}");
        let narrow = log_range(2.0, 3.0);
        assert!(narrow.start <= 1.0 + 1e-12 && narrow.end >= 10.0 - 1e-9, "{narrow:?}");
        let wide = log_range(0.01, 100.0);
        assert!(wide.start < 0.01 && wide.end > 100.0 && wide.end < 1000.0, "{wide:?}");
    }
}
