//! An exported table set read back: its manifest, and whether the files in
//! the folder are the ones it records.
//!
//! `spider-gait export` writes every file of a set complete and on disk
//! before it renames any into place, and the manifest last
//! ([`super::job`]). An interrupted export therefore leaves either the old
//! set, or a set whose manifest does not match its files: **torn**. Every
//! consumer in spider-kit ([`crate::runtime::TableSet::load`],
//! `spider-run`, `spider-gait inspect`) checks the files it reads against
//! the manifest's SHA-256 digests and refuses a torn set, naming the file.
//! A folder without `manifest.json` (tables copied by hand) is not checked.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::job::MANIFEST;
use crate::io::sha256_hex;

/// Why a set cannot be trusted.
#[derive(Debug, thiserror::Error)]
pub enum SetError {
    /// The manifest exists but cannot be read.
    #[error("cannot read the manifest '{path}': {source}")]
    Read {
        /// The manifest.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The manifest is not one spider-gait wrote.
    #[error("the manifest '{path}' is not a spider-kit manifest: {message}")]
    Malformed {
        /// The manifest.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file is not the one the manifest records.
    #[error(
        "the table set in '{dir}' is torn: '{file}' {why} (an export was interrupted, or files were copied from another export); export the set again"
    )]
    Torn {
        /// The set's folder.
        dir: PathBuf,
        /// The file.
        file: PathBuf,
        /// What does not match.
        why: &'static str,
    },
}

/// The file digests a manifest records, by path inside the set's folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetManifest {
    dir: PathBuf,
    files: BTreeMap<String, String>,
}

#[derive(Deserialize)]
struct RawManifest {
    tool: String,
    gaits: Vec<RawGait>,
    #[serde(default)]
    transitions: Vec<RawGait>,
    #[serde(default)]
    support_files: Vec<RawFile>,
}

#[derive(Deserialize)]
struct RawGait {
    files: Vec<RawFile>,
}

#[derive(Deserialize)]
struct RawFile {
    path: String,
    sha256: String,
}

impl SetManifest {
    /// The manifest of the set in `dir`, or `None` when there is none.
    pub fn read(dir: &Path) -> Result<Option<SetManifest>, SetError> {
        let path = dir.join(MANIFEST);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(SetError::Read { path, source }),
        };
        let malformed = |message: String| SetError::Malformed {
            path: path.clone(),
            message,
        };
        let raw: RawManifest =
            serde_json::from_slice(&bytes).map_err(|e| malformed(e.to_string()))?;
        if raw.tool != "spider-kit" {
            return Err(malformed(format!("its tool is '{}'", raw.tool)));
        }
        let files = raw
            .gaits
            .iter()
            .chain(&raw.transitions)
            .flat_map(|g| &g.files)
            .chain(&raw.support_files)
            .map(|f| (f.path.clone(), f.sha256.clone()))
            .collect();
        Ok(Some(SetManifest {
            dir: dir.to_path_buf(),
            files,
        }))
    }

    /// The files the manifest lists (paths inside the set's folder).
    pub fn files(&self) -> impl Iterator<Item = &str> {
        self.files.keys().map(String::as_str)
    }

    /// Checks that `bytes`, read from `rel` inside the set's folder, are
    /// the file the manifest records.
    pub fn check(&self, rel: &str, bytes: &[u8]) -> Result<(), SetError> {
        let torn = |why| SetError::Torn {
            dir: self.dir.clone(),
            file: self.dir.join(rel),
            why,
        };
        match self.files.get(rel) {
            None => Err(torn("is not part of the export its manifest records")),
            Some(sha) if *sha != sha256_hex(bytes) => {
                Err(torn("does not have the SHA-256 its manifest records"))
            }
            Some(_) => Ok(()),
        }
    }

    /// Checks every file the manifest lists; the first problem found, in
    /// path order.
    pub fn check_all(&self) -> Result<usize, SetError> {
        for rel in self.files.keys() {
            let path = self.dir.join(rel);
            let bytes = std::fs::read(&path).map_err(|_| SetError::Torn {
                dir: self.dir.clone(),
                file: path.clone(),
                why: "is listed in its manifest but cannot be read",
            })?;
            self.check(rel, &bytes)?;
        }
        Ok(self.files.len())
    }
}
