//! The export job: plan and check every gait, encode, serialise every
//! format, check the memory budget, then write every file atomically and the
//! manifest last. Nothing is written unless every gait passed (or `force`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::write::write_atomic;
use super::{ExportError, Format, Quantisation, encode, exporter, quantisation};
use crate::gait::{self, GaitSpec, PlanError};
use crate::robot::Robot;
use crate::table::binary::Units;

/// Settings of an export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Formats to write.
    pub formats: Vec<Format>,
    /// Units of CSV, C header and binary values.
    pub units: Units,
    /// CSV delimiter.
    pub delimiter: u8,
    /// Override of every gait's `frames.swing`.
    pub frames_per_swing: Option<u32>,
    /// Export gaits that fail their check, recording the failures.
    pub force: bool,
    /// Largest binary or C payload allowed per gait (bytes).
    pub budget_bytes: Option<u64>,
    /// Also plan, check and write a transition table for every ordered pair
    /// of gaits, into `transitions/` (what a controller plays to switch
    /// gaits without a jump).
    pub transitions: bool,
}

/// A gait to export and the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitSource {
    /// The gait file.
    pub path: PathBuf,
    /// Its validated contents.
    pub spec: GaitSpec,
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
    /// Files written.
    pub files: Vec<FileRecord>,
}

/// The manifest (`manifest.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportReport {
    /// `spider-kit`.
    pub tool: &'static str,
    /// Tool version.
    pub version: &'static str,
    /// Robot name.
    pub robot: String,
    /// Robot file as given.
    pub robot_file: String,
    /// SHA-256 of the robot file, hex.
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
}

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

/// The folder (inside the output folder) of the transition tables.
pub const TRANSITIONS_DIR: &str = "transitions/";

fn check_failed(gait: &str, path: &str, report: &gait::CheckReport) -> JobError {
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
    robot_file: &Path,
    gaits: &[GaitSource],
    opts: &ExportOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<ExportReport, JobError> {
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

    // 1. Plan and check every gait, then every transition.
    let mut planned = Vec::with_capacity(gaits.len());
    for g in gaits {
        progress(&format!("{}: planning", g.spec.name));
        let mut spec = g.spec.clone();
        if let Some(n) = opts.frames_per_swing {
            spec.frames.swing = n.max(3);
        }
        let table = gait::plan(robot, &spec)?;
        let report = gait::check(robot, &table);
        if !report.passed() && !opts.force {
            return Err(check_failed(
                &spec.name,
                &g.path.display().to_string(),
                &report,
            ));
        }
        planned.push((g, spec, table, report));
    }
    let mut transitions = Vec::new();
    if opts.transitions {
        for (_, _, from, _) in &planned {
            for (_, to_spec, to, _) in &planned {
                if from.gait_name == to.gait_name {
                    continue;
                }
                progress(&format!("{}-to-{}: planning", from.gait_name, to.gait_name));
                let t = gait::plan_transition(robot, from, to, to_spec)?;
                let report = gait::check_transition(robot, from, &t, to);
                let source = format!("transition from '{}' to '{}'", from.gait_name, to.gait_name);
                if !report.passed() && !opts.force {
                    return Err(check_failed(&t.gait_name, &source, &report));
                }
                let joins = [from.gait_name.clone(), to.gait_name.clone()];
                transitions.push((source, t, report, joins));
            }
        }
    }

    // 2. Encode and serialise everything in memory.
    let mut pending: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let mut records = Vec::new();
    let mut transition_records = Vec::new();
    let jobs = planned
        .iter()
        .map(|(g, _, t, r)| ("", g.path.display().to_string(), t, r, None))
        .chain(
            transitions
                .iter()
                .map(|(s, t, r, j)| (TRANSITIONS_DIR, s.clone(), t, r, Some(j.clone()))),
        );
    for (dir, source, table, report, joins) in jobs {
        let name = &table.gait_name;
        progress(&format!("{name}: encoding"));
        let enc = encode(robot, table, opts.units)?;
        let Quantisation {
            max_joint_error_deg,
            max_foot_error_mm,
        } = quantisation(robot, &enc);
        let mut files = Vec::new();
        for &format in &formats {
            let ex = exporter(format, opts.delimiter);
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
            let file = format!("{dir}{name}.{}", format.extension());
            files.push(FileRecord {
                path: file.clone(),
                format: format.name(),
                bytes: bytes.len(),
                payload_bytes: payload,
                sha256: sha256_hex(&bytes),
            });
            pending.push((opts.out_dir.join(file), bytes));
        }
        let record = GaitRecord {
            name: name.clone(),
            source,
            frames: table.frames.len(),
            stride_mm: table.stride_mm,
            cycle_time_ms: table.cycle_time_ms,
            frame_period_us: super::frame_period_us(table),
            min_stability_margin_mm: report.min_margin.0,
            check: CheckRecord {
                passed: report.passed(),
                failures: report.issues.iter().map(|i| i.to_string()).collect(),
            },
            joins: joins.clone(),
            quantisation: QuantisationRecord {
                units: opts.units.name(),
                max_joint_error_deg,
                max_foot_error_mm,
            },
            files,
        };
        if joins.is_some() {
            transition_records.push(record);
        } else {
            records.push(record);
        }
    }

    let total_bytes = formats
        .iter()
        .map(|f| {
            let sum = records
                .iter()
                .chain(&transition_records)
                .flat_map(|r| &r.files)
                .filter(|x| x.format == f.name())
                .map(|x| x.bytes)
                .sum();
            (f.name().to_string(), sum)
        })
        .collect();
    let robot_bytes = std::fs::read(robot_file).unwrap_or_default();
    let report = ExportReport {
        tool: "spider-kit",
        version: env!("CARGO_PKG_VERSION"),
        robot: robot.name.clone(),
        robot_file: robot_file.display().to_string(),
        robot_sha256: sha256_hex(&robot_bytes),
        units: opts.units.name(),
        formats: formats.iter().map(|f| f.name()).collect(),
        gaits: records,
        transitions: transition_records,
        total_bytes,
    };

    // 2. Write: every table atomically, the manifest last.
    let mut dirs: Vec<&Path> = pending.iter().filter_map(|(p, _)| p.parent()).collect();
    dirs.push(&opts.out_dir);
    dirs.sort();
    dirs.dedup();
    for dir in dirs {
        std::fs::create_dir_all(dir).map_err(|source| JobError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    for (path, bytes) in &pending {
        progress(&format!("writing {}", path.display()));
        write_atomic(path, bytes).map_err(|source| JobError::Write {
            path: path.clone(),
            source,
        })?;
    }
    let mut manifest = serde_json::to_vec_pretty(&report).unwrap_or_default();
    manifest.push(b'\n');
    let path = opts.out_dir.join(MANIFEST);
    write_atomic(&path, &manifest).map_err(|source| JobError::Write { path, source })?;
    Ok(report)
}

/// SHA-256 of `bytes` as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
