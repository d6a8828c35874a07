//! The one module that talks to the YAML backend (serde-saphyr).
//!
//! Loaders deserialize into their own raw structs through [`from_str`] and
//! use [`Spanned`] for values whose position they report in validation
//! errors. Swapping the backend means changing this file only.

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
    serde_saphyr::from_str::<T>(text).map_err(|err| {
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
            // A hint about the backend's options means nothing to a user.
            .replace(", set DuplicateKeyPolicy in Options if acceptable", "");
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
