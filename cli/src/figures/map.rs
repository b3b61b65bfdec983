//! Heat maps of a stable/unstable grid: a palette that tells the two apart in greyscale, and
//! its colour bar.

use super::units::significant;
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
    /// What the bar measures, with its unit.
    pub label: String,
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
    let (columns, rows) = (x_values.len(), y_values.len());
    let mut chart = ChartBuilder::on(&map_area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(if rows > 1 { 70 } else { 10 })
        .build_cartesian_2d(0.0..columns as f64, 0.0..rows as f64)
        .map_err(|e| e.to_string())?;
    // a label at a cell's centre: every cell's up to ten cells, every other (third…) beyond
    let label = |values: &[f64], v: f64| {
        let i = v.floor();
        let every = values.len().div_ceil(10).max(1);
        if (v - i - 0.5).abs() > 1e-6 || i < 0.0 || !(i as usize).is_multiple_of(every) {
            return String::new();
        }
        values.get(i as usize).map_or_else(String::new, |x| significant(*x, 3))
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(2 * columns + 1)
        .y_labels(2 * rows + 1)
        .x_label_formatter(&|v| label(x_values, *v))
        .y_label_formatter(&|v| label(y_values, *v))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(cells.iter().map(|c| {
            let (x, y) = (c.column as f64, c.row as f64);
            Rectangle::new([(x, y), (x + 1.0, y + 1.0)], cell_colour(c.shade, c.inside).filled())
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
    colour_bar(&bar_area, scale)
}

/// Two bars side by side, stable and unstable, shaded along the scale with decade ticks.
fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, scale: &ShadeScale) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(10)
        .caption(&scale.label, ("sans-serif", 14))
        .y_label_area_size(52)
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
                format!("1e{}", decade.round())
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
    fn luminance_runs_from_black_to_white() {
        assert!(luminance(RGBColor(0, 0, 0)).abs() < 1e-12);
        assert!((luminance(RGBColor(255, 255, 255)) - 1.0).abs() < 1e-12);
        assert!(luminance(RGBColor(0, 255, 0)) > luminance(RGBColor(255, 0, 0)));
    }
}
