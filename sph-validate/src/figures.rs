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

/// A particle snapshot: one dot per particle, coloured by a field on the
/// viridis scale, with a colour bar.
pub struct Snapshot<'a> {
    /// The figure's title.
    pub title: &'a str,
    /// The particles' (x, y).
    pub positions: &'a [(f64, f64)],
    /// The field at each particle.
    pub values: &'a [f64],
    /// The field's name, the colour bar's label.
    pub quantity: &'a str,
    /// The values at the bottom and the top of the colour scale.
    pub range: (f64, f64),
    /// The particle spacing in the units of `positions`.
    pub spacing: f64,
}

/// Writes `snapshot` to `path` as PNG.
///
/// Each dot is drawn with a radius of (spacing + 1 px)/√2, the distance
/// from a lattice cell's centre to its corners (a pixel more for the
/// rounding of the dots' centres to pixels), so that a lattice is drawn
/// without gaps and a gap in the picture is a gap among the particles. The
/// canvas keeps the domain's aspect ratio (a long domain makes a wide
/// picture).
pub fn particle_snapshot(path: &Path, snapshot: &Snapshot) -> Result<(), FigureError> {
    let layout = SnapshotLayout::of(snapshot.positions);
    draw_png(path, layout.canvas, |root| draw_snapshot(root, &layout, snapshot))
}

/// The ranges and canvas of a snapshot.
struct SnapshotLayout {
    x_range: std::ops::Range<f64>,
    y_range: std::ops::Range<f64>,
    /// Width of the particles' part of the canvas (the colour bar beside it).
    plot_width: u32,
    canvas: (u32, u32),
}

impl SnapshotLayout {
    /// Pixels around the plotting area: caption, labels and margins.
    const FRAME: (u32, u32) = (75, 90);
    /// The colour bar's width.
    const BAR: u32 = 150;

    fn of(positions: &[(f64, f64)]) -> Self {
        let x_range = padded_range(positions.iter().map(|p| p.0));
        let y_range = padded_range(positions.iter().map(|p| p.1));
        let aspect = (y_range.end - y_range.start) / (x_range.end - x_range.start);
        // The plotting area is at least 110 px high and at most 1300 px
        // high or 2200 px wide; within those bounds it keeps the aspect.
        let mut inner_width = SIZE.0 - Self::BAR - Self::FRAME.0;
        let mut inner_height = inner_width as f64 * aspect;
        if inner_height < 110.0 {
            inner_width = ((110.0 / aspect) as u32).min(2200);
            inner_height = 110.0;
        }
        let inner_height = (inner_height as u32).min(1300);
        let plot_width = inner_width + Self::FRAME.0;
        Self {
            x_range,
            y_range,
            plot_width,
            canvas: (plot_width + Self::BAR, inner_height + Self::FRAME.1),
        }
    }
}

/// Draws `snapshot` on `root` (see [`particle_snapshot`]).
fn draw_snapshot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &SnapshotLayout,
    snapshot: &Snapshot,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let Snapshot {
        title,
        positions,
        values,
        quantity,
        range,
        spacing,
    } = *snapshot;
    let (lo, hi) = (range.0, range.1.max(range.0 + 1e-12));
    let (plot, bar) = root.split_horizontally(layout.plot_width);
    let mut chart = ChartBuilder::on(&plot)
        .caption(title, ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(layout.x_range.clone(), layout.y_range.clone())?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .disable_mesh()
        .draw()?;
    let (width, height) = chart.plotting_area().dim_in_pixel();
    let pixels_per_unit = (width as f64 / (layout.x_range.end - layout.x_range.start))
        .max(height as f64 / (layout.y_range.end - layout.y_range.start));
    // The dots' centres are rounded to whole pixels: a cell can be a pixel
    // wider than the spacing.
    let dot = ((spacing * pixels_per_unit + 1.0) / std::f64::consts::SQRT_2)
        .ceil()
        .clamp(1.0, 12.0) as i32;
    chart.draw_series(positions.iter().zip(values).map(|(&p, &v)| {
        let c = ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi);
        Circle::new(p, dot, c.filled())
    }))?;
    colour_bar(&bar, quantity, lo, hi)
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
    // The spacing of the particles' median volume m/ρ (2D: V = Δx²).
    let mut volumes: Vec<_> = shown.iter().map(|&i| p.mass[i] / p.density[i]).collect();
    volumes.sort_unstable_by(f64::total_cmp);
    let spacing = volumes.get(volumes.len() / 2).map_or(0.0, |v| v.sqrt() / length);
    particle_snapshot(
        path,
        &Snapshot {
            title,
            positions: &positions,
            values: &magnitude,
            quantity: "|u|/U",
            range: (0.0, top),
            spacing,
        },
    )
}

/// Draws with `draw` on a fresh canvas of `size` and writes the PNG
/// atomically to `path` ([`sph_io::write_atomic`]: no partial file is
/// left, even by a failed write).
///
/// Decision: the canvas is drawn in memory and encoded by the `png` crate,
/// not by plotters' own file backend, which brings in the whole `image`
/// crate (and its JPEG decoder) for the one format written here: 74 of the
/// dependencies' some 500 unit-seconds in a timings build
/// (docs/PERFORMANCE.md, "Compile time").
fn draw_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), FigureError>,
) -> Result<(), FigureError> {
    register_font();
    let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    sph_io::write_atomic(path, &encode_png(size, &rgb)?)?;
    Ok(())
}

/// 8-bit RGB pixels, row by row from the top, encoded as a PNG file.
fn encode_png((width, height): (u32, u32), rgb: &[u8]) -> Result<Vec<u8>, FigureError> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(bytes)
}

/// A vertical colour bar from `lo` (bottom) to `hi` (top) with five ticks.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    quantity: &str,
    lo: f64,
    hi: f64,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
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
        let positions = lattice(40, 10);
        let values: Vec<_> = positions.iter().map(|p| p.0 / 40.0).collect();
        let lattice_snapshot = Snapshot {
            title: "lattice",
            positions: &positions,
            values: &values,
            quantity: "|u| (m/s)",
            range: (0.0, 1.0),
            spacing: 1.0,
        };
        particle_snapshot(&snapshot, &lattice_snapshot).unwrap();
        assert!(is_png(&snapshot));
        let leftovers = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(leftovers, 2, "no partial file is left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// An nx × ny lattice of unit spacing.
    fn lattice(nx: usize, ny: usize) -> Vec<(f64, f64)> {
        (0..nx * ny).map(|k| ((k % nx) as f64, (k / nx) as f64)).collect()
    }

    /// The snapshot of `positions`, all of one value, drawn into memory:
    /// the canvas, its size, and the particles' colour.
    fn snapshot_pixels(positions: &[(f64, f64)]) -> (Vec<u8>, (u32, u32), RGBColor) {
        register_font();
        let layout = SnapshotLayout::of(positions);
        let (w, h) = layout.canvas;
        let mut buffer = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, layout.canvas).into_drawing_area();
            root.fill(&WHITE).unwrap();
            let values = vec![0.5; positions.len()];
            let snapshot = Snapshot {
                title: "",
                positions,
                values: &values,
                quantity: "",
                range: (0.0, 1.0),
                spacing: 1.0,
            };
            draw_snapshot(&root, &layout, &snapshot).unwrap();
            root.present().unwrap();
        }
        let colour = ViridisRGB::get_color_normalized(0.5, 0.0, 1.0);
        (buffer, (layout.plot_width, h), colour)
    }

    #[test]
    fn a_lattice_is_drawn_without_gaps_between_its_dots() {
        // A wide lattice (the steps' shape) and a square one.
        for (nx, ny) in [(280, 20), (40, 40)] {
            let (pixels, (plot_width, height), colour) = snapshot_pixels(&lattice(nx, ny));
            let stride = pixels.len() / height as usize;
            let is_dot = |x: u32, y: u32| {
                let at = y as usize * stride + 3 * x as usize;
                pixels[at..at + 3] == [colour.0, colour.1, colour.2]
            };
            let dots: Vec<_> = (0..height)
                .flat_map(|y| (0..plot_width).map(move |x| (x, y)))
                .filter(|&(x, y)| is_dot(x, y))
                .collect();
            let (x0, x1) = dots
                .iter()
                .fold((u32::MAX, 0), |(a, b), p| (a.min(p.0), b.max(p.0)));
            let (y0, y1) = dots
                .iter()
                .fold((u32::MAX, 0), |(a, b), p| (a.min(p.1), b.max(p.1)));
            // Inside the lattice, a dot's radius in from its drawn edge, every
            // pixel is a particle's.
            let margin = (x1 - x0) / nx as u32 + 1;
            let gaps = (y0 + margin..y1 - margin)
                .flat_map(|y| (x0 + margin..x1 - margin).map(move |x| (x, y)))
                .filter(|&(x, y)| !is_dot(x, y))
                .count();
            assert_eq!(gaps, 0, "{nx} × {ny}: {gaps} background pixels among the dots");
        }
    }

    #[test]
    fn a_long_domain_keeps_its_aspect_ratio() {
        let layout = SnapshotLayout::of(&lattice(280, 20));
        let inner = (
            layout.plot_width - SnapshotLayout::FRAME.0,
            layout.canvas.1 - SnapshotLayout::FRAME.1,
        );
        let drawn = inner.1 as f64 / inner.0 as f64;
        let domain =
            (layout.y_range.end - layout.y_range.start) / (layout.x_range.end - layout.x_range.start);
        assert!(
            (drawn / domain - 1.0).abs() < 0.02,
            "drawn {drawn}, domain {domain}"
        );
    }
}
