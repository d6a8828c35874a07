//! The one module that talks to the YAML backend (serde-saphyr).
//!
//! Loaders deserialize into their own raw structs through [`from_str`] and
//! use [`Spanned`] for values whose position they report in validation
//! errors. Swapping the backend means changing this file only.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// A value with the line and column it was read from.
pub use serde_saphyr::Spanned;

/// A YAML syntax or type error with its position in the input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct YamlError {
    /// 1-based line (0 when the backend gave none).
    pub line: u64,
    /// 1-based column (0 when the backend gave none).
    pub column: u64,
    /// What is wrong, on one line, without position.
    pub message: String,
}

/// Parses a YAML document into `T`, rejecting duplicate keys.
///
/// The error message is one line without the backend's source snippet (which
/// would name the input `<input>`); callers put the file path in front.
pub fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, YamlError> {
    // Strict: YAML 1.2 booleans only (`true`/`false`, not `yes`/`on`), and no
    // tags the files do not use (`!custom 2.2` is an error, not a number).
    let mut options = serde_saphyr::Options::default();
    options.strict_booleans = true;
    options.reject_unsupported_tags = true;
    serde_saphyr::from_str_with_options::<T>(text, options).map_err(|err| {
        let (line, column) = err
            .location()
            .map(|l| (l.line(), l.column()))
            .unwrap_or((0, 0));
        let plain = err.without_snippet().to_string();
        // The plain rendering ends with " at line L, column C"; we report the
        // position ourselves in `path:line:column:` form.
        let suffix = format!(" at line {line}, column {column}");
        let message = plain
            .strip_suffix(suffix.as_str())
            .unwrap_or(&plain)
            .replace(['\n', '\r'], " ")
            // A hint about the backend's API means nothing to a user.
            .replace(", set DuplicateKeyPolicy in Options if acceptable", "")
            .replace(
                "cannot deserialize null into string; use Option<String>",
                "a text value is required here, not null (~ or nothing)",
            )
            .replace(
                "invalid boolean (strict mode expects true/false)",
                "not a boolean: write true or false (yes, no, on and off are not booleans here)",
            );
        let message = if message.starts_with("unsupported tag") {
            format!("{message}: these files use no YAML tags")
        } else {
            message
        };
        let message = if message.contains("from_str_multiple") {
            "the file holds more than one YAML document (a second `---` line); keep one".to_string()
        } else {
            message
        };
        YamlError {
            line,
            column,
            message,
        }
    })
}

/// Line and column of a spanned value (1-based).
pub fn position<T>(value: &Spanned<T>) -> (u64, u64) {
    (value.referenced.line(), value.referenced.column())
}

/// Why an input file (robot, gait) could not be loaded. Every message
/// starts with the file, and the line and column where there is one.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file could not be read.
    #[error("cannot read {what} '{path}': {source}")]
    Read {
        /// `robot file`, `gait file`, …
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Malformed YAML, an unknown or missing field, a wrong type.
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        column: u64,
        /// What is wrong.
        message: String,
    },
    /// Well-formed, but a value is not acceptable.
    #[error("{path}:{line}:{column}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending value.
        line: u64,
        /// 1-based column of the offending value.
        column: u64,
        /// What is wrong and what was expected.
        message: String,
    },
}

impl FileError {
    /// A validation error at `at` (line, column) of `path`.
    pub fn invalid(path: &Path, at: (u64, u64), message: String) -> FileError {
        FileError::Invalid {
            path: path.to_path_buf(),
            line: at.0,
            column: at.1,
            message,
        }
    }
}

/// Reads `path` (a `what`, for the message) as text.
pub fn read(path: &Path, what: &'static str) -> Result<String, FileError> {
    std::fs::read_to_string(path).map_err(|source| FileError::Read {
        what,
        path: path.to_path_buf(),
        source,
    })
}

/// Parses `text` into `T`, naming `path` in errors.
pub fn parse<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, FileError> {
    from_str(text).map_err(|e| FileError::Syntax {
        path: path.to_path_buf(),
        line: e.line,
        column: e.column,
        message: e.message,
    })
}

/// Writes `value` as a YAML document (block style).
pub fn to_string<T: Serialize>(value: &T) -> Result<String, String> {
    serde_saphyr::to_string(value).map_err(|e| e.to_string())
}
