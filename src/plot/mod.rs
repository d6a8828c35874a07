//! Pictures for reports: the joint-angle charts of the paper's Figs. 7–10,
//! stability margins, foot paths, a swing from the side, the reach map of a
//! leg, and an animated GIF of a cycle. The only module that uses plotters.
//!
//! Text is drawn with the bundled Liberation Sans (assets/fonts, SIL OFL
//! 1.1) through ab_glyph, so plots render on machines without any fonts.
//! Every chart plots the series of [`series`], which come from the gait
//! table alone. SVG output is deterministic.

pub mod series;
mod sim;

pub use sim::sim_plots;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::export::write::write_atomic;
use crate::reach::WorkspaceMap;
use crate::robot::{LegId, Robot};
use crate::table::GaitTable;

/// Image formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum PlotFormat {
    /// PNG bitmap.
    Png,
    /// SVG vector graphics.
    Svg,
}

impl PlotFormat {
    /// File extension.
    pub fn extension(self) -> &'static str {
        match self {
            PlotFormat::Png => "png",
            PlotFormat::Svg => "svg",
        }
    }
}

/// What to draw and how big.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// Formats of the charts (the animation is always a GIF).
    pub formats: Vec<PlotFormat>,
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// Whether to draw the animated GIF too.
    pub animation: bool,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            formats: vec![PlotFormat::Png, PlotFormat::Svg],
            size: (1000, 700),
            animation: true,
        }
    }
}

/// Why a plot could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed.
    #[error("cannot draw '{path}': {message}")]
    Draw {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Writing failed.
    #[error("cannot write '{path}': {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

static FONTS: Once = Once::new();

/// Registers the bundled font as the sans-serif family (once).
pub fn register_fonts() {
    FONTS.call_once(|| {
        let regular: &'static [u8] =
            include_bytes!("../../assets/fonts/LiberationSans-Regular.ttf");
        let bold: &'static [u8] = include_bytes!("../../assets/fonts/LiberationSans-Bold.ttf");
        // Both files are valid TrueType; a failure would only mean text is
        // missing, which the tests catch.
        let _ = register_font("sans-serif", FontStyle::Normal, regular);
        let _ = register_font("sans-serif", FontStyle::Bold, bold);
    });
}

const JOINT_COLORS: [RGBColor; 3] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 80, 200),
    RGBColor(20, 140, 60),
];
const LEG_COLORS: [RGBColor; 4] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

fn leg_title(leg: LegId) -> &'static str {
    match leg {
        LegId::FrontRight => "front right",
        LegId::FrontLeft => "front left",
        LegId::BackLeft => "back left",
        LegId::BackRight => "back right",
    }
}

type DrawResult = Result<(), String>;

/// One chart that can be drawn on any backend.
trait Chart {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult;
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Padded range of values.
fn range_of(values: impl Iterator<Item = f64>, pad_fraction: f64, min_span: f64) -> (f64, f64) {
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
type Chart2d<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A titled chart over `x` × `y` with its mesh and axis titles drawn: the
/// layout every report chart shares.
fn cartesian<'a, DB: DrawingBackend>(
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
fn legend<'a, DB: DrawingBackend + 'a>(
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

/// The joint-angle chart of one leg (the paper's Figs. 7–10).
struct JointChart<'a> {
    table: &'a GaitTable,
    leg: LegId,
    title: String,
}

impl Chart for JointChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let series = series::joint_angles_deg(self.table, self.leg);
        let n = self.table.frames.len() as f64;
        let (lo, hi) = range_of(series.iter().flatten().map(|p| p.1), 0.12, 10.0);
        let mut chart = cartesian(
            area,
            &self.title,
            (-0.5, n - 0.5),
            (lo, hi),
            ("walking sequence step (frame)", "joint angle (deg)"),
        )?;
        // Phase marks: a band per swing (in the swinging leg's colour) and
        // per push, labelled along the top.
        let spans = series::phase_spans(self.table);
        chart
            .draw_series(spans.iter().filter(|s| s.kind != "sway").map(|s| {
                let color = match s.leg {
                    Some(l) => LEG_COLORS[l.index()].mix(0.13),
                    None => BLACK.mix(0.07),
                };
                Rectangle::new(
                    [(s.first as f64 - 0.5, lo), (s.last as f64 + 0.5, hi)],
                    color.filled(),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(spans.iter().filter(|s| s.kind != "sway").map(|s| {
                let label = match s.leg {
                    Some(l) => format!("Leg{}", l.number()),
                    None => "push".to_string(),
                };
                Text::new(
                    label,
                    (s.first as f64, hi - (hi - lo) * 0.02),
                    ("sans-serif", 13).into_font(),
                )
            }))
            .map_err(err)?;
        for (j, points) in series.iter().enumerate() {
            let color = JOINT_COLORS[j];
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(self.leg.joint_name(j + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight, 15)?;
        Ok(())
    }
}

/// The four joint charts in a 2×2 figure, laid out as the legs stand
/// (front legs on top, left legs on the left).
struct JointGrid<'a> {
    table: &'a GaitTable,
}

impl Chart for JointGrid<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (title, body) = area.split_vertically(40);
        title
            .titled(
                &format!(
                    "Gait '{}': joint angles over the walking sequence",
                    self.table.gait_name
                ),
                ("sans-serif", 22).into_font().style(FontStyle::Bold),
            )
            .map_err(err)?;
        let cells = body.split_evenly((2, 2));
        let order = [
            LegId::FrontLeft,
            LegId::FrontRight,
            LegId::BackLeft,
            LegId::BackRight,
        ];
        for (cell, leg) in cells.iter().zip(order) {
            JointChart {
                table: self.table,
                leg,
                title: format!("{leg} {}", leg_title(leg)),
            }
            .draw(cell)?;
        }
        Ok(())
    }
}

/// Stability margin per frame with the required minimum.
struct MarginChart<'a> {
    table: &'a GaitTable,
}

impl Chart for MarginChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let points = series::margin_mm(self.table);
        let required = self.table.required_margin_mm;
        let n = self.table.frames.len() as f64;
        let (lo, hi) = range_of(
            points.iter().map(|p| p.1).chain([0.0, required]),
            0.08,
            10.0,
        );
        let mut chart = cartesian(
            area,
            &format!(
                "Gait '{}': static stability margin per frame",
                self.table.gait_name
            ),
            (-0.5, n - 0.5),
            (lo, hi),
            ("walking sequence step (frame)", "stability margin (mm)"),
        )?;
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                BLUE.stroke_width(2),
            ))
            .map_err(err)?
            .label("margin")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLUE.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                vec![(-0.5, required), (n - 0.5, required)],
                RED.stroke_width(2),
            ))
            .map_err(err)?
            .label(format!("required minimum {required:.1} mm"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], RED.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                vec![(-0.5, 0.0), (n - 0.5, 0.0)],
                BLACK.mix(0.6),
            ))
            .map_err(err)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight, 15)?;
        Ok(())
    }
}

/// Ranges with equal scale on both axes for an area of `size` pixels.
fn equal_aspect(x: (f64, f64), y: (f64, f64), size: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(size.0.max(1)), f64::from(size.1.max(1)));
    let (sx, sy) = (x.1 - x.0, y.1 - y.0);
    let scale = (sx / w).max(sy / h);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    (
        (cx - 0.5 * scale * w, cx + 0.5 * scale * w),
        (cy - 0.5 * scale * h, cy + 0.5 * scale * h),
    )
}

/// Foot paths from above with each leg's reach segment and the part used.
struct FeetTopChart<'a> {
    robot: &'a Robot,
    table: &'a GaitTable,
}

impl Chart for FeetTopChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let paths = series::foot_paths_top(self.table);
        let xs = paths.iter().flatten().map(|p| p.0).chain(
            self.table
                .reach
                .iter()
                .flat_map(|r| [r.segment_start_mm.x, r.segment_end_mm.x]),
        );
        let ys = paths.iter().flatten().map(|p| p.1).chain(
            self.table
                .reach
                .iter()
                .flat_map(|r| [r.segment_start_mm.y, r.segment_end_mm.y]),
        );
        let (x, y) = equal_aspect(
            range_of(xs, 0.08, 50.0),
            range_of(ys, 0.08, 50.0),
            (
                area.dim_in_pixel().0.saturating_sub(80),
                area.dim_in_pixel().1.saturating_sub(100),
            ),
        );
        let mut chart = cartesian(
            area,
            &format!(
                "Gait '{}': feet from above (body frame)",
                self.table.gait_name
            ),
            (x.0, x.1),
            (y.0, y.1),
            ("x forward (mm)", "y left (mm)"),
        )?;
        let b = &self.robot.body;
        let (hl, hw) = (b.length_mm / 2.0, b.width_mm / 2.0);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw), (-hl, -hw)],
                BLACK.stroke_width(2),
            )))
            .map_err(err)?
            .label("body")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2)));
        for (k, r) in self.table.reach.iter().enumerate() {
            let color = LEG_COLORS[k];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![
                        (r.segment_start_mm.x, r.segment_start_mm.y),
                        (r.segment_end_mm.x, r.segment_end_mm.y),
                    ],
                    BLACK.mix(0.35).stroke_width(1),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![
                        (r.used_start_mm.x, r.used_start_mm.y),
                        (r.used_end_mm.x, r.used_end_mm.y),
                    ],
                    color.mix(0.35).stroke_width(9),
                )))
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    paths[k].iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(format!("{} foot path (band: part in use)", r.leg))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
            let hip = self.robot.legs[k].body_from_leg_point(&nalgebra::Point3::origin());
            chart
                .draw_series(std::iter::once(Circle::new(
                    (hip.x, hip.y),
                    4,
                    color.filled(),
                )))
                .map_err(err)?;
        }
        let com = self.robot.body.com_body_mm;
        chart
            .draw_series(std::iter::once(Cross::new(
                (com.x, com.y),
                7,
                BLACK.stroke_width(2),
            )))
            .map_err(err)?
            .label("centre of mass")
            .legend(|(x, y)| Cross::new((x + 12, y), 5, BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::LowerMiddle, 13)?;
        Ok(())
    }
}

/// One swing from the side: lift, carry, place.
struct SwingSideChart<'a> {
    table: &'a GaitTable,
}

impl Chart for SwingSideChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (leg, points) = series::swing_side(self.table);
        let (x, y) = (
            range_of(points.iter().map(|p| p.0), 0.08, 20.0),
            range_of(points.iter().map(|p| p.1).chain([0.0]), 0.15, 20.0),
        );
        let mut chart = cartesian(
            area,
            &format!(
                "Gait '{}': swing of {leg} seen from the side",
                self.table.gait_name
            ),
            (x.0, x.1),
            (y.0, y.1),
            (
                "foot travel along the walking direction (mm, world)",
                "foot height above the ground (mm)",
            ),
        )?;
        chart
            .draw_series(LineSeries::new(
                vec![(x.0, 0.0), (x.1, 0.0)],
                BLACK.mix(0.5),
            ))
            .map_err(err)?;
        let color = LEG_COLORS[leg.index()];
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(err)?
            .label("foot path: lift, carry, place")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
            });
        chart
            .draw_series(points.iter().map(|p| Circle::new(*p, 4, color.filled())))
            .map_err(err)?
            .label("one frame")
            .legend(move |(x, y)| Circle::new((x + 12, y), 4, color.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
        Ok(())
    }
}

/// The reach map of a leg.
struct WorkspaceChart<'a> {
    map: &'a WorkspaceMap,
}

impl Chart for WorkspaceChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let m = self.map;
        let (fx, fz) = m.femur_joint;
        let xs =
            m.points
                .iter()
                .map(|p| p.0)
                .chain([0.0, fx + m.max_reach_mm, fx - m.max_reach_mm]);
        let zs = m
            .points
            .iter()
            .map(|p| p.1)
            .chain([fz + m.max_reach_mm, fz - m.max_reach_mm]);
        let (x, y) = equal_aspect(
            range_of(xs, 0.05, 50.0),
            range_of(zs, 0.05, 50.0),
            (
                area.dim_in_pixel().0.saturating_sub(80),
                area.dim_in_pixel().1.saturating_sub(100),
            ),
        );
        let mut chart = cartesian(
            area,
            &format!("{}: reachable region in its vertical plane", m.leg),
            (x.0, x.1),
            (y.0, y.1),
            (
                "r: out along the coxa from its axis (mm)",
                "z: up, leg frame (mm)",
            ),
        )?;
        chart
            .draw_series(
                m.points
                    .iter()
                    .map(|p| Circle::new(*p, 1, BLUE.mix(0.25).filled())),
            )
            .map_err(err)?
            .label("reachable inside the joint limits")
            .legend(|(x, y)| Circle::new((x + 12, y), 4, BLUE.mix(0.4).filled()));
        let circle = |r: f64| -> Vec<(f64, f64)> {
            (0..=180)
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 180.0;
                    (fx + r * a.cos(), fz + r * a.sin())
                })
                .collect()
        };
        chart
            .draw_series(LineSeries::new(circle(m.max_reach_mm), BLACK.mix(0.5)))
            .map_err(err)?
            .label(format!(
                "L2 + L3 = {:.0} mm and |L2 - L3| = {:.0} mm",
                m.max_reach_mm, m.min_reach_mm
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.mix(0.5)));
        chart
            .draw_series(LineSeries::new(circle(m.min_reach_mm), BLACK.mix(0.5)))
            .map_err(err)?;
        let limit_colors = [RED, MAGENTA, GREEN, RGBColor(230, 140, 0)];
        for ((label, points), color) in m.limit_curves.iter().zip(limit_colors) {
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(format!("limit {label}"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
        }
        chart
            .draw_series(std::iter::once(Circle::new((fx, fz), 5, BLACK.filled())))
            .map_err(err)?
            .label("femur joint")
            .legend(|(x, y)| Circle::new((x + 12, y), 4, BLACK.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        Ok(())
    }
}

/// Draws `chart` into every requested format at `stem.{ext}`; returns the
/// files written.
fn save(chart: &impl Chart, stem: &Path, opts: &PlotOptions) -> Result<Vec<PathBuf>, PlotError> {
    register_fonts();
    let mut written = Vec::new();
    for &format in &opts.formats {
        let path = stem.with_extension(format.extension());
        let draw_err = |message: String| PlotError::Draw {
            path: path.clone(),
            message,
        };
        match format {
            PlotFormat::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, opts.size).into_drawing_area();
                    root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                    chart.draw(&root).map_err(draw_err)?;
                    root.present().map_err(|e| draw_err(e.to_string()))?;
                }
                write_atomic(&path, svg.as_bytes()).map_err(|source| PlotError::Write {
                    path: path.clone(),
                    source,
                })?;
            }
            PlotFormat::Png => {
                // Drawn into a temporary .png beside the target, renamed
                // into place when complete.
                let tmp = temp_beside(&path, ".png")?;
                {
                    let root = BitMapBackend::new(tmp.path(), opts.size).into_drawing_area();
                    root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                    chart.draw(&root).map_err(draw_err)?;
                    root.present().map_err(|e| draw_err(e.to_string()))?;
                }
                persist(tmp, &path)?;
            }
        }
        written.push(path);
    }
    Ok(written)
}

/// A temporary file in the target's folder.
fn temp_beside(path: &Path, suffix: &str) -> Result<tempfile::NamedTempFile, PlotError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    tempfile::Builder::new()
        .prefix(".spider-kit-")
        .suffix(suffix)
        .tempfile_in(&dir)
        .map_err(|source| PlotError::Write {
            path: path.to_path_buf(),
            source,
        })
}

/// Renames a finished temporary file into place (readable by all).
fn persist(tmp: tempfile::NamedTempFile, path: &Path) -> Result<(), PlotError> {
    let write_err = |source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    };
    crate::export::write::readable_by_all(tmp.as_file()).map_err(write_err)?;
    tmp.persist(path).map_err(|e| write_err(e.error))?;
    Ok(())
}

/// Every chart of one gait into `dir` (and the GIF when asked):
/// `{gait}-leg{i}` (i = 1..4), `{gait}-joints` (2×2), `{gait}-margin`,
/// `{gait}-feet-top`, `{gait}-swing-side`, `{gait}.gif`.
pub fn gait_plots(
    robot: &Robot,
    table: &GaitTable,
    dir: &Path,
    opts: &PlotOptions,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let name = &table.gait_name;
    let mut files = Vec::new();
    for leg in LegId::ALL {
        let chart = JointChart {
            table,
            leg,
            title: format!(
                "Changes in angles of respective joint with respect to sequence of walking for {} leg ({}, gait '{}')",
                leg_title(leg),
                leg.short_name(),
                name
            ),
        };
        files.extend(save(
            &chart,
            &dir.join(format!("{name}-leg{}", leg.number())),
            opts,
        )?);
    }
    files.extend(save(
        &JointGrid { table },
        &dir.join(format!("{name}-joints")),
        opts,
    )?);
    files.extend(save(
        &MarginChart { table },
        &dir.join(format!("{name}-margin")),
        opts,
    )?);
    files.extend(save(
        &FeetTopChart { robot, table },
        &dir.join(format!("{name}-feet-top")),
        opts,
    )?);
    files.extend(save(
        &SwingSideChart { table },
        &dir.join(format!("{name}-swing-side")),
        opts,
    )?);
    if opts.animation {
        let path = dir.join(format!("{name}.gif"));
        gait_animation(robot, table, &path, animation_size(opts.size))?;
        files.push(path);
    }
    Ok(files)
}

/// The animation is drawn at most 900 pixels wide, twice as wide as high,
/// to keep the GIF small.
pub fn animation_size((w, _): (u32, u32)) -> (u32, u32) {
    let w = w.min(900);
    (w, w / 2)
}

/// The reach map of one leg into `path` (`.png` or `.svg` by extension).
pub fn workspace_plot(map: &WorkspaceMap, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    let format = match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => PlotFormat::Svg,
        _ => PlotFormat::Png,
    };
    let stem = path.with_extension("");
    let opts = PlotOptions {
        formats: vec![format],
        size,
        animation: false,
    };
    let written = save(&WorkspaceChart { map }, &stem, &opts)?;
    // `save` names the file stem.ext; keep the exact name asked for.
    if let Some(first) = written.first() {
        if first != path {
            std::fs::rename(first, path).map_err(|source| PlotError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        }
    }
    Ok(())
}

/// An animated GIF of the cycle, one GIF frame per table frame: the robot
/// from above (body frame: legs, support polygon, CoM projection) and from
/// the side.
///
/// Frames are drawn into RGB buffers and mapped onto a fixed palette (a
/// 6×6×6 colour cube and 40 greys) instead of a per-frame quantiser: fast,
/// deterministic, and plenty for line drawings.
pub fn gait_animation(
    robot: &Robot,
    table: &GaitTable,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    register_fonts();
    let draw_err = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let (w, h) = size;
    let (w16, h16) = (
        u16::try_from(w).map_err(|_| draw_err("width above 65535".into()))?,
        u16::try_from(h).map_err(|_| draw_err("height above 65535".into()))?,
    );
    let palette = gif_palette();
    let mut bytes = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut bytes, w16, h16, &palette)
            .map_err(err)
            .map_err(draw_err)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(err)
            .map_err(draw_err)?;
        let delay_cs = (table.frame_period_ms / 10.0).round().clamp(2.0, 65535.0) as u16;
        // Fixed axes for the whole cycle.
        let all = table
            .frames
            .iter()
            .flat_map(|f| f.skeleton_body_mm.iter().flatten().flatten());
        let xs: Vec<f64> = all.clone().map(|p| p.x).collect();
        let ys: Vec<f64> = all.clone().map(|p| p.y).collect();
        let zs: Vec<f64> = all.map(|p| p.z).collect();
        let d = nalgebra::Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
        let mut rgb = vec![255u8; (w as usize) * (h as usize) * 3];
        for f in &table.frames {
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                draw_animation_frame(robot, table, f, &root, (&xs, &ys, &zs), &d)
                    .map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.to_string()))?;
            }
            let frame = gif::Frame {
                width: w16,
                height: h16,
                delay: delay_cs,
                buffer: std::borrow::Cow::Owned(rgb.chunks_exact(3).map(palette_index).collect()),
                ..gif::Frame::default()
            };
            encoder.write_frame(&frame).map_err(err).map_err(draw_err)?;
        }
    }
    write_atomic(path, &bytes).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// 216 colours of a 6×6×6 cube, then 40 greys: 256 RGB triples.
fn gif_palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend_from_slice(&[r * 51, g * 51, b * 51]);
            }
        }
    }
    for k in 0..40u32 {
        let v = (k * 255 / 39) as u8;
        p.extend_from_slice(&[v, v, v]);
    }
    p
}

/// The palette entry for one RGB pixel: a grey when the channels agree,
/// else the nearest cube colour.
fn palette_index(px: &[u8]) -> u8 {
    let (r, g, b) = (px[0], px[1], px[2]);
    if r.abs_diff(g) < 8 && g.abs_diff(b) < 8 && r.abs_diff(b) < 8 {
        let v = (u32::from(r) + u32::from(g) + u32::from(b)) / 3;
        return 216 + ((v * 39 + 127) / 255) as u8;
    }
    let q = |c: u8| (u32::from(c) + 25) / 51;
    (q(r) * 36 + q(g) * 6 + q(b)) as u8
}

fn draw_animation_frame<DB: DrawingBackend>(
    robot: &Robot,
    table: &GaitTable,
    f: &crate::table::Frame,
    root: &DrawingArea<DB, Shift>,
    (xs, ys, zs): (&[f64], &[f64], &[f64]),
    d: &nalgebra::Vector3<f64>,
) -> DrawResult {
    let (title, body) = root.split_vertically(36);
    let leg = f.swing_leg.map(|l| format!(" of {l}")).unwrap_or_default();
    title
        .titled(
            &format!(
                "{}: frame {}/{}  {}{}  margin {:.1} mm",
                table.gait_name,
                f.index,
                table.frames.len(),
                f.phase.name(),
                leg,
                f.stability_margin_mm
            ),
            ("sans-serif", 20).into_font().style(FontStyle::Bold),
        )
        .map_err(err)?;
    let (top, side) = body.split_horizontally(body.dim_in_pixel().0 * 11 / 20);
    // From above, body frame.
    let (x, y) = equal_aspect(
        range_of(xs.iter().copied(), 0.06, 50.0),
        range_of(ys.iter().copied(), 0.06, 50.0),
        (
            top.dim_in_pixel().0.saturating_sub(70),
            top.dim_in_pixel().1.saturating_sub(60),
        ),
    );
    let mut chart = ChartBuilder::on(&top)
        .caption("from above (body frame)", ("sans-serif", 15))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 11))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let b = &robot.body;
    let (hl, hw) = (b.length_mm / 2.0, b.width_mm / 2.0);
    chart
        .draw_series(std::iter::once(Polygon::new(
            vec![(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)],
            BLACK.mix(0.08).filled(),
        )))
        .map_err(err)?;
    let support: Vec<(f64, f64)> = {
        let pts: Vec<nalgebra::Point2<f64>> = (0..4)
            .filter(|&i| f.stance[i])
            .map(|i| f.feet_body_mm[i].xy())
            .collect();
        crate::gait::stability::support_polygon(&pts)
            .iter()
            .map(|p| (p.x, p.y))
            .collect()
    };
    if support.len() >= 3 {
        chart
            .draw_series(std::iter::once(Polygon::new(
                support.clone(),
                GREEN.mix(0.18).filled(),
            )))
            .map_err(err)?;
        let mut ring = support.clone();
        ring.push(support[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                ring,
                GREEN.stroke_width(2),
            )))
            .map_err(err)?;
    }
    for (i, skeleton) in f.skeleton_body_mm.iter().enumerate() {
        let Some(s) = skeleton else { continue };
        let color = LEG_COLORS[i];
        chart
            .draw_series(std::iter::once(PathElement::new(
                s.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(),
                color.stroke_width(3),
            )))
            .map_err(err)?;
        let foot = (s[3].x, s[3].y);
        let style = if f.stance[i] {
            color.filled()
        } else {
            color.stroke_width(2)
        };
        chart
            .draw_series(std::iter::once(Circle::new(foot, 6, style)))
            .map_err(err)?;
    }
    let com = robot.body.com_body_mm;
    chart
        .draw_series(std::iter::once(Cross::new(
            (com.x, com.y),
            7,
            BLACK.stroke_width(2),
        )))
        .map_err(err)?;
    // From the side: along the walking direction against height.
    let along = |p: &nalgebra::Point3<f64>| p.coords.dot(d);
    let all_along: Vec<f64> = table
        .frames
        .iter()
        .flat_map(|fr| fr.skeleton_body_mm.iter().flatten().flatten().map(along))
        .collect();
    let (sx, sz) = equal_aspect(
        range_of(all_along.iter().copied(), 0.06, 50.0),
        range_of(zs.iter().copied().chain([0.0]), 0.15, 50.0),
        (
            side.dim_in_pixel().0.saturating_sub(70),
            side.dim_in_pixel().1.saturating_sub(60),
        ),
    );
    let mut chart = ChartBuilder::on(&side)
        .caption(
            "from the side (along the walking direction)",
            ("sans-serif", 15),
        )
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(sx.0..sx.1, sz.0..sz.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 11))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let ground = table.stance_height_mm;
    chart
        .draw_series(LineSeries::new(
            vec![(sx.0, ground), (sx.1, ground)],
            BLACK.mix(0.6),
        ))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(-hl, 0.0), (hl, 0.0)],
            BLACK.stroke_width(5),
        )))
        .map_err(err)?;
    for (i, skeleton) in f.skeleton_body_mm.iter().enumerate() {
        let Some(s) = skeleton else { continue };
        chart
            .draw_series(std::iter::once(PathElement::new(
                s.iter().map(|p| (along(p), p.z)).collect::<Vec<_>>(),
                LEG_COLORS[i].stroke_width(3),
            )))
            .map_err(err)?;
    }
    Ok(())
}
