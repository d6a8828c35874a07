//! The export job: plan and check every gait and transition, encode,
//! serialise every format, check the memory budget, then write every file
//! atomically and the manifest last. Nothing is written unless every table
//! passed (or `force`). The job hands back the tables it planned, so that
//! nothing downstream (the plots) plans them again.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Serialize;

use spider_table::ValueUnit;

use super::board::{Board, BoardFit, FormatFit, TableFit, bytes_on_board};
use super::keys::{DECODER_FILE, DECODER_HEADER, encode_keys};
use super::{ExportError, Format, Quantisation, encode, exporter, quantisation};
use crate::gait::{self, CheckReport, GaitSpec, PlanError};
use std::io::Write as _;

use crate::io::atomic::Prepared;
use crate::io::{AtomicFile, Durability, sha256_hex};
use crate::robot::{Robot, RobotSource};
use crate::table::GaitTable;

/// Settings of an export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Formats to write.
    pub formats: Vec<Format>,
    /// Units of CSV, C header and binary values.
    pub units: ValueUnit,
    /// CSV delimiter (a tab writes `.tsv` files).
    pub delimiter: u8,
    /// The CSV's numeric form: no header row, phases as codes.
    pub csv_numeric: bool,
    /// Override of every gait's `frames.swing`.
    pub frames_per_swing: Option<u32>,
    /// Export gaits that fail their check, recording the failures.
    pub force: bool,
    /// Largest binary or C payload allowed per gait (bytes).
    pub budget_bytes: Option<u64>,
    /// The largest foot error (mm) the compact keyframe tables may play
    /// (`--max-error-mm`).
    pub max_error_mm: f64,
    /// Check the set against this board (`--board`).
    pub board: Option<Board>,
    /// Also plan, check and write a transition table for every ordered pair
    /// of gaits, into `transitions/` (what a controller plays to switch
    /// gaits without a jump).
    pub transitions: bool,
}

impl ExportOptions {
    /// `formats` into `out_dir` with `spider-gait export`'s defaults:
    /// transitions, PWM microseconds, comma-separated labelled CSV, each
    /// gait's own frame counts, no forcing, no budget, the compact tables'
    /// default error bound, no board.
    pub fn new(out_dir: impl Into<PathBuf>, formats: Vec<Format>) -> ExportOptions {
        ExportOptions {
            out_dir: out_dir.into(),
            formats,
            units: ValueUnit::PwmMicroseconds,
            delimiter: b',',
            csv_numeric: false,
            frames_per_swing: None,
            force: false,
            budget_bytes: None,
            max_error_mm: super::keyframe::DEFAULT_MAX_ERROR_MM,
            board: None,
            transitions: true,
        }
    }
}

/// A gait to export and the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitSource {
    /// The gait file.
    pub path: PathBuf,
    /// Its validated contents.
    pub spec: GaitSpec,
}

impl GaitSource {
    /// Loads and validates the gait file at `path`.
    pub fn load(path: &Path) -> Result<GaitSource, crate::io::FileError> {
        Ok(GaitSource {
            spec: gait::load(path)?,
            path: path.to_path_buf(),
        })
    }
}

/// Why an export stopped (nothing was written).
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// A gait could not be planned.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A gait failed its check.
    #[error(
        "gait '{gait}' ({path}) fails {count} checks, first: {first}; nothing was written (fix the gait, or export anyway with --force)"
    )]
    CheckFailed {
        /// Gait.
        gait: String,
        /// Its file.
        path: String,
        /// Number of failed checks.
        count: usize,
        /// The first failure.
        first: String,
    },
    /// Encoding failed.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// A payload is over the budget.
    #[error(
        "gait '{gait}': the {format} payload is {bytes} bytes, over the budget of {budget} bytes; nothing was written (fewer frames: --frames-per-swing, or a larger --budget)"
    )]
    Budget {
        /// Gait.
        gait: String,
        /// Format name.
        format: &'static str,
        /// Payload bytes.
        bytes: usize,
        /// Budget.
        budget: u64,
    },
    /// The set does not fit the board (`--board`); nothing was written.
    #[error("{0}")]
    BoardFit(String),
    /// Two gaits have the same name (their files would collide).
    #[error("two gaits are named '{0}'; gait names must be unique in one export")]
    DuplicateName(String),
    /// A file could not be written.
    #[error("cannot write '{path}': {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// One written file, as recorded in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileRecord {
    /// File name inside the output folder.
    pub path: String,
    /// Format name.
    pub format: &'static str,
    /// File size (bytes).
    pub bytes: usize,
    /// Table data a controller holds (bytes).
    pub payload_bytes: usize,
    /// SHA-256 of the whole file, hex.
    pub sha256: String,
}

/// The check result recorded for a gait.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckRecord {
    /// Whether every check passed.
    pub passed: bool,
    /// The failures (only with `--force`).
    pub failures: Vec<String>,
}

/// Quantisation figures for the manifest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuantisationRecord {
    /// Units of the integers measured.
    pub units: &'static str,
    /// Largest joint-angle error (°).
    pub max_joint_error_deg: f64,
    /// Largest foot-position error (mm).
    pub max_foot_error_mm: f64,
}

/// One exported gait.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaitRecord {
    /// Gait name.
    pub name: String,
    /// Gait file.
    pub source: String,
    /// Frames.
    pub frames: usize,
    /// Stride (mm).
    pub stride_mm: f64,
    /// Turn per cycle of a turning gait (°, counter-clockwise positive).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_deg_per_cycle: Option<f64>,
    /// Cycle time (ms).
    pub cycle_time_ms: f64,
    /// Frame period (µs) in the integer tables.
    pub frame_period_us: u32,
    /// Smallest stability margin (mm).
    pub min_stability_margin_mm: f64,
    /// Check result.
    pub check: CheckRecord,
    /// For a transition table: the gaits it joins, `[from, to]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joins: Option<[String; 2]>,
    /// Quantisation of the integer encoding.
    pub quantisation: QuantisationRecord,
    /// The compact keyframe form, when a keys format was written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub keyframes: Option<KeysRecord>,
    /// Files written.
    pub files: Vec<FileRecord>,
    /// Bytes of the compact keys blob, also when no keys format was
    /// written (for the board report); not in the manifest.
    #[serde(skip)]
    pub keys_blob_bytes: Option<usize>,
}

/// A table's compact keyframe form.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeysRecord {
    /// The bound the keyframes were chosen for (mm).
    pub max_error_mm: f64,
    /// Keyframes over the four legs.
    pub keyframes: usize,
    /// Bytes of the keys blob.
    pub bytes: usize,
    /// Largest foot error of the played frames against the plan (mm, FK).
    pub max_foot_error_mm: f64,
    /// Largest joint error of the played frames against the plan (°).
    pub max_joint_error_deg: f64,
    /// Fastest joint of the played frames (°/s).
    pub max_speed_deg_s: f64,
}

/// The manifest (`manifest.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Manifest {
    /// `spider-kit`.
    pub tool: &'static str,
    /// Tool version.
    pub version: &'static str,
    /// Robot name.
    pub robot: String,
    /// Robot file as given.
    pub robot_file: String,
    /// SHA-256 of the robot file, hex (of the bytes the robot was loaded
    /// from).
    pub robot_sha256: String,
    /// Units of CSV, C and binary values.
    pub units: &'static str,
    /// Formats written.
    pub formats: Vec<&'static str>,
    /// The gaits.
    pub gaits: Vec<GaitRecord>,
    /// The transition tables (in `transitions/`).
    pub transitions: Vec<GaitRecord>,
    /// Total bytes per format (files).
    pub total_bytes: BTreeMap<String, usize>,
    /// Files of the set that are no table (the C player of the compact
    /// tables, `spider_keys.h`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub support_files: Vec<FileRecord>,
    /// The fit on the board of `--board`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub board: Option<BoardFit>,
}

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

/// The folder (inside the output folder) of the transition tables.
pub const TRANSITIONS_DIR: &str = "transitions/";

/// What an export wrote and planned.
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    /// The manifest, as written to `manifest.json`.
    pub manifest: Manifest,
    /// The gait tables, in the order of the gaits given.
    pub gaits: Vec<GaitTable>,
    /// The transition tables, in manifest order.
    pub transitions: Vec<GaitTable>,
    /// What `gait::check` said of each gait table, in the order of `gaits`
    /// (a report with issues only when the export was forced).
    pub checks: Vec<CheckReport>,
}

/// A table planned and checked, with where it came from.
struct Planned {
    /// The gait file, or which gaits a transition joins.
    source: String,
    table: GaitTable,
    report: CheckReport,
    /// For a transition: `[from, to]`.
    joins: Option<[String; 2]>,
}

/// A file to write: its path in the output folder and its bytes.
type Pending = (PathBuf, Vec<u8>);

fn check_failed(gait: &str, path: &str, report: &CheckReport) -> JobError {
    JobError::CheckFailed {
        gait: gait.to_string(),
        path: path.to_string(),
        count: report.issues.len(),
        first: report
            .issues
            .first()
            .map(|i| i.to_string())
            .unwrap_or_default(),
    }
}

/// Runs the export. `progress` is told each step (gait name and what).
pub fn export(
    robot: &Robot,
    robot_file: &RobotSource,
    gaits: &[GaitSource],
    opts: &ExportOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Exported, JobError> {
    let mut names = BTreeSet::new();
    for g in gaits {
        if !names.insert(g.spec.name.clone()) {
            return Err(JobError::DuplicateName(g.spec.name.clone()));
        }
    }
    let formats: Vec<Format> = {
        let mut f = opts.formats.clone();
        f.sort();
        f.dedup();
        f
    };
    let planned = plan_gaits(robot, gaits, opts, progress)?;
    let transitions = if opts.transitions {
        plan_transitions(robot, gaits, &planned, opts, progress)?
    } else {
        Vec::new()
    };
    let mut pending = Vec::new();
    let records = serialise(robot, &planned, "", &formats, opts, &mut pending, progress)?;
    let transition_records = serialise(
        robot,
        &transitions,
        TRANSITIONS_DIR,
        &formats,
        opts,
        &mut pending,
        progress,
    )?;
    let board = match &opts.board {
        Some(b) => {
            let fit = board_fit(b, &formats, &records, &transition_records);
            if !fit.fits() {
                return Err(JobError::BoardFit(board_advice(
                    b,
                    &fit,
                    &records,
                    &transition_records,
                )));
            }
            Some(fit)
        }
        None => None,
    };
    let mut support_files = Vec::new();
    if formats.contains(&Format::KeysHeader) {
        let bytes = DECODER_HEADER.as_bytes().to_vec();
        support_files.push(FileRecord {
            path: DECODER_FILE.to_string(),
            format: Format::KeysHeader.name(),
            bytes: bytes.len(),
            payload_bytes: 0,
            sha256: sha256_hex(&bytes),
        });
        pending.push((opts.out_dir.join(DECODER_FILE), bytes));
    }
    let mut manifest = manifest(
        robot,
        robot_file,
        &formats,
        opts,
        records,
        transition_records,
    );
    manifest.support_files = support_files;
    manifest.board = board;
    write_set(&pending, &manifest, &opts.out_dir, progress)?;
    let (gaits, checks) = planned.into_iter().map(|p| (p.table, p.report)).unzip();
    Ok(Exported {
        manifest,
        gaits,
        transitions: transitions.into_iter().map(|p| p.table).collect(),
        checks,
    })
}

/// Plans and checks every gait (with `frames_per_swing` applied); a failed
/// check stops the export unless `force`.
fn plan_gaits(
    robot: &Robot,
    gaits: &[GaitSource],
    opts: &ExportOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<Planned>, JobError> {
    let mut planned = Vec::with_capacity(gaits.len());
    for g in gaits {
        progress(&format!("{}: planning", g.spec.name));
        let table = gait::plan(robot, &export_spec(&g.spec, opts))?;
        let report = gait::check(robot, &table);
        let source = g.path.display().to_string();
        if !report.passed() && !opts.force {
            return Err(check_failed(&g.spec.name, &source, &report));
        }
        planned.push(Planned {
            source,
            table,
            report,
            joins: None,
        });
    }
    Ok(planned)
}

/// The spec a gait is exported with: the file's, with `--frames-per-swing`.
fn export_spec(spec: &GaitSpec, opts: &ExportOptions) -> GaitSpec {
    let mut spec = spec.clone();
    if let Some(n) = opts.frames_per_swing {
        spec.frames.swing = n.max(3);
    }
    spec
}

/// Plans and checks the transition between every ordered pair of planned
/// gaits; the first that fails its check stops the export unless forced.
fn plan_transitions(
    robot: &Robot,
    gaits: &[GaitSource],
    planned: &[Planned],
    opts: &ExportOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<Planned>, JobError> {
    let specs: Vec<GaitSpec> = gaits.iter().map(|g| export_spec(&g.spec, opts)).collect();
    let set: Vec<(&GaitTable, &GaitSpec)> = planned.iter().map(|p| &p.table).zip(&specs).collect();
    let mut transitions = Vec::new();
    for t in gait::plan_transitions_between(robot, &set, progress)? {
        let (a, b) = (&set[t.from].0.gait_name, &set[t.to].0.gait_name);
        let source = format!("transition from '{a}' to '{b}'");
        if !t.report.passed() && !opts.force {
            return Err(check_failed(&t.table.gait_name, &source, &t.report));
        }
        transitions.push(Planned {
            source,
            table: t.table,
            report: t.report,
            joins: Some([a.clone(), b.clone()]),
        });
    }
    Ok(transitions)
}

/// Encodes and serialises every table in every format into `pending`
/// (files under `dir` in the output folder), checking the budget; returns
/// the manifest records.
fn serialise(
    robot: &Robot,
    tables: &[Planned],
    dir: &str,
    formats: &[Format],
    opts: &ExportOptions,
    pending: &mut Vec<Pending>,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<GaitRecord>, JobError> {
    let mut records = Vec::with_capacity(tables.len());
    for p in tables {
        let table = &p.table;
        let name = &table.gait_name;
        progress(&format!("{name}: encoding"));
        let mut enc = encode(robot, table, opts.units)?;
        if formats.iter().any(|f| f.is_keys()) {
            progress(&format!("{name}: choosing keyframes"));
            enc.keys = Some(encode_keys(robot, &enc, opts.max_error_mm)?);
        } else if opts.board.is_some() {
            // Only for the board report's advice: no compact form, no advice.
            progress(&format!("{name}: choosing keyframes for the board report"));
            enc.keys = encode_keys(robot, &enc, opts.max_error_mm).ok();
        }
        let Quantisation {
            max_joint_error_deg,
            max_foot_error_mm,
        } = quantisation(robot, &enc);
        let mut files = Vec::new();
        for &format in formats {
            let ex = exporter(format, opts.delimiter, opts.csv_numeric);
            let bytes = ex.serialize(&enc)?;
            let payload = ex.payload_bytes(&enc);
            if let (Some(budget), Format::Binary | Format::CHeader) = (opts.budget_bytes, format) {
                if payload as u64 > budget {
                    return Err(JobError::Budget {
                        gait: name.clone(),
                        format: format.name(),
                        bytes: payload,
                        budget,
                    });
                }
            }
            // Tab-separated values are named so (LabVIEW and spreadsheets
            // open a .tsv as tab-separated).
            let extension = match (format, opts.delimiter) {
                (Format::Csv, b'\t') => "tsv",
                _ => format.extension(),
            };
            let file = format!("{dir}{name}.{extension}");
            files.push(FileRecord {
                path: file.clone(),
                format: format.name(),
                bytes: bytes.len(),
                payload_bytes: payload,
                sha256: sha256_hex(&bytes),
            });
            pending.push((opts.out_dir.join(file), bytes));
        }
        records.push(GaitRecord {
            name: name.clone(),
            source: p.source.clone(),
            frames: table.frames.len(),
            stride_mm: table.stride_mm,
            turn_deg_per_cycle: table.turn.map(|t| t.angle_rad.to_degrees()),
            cycle_time_ms: table.cycle_time_ms,
            frame_period_us: enc.frame_period_us,
            min_stability_margin_mm: p.report.min_margin.0,
            check: CheckRecord {
                passed: p.report.passed(),
                failures: p.report.issues.iter().map(|i| i.to_string()).collect(),
            },
            joins: p.joins.clone(),
            quantisation: QuantisationRecord {
                units: opts.units.name(),
                max_joint_error_deg,
                max_foot_error_mm,
            },
            keyframes: enc
                .keys
                .as_ref()
                .filter(|_| formats.iter().any(|f| f.is_keys()))
                .map(|k| KeysRecord {
                    max_error_mm: k.max_error_mm,
                    keyframes: k.keyframes.stored(),
                    bytes: k.blob.len(),
                    max_foot_error_mm: k.error.max_foot_error_mm,
                    max_joint_error_deg: k.error.max_joint_error_deg,
                    max_speed_deg_s: k.error.max_speed_deg_s,
                }),
            files,
            keys_blob_bytes: enc.keys.as_ref().map(|k| k.blob.len()),
        });
    }
    Ok(records)
}

/// The manifest of the set.
fn manifest(
    robot: &Robot,
    robot_file: &RobotSource,
    formats: &[Format],
    opts: &ExportOptions,
    gaits: Vec<GaitRecord>,
    transitions: Vec<GaitRecord>,
) -> Manifest {
    let total_bytes = formats
        .iter()
        .map(|f| {
            let sum = gaits
                .iter()
                .chain(&transitions)
                .flat_map(|r| &r.files)
                .filter(|x| x.format == f.name())
                .map(|x| x.bytes)
                .sum();
            (f.name().to_string(), sum)
        })
        .collect();
    Manifest {
        tool: "spider-kit",
        version: env!("CARGO_PKG_VERSION"),
        robot: robot.name.clone(),
        robot_file: robot_file.path.display().to_string(),
        robot_sha256: robot_file.sha256.clone(),
        units: opts.units.name(),
        formats: formats.iter().map(|f| f.name()).collect(),
        gaits,
        transitions,
        total_bytes,
        support_files: Vec::new(),
        board: None,
    }
}

/// The bytes every table needs on `board` in each exported format it
/// reads.
fn board_fit(
    board: &Board,
    formats: &[Format],
    gaits: &[GaitRecord],
    transitions: &[GaitRecord],
) -> BoardFit {
    let read: Vec<Format> = formats
        .iter()
        .copied()
        .filter(|&f| board.reads(f))
        .collect();
    let tables: Vec<TableFit> = gaits
        .iter()
        .chain(transitions)
        .map(|r| TableFit {
            name: r.name.clone(),
            bytes: read
                .iter()
                .filter_map(|f| {
                    let file = r.files.iter().find(|x| x.format == f.name())?;
                    Some((
                        f.name().to_string(),
                        bytes_on_board(*f, file.bytes, file.payload_bytes),
                    ))
                })
                .collect(),
        })
        .collect();
    let room = board.table_bytes();
    let formats = read
        .iter()
        .map(|f| {
            let bytes = tables
                .iter()
                .flat_map(|t| &t.bytes)
                .filter(|(n, _)| n == f.name())
                .map(|(_, b)| b)
                .sum();
            FormatFit {
                format: f.name().to_string(),
                bytes,
                fits: bytes <= room,
            }
        })
        .collect();
    BoardFit {
        board: board.name.clone(),
        table_memory: board.table_memory,
        capacity_bytes: board.capacity_bytes,
        reserve_bytes: board.reserve_bytes,
        table_bytes: room,
        formats,
        tables,
    }
}

/// What does not fit and what would: the compact encoding, or the
/// transitions (largest first) to leave out.
fn board_advice(
    board: &Board,
    fit: &BoardFit,
    gaits: &[GaitRecord],
    transitions: &[GaitRecord],
) -> String {
    let room = fit.table_bytes;
    let mut lines = Vec::new();
    if fit.formats.is_empty() {
        return format!(
            "board '{}' reads none of the exported formats (it reads {}); nothing was written",
            board.name,
            board.formats.join(", ")
        );
    }
    for f in fit.formats.iter().filter(|f| !f.fits) {
        lines.push(format!(
            "board '{}': the {} tables need {} bytes, {} more than the {} bytes left for tables ({} of {} less {} kept for the firmware)",
            board.name,
            f.format,
            f.bytes,
            f.bytes - room,
            room,
            match board.table_memory {
                super::board::TableMemory::Flash => "flash",
                super::board::TableMemory::Ram => "RAM",
            },
            board.capacity_bytes,
            board.reserve_bytes
        ));
        let compact = if f.format == Format::CHeader.name() || f.format == Format::KeysHeader.name()
        {
            Format::KeysHeader
        } else {
            Format::KeysBinary
        };
        let compact_bytes: u64 = gaits
            .iter()
            .chain(transitions)
            .filter_map(|r| r.keys_blob_bytes)
            .map(|b| match compact {
                Format::KeysHeader => b as u64 + 12,
                _ => (b + spider_table::HEADER_SIZE + spider_table::CRC_SIZE) as u64,
            })
            .sum();
        if f.format != compact.name() && compact_bytes <= room && board.reads(compact) {
            lines.push(format!(
                "the compact keyframe tables need {compact_bytes} bytes and fit: export with --format {} (and --board {})",
                compact.name(),
                board.name
            ));
            continue;
        }
        // Leave out transitions, largest first, until the rest fits.
        let size = |r: &GaitRecord| -> u64 {
            fit.tables
                .iter()
                .find(|t| t.name == r.name)
                .and_then(|t| t.bytes.iter().find(|(n, _)| *n == f.format))
                .map_or(0, |(_, b)| *b)
        };
        let gaits_bytes: u64 = gaits.iter().map(size).sum();
        if gaits_bytes > room {
            lines.push(format!(
                "the gaits alone need {gaits_bytes} bytes: export fewer gaits{}",
                if f.format == Format::KeysHeader.name() || f.format == Format::KeysBinary.name() {
                    ", or allow a larger --max-error-mm"
                } else {
                    ", or the compact tables (--format keys-h)"
                }
            ));
            continue;
        }
        let mut order: Vec<&GaitRecord> = transitions.iter().collect();
        order.sort_by(|a, b| size(b).cmp(&size(a)).then(a.name.cmp(&b.name)));
        let mut total = f.bytes;
        let mut dropped = Vec::new();
        for t in order {
            if total <= room {
                break;
            }
            total -= size(t);
            dropped.push(t.name.clone());
        }
        lines.push(format!(
            "it fits without these {} transitions ({total} bytes): {}; a controller that never makes those switches does not need them",
            dropped.len(),
            dropped.join(", ")
        ));
    }
    lines.push("nothing was written".to_string());
    lines.join("; ")
}

/// Writes the set: every table and the manifest complete on disk in
/// temporary files first (any failure there removes them and leaves the old
/// set as it was), then renamed into place, the manifest last. A set torn by
/// an interruption during the renames is told by its manifest: the files
/// it lists do not all have their digests (see docs/table-format.md).
fn write_set(
    pending: &[Pending],
    manifest: &Manifest,
    out_dir: &Path,
    progress: &mut dyn FnMut(&str),
) -> Result<(), JobError> {
    let mut dirs: Vec<&Path> = pending.iter().filter_map(|(p, _)| p.parent()).collect();
    dirs.push(out_dir);
    dirs.sort();
    dirs.dedup();
    for dir in &dirs {
        std::fs::create_dir_all(dir).map_err(|source| JobError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    // Serialising a struct of strings and numbers into memory cannot fail.
    let mut json = serde_json::to_vec_pretty(manifest).unwrap_or_default();
    json.push(b'\n');
    let manifest_path = out_dir.join(MANIFEST);
    let mut prepared = Vec::with_capacity(pending.len() + 1);
    for (path, bytes) in pending
        .iter()
        .map(|(p, b)| (p, b.as_slice()))
        .chain(std::iter::once((&manifest_path, json.as_slice())))
    {
        progress(&format!("writing {}", path.display()));
        prepared.push(prepare(path, bytes)?);
    }
    // The commit: renames only, the manifest last.
    for (path, file) in pending
        .iter()
        .map(|(p, _)| p)
        .chain(std::iter::once(&manifest_path))
        .zip(prepared)
    {
        file.rename().map_err(|source| JobError::Write {
            path: path.clone(),
            source,
        })?;
    }
    for dir in dirs {
        sync_dir(dir);
    }
    Ok(())
}

/// One file of the set, complete and on disk beside its target.
fn prepare(path: &Path, bytes: &[u8]) -> Result<Prepared, JobError> {
    let write = |source| JobError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut file = AtomicFile::create(path).map_err(write)?;
    if file.is_in_place() {
        return Err(write(std::io::Error::other(
            "it is not a regular file; a table set is written only into regular files",
        )));
    }
    file.write_all(bytes).map_err(write)?;
    file.prepare(Durability::Synced).map_err(write)
}

/// Flushes a folder's entries (the renames) to disk, where the system
/// allows it.
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}
