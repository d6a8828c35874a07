//! Pictures for reports: the joint-angle charts of the paper's Figs. 7–10,
//! stability margins, foot paths, a swing from the side, the reach map of a
//! leg, and an animated GIF of a cycle. The only module that uses plotters.
//!
//! Text is drawn with the bundled Liberation Sans (assets/fonts, SIL OFL
//! 1.1) through ab_glyph, so plots render on machines without any fonts.
//! Every chart plots the series of [`series`], which come from the gait
//! table alone. SVG output is deterministic.

//!
//! One file per kind of picture: [`joints`] (Figs. 7–10 and the 2×2
//! figure), [`margin`], [`feet`] (from above), [`swing`] (from the side),
//! [`animation`] (the GIF), [`workspace`] (a leg's reach map), [`sim`] (a
//! simulated run); `chart` holds what they share.

mod chart;
mod text;

pub mod animation;
pub mod feet;
pub mod inline;
pub mod joints;
pub mod margin;
#[cfg(feature = "physics")]
pub mod physics;
pub mod series;
pub mod sim;
pub mod swing;
pub mod workspace;

pub use animation::{animation_size, animation_still, gait_animation};
pub use sim::sim_plots;
pub use workspace::workspace_plot;

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::style::{FontStyle, register_font};

use crate::gait::CheckReport;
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

impl PlotOptions {
    /// PNG and SVG charts of `size` pixels, no animation.
    pub fn charts(size: (u32, u32)) -> PlotOptions {
        PlotOptions {
            formats: vec![PlotFormat::Png, PlotFormat::Svg],
            size,
            animation: false,
        }
    }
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

/// The red band's line for a gait that fails its checks, `None` when it
/// passes.
fn failure_line(report: &CheckReport) -> Option<String> {
    (!report.passed()).then(|| {
        let first = report.issues.first().map_or(String::new(), |i| {
            let at = i
                .frame
                .map(|f| format!(" at frame {f}"))
                .unwrap_or_default();
            format!("; first: {}{at}", i.kind.name())
        });
        format!(
            "THIS GAIT FAILS ITS CHECKS ({} issues{first}: spider-gait check)",
            report.issues.len()
        )
    })
}

static FONTS: Once = Once::new();

/// The bundled fonts (assets/fonts, SIL OFL 1.1).
const REGULAR_TTF: &[u8] = include_bytes!("../../assets/fonts/LiberationSans-Regular.ttf");
const BOLD_TTF: &[u8] = include_bytes!("../../assets/fonts/LiberationSans-Bold.ttf");

/// Registers the bundled font as the sans-serif family (once).
pub fn register_fonts() {
    FONTS.call_once(|| {
        let (regular, bold) = (REGULAR_TTF, BOLD_TTF);
        // Both files are valid TrueType; a failure would only mean text is
        // missing, which the tests catch.
        let _ = register_font("sans-serif", FontStyle::Normal, regular);
        let _ = register_font("sans-serif", FontStyle::Bold, bold);
    });
}

/// Every chart of one gait into `dir` (and the GIF when asked):
/// `{gait}-leg{i}` (i = 1..4), `{gait}-joints` (2×2), `{gait}-margin`,
/// `{gait}-feet-top`, `{gait}-swing-side`, `{gait}.gif`.
/// A gait that fails its checks has a red band on every chart; see
/// [`checked_gait_plots`] to pass the check's report in.
pub fn gait_plots(
    robot: &Robot,
    table: &GaitTable,
    dir: &Path,
    opts: &PlotOptions,
) -> Result<Vec<PathBuf>, PlotError> {
    checked_gait_plots(robot, table, &crate::gait::check(robot, table), dir, opts)
}

/// [`gait_plots`] for a table already checked: `report` is what
/// [`crate::gait::check`] said of `table` (the export has it), and decides
/// the failure band.
pub fn checked_gait_plots(
    robot: &Robot,
    table: &GaitTable,
    report: &CheckReport,
    dir: &Path,
    opts: &PlotOptions,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let name = &table.gait_name;
    let failure = failure_line(report);
    let failure = failure.as_deref();
    // The GIF (itself drawn on every core) beside the charts: the charts
    // fill the cores the GIF leaves idle. Files and bytes are the same
    // either way.
    let (charts, gif) = std::thread::scope(|s| {
        let gif = s.spawn(|| -> Result<Option<PathBuf>, PlotError> {
            if !opts.animation {
                return Ok(None);
            }
            let path = dir.join(format!("{name}.gif"));
            animation::marked_gait_animation(
                robot,
                table,
                failure,
                &path,
                animation_size(opts.size),
            )?;
            Ok(Some(path))
        });
        let charts = gait_charts(robot, table, failure, dir, opts);
        let gif = gif.join().unwrap_or_else(|_| {
            Err(PlotError::Draw {
                path: dir.join(format!("{name}.gif")),
                message: "the drawing thread failed".to_string(),
            })
        });
        (charts, gif)
    });
    let mut files = charts?;
    files.extend(gif?);
    Ok(files)
}

/// The charts of [`checked_gait_plots`] (all but the GIF).
fn gait_charts(
    robot: &Robot,
    table: &GaitTable,
    failure: Option<&str>,
    dir: &Path,
    opts: &PlotOptions,
) -> Result<Vec<PathBuf>, PlotError> {
    let name = &table.gait_name;
    let mut files = Vec::new();
    for leg in LegId::ALL {
        let chart = joints::JointChart {
            table,
            leg,
            title: format!(
                "Changes in angles of respective joint with respect to sequence of walking for {} leg ({}, gait '{}')",
                chart::leg_title(leg),
                leg.short_name(),
                name
            ),
        };
        files.extend(chart::save(
            &chart::Marked {
                chart: &chart,
                failure,
            },
            &dir.join(format!("{name}-leg{}", leg.number())),
            opts,
        )?);
    }
    files.extend(chart::save(
        &chart::Marked {
            chart: &joints::JointGrid { table },
            failure,
        },
        &dir.join(format!("{name}-joints")),
        opts,
    )?);
    files.extend(chart::save(
        &chart::Marked {
            chart: &margin::MarginChart { table },
            failure,
        },
        &dir.join(format!("{name}-margin")),
        opts,
    )?);
    files.extend(chart::save(
        &chart::Marked {
            chart: &feet::FeetTopChart { robot, table },
            failure,
        },
        &dir.join(format!("{name}-feet-top")),
        opts,
    )?);
    files.extend(chart::save(
        &chart::Marked {
            chart: &swing::SwingSideChart { table },
            failure,
        },
        &dir.join(format!("{name}-swing-side")),
        opts,
    )?);
    Ok(files)
}
