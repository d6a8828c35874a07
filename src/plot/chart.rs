//! The plumbing every chart shares: the [`Chart`] trait, colours, ranges,
//! the titled cartesian layout, the legend strip, and saving a chart as PNG
//! or SVG atomically.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::{PlotError, PlotFormat, PlotOptions, register_fonts};
use crate::io::{AtomicFile, Durability};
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

/// The sans-serif font of `size` pixels (bold when asked), shrunk until
/// `text` fits the width of `area` with 8 pixels to spare (not below 9
/// pixels).
pub(super) fn fitted_font<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: u32,
    bold: bool,
) -> FontDesc<'static> {
    let room = area.dim_in_pixel().0.saturating_sub(8);
    // The face itself must be the bold one (FontDesc::style keeps the
    // face it was made with, and so would measure the regular one).
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    let font = |px: u32| FontDesc::new(FontFamily::SansSerif, f64::from(px), style);
    let mut px = size.max(9);
    while px > 9 {
        match area.estimate_text_size(text, &font(px).into()) {
            Ok((w, _)) if w <= room => break,
            _ => px -= 1,
        }
    }
    font(px)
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
        .caption(title, fitted_font(area, title, 22, true))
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
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(err)?;
    Ok(chart)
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

/// `chart` drawn as an SVG document of `size` pixels, in memory.
pub(super) fn svg_string(chart: &impl Chart, size: (u32, u32)) -> Result<String, String> {
    register_fonts();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        chart.draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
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
    let bytes = match format {
        PlotFormat::Svg => svg_string(chart, size).map_err(draw_err)?.into_bytes(),
        PlotFormat::Png => png_bytes(chart, size).map_err(draw_err)?,
    };
    write_plot(path, &bytes).map_err(write_err)
}

/// Writes a picture's bytes atomically. Pictures are easy to draw again:
/// renamed into place, not synced to disk first.
pub(super) fn write_plot(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit(Durability::Unsynced)
}

/// `chart` drawn on white, `size` pixels, as PNG bytes: 8-bit RGB, the
/// Paeth filter and the encoder's fast compression (a 1000×700 chart in
/// about 2 ms and 60–180 KB; the default level takes ten times as long
/// for files half the size).
pub(super) fn png_bytes(chart: &impl Chart, (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
    let mut rgb = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = super::text::TextBitMap::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        chart.draw(&root)?;
        root.present().map_err(err)?;
    }
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::FilterType::Paeth);
    let mut writer = encoder.write_header().map_err(err)?;
    writer.write_image_data(&rgb).map_err(err)?;
    writer.finish().map_err(err)?;
    Ok(out)
}

/// What a legend entry shows beside its label.
#[derive(Debug, Clone, Copy)]
pub(super) enum Swatch {
    /// A line of this colour and width.
    Line(RGBColor, u32),
    /// A dashed line.
    Dashed(RGBColor, u32),
    /// A dot, filled or a ring.
    Dot(RGBColor, bool),
    /// A filled box (a band or an area).
    Area(RGBAColor),
    /// A cross.
    Cross(RGBColor),
    /// An up and a down triangle.
    Triangles(RGBColor),
}

/// One legend entry.
#[derive(Debug, Clone)]
pub(super) struct Key {
    pub(super) label: String,
    pub(super) swatch: Swatch,
}

impl Key {
    pub(super) fn new(label: impl Into<String>, swatch: Swatch) -> Key {
        Key {
            label: label.into(),
            swatch,
        }
    }
}

/// Pixels per legend row, and the swatch's width.
const KEY_ROW_PX: u32 = 18;
const SWATCH_PX: i32 = 22;

/// Splits `area` into the chart (returned) and a legend strip along its
/// bottom edge, where `keys` are drawn in as many rows as they need: a
/// legend outside the plot, so it never covers the data.
pub(super) fn legend_below<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    keys: &[Key],
    font_px: u32,
) -> Result<DrawingArea<DB, Shift>, String> {
    if keys.is_empty() {
        return Ok(area.clone());
    }
    let (w, h) = area.dim_in_pixel();
    let font: TextStyle = ("sans-serif", font_px).into_font().into();
    let gap = 16;
    let widths: Vec<u32> = keys
        .iter()
        .map(|k| {
            area.estimate_text_size(&k.label, &font)
                .map_or(8 * k.label.len() as u32, |s| s.0)
                + SWATCH_PX as u32
                + 6
        })
        .collect();
    // Greedy rows inside the width, 12 pixels from each side.
    let room = w.saturating_sub(24).max(1);
    let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
    let mut used = 0;
    for (i, &kw) in widths.iter().enumerate() {
        let row = rows.last_mut().expect("one row");
        if !row.is_empty() && used + gap + kw > room {
            rows.push(vec![i]);
            used = kw;
        } else {
            used += if row.is_empty() { kw } else { gap + kw };
            row.push(i);
        }
    }
    let strip = KEY_ROW_PX * rows.len() as u32 + 6;
    let (chart, bottom) = area.split_vertically(h.saturating_sub(strip));
    for (r, row) in rows.iter().enumerate() {
        let total: u32 = row.iter().map(|&i| widths[i]).sum::<u32>() + gap * (row.len() as u32 - 1);
        let mut x = (w.saturating_sub(total) / 2) as i32;
        let y = (3 + KEY_ROW_PX * r as u32 + KEY_ROW_PX / 2) as i32;
        for &i in row {
            draw_swatch(&bottom, keys[i].swatch, (x, y))?;
            bottom
                .draw(&Text::new(
                    keys[i].label.clone(),
                    (x + SWATCH_PX + 6, y - (font_px as i32) / 2),
                    font.clone(),
                ))
                .map_err(err)?;
            x += (widths[i] + gap) as i32;
        }
    }
    Ok(chart)
}

/// One swatch with its left end at `(x, y)` (pixels, centre line).
fn draw_swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    swatch: Swatch,
    (x, y): (i32, i32),
) -> DrawResult {
    let mid = (x + SWATCH_PX / 2, y);
    match swatch {
        Swatch::Line(c, width) => area
            .draw(&PathElement::new(
                vec![(x, y), (x + SWATCH_PX, y)],
                c.stroke_width(width),
            ))
            .map_err(err),
        Swatch::Dashed(c, width) => {
            for k in 0..3 {
                let x0 = x + k * 8;
                area.draw(&PathElement::new(
                    vec![(x0, y), (x0 + 5, y)],
                    c.stroke_width(width),
                ))
                .map_err(err)?;
            }
            Ok(())
        }
        Swatch::Dot(c, filled) => {
            let style = if filled {
                c.filled()
            } else {
                c.stroke_width(2)
            };
            area.draw(&Circle::new(mid, 5, style)).map_err(err)
        }
        Swatch::Area(c) => area
            .draw(&Rectangle::new(
                [(x, y - 6), (x + SWATCH_PX, y + 6)],
                c.filled(),
            ))
            .map_err(err),
        Swatch::Cross(c) => area
            .draw(&Cross::new(mid, 5, c.stroke_width(2)))
            .map_err(err),
        Swatch::Triangles(c) => {
            area.draw(&Polygon::new(
                vec![(x + 1, y + 4), (x + 9, y + 4), (x + 5, y - 4)],
                c.filled(),
            ))
            .map_err(err)?;
            area.draw(&Polygon::new(
                vec![(x + 13, y - 4), (x + 21, y - 4), (x + 17, y + 4)],
                c.filled(),
            ))
            .map_err(err)
        }
    }
}

/// Tick labels: whole numbers without a fraction ("20", not "20.0"),
/// others with one decimal.
pub(super) fn tick_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{:.0}", v.round() + 0.0)
    } else {
        format!("{v:.1}")
    }
}

/// A chart with a red band along its top saying that its gait fails its
/// checks, when it does: a picture of a failing gait never goes out
/// without a word.
pub(super) struct Marked<'a, C> {
    pub(super) chart: &'a C,
    /// What fails, in one line; `None` for a gait that passes.
    pub(super) failure: Option<&'a str>,
}

impl<C: Chart> Chart for Marked<'_, C> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let Some(text) = self.failure else {
            return self.chart.draw(area);
        };
        let (band, rest) = area.split_vertically(24);
        failure_band(&band, text)?;
        self.chart.draw(&rest)
    }
}

/// `area` filled red with `text` (a failing gait's line) in white on it.
pub(super) fn failure_band<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
) -> DrawResult {
    area.fill(&RGBColor(190, 20, 20)).map_err(err)?;
    let font = fitted_font(area, text, 14, true).color(&WHITE);
    area.titled(text, font).map_err(err)?;
    Ok(())
}
