//! Loading the exported binary tables into memory for the controller.
//!
//! Every file goes through the validating loader
//! [`crate::table::binary::decode`]; then the set is checked as a whole
//! (PWM units, format version 2, one channel map, every table ending with
//! all four feet down, the transitions the policy needs). After loading,
//! the controller only indexes arrays: nothing is allocated per frame.

use std::path::{Path, PathBuf};

use super::Gait;
use crate::table::binary::{self, BinaryError, FrameRecord, JOINTS, Units};

/// Why the tables cannot be played. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// A file could not be read.
    #[error(
        "cannot read table '{path}': {source}; export the tables first (spider-gait export --out DIR)"
    )]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The validating loader rejected a file.
    #[error("table '{path}' is invalid: {source}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: BinaryError,
    },
    /// A valid table the controller cannot play.
    #[error("table '{path}' cannot be played: {why}")]
    Unplayable {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
}

/// One table in memory, ready to play.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedTable {
    /// The gait name stored in the header (`forward`, `left-to-forward`, …).
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// Time from one frame to the next (µs).
    pub frame_period_us: u32,
    /// Body advance per cycle (µm).
    pub stride_um: u32,
    /// PWM channel of each joint (L11 … L43).
    pub channels: [u8; JOINTS],
    /// Per frame, the 12 pulse widths (µs), joints L11 … L43.
    pub pulses_us: Vec<[u16; JOINTS]>,
    /// Per frame, stance, phase and body motion.
    pub records: Vec<FrameRecord>,
    /// CRC-32 of the file (from its header).
    pub crc32: u32,
}

impl LoadedTable {
    /// Reads and validates one file, expecting the binary gait id `id`.
    pub fn load(path: &Path, id: u16) -> Result<LoadedTable, TableError> {
        let bytes = std::fs::read(path).map_err(|source| TableError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path, id)
    }

    /// Validates `bytes` (read from `path`) as a playable table with gait id
    /// `id`.
    pub fn from_bytes(bytes: &[u8], path: &Path, id: u16) -> Result<LoadedTable, TableError> {
        let unplayable = |why: String| TableError::Unplayable {
            path: path.to_path_buf(),
            why,
        };
        let view = binary::decode(bytes).map_err(|source| TableError::Invalid {
            path: path.to_path_buf(),
            source,
        })?;
        let h = view.header;
        if !view.has_records() {
            return Err(unplayable(format!(
                "format version {} has no stance flags or body motion; export it again with this version of spider-gait",
                h.version
            )));
        }
        if h.units != Units::PwmMicroseconds {
            return Err(unplayable(format!(
                "its values are {}, the controller plays pulse widths; export with --units pwm (the default)",
                h.units.name()
            )));
        }
        if h.gait_id != id {
            return Err(unplayable(format!(
                "its header says gait id {} ('{}'), this file name needs id {id}",
                h.gait_id,
                h.name_str()
            )));
        }
        let n = h.frame_count as usize;
        let mut pulses_us = Vec::with_capacity(n);
        let mut records = Vec::with_capacity(n);
        for k in 0..n {
            let (Some(values), Some(record)) = (view.frame(k), view.record(k)) else {
                return Err(unplayable(format!("frame {k} cannot be read")));
            };
            // PWM values are validated to 100..=3000 by the loader.
            pulses_us.push(values.map(|v| u16::try_from(v).unwrap_or(0)));
            records.push(record);
        }
        if !records.last().is_some_and(|r| r.all_feet_down()) {
            return Err(unplayable(
                "its last frame does not have all four feet down, so no gait could follow it"
                    .to_string(),
            ));
        }
        Ok(LoadedTable {
            name: h.name_str().to_string(),
            path: path.to_path_buf(),
            frame_period_us: h.frame_period_us,
            stride_um: h.stride_um,
            channels: h.channels,
            pulses_us,
            records,
            crc32: h.crc32,
        })
    }

    /// Frames per cycle.
    pub fn frame_count(&self) -> usize {
        self.pulses_us.len()
    }

    /// Duration of one cycle (µs).
    pub fn cycle_us(&self) -> u64 {
        u64::from(self.frame_period_us) * self.frame_count() as u64
    }
}

/// The four gaits and the transitions between them, as exported into one
/// folder by `spider-gait export` (`NAME.bin`, `transitions/A-to-B.bin`).
#[derive(Debug, Clone, PartialEq)]
pub struct TableSet {
    gaits: [Option<LoadedTable>; 4],
    transitions: [[Option<LoadedTable>; 4]; 4],
    /// The channel map shared by every table.
    pub channels: [u8; JOINTS],
}

impl TableSet {
    /// Loads `forward` and every gait in `needed` with the transitions
    /// between all of them from `dir`. Any missing or invalid file is an
    /// error: the controller must not discover it while walking.
    pub fn load(dir: &Path, needed: &[Gait]) -> Result<TableSet, TableError> {
        let mut gaits: Vec<Gait> = vec![Gait::Forward];
        for g in needed {
            if !gaits.contains(g) {
                gaits.push(*g);
            }
        }
        let mut set = TableSet {
            gaits: Default::default(),
            transitions: Default::default(),
            channels: [0; JOINTS],
        };
        let mut first: Option<PathBuf> = None;
        let mut check_channels = |t: &LoadedTable, set: &mut TableSet| match &first {
            None => {
                set.channels = t.channels;
                first = Some(t.path.clone());
                Ok(())
            }
            Some(p) if set.channels != t.channels => Err(TableError::Unplayable {
                path: t.path.clone(),
                why: format!(
                    "its channel map differs from that of '{}'; export every table from the same robot file",
                    p.display()
                ),
            }),
            Some(_) => Ok(()),
        };
        for &g in &gaits {
            let t = LoadedTable::load(&dir.join(format!("{}.bin", g.name())), g.id())?;
            check_channels(&t, &mut set)?;
            set.gaits[g.index()] = Some(t);
        }
        for &a in &gaits {
            for &b in &gaits {
                if a == b {
                    continue;
                }
                let path =
                    dir.join("transitions")
                        .join(format!("{}-to-{}.bin", a.name(), b.name()));
                let t = LoadedTable::load(&path, 256 * a.id() + b.id())?;
                check_channels(&t, &mut set)?;
                if t.records.last().is_some_and(|r| r.body_um[..2] != [0, 0]) {
                    return Err(TableError::Unplayable {
                        path,
                        why: "a transition must end with the body where it started".to_string(),
                    });
                }
                set.transitions[a.index()][b.index()] = Some(t);
            }
        }
        Ok(set)
    }

    /// The table of gait `g`, if loaded.
    pub fn gait(&self, g: Gait) -> Option<&LoadedTable> {
        self.gaits[g.index()].as_ref()
    }

    /// The transition table from `a` to `b`, if loaded.
    pub fn transition(&self, a: Gait, b: Gait) -> Option<&LoadedTable> {
        self.transitions[a.index()][b.index()].as_ref()
    }

    /// Every loaded table: gaits first, then transitions.
    pub fn all(&self) -> impl Iterator<Item = &LoadedTable> {
        self.gaits
            .iter()
            .flatten()
            .chain(self.transitions.iter().flatten().flatten())
    }
}
