//! The plumbing every chart shares: the [`Chart`] trait, colours, ranges,
//! the titled cartesian layout, the legend box, and saving a chart as PNG
//! or SVG atomically.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::{PlotError, PlotFormat, PlotOptions, register_fonts};
use crate::io::{AtomicFile, Durability, write_atomic};
use crate::robot::LegId;

pub(super) const JOINT_COLORS: [RGBColor; 3] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 80, 200),
    RGBColor(20, 140, 60),
];
pub(super) const LEG_COLORS: [RGBColor; 4] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

pub(super) fn leg_title(leg: LegId) -> &'static str {
    match leg {
        LegId::FrontRight => "front right",
        LegId::FrontLeft => "front left",
        LegId::BackLeft => "back left",
        LegId::BackRight => "back right",
    }
}

pub(super) type DrawResult = Result<(), String>;

/// One chart that can be drawn on any backend.
pub(super) trait Chart {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult;
}

pub(super) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Padded range of values.
pub(super) fn range_of(
    values: impl Iterator<Item = f64>,
    pad_fraction: f64,
    min_span: f64,
) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(min_span);
    let mid = 0.5 * (lo + hi);
    (
        mid - span * (0.5 + pad_fraction),
        mid + span * (0.5 + pad_fraction),
    )
}

/// The chart type of every report chart.
pub(super) type Chart2d<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A titled chart over `x` × `y` with its mesh and axis titles drawn: the
/// layout every report chart shares.
pub(super) fn cartesian<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart2d<'a, DB>, String> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22).into_font().style(FontStyle::Bold))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// The legend box, in the same style on every chart.
pub(super) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart2d<'a, DB>,
    at: SeriesLabelPosition,
    font_size: u32,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(at)
        .label_font(("sans-serif", font_size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .draw()
        .map_err(err)
}

/// Ranges with equal scale on both axes for an area of `size` pixels.
pub(super) fn equal_aspect(
    x: (f64, f64),
    y: (f64, f64),
    size: (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(size.0.max(1)), f64::from(size.1.max(1)));
    let (sx, sy) = (x.1 - x.0, y.1 - y.0);
    let scale = (sx / w).max(sy / h);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    (
        (cx - 0.5 * scale * w, cx + 0.5 * scale * w),
        (cy - 0.5 * scale * h, cy + 0.5 * scale * h),
    )
}

/// Draws `chart` into every requested format at `stem.{ext}`; returns the
/// files written.
pub(super) fn save(
    chart: &impl Chart,
    stem: &Path,
    opts: &PlotOptions,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    for &format in &opts.formats {
        let path = stem.with_extension(format.extension());
        save_as(chart, &path, format, opts.size)?;
        written.push(path);
    }
    Ok(written)
}

/// Draws `chart` into `path` in `format`, `size` pixels, atomically.
pub(super) fn save_as(
    chart: &impl Chart,
    path: &Path,
    format: PlotFormat,
    size: (u32, u32),
) -> Result<(), PlotError> {
    register_fonts();
    let draw_err = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let write_err = |source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    };
    match format {
        PlotFormat::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                chart.draw(&root).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.to_string()))?;
            }
            write_atomic(path, svg.as_bytes()).map_err(write_err)
        }
        PlotFormat::Png => {
            // plotters writes the PNG by path, choosing the encoder by the
            // extension: draw into a temporary .png beside the target.
            let tmp = AtomicFile::create_with_suffix(path, ".png").map_err(write_err)?;
            if tmp.is_in_place() {
                // The PNG encoder writes by path and names the format by the
                // extension: it cannot stream into a device or a FIFO.
                return Err(write_err(std::io::Error::other(
                    "a PNG can only be written into a regular file (SVG can go anywhere)",
                )));
            }
            {
                let root = BitMapBackend::new(tmp.temp_path(), size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                chart.draw(&root).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.to_string()))?;
            }
            tmp.commit(Durability::Unsynced).map_err(write_err)
        }
    }
}
