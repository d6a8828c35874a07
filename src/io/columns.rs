//! CSV files with named columns that may come in any order (sensor traces,
//! calibration measurements): the header check, the rows with their line
//! numbers, finite numbers with one-line errors, and the error type of
//! such files.

use std::path::{Path, PathBuf};

/// A CSV input file that cannot be used: unreadable, or a bad line.
#[derive(Debug, thiserror::Error)]
pub enum CsvFileError {
    /// The file could not be read.
    #[error("cannot read {what} '{path}': {message}")]
    Read {
        /// What the file is: `sensor trace`, `measurements`.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A line is malformed.
    #[error("{path}:{line}: {message}")]
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

impl CsvFileError {
    /// The error at a line of `path`.
    pub fn at(path: &Path, (line, message): LineError) -> CsvFileError {
        CsvFileError::Line {
            path: path.to_path_buf(),
            line,
            message,
        }
    }

    /// Opens `path` (a `what`, for the message) for reading.
    pub fn open(path: &Path, what: &'static str) -> Result<std::fs::File, CsvFileError> {
        std::fs::File::open(path).map_err(|e| CsvFileError::Read {
            what,
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }
}

/// The index of each of `wanted` in `headers`: every column once, no other
/// column. `what` names the file's kind in the message (`a trace`).
pub fn locate(
    headers: &csv::StringRecord,
    wanted: &[&str],
    what: &str,
) -> Result<Vec<usize>, String> {
    let list = wanted.join(",");
    let mut index = Vec::with_capacity(wanted.len());
    for name in wanted {
        let found: Vec<usize> = headers
            .iter()
            .enumerate()
            .filter(|(_, h)| h == name)
            .map(|(i, _)| i)
            .collect();
        match found.as_slice() {
            [i] => index.push(*i),
            [] => {
                return Err(format!(
                    "the header has no column '{name}'; {what} needs the columns {list}"
                ));
            }
            _ => return Err(format!("the header names column '{name}' twice")),
        }
    }
    if let Some(extra) = headers.iter().find(|h| !wanted.contains(h)) {
        return Err(format!(
            "unknown column '{extra}'; {what} has the columns {list}"
        ));
    }
    Ok(index)
}

/// What is wrong at a line of a CSV file (line 1 is the header).
pub type LineError = (u64, String);

/// A CSV file whose header names `names` in any order (trimmed fields).
pub struct NamedCsv<R: std::io::Read> {
    reader: csv::Reader<R>,
    index: Vec<usize>,
    names: Vec<String>,
    record: csv::StringRecord,
}

impl<R: std::io::Read> NamedCsv<R> {
    /// Reads and checks the header; `what` names the file's kind in the
    /// message (`a trace`).
    pub fn new(input: R, names: &[&str], what: &str) -> Result<Self, LineError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(input);
        let headers = reader
            .headers()
            .map_err(|e| (1, format!("cannot read the header line: {e}")))?
            .clone();
        let index = locate(&headers, names, what).map_err(|m| (1, m))?;
        Ok(NamedCsv {
            reader,
            index,
            names: names.iter().map(|n| n.to_string()).collect(),
            record: csv::StringRecord::new(),
        })
    }

    /// The next row, or `None` at the end of the file.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, LineError> {
        let more = self.reader.read_record(&mut self.record).map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            (line, format!("malformed CSV: {e}"))
        })?;
        if !more {
            return Ok(None);
        }
        Ok(Some(Row {
            line: self.record.position().map(|p| p.line()).unwrap_or(0),
            record: &self.record,
            index: &self.index,
            names: &self.names,
        }))
    }
}

/// One row of a [`NamedCsv`].
pub struct Row<'a> {
    /// Its 1-based line.
    pub line: u64,
    record: &'a csv::StringRecord,
    index: &'a [usize],
    names: &'a [String],
}

impl Row<'_> {
    /// The text of column `k` (in the order of the names).
    pub fn text(&self, k: usize) -> &str {
        self.index
            .get(k)
            .and_then(|&i| self.record.get(i))
            .unwrap_or("")
    }

    /// Column `k` as a finite number.
    pub fn number(&self, k: usize) -> Result<f64, LineError> {
        let text = self.text(k);
        let name = self.names.get(k).map_or("?", String::as_str);
        let v: f64 = text
            .parse()
            .map_err(|_| (self.line, format!("{name} '{text}' is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err((self.line, format!("{name} must be finite, got '{text}'")))
        }
    }
}
