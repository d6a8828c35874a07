//! Numbers read from input files: finite, positive, non-negative, within
//! bounds. Every failure is a [`FileError::Invalid`] naming the file, the
//! line and column of the value, the field and what was expected, in the
//! same words for every file format.

use std::path::Path;

use super::yaml::{FileError, Spanned, position};

/// A number with the position it was read from.
pub type Num = Spanned<f64>;

/// The checks of one file's values; `path` names the file in errors.
#[derive(Debug, Clone, Copy)]
pub struct Fields<'a> {
    path: &'a Path,
}

impl<'a> Fields<'a> {
    /// Checks for the values of `path`.
    pub fn new(path: &'a Path) -> Fields<'a> {
        Fields { path }
    }

    /// A validation error at `at` (line, column).
    pub fn error(&self, at: (u64, u64), message: String) -> FileError {
        FileError::invalid(self.path, at, message)
    }

    /// `Err` with a validation error at `at`.
    pub fn fail<T>(&self, at: (u64, u64), message: String) -> Result<T, FileError> {
        Err(self.error(at, message))
    }

    /// The value of `v`, which must be finite.
    pub fn finite(&self, v: &Num, what: &str) -> Result<f64, FileError> {
        if v.value.is_finite() {
            Ok(v.value)
        } else {
            self.fail(
                position(v),
                format!("{what} must be a finite number, got {}", v.value),
            )
        }
    }

    /// The value of `v`, or `default` when the field is absent; finite.
    pub fn finite_or(&self, v: Option<&Num>, what: &str, default: f64) -> Result<f64, FileError> {
        v.map_or(Ok(default), |v| self.finite(v, what))
    }

    /// The value of `v`, which must be finite and above 0.
    pub fn positive(&self, v: &Num, what: &str) -> Result<f64, FileError> {
        let x = self.finite(v, what)?;
        if x > 0.0 {
            Ok(x)
        } else {
            self.fail(position(v), format!("{what} must be positive, got {x}"))
        }
    }

    /// The value of `v`, which must be finite and at least 0.
    pub fn non_negative(&self, v: &Num, what: &str) -> Result<f64, FileError> {
        let x = self.finite(v, what)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            self.fail(position(v), format!("{what} must be >= 0, got {x}"))
        }
    }
}
