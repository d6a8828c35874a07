//! Loading the exported binary tables into memory for the controller.
//!
//! Every file goes through the validating loader [`spider_table::decode`]
//! and the controller's checks [`spider_table::check_playable`] (PWM
//! units, format version 2, the gait id of its file name, a last frame
//! with all four feet down; transitions bring the body back); then the set
//! is checked as a whole (one channel map, the transitions the policy
//! needs). After loading, the controller only indexes arrays: nothing is
//! allocated per frame.

use std::path::{Path, PathBuf};

use super::Gait;
use spider_table::{BinaryError, FrameRecord, JOINTS, PlayableError};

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
    #[error("table '{path}' cannot be played: {source}")]
    Unplayable {
        /// The file.
        path: PathBuf,
        /// Why.
        source: PlayableError,
    },
    /// The set's manifest says its files are not all from one export.
    #[error(transparent)]
    Set(#[from] crate::export::SetError),
    /// A table made for another robot than the rest of the set.
    #[error(
        "table '{path}' cannot be played: its channel map differs from that of '{first}'; export every table from the same robot file"
    )]
    ChannelMap {
        /// The file.
        path: PathBuf,
        /// The first table of the set.
        first: PathBuf,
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
    /// Body turn per cycle (µrad, counter-clockwise positive; 0 for a
    /// straight gait).
    pub turn_urad: i32,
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
        Self::from_bytes(&read(path)?, path, id)
    }

    /// Validates `bytes` (read from `path`) as a playable table with gait id
    /// `id`; a transition table must also bring the body back.
    pub fn from_bytes(bytes: &[u8], path: &Path, id: u16) -> Result<LoadedTable, TableError> {
        let view = spider_table::decode(bytes).map_err(|source| TableError::Invalid {
            path: path.to_path_buf(),
            source,
        })?;
        let is_transition = id > 0xff;
        let playable = if is_transition {
            spider_table::check_transition(&view, id)
        } else {
            spider_table::check_playable(&view, id)
        };
        playable.map_err(|source| TableError::Unplayable {
            path: path.to_path_buf(),
            source,
        })?;
        let h = view.header;
        let n = h.frame_count as usize;
        // A playable table has pulse widths and a record for every frame.
        let pulses_us: Vec<[u16; JOINTS]> = (0..n).filter_map(|k| view.pulses_us(k)).collect();
        let records: Vec<FrameRecord> = (0..n).filter_map(|k| view.record(k)).collect();
        Ok(LoadedTable {
            name: h.name_str().to_string(),
            path: path.to_path_buf(),
            frame_period_us: h.frame_period_us,
            stride_um: h.stride_um,
            turn_urad: h.turn_urad,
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
}

/// The bytes of a table file.
fn read(path: &Path) -> Result<Vec<u8>, TableError> {
    std::fs::read(path).map_err(|source| TableError::Read {
        path: path.to_path_buf(),
        source,
    })
}

impl spider_table::Table for LoadedTable {
    fn frame_count(&self) -> usize {
        self.pulses_us.len()
    }
    fn frame_period_us(&self) -> u32 {
        self.frame_period_us
    }
    fn pulses_us(&self, frame: usize) -> Option<[u16; JOINTS]> {
        self.pulses_us.get(frame).copied()
    }
    fn record(&self, frame: usize) -> Option<FrameRecord> {
        self.records.get(frame).copied()
    }
}

/// The gaits and the transitions between them, as exported into one
/// folder by `spider-gait export` (`NAME.bin`, `transitions/A-to-B.bin`).
#[derive(Debug, Clone, PartialEq)]
pub struct TableSet {
    gaits: [Option<LoadedTable>; Gait::ALL.len()],
    transitions: [[Option<LoadedTable>; Gait::ALL.len()]; Gait::ALL.len()],
    /// The channel map shared by every table.
    pub channels: [u8; JOINTS],
}

impl TableSet {
    /// Loads `forward` and every gait in `needed` with the transitions
    /// between all of them from `dir`. Any missing or invalid file is an
    /// error: the controller must not discover it while walking. When the
    /// folder has the `manifest.json` of an export, every file must be the
    /// one it records (a torn set is refused, naming the file).
    pub fn load(dir: &Path, needed: &[Gait]) -> Result<TableSet, TableError> {
        let manifest = crate::export::SetManifest::read(dir)?;
        let load = |rel: String, id: u16| -> Result<LoadedTable, TableError> {
            let path = dir.join(&rel);
            let bytes = read(&path)?;
            if let Some(m) = &manifest {
                m.check(&rel, &bytes)?;
            }
            LoadedTable::from_bytes(&bytes, &path, id)
        };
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
            Some(p) if set.channels != t.channels => Err(TableError::ChannelMap {
                path: t.path.clone(),
                first: p.clone(),
            }),
            Some(_) => Ok(()),
        };
        for &g in &gaits {
            let t = load(format!("{}.bin", g.name()), g.id())?;
            check_channels(&t, &mut set)?;
            set.gaits[g.index()] = Some(t);
        }
        for &a in &gaits {
            for &b in &gaits {
                if a == b {
                    continue;
                }
                let rel = format!("transitions/{}-to-{}.bin", a.name(), b.name());
                let id = spider_table::transition_id(a.id(), b.id());
                let t = load(rel, id)?;
                check_channels(&t, &mut set)?;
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

/// The player's view of the set: gaits by [`Gait::index`].
impl spider_table::Tables for TableSet {
    type Table = LoadedTable;
    fn gait(&self, gait: usize) -> Option<&LoadedTable> {
        self.gaits.get(gait)?.as_ref()
    }
    fn transition(&self, from: usize, to: usize) -> Option<&LoadedTable> {
        self.transitions.get(from)?.get(to)?.as_ref()
    }
}
