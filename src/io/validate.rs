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

/// A number for a message: as written for ordinary magnitudes, in
/// scientific notation for huge or tiny ones (`1e308`, not 309 digits).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The closed range a number read from a file must lie in, with its unit
/// for messages. Every number of every input file has one, documented with
/// the format, so that every quantity derived from the file stays finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Whether `min` itself is excluded (lengths that must be positive).
    pub min_exclusive: bool,
    /// The unit, for messages (`mm`, `deg`, `kg`).
    pub unit: &'static str,
}

impl Bound {
    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64, unit: &'static str) -> Bound {
        Bound {
            min,
            max,
            min_exclusive: false,
            unit,
        }
    }

    /// `(min, max]`.
    pub const fn above(min: f64, max: f64, unit: &'static str) -> Bound {
        Bound {
            min,
            max,
            min_exclusive: true,
            unit,
        }
    }

    /// True when `v` lies inside (NaN never does).
    pub fn contains(&self, v: f64) -> bool {
        let low_ok = if self.min_exclusive {
            v > self.min
        } else {
            v >= self.min
        };
        low_ok && v <= self.max
    }

    /// `[0, 10000] mm`, `(0, 1000] kg`.
    pub fn describe(&self) -> String {
        format!(
            "{}{}, {}] {}",
            if self.min_exclusive { "(" } else { "[" },
            self.min,
            self.max,
            self.unit
        )
    }
}

impl Fields<'_> {
    /// The value of `v`, which must lie within `bound`.
    pub fn within(&self, v: &Num, what: &str, bound: Bound) -> Result<f64, FileError> {
        self.check_within(v.value, position(v), what, bound)
    }

    /// The value of `v` (or `default` when absent), within `bound`.
    pub fn within_or(
        &self,
        v: Option<&Num>,
        what: &str,
        bound: Bound,
        default: f64,
    ) -> Result<f64, FileError> {
        v.map_or(Ok(default), |v| self.within(v, what, bound))
    }

    /// `value` (read at `at`), which must lie within `bound`.
    pub fn check_within(
        &self,
        value: f64,
        at: (u64, u64),
        what: &str,
        bound: Bound,
    ) -> Result<f64, FileError> {
        if !value.is_finite() {
            return self.fail(at, format!("{what} must be a finite number, got {value}"));
        }
        if bound.contains(value) {
            return Ok(value);
        }
        let v = number(value);
        let message = match (bound.min == 0.0, bound.min_exclusive) {
            (true, true) if value <= 0.0 => format!("{what} must be positive, got {v}"),
            (true, false) if value < 0.0 => format!("{what} must be >= 0, got {v}"),
            _ => format!("{what} must lie within {}, got {v}", bound.describe()),
        };
        self.fail(at, message)
    }

    /// Every value of a list read at `at`, each within `bound`; `what` names
    /// the list (`body.com_mm`).
    pub fn each_within<const N: usize>(
        &self,
        values: [f64; N],
        at: (u64, u64),
        what: &str,
        bound: Bound,
    ) -> Result<[f64; N], FileError> {
        for (k, &v) in values.iter().enumerate() {
            self.check_within(v, at, &format!("{what}[{k}]"), bound)?;
        }
        Ok(values)
    }
}
