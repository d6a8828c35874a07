//! The report of `spider-gait report` (and of `spider-gait export`'s
//! `OUT/report.html`): one self-contained HTML page per robot and set of
//! gaits, for a person to look at (docs/report.md).
//!
//! The page shows the robot, each gait's summary and check results, the
//! joint and margin charts as inline SVG ([`crate::plot::inline`]), an
//! interactive 3-D view of a cycle drawn by the page's own script from the
//! gait data embedded as JSON ([`view`]), the table sizes per export format
//! and the fit on the shipped board profiles ([`data`]), and the results of
//! `spider-run physics` where it has been run ([`physics`]). It fetches
//! nothing: its script, style and pictures are in the file.
//!
//! - [`data`]: what the page says, taken from the library's results;
//! - [`view`]: the 3-D view's frames;
//! - [`physics`]: the physics time series, where present;
//! - [`html`]: the page itself.
//!
//! Building is separate from writing: [`build`] gathers everything into a
//! [`Report`], [`html::render`] turns it into the page's bytes (the same
//! inputs give the same bytes), [`write`] writes them atomically.

pub mod data;
pub mod html;
pub mod physics;
pub mod view;

use std::path::{Path, PathBuf};

use crate::gait::CheckReport;
use crate::plot::inline::{InlineChart, chart_svg};
use crate::robot::Robot;
use crate::table::GaitTable;

pub use data::Encoding;

/// Why a report cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A chart could not be drawn.
    #[error("cannot draw the {chart} chart of gait '{gait}': {message}")]
    Chart {
        /// The gait.
        gait: String,
        /// Which chart.
        chart: &'static str,
        /// plotters' message.
        message: String,
    },
    /// The gait data of the 3-D view could not be encoded.
    #[error("cannot encode the 3-D view's data: {0}")]
    Data(String),
    /// The page could not be written.
    #[error("cannot write the report '{path}': {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// A gait to report: its table, checked, and the file it came from.
#[derive(Debug, Clone, Copy)]
pub struct GaitInput<'a> {
    /// The gait file (or where the table came from).
    pub source: &'a str,
    /// The planned table.
    pub table: &'a GaitTable,
    /// Its check ([`crate::gait::check`]).
    pub check: &'a CheckReport,
}

/// A transition table to report (sizes and board fit), with the result of
/// its check.
#[derive(Debug, Clone, Copy)]
pub struct TransitionInput<'a> {
    /// The planned transition.
    pub table: &'a GaitTable,
    /// Whether it passed [`crate::gait::check_transition`].
    pub passed: bool,
}

/// What a report covers.
#[derive(Debug, Clone)]
pub struct ReportInput<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Its file, as given.
    pub robot_file: &'a str,
    /// The gaits, in page order.
    pub gaits: Vec<GaitInput<'a>>,
    /// The transitions between them (empty when not planned).
    pub transitions: Vec<TransitionInput<'a>>,
    /// How the tables are encoded for their sizes.
    pub encoding: Encoding,
    /// Folders where `spider-run physics --out` may have left
    /// `GAIT-physics.csv`, in the order they are looked in.
    pub physics_dirs: Vec<PathBuf>,
}

/// One gait's part of the page.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitSection {
    /// Summary and check.
    pub summary: data::GaitSummary,
    /// The 2×2 joint-angle figure, inline SVG.
    pub joints_svg: String,
    /// The margin chart, inline SVG.
    pub margin_svg: String,
    /// Physics results.
    pub physics: physics::PhysicsResult,
}

/// Everything the page shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The robot.
    pub robot: data::RobotSummary,
    /// Per gait.
    pub gaits: Vec<GaitSection>,
    /// Transitions: how many were planned and how many passed their check.
    pub transitions: (usize, usize),
    /// How the sizes were encoded.
    pub encoding: Encoding,
    /// Sizes of every table (gaits, then transitions).
    pub sizes: Vec<data::TableSizes>,
    /// The fit of all those tables on each shipped board.
    pub boards: Vec<data::BoardSummary>,
    /// The 3-D view's data, JSON.
    pub view_json: String,
    /// The physics folders looked in.
    pub physics_dirs: Vec<PathBuf>,
}

/// The size of the charts' `viewBox` (pixels).
pub const CHART_SIZE: (u32, u32) = (1000, 700);

/// Gathers everything the page shows.
pub fn build(input: &ReportInput<'_>) -> Result<Report, ReportError> {
    let robot = input.robot;
    let mut gaits = Vec::with_capacity(input.gaits.len());
    for g in &input.gaits {
        let chart = |which: InlineChart, name: &'static str| {
            chart_svg(g.table, which, CHART_SIZE).map_err(|message| ReportError::Chart {
                gait: g.table.gait_name.clone(),
                chart: name,
                message,
            })
        };
        gaits.push(GaitSection {
            summary: data::GaitSummary::of(g.table, g.source, g.check),
            joints_svg: chart(InlineChart::JointGrid, "joint-angle")?,
            margin_svg: chart(InlineChart::Margin, "margin")?,
            physics: physics::find(&input.physics_dirs, g.table),
        });
    }
    let tables: Vec<(&GaitTable, bool)> = input
        .gaits
        .iter()
        .map(|g| (g.table, false))
        .chain(input.transitions.iter().map(|t| (t.table, true)))
        .collect();
    let sizes = sizes_of(robot, &tables, &input.encoding);
    let views: Vec<view::ViewGait> = input
        .gaits
        .iter()
        .map(|g| view::ViewGait::of(robot, g.table))
        .collect();
    let view_json = serde_json::to_string(&views).map_err(|e| ReportError::Data(e.to_string()))?;
    Ok(Report {
        robot: data::RobotSummary::of(robot, input.robot_file),
        gaits,
        transitions: (
            input.transitions.len(),
            input.transitions.iter().filter(|t| t.passed).count(),
        ),
        encoding: input.encoding,
        boards: data::BoardSummary::shipped(&sizes),
        sizes,
        view_json,
        physics_dirs: input.physics_dirs.clone(),
    })
}

/// The sizes of `tables` in every format, in their order. The compact
/// tables' keyframe search is most of the work, so the tables are shared
/// out over the machine's cores; each is encoded alone, so the result does
/// not depend on how.
fn sizes_of(
    robot: &Robot,
    tables: &[(&GaitTable, bool)],
    encoding: &Encoding,
) -> Vec<data::TableSizes> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 8)
        .min(tables.len().max(1));
    let chunk = tables.len().div_ceil(workers).max(1);
    std::thread::scope(|scope| {
        let handles: Vec<_> = tables
            .chunks(chunk)
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|&(t, transition)| {
                            data::TableSizes::of(robot, t, transition, encoding)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| match h.join() {
                Ok(part) => part,
                // A worker that panicked: let the panic go on in this thread.
                Err(panic) => std::panic::resume_unwind(panic),
            })
            .collect()
    })
}

/// Writes the page of `report` to `path` atomically (a reader sees the old
/// page or the new one, never half of one).
pub fn write(path: &Path, report: &Report) -> Result<(), ReportError> {
    let page = html::render(report);
    crate::io::write_atomic(path, page.as_bytes()).map_err(|source| ReportError::Write {
        path: path.to_path_buf(),
        source,
    })
}
