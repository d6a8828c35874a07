//! Results of `spider-run physics` where it has been run: its time series
//! `GAIT-physics.csv` (docs/physics.md, written by `--out DIR`), looked for
//! in the folders the page names (the report's own folder and its
//! `physics/` subfolder). The page summarises what the file holds; the
//! physics is not run again here.

use std::path::{Path, PathBuf};

use crate::table::GaitTable;

/// What a physics time series says about one gait.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicsSummary {
    /// The file read.
    pub file: PathBuf,
    /// Samples in it.
    pub samples: usize,
    /// Played time (s): from the first sample to one sample period after
    /// the last.
    pub played_s: f64,
    /// Whole cycles of the gait in the played time.
    pub cycles: usize,
    /// The body's mean advance per cycle along the gait's direction (mm),
    /// over the whole cycles; `None` without one.
    pub advance_per_cycle_mm: Option<f64>,
    /// The body's change of heading over the played time (°).
    pub yaw_change_deg: f64,
    /// The largest |roll| and |pitch| (°).
    pub max_tilt_deg: (f64, f64),
    /// The lowest body height (mm).
    pub min_body_height_mm: f64,
    /// The largest |torque| (N·m) and its joint (`L23`).
    pub peak_torque: (f64, String),
}

/// The physics results found for a gait, or what was wrong with the file.
#[derive(Debug, Clone, PartialEq)]
pub enum PhysicsResult {
    /// No `GAIT-physics.csv` in any folder looked in.
    NotRun,
    /// Read and summarised.
    Found(PhysicsSummary),
    /// A file is there but cannot be read as a time series.
    Unreadable {
        /// The file.
        file: PathBuf,
        /// Why.
        message: String,
    },
}

/// The results for `table` from the first of `dirs` that holds
/// `GAIT-physics.csv`.
pub fn find(dirs: &[PathBuf], table: &GaitTable) -> PhysicsResult {
    let name = format!("{}-physics.csv", table.gait_name);
    let Some(file) = dirs.iter().map(|d| d.join(&name)).find(|p| p.is_file()) else {
        return PhysicsResult::NotRun;
    };
    match summarise(&file, table) {
        Ok(s) => PhysicsResult::Found(s),
        Err(message) => PhysicsResult::Unreadable { file, message },
    }
}

/// The columns the summary reads (and every joint's torque).
const COLUMNS: [&str; 7] = crate::physics_samples::BODY_COLUMNS;

fn summarise(file: &Path, table: &GaitTable) -> Result<PhysicsSummary, String> {
    let mut reader = csv::Reader::from_path(file).map_err(|e| e.to_string())?;
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    let mut at = [0usize; 7];
    for (slot, name) in at.iter_mut().zip(COLUMNS) {
        *slot = header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no column '{name}'"))?;
    }
    let torques: Vec<(usize, String)> = header
        .iter()
        .enumerate()
        .filter_map(|(i, h)| {
            let joint = crate::physics_samples::torque_joint(h)?;
            Some((i, joint.to_string()))
        })
        .collect();
    let mut rows: Vec<[f64; 7]> = Vec::new();
    let mut peak = (0.0f64, String::new());
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| e.to_string())?;
        let number = |i: usize| -> Result<f64, String> {
            let cell = record.get(i).unwrap_or("");
            cell.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("line {}: '{cell}' is not a number", line + 2))
        };
        let mut row = [0.0; 7];
        for (v, &i) in row.iter_mut().zip(&at) {
            *v = number(i)?;
        }
        for (i, joint) in &torques {
            let t = number(*i)?.abs();
            if t > peak.0 {
                peak = (t, joint.clone());
            }
        }
        rows.push(row);
    }
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Err("no samples".to_string());
    };
    // Each sample stands for the time until the next one.
    let step_s = rows.get(1).map_or(0.0, |second| second[0] - first[0]);
    let played_s = last[0] - first[0] + step_s;
    let cycle_s = table.cycle_time_ms / 1000.0;
    let cycles = if cycle_s > 0.0 {
        (played_s / cycle_s + 1e-6).floor() as usize
    } else {
        0
    };
    // The body where each whole cycle ends: the sample nearest its time.
    let at_time = |t: f64| -> &[f64; 7] {
        rows.iter()
            .min_by(|a, b| (a[0] - t).abs().total_cmp(&(b[0] - t).abs()))
            .unwrap_or(first)
    };
    let advance_per_cycle_mm = (cycles > 0).then(|| {
        let end = at_time(first[0] + cycles as f64 * cycle_s);
        let d = table.direction_body;
        ((end[1] - first[1]) * d.x + (end[2] - first[2]) * d.y) / cycles as f64
    });
    let max_abs = |k: usize| rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
    Ok(PhysicsSummary {
        file: file.to_path_buf(),
        samples: rows.len(),
        played_s,
        cycles,
        advance_per_cycle_mm,
        yaw_change_deg: last[6] - first[6],
        max_tilt_deg: (max_abs(4), max_abs(5)),
        min_body_height_mm: rows.iter().map(|r| r[3]).fold(f64::INFINITY, f64::min),
        peak_torque: peak,
    })
}
