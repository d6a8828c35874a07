//! Files in and out: the plumbing every stage shares, one module per job.
//!
//! - [`yaml`]: the YAML backend (serde-saphyr) and [`FileError`], the one
//!   error type of every input file (robot, gait, policy, world), with the
//!   file, line and column;
//! - [`validate`]: numbers read from those files (finite, positive, within
//!   bounds), with the field's name and position in every message;
//! - [`columns`]: CSV files with named columns in any order (sensor traces,
//!   calibration measurements) and their error type;
//! - [`atomic`]: writing a file so that no reader ever sees it half
//!   written.

pub mod atomic;
pub mod columns;
pub mod validate;
pub mod yaml;

pub use atomic::{AtomicFile, Durability, write_atomic};
pub use columns::CsvFileError;
pub use yaml::FileError;

/// SHA-256 of `bytes` as lower-case hex (the manifest's file digests).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
