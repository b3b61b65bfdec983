//! Heat maps of a stable/unstable grid: a palette that tells the two apart in greyscale, and
//! its colour bar.

use super::units::{linear_tick, prefixed, significant};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One cell of a heat map.
pub struct Cell {
    /// Column (x index).
    pub column: usize,
    /// Row (y index).
    pub row: usize,
    /// Colour value, 0 to 1 (0: least residual oscillation).
    pub shade: f64,
    /// Whether the cell is stable (light colours, outlined) or not (dark colours).
    pub inside: bool,
}

/// The colour bar's scale: what a shade of 0 and of 1 stand for, logarithmically.
pub struct ShadeScale {
    /// What the bar measures.
    pub label: String,
    /// Its unit, which each tick shows with the SI prefix it needs (10 µrad, 1 mrad).
    pub unit: &'static str,
    /// The value at shade 0.
    pub low: f64,
    /// The value at shade 1.
    pub high: f64,
}

/// The colour of a cell: stable cells light blue to pale yellow, unstable ones dark red to
/// near black, so the two stay apart in luminance (greyscale print) whatever the shade.
#[must_use]
pub fn cell_colour(shade: f64, stable: bool) -> RGBColor {
    let s = if shade.is_finite() { shade.clamp(0.0, 1.0) } else { 1.0 };
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64)| {
        let at = |x: f64, y: f64| (x + (y - x) * s).round() as u8;
        RGBColor(at(a.0, b.0), at(a.1, b.1), at(a.2, b.2))
    };
    if stable {
        mix((205.0, 228.0, 250.0), (250.0, 232.0, 160.0))
    } else {
        mix((190.0, 50.0, 40.0), (45.0, 10.0, 10.0))
    }
}

/// Relative luminance (ITU-R BT.709 weights, sRGB linearised), 0 (black) to 1 (white).
#[must_use]
pub fn luminance(colour: RGBColor) -> f64 {
    let linear = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.040_45 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * linear(colour.0) + 0.7152 * linear(colour.1) + 0.0722 * linear(colour.2)
}

/// A heat map over an `x_values × y_values` grid, stable cells outlined in black, with a colour
/// bar for stable and unstable cells on the right.
///
/// # Errors
/// A drawing failure.
pub fn heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    (x_label, x_values): (&str, &[f64]),
    (y_label, y_values): (&str, &[f64]),
    cells: &[Cell],
    scale: &ShadeScale,
) -> Result<(), String> {
    let (width, _) = area.dim_in_pixel();
    let (map_area, bar_area) = area.split_horizontally(width.saturating_sub(190));
    let (x, y) = (CellAxis::of(x_values), CellAxis::of(y_values));
    let rows = y_values.len();
    let mut chart = ChartBuilder::on(&map_area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(if rows > 1 { 70 } else { 10 })
        .build_cartesian_2d(x.range(), y.range())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(x.labels())
        .y_labels(y.labels())
        .x_label_formatter(&|v| x.label(*v))
        .y_label_formatter(&|v| y.label(*v))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(|e| e.to_string())?;
    let corner = |column: usize, row: usize| (x.edge(column), y.edge(row));
    chart
        .draw_series(cells.iter().map(|c| {
            Rectangle::new(
                [corner(c.column, c.row), corner(c.column + 1, c.row + 1)],
                cell_colour(c.shade, c.inside).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    // outline: every edge between a stable cell and an unstable one (or the border)
    let inside = |column: isize, row: isize| {
        column >= 0
            && row >= 0
            && cells.iter().any(|c| c.column as isize == column && c.row as isize == row && c.inside)
    };
    let mut edges = Vec::new();
    for c in cells.iter().filter(|c| c.inside) {
        let (i, j) = (c.column as isize, c.row as isize);
        let (left, right, bottom, top) =
            (x.edge(c.column), x.edge(c.column + 1), y.edge(c.row), y.edge(c.row + 1));
        if !inside(i - 1, j) {
            edges.push([(left, bottom), (left, top)]);
        }
        if !inside(i + 1, j) {
            edges.push([(right, bottom), (right, top)]);
        }
        if !inside(i, j - 1) {
            edges.push([(left, bottom), (right, bottom)]);
        }
        if !inside(i, j + 1) {
            edges.push([(left, top), (right, top)]);
        }
    }
    chart
        .draw_series(edges.into_iter().map(|e| PathElement::new(e.to_vec(), BLACK.stroke_width(3))))
        .map_err(|e| e.to_string())?;
    colour_bar(&bar_area, scale)
}

/// A map's axis over its cells' values: for evenly spaced values, the values themselves (a
/// cell spans half a step each side of its own, and the ticks are round numbers wherever they
/// fall); otherwise the cells' indices, each labelled with its value (every other, third…
/// past ten cells).
enum CellAxis<'a> {
    /// Evenly spaced: the first value and the step.
    Even { first: f64, step: f64, cells: usize },
    /// Any other: by index.
    Indexed(&'a [f64]),
}

impl<'a> CellAxis<'a> {
    /// The fewest evenly spaced cells drawn in their values.
    const FEWEST_EVEN: usize = 5;

    fn of(values: &'a [f64]) -> Self {
        let (first, last) = (values.first().copied().unwrap_or(0.0), values.last().copied().unwrap_or(0.0));
        let step = if values.len() > 1 { (last - first) / (values.len() - 1) as f64 } else { 0.0 };
        let even = values
            .iter()
            .enumerate()
            .all(|(i, v)| (v - (first + step * i as f64)).abs() <= 1e-9 * step.abs());
        // a few cells read best labelled each with its value (round ticks over two cells
        // would name values the sweep never ran, n = 0 among them)
        if even && step > 0.0 && step.is_finite() && values.len() >= Self::FEWEST_EVEN {
            Self::Even { first, step, cells: values.len() }
        } else {
            Self::Indexed(values)
        }
    }

    /// Where cell `i` begins (cell `i - 1` ends).
    fn edge(&self, i: usize) -> f64 {
        match *self {
            Self::Even { first, step, .. } => first + step * (i as f64 - 0.5),
            Self::Indexed(_) => i as f64,
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        match *self {
            Self::Even { cells, .. } => self.edge(0)..self.edge(cells),
            Self::Indexed(values) => 0.0..values.len() as f64,
        }
    }

    /// How many labels to ask for: round numbers, about seven; or one a cell (half-cells
    /// asked for, so the cells' centres are among them).
    fn labels(&self) -> usize {
        match *self {
            Self::Even { .. } => 7,
            Self::Indexed(values) => 2 * values.len() + 1,
        }
    }

    fn label(&self, v: f64) -> String {
        match *self {
            Self::Even { .. } => {
                let span = self.range().end - self.range().start;
                linear_tick(v, span, self.labels())
            }
            Self::Indexed(values) => {
                let i = v.floor();
                let every = values.len().div_ceil(10).max(1);
                if (v - i - 0.5).abs() > 1e-6 || i < 0.0 || !(i as usize).is_multiple_of(every) {
                    return String::new();
                }
                values.get(i as usize).map_or_else(String::new, |x| significant(*x, 3))
            }
        }
    }
}

/// Two bars side by side, stable and unstable, shaded along the scale with decade ticks.
fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, scale: &ShadeScale) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(10)
        .caption(&scale.label, ("sans-serif", 14))
        .y_label_area_size(72)
        .x_label_area_size(24)
        .build_cartesian_2d(0.0..2.0, (scale.low..scale.high).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(5)
        .x_label_formatter(&|v: &f64| match *v {
            v if (v - 0.5).abs() < 1e-6 => "stable".to_owned(),
            v if (v - 1.5).abs() < 1e-6 => "unstable".to_owned(),
            _ => String::new(),
        })
        .y_label_formatter(&|v| {
            let decade = v.log10();
            if (decade - decade.round()).abs() < 1e-6 {
                prefixed(10f64.powf(decade.round()), scale.unit)
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 60;
    let (lo, hi) = (scale.low.log10(), scale.high.log10());
    let at = |k: usize| 10f64.powf(lo + (hi - lo) * k as f64 / steps as f64);
    for (column, stable) in [(0.0, true), (1.0, false)] {
        chart
            .draw_series((0..steps).map(|k| {
                let shade = (k as f64 + 0.5) / steps as f64;
                Rectangle::new(
                    [(column + 0.1, at(k)), (column + 0.9, at(k + 1))],
                    cell_colour(shade, stable).filled(),
                )
            }))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_and_unstable_cells_differ_in_luminance_at_every_shade() {
        let shades: Vec<f64> = (0..=100).map(|k| f64::from(k) / 100.0).collect();
        let darkest_stable =
            shades.iter().map(|&s| luminance(cell_colour(s, true))).fold(f64::INFINITY, f64::min);
        let lightest_unstable =
            shades.iter().map(|&s| luminance(cell_colour(s, false))).fold(f64::NEG_INFINITY, f64::max);
        assert!(
            darkest_stable > lightest_unstable + 0.4,
            "stable from {darkest_stable:.3}, unstable up to {lightest_unstable:.3}"
        );
        // and the shade still shows within each: a visible change from one end to the other
        for stable in [true, false] {
            assert_ne!(cell_colour(0.0, stable), cell_colour(1.0, stable));
        }
    }

    #[test]
    fn an_evenly_spaced_axis_is_drawn_in_its_values_and_another_by_index() {
        let even = [0.5, 0.75, 1.0, 1.25, 1.5];
        let axis = CellAxis::of(&even);
        // each cell spans half a step each side of its value; ticks read as round numbers
        assert!((axis.edge(0) - 0.375).abs() < 1e-12 && (axis.edge(5) - 1.625).abs() < 1e-12);
        assert_eq!(axis.label(1.0), "1.0");
        // uneven, or too few to be read as a scale: each cell its own value
        for values in [&[1.0, 2.0, 4.0][..], &[10.0, 50.0]] {
            let axis = CellAxis::of(values);
            assert_eq!((axis.edge(0), axis.edge(values.len())), (0.0, values.len() as f64));
            let last = values.len() as f64 - 0.5;
            assert_eq!(
                [axis.label(0.5), axis.label(last), axis.label(1.0)],
                [significant(values[0], 3), significant(values[values.len() - 1], 3), String::new()]
            );
        }
        assert_eq!(prefixed(1e-5, "rad"), "10 µrad");
        assert_eq!(prefixed(1.0, "rad"), "1 rad");
    }

    #[test]
    fn luminance_runs_from_black_to_white() {
        assert!(luminance(RGBColor(0, 0, 0)).abs() < 1e-12);
        assert!((luminance(RGBColor(255, 255, 255)) - 1.0).abs() < 1e-12);
        assert!(luminance(RGBColor(0, 255, 0)) > luminance(RGBColor(255, 0, 0)));
    }
}
