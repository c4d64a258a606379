//! Figures of the validation report: line charts of a result against its
//! reference, and particle snapshots coloured by a field with a colour bar.
//!
//! PNG through plotters' bitmap backend. The text is drawn with DejaVu Sans,
//! compiled in (the `dejavu` crate), so the figures render the same on a
//! machine with no system fonts. Each file is drawn under a temporary name
//! and renamed into place, so a crash never leaves a half-drawn figure.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;
use std::sync::Once;

/// An error while drawing or writing a figure.
pub type FigureError = Box<dyn std::error::Error>;

/// Figure size in pixels.
const SIZE: (u32, u32) = (900, 600);

/// The line colours, in series order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A solid line (a computed result).
    Line,
    /// Circles (samples of a reference).
    Points,
}

/// One labelled curve of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// (x, y) in the chart's units.
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub mark: Mark,
}

impl Series {
    /// A curve drawn as a line.
    pub fn line(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.to_string(),
            points,
            mark: Mark::Line,
        }
    }

    /// A curve drawn as markers.
    pub fn points(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.to_string(),
            points,
            mark: Mark::Points,
        }
    }
}

/// Title and axis labels of a chart.
#[derive(Clone)]
pub struct Axes<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Label of the horizontal axis.
    pub x: &'a str,
    /// Label of the vertical axis.
    pub y: &'a str,
    /// Where the legend stands.
    pub legend: SeriesLabelPosition,
}

fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("the compiled-in DejaVu Sans is a valid font"));
    });
}

/// The range of `values` with a margin of 5 % (or ±1 around a constant).
fn padded_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0)
    };
    (lo - pad)..(hi + pad)
}

/// A chart of `series` on linear axes, written to `path` as PNG.
pub fn line_chart(path: &Path, axes: Axes, series: &[Series]) -> Result<(), FigureError> {
    let x_range = padded_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let y_range = padded_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    draw_png(path, SIZE, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(axes.title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range, y_range)?;
        chart
            .configure_mesh()
            .x_desc(axes.x)
            .y_desc(axes.y)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .draw()?;
        for (k, s) in series.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let finite = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite());
            let drawn = match s.mark {
                Mark::Line => chart.draw_series(LineSeries::new(finite, colour.stroke_width(2)))?,
                Mark::Points => {
                    chart.draw_series(finite.map(|p| Circle::new(p, 3, colour.stroke_width(1))))?
                }
            };
            drawn
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(axes.legend.clone())
            .draw()?;
        Ok(())
    })
}

/// A particle snapshot: one dot per particle at `positions` (x, y), coloured
/// by `values` on the viridis scale from `range.0` to `range.1`, with a
/// colour bar labelled `quantity`, written to `path` as PNG.
pub fn particle_snapshot(
    path: &Path,
    title: &str,
    positions: &[(f64, f64)],
    values: &[f64],
    quantity: &str,
    range: (f64, f64),
) -> Result<(), FigureError> {
    let x_range = padded_range(positions.iter().map(|p| p.0));
    let y_range = padded_range(positions.iter().map(|p| p.1));
    // Keep the aspect ratio of the domain.
    let plot_width = SIZE.0 - 170;
    let aspect = (y_range.end - y_range.start) / (x_range.end - x_range.start);
    let plot_height = ((plot_width as f64 * aspect) as u32 + 90).clamp(200, 1400);
    let (lo, hi) = (range.0, range.1.max(range.0 + 1e-12));
    let draw = |root: &DrawingArea<BitMapBackend, Shift>| -> Result<(), FigureError> {
        let (plot, bar) = root.split_horizontally(plot_width + 20);
        let mut chart = ChartBuilder::on(&plot)
            .caption(title, ("sans-serif", 22))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x_range.clone(), y_range.clone())?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 14))
            .disable_mesh()
            .draw()?;
        let dot = (plot_width as f64 / positions.len().max(1) as f64 * 40.0)
            .sqrt()
            .clamp(1.0, 4.0) as i32;
        chart.draw_series(positions.iter().zip(values).map(|(&p, &v)| {
            let c = ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi);
            Circle::new(p, dot, c.filled())
        }))?;
        colour_bar(&bar, quantity, lo, hi)
    };
    draw_png(path, (SIZE.0, plot_height), draw)
}

/// A snapshot of the particles that carry the flow (fluid and buffers)
/// coloured by |u|/`speed` from 0 to `top`, positions in units of `length`.
pub fn flow_snapshot(
    path: &Path,
    title: &str,
    particles: &sph_core::particles::Particles<2>,
    (length, speed): (f64, f64),
    top: f64,
) -> Result<(), FigureError> {
    use sph_core::particles::ParticleKind;
    let p = particles;
    let shown: Vec<usize> = (0..p.len())
        .filter(|&i| {
            matches!(
                p.kind[i],
                ParticleKind::Fluid | ParticleKind::Inflow | ParticleKind::Outflow
            )
        })
        .collect();
    let positions: Vec<_> = shown
        .iter()
        .map(|&i| (p.position[i].x / length, p.position[i].y / length))
        .collect();
    let magnitude: Vec<_> = shown.iter().map(|&i| p.velocity[i].norm() / speed).collect();
    particle_snapshot(path, title, &positions, &magnitude, "|u|/U", (0.0, top))
}

/// Draws with `draw` on a fresh canvas of `size` and writes the PNG
/// atomically to `path`.
fn draw_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), FigureError>,
) -> Result<(), FigureError> {
    register_font();
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)?;
    }
    let name = path
        .file_name()
        .ok_or("a figure needs a file name")?
        .to_string_lossy();
    let temporary = path.with_file_name(format!(".{name}.partial.png"));
    {
        let root = BitMapBackend::new(&temporary, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    std::fs::rename(&temporary, path)?;
    Ok(())
}

/// A vertical colour bar from `lo` (bottom) to `hi` (top) with five ticks.
fn colour_bar(
    area: &DrawingArea<BitMapBackend, Shift>,
    quantity: &str,
    lo: f64,
    hi: f64,
) -> Result<(), FigureError> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(45)
        .margin_bottom(45)
        .margin_right(70)
        .y_label_area_size(0)
        .right_y_label_area_size(60)
        .caption(quantity, ("sans-serif", 16))
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(5)
        .label_style(("sans-serif", 14))
        .draw()?;
    let bands = 100;
    chart.draw_series((0..bands).map(|k| {
        let a = lo + (hi - lo) * k as f64 / bands as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / bands as f64;
        let c = ViridisRGB::get_color_normalized(0.5 * (a + b), lo, hi);
        Rectangle::new([(0.0, a), (1.0, b)], c.filled())
    }))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_png(path: &Path) -> bool {
        std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n") && b.len() > 2000)
    }

    #[test]
    fn a_chart_and_a_snapshot_render_to_png_without_system_fonts() {
        let dir = std::env::temp_dir().join(format!("sph-figures-{}", std::process::id()));
        let chart = dir.join("chart.png");
        let curve: Vec<_> = (0..50).map(|k| (k as f64, (k as f64 / 8.0).sin())).collect();
        let samples: Vec<_> = (0..10)
            .map(|k| (5.0 * k as f64, (5.0 * k as f64 / 8.0).sin()))
            .collect();
        let axes = Axes {
            title: "sine",
            x: "t",
            y: "sin(t/8)",
            legend: SeriesLabelPosition::UpperRight,
        };
        line_chart(
            &chart,
            axes,
            &[
                Series::line("computed", curve),
                Series::points("reference", samples),
            ],
        )
        .unwrap();
        assert!(is_png(&chart));
        let snapshot = dir.join("snapshot.png");
        let positions: Vec<_> = (0..400).map(|k| ((k % 40) as f64, (k / 40) as f64)).collect();
        let values: Vec<_> = positions.iter().map(|p| p.0 / 40.0).collect();
        particle_snapshot(&snapshot, "lattice", &positions, &values, "|u| (m/s)", (0.0, 1.0)).unwrap();
        assert!(is_png(&snapshot));
        let leftovers = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(leftovers, 2, "no partial file is left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
