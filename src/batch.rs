//! Streaming batch IK and FK over CSV.
//!
//! Input is read record by record and every result is written before the
//! next record is read (through buffered I/O), so memory stays flat whatever
//! the input size. Formats (documented in README):
//!
//! - IK input `leg,x,y,z` → output `leg,x,y,z,q1,q2,q3,status`;
//! - FK input `leg,q1,q2,q3` → output
//!   `leg,q1,q2,q3,x,y,z,x_body,y_body,z_body,status`;
//!
//! either as CSV or as JSON lines with the same field names. `status` is
//! `ok` or a short reason: `too_far`, `too_close`, `limit_L{i}{j}`,
//! `non_finite`, `malformed`. Numbers are written in the shortest form that
//! reads back to the same `f64` (ryu), so nothing is lost in the file.

use std::borrow::Cow;
use std::io::{self, Read, Write};

use nalgebra::Point3;
use serde::Serialize;

use crate::kinematics::{IkError, foot_leg, solve_leg};
use crate::robot::{Knee, LegId, Robot};
use crate::units::AngleUnit;

/// The frame in which foot positions are given or reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Frame {
    /// The leg's DH base frame.
    #[default]
    Leg,
    /// The body frame.
    Body,
}

/// Output encoding of a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BatchFormat {
    /// CSV with a header line.
    #[default]
    Csv,
    /// One JSON object per line.
    JsonLines,
}

/// Settings of a batch run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchOptions {
    /// Frame of the foot positions (IK input; FK output has both).
    pub frame: Frame,
    /// Knee branch for IK; the robot's default when `None`.
    pub knee: Option<Knee>,
    /// Unit of the joint angles (IK output, FK input and output).
    pub unit: AngleUnit,
    /// Output encoding.
    pub format: BatchFormat,
    /// Stop at the first failed row with an error.
    pub strict: bool,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions {
            frame: Frame::Leg,
            knee: None,
            unit: AngleUnit::Degrees,
            format: BatchFormat::Csv,
            strict: false,
        }
    }
}

/// A row that did not give a result, for reporting.
#[derive(Debug, Clone, PartialEq)]
pub struct RowFailure {
    /// 1-based line number in the input.
    pub line: u64,
    /// The status code written for it.
    pub status: String,
    /// A sentence saying what is wrong.
    pub message: String,
}

/// What a batch run did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BatchSummary {
    /// Data rows read.
    pub rows: u64,
    /// Rows whose status is not `ok`.
    pub failed: u64,
    /// The first few failures (at most [`BatchSummary::KEPT_FAILURES`]).
    pub first_failures: Vec<RowFailure>,
}

impl BatchSummary {
    /// How many failures are kept for the report.
    pub const KEPT_FAILURES: usize = 10;
}

/// Why a batch stopped.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// Reading or writing failed.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// The CSV could not be parsed.
    #[error("line {line}: malformed CSV: {message}")]
    Csv {
        /// 1-based line.
        line: u64,
        /// Parser message.
        message: String,
    },
    /// The header is not the expected one.
    #[error("line 1: header must be '{expected}', found '{found}'")]
    Header {
        /// The header required.
        expected: &'static str,
        /// The header given.
        found: String,
    },
    /// In strict mode: the first row that failed.
    #[error("line {}: {}", .0.line, .0.message)]
    Row(RowFailure),
}

impl From<csv::Error> for BatchError {
    fn from(e: csv::Error) -> Self {
        let line = e.position().map(|p| p.line()).unwrap_or(0);
        match e.into_kind() {
            csv::ErrorKind::Io(io) => BatchError::Io(io),
            other => BatchError::Csv {
                line,
                message: format!("{other:?}"),
            },
        }
    }
}

const IK_HEADER: &str = "leg,x,y,z";
const FK_HEADER: &str = "leg,q1,q2,q3";
const IK_OUT_HEADER: [&str; 8] = ["leg", "x", "y", "z", "q1", "q2", "q3", "status"];
const FK_OUT_HEADER: [&str; 11] = [
    "leg", "q1", "q2", "q3", "x", "y", "z", "x_body", "y_body", "z_body", "status",
];

/// How often (in rows) the progress callback is called.
const PROGRESS_EVERY_ROWS: u64 = 1 << 15;

/// One parsed-or-not input row.
enum Parsed {
    Ok(LegId, [f64; 3]),
    Malformed(String),
}

fn parse_row(rec: &csv::ByteRecord, names: [&str; 3]) -> Parsed {
    if rec.len() != 4 {
        return Parsed::Malformed(format!("expected 4 fields, found {}", rec.len()));
    }
    let text = |i: usize| String::from_utf8_lossy(&rec[i]).into_owned();
    let Some(leg) = std::str::from_utf8(&rec[0])
        .ok()
        .and_then(|s| s.parse::<LegId>().ok())
    else {
        return Parsed::Malformed(format!(
            "leg '{}' is not 1, 2, 3, 4, FR, FL, BL or BR",
            text(0)
        ));
    };
    let mut v = [0.0; 3];
    for i in 0..3 {
        match std::str::from_utf8(&rec[i + 1])
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
        {
            Some(x) => v[i] = x,
            None => {
                return Parsed::Malformed(format!(
                    "{} '{}' is not a number",
                    names[i],
                    text(i + 1)
                ));
            }
        }
    }
    Parsed::Ok(leg, v)
}

fn check_header(
    rdr: &mut csv::Reader<impl Read>,
    expected: &'static str,
) -> Result<(), BatchError> {
    let found = rdr.byte_headers()?.clone();
    let names: Vec<String> = found
        .iter()
        .map(|f| String::from_utf8_lossy(f).trim().to_ascii_lowercase())
        .collect();
    let joined = names.join(",");
    if joined != expected {
        return Err(BatchError::Header {
            expected,
            found: joined,
        });
    }
    Ok(())
}

/// One output row: `leg`, the named values, `status`. The same row is
/// written as CSV fields or as a JSON object (non-finite numbers become
/// `null` in JSON).
struct Row<'a> {
    names: &'a [&'static str],
    leg: Option<LegId>,
    values: &'a [Option<f64>],
    status: &'a str,
}

impl Serialize for Row<'_> {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = ser.serialize_map(Some(self.names.len()))?;
        m.serialize_entry("leg", &self.leg.map(|l| l.number()))?;
        // Every field is present; values missing (malformed row, failed
        // solve) or non-finite are null.
        for (i, name) in self.names[1..self.names.len() - 1].iter().enumerate() {
            let v = self
                .values
                .get(i)
                .copied()
                .flatten()
                .filter(|x| x.is_finite());
            m.serialize_entry(name, &v)?;
        }
        m.serialize_entry("status", self.status)?;
        m.end()
    }
}

/// Output sink for both formats.
enum Sink<W: Write> {
    Csv(Box<csv::Writer<W>>),
    Json(io::BufWriter<W>),
}

impl<W: Write> Sink<W> {
    fn new(out: W, format: BatchFormat, names: &[&str]) -> Result<Self, BatchError> {
        Ok(match format {
            BatchFormat::Csv => {
                let mut w = csv::WriterBuilder::new()
                    .flexible(true)
                    .buffer_capacity(1 << 16)
                    .from_writer(out);
                w.write_record(names)?;
                Sink::Csv(Box::new(w))
            }
            BatchFormat::JsonLines => Sink::Json(io::BufWriter::with_capacity(1 << 16, out)),
        })
    }

    /// Writes a row; `raw` (a malformed input record) is echoed as-is in CSV.
    fn row(&mut self, row: &Row<'_>, raw: Option<&csv::ByteRecord>) -> Result<(), BatchError> {
        match self {
            Sink::Csv(w) => {
                let width = row.names.len();
                let mut written = 0;
                if let Some(raw) = raw {
                    for f in raw.iter().take(4) {
                        w.write_field(f)?;
                        written += 1;
                    }
                } else {
                    w.write_field(row.leg.map(leg_text).unwrap_or(""))?;
                    written += 1;
                    let mut buf = ryu::Buffer::new();
                    for v in row.values {
                        match v {
                            Some(x) => w.write_field(buf.format(*x))?,
                            None => w.write_field("")?,
                        }
                        written += 1;
                    }
                }
                for _ in written..width - 1 {
                    w.write_field("")?;
                }
                w.write_field(row.status)?;
                w.write_record(None::<&[u8]>)?;
            }
            Sink::Json(w) => {
                serde_json::to_writer(&mut *w, row).map_err(io::Error::from)?;
                w.write_all(b"\n")?;
            }
        }
        Ok(())
    }

    fn finish(self) -> Result<(), BatchError> {
        match self {
            Sink::Csv(mut w) => w.flush()?,
            Sink::Json(mut w) => w.flush()?,
        }
        Ok(())
    }
}

/// Counts failed rows, keeps the first few, and in strict mode turns the
/// first one into an error.
struct Failures {
    summary: BatchSummary,
    strict: bool,
}

impl Failures {
    fn record(&mut self, line: u64, status: &str, message: String) -> Result<(), BatchError> {
        let failure = RowFailure {
            line,
            status: status.to_string(),
            message,
        };
        if self.strict {
            return Err(BatchError::Row(failure));
        }
        self.summary.failed += 1;
        if self.summary.first_failures.len() < BatchSummary::KEPT_FAILURES {
            self.summary.first_failures.push(failure);
        }
        Ok(())
    }
}

/// The leg number as CSV text.
fn leg_text(leg: LegId) -> &'static str {
    ["1", "2", "3", "4"][leg.index()]
}

/// What one input row became: status, and output values (None = blank).
struct Outcome<const N: usize> {
    values: [Option<f64>; N],
    status: Cow<'static, str>,
    failure: Option<String>,
}

/// The shared streaming loop: header check, per-row parse, `compute`,
/// write, failure accounting, progress.
/// Column layout of one kind of batch.
struct Layout {
    header_in: &'static str,
    input_names: [&'static str; 3],
    header_out: &'static [&'static str],
}

fn stream<R: Read, W: Write, const N: usize>(
    input: R,
    output: W,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(u64),
    layout: &Layout,
    mut compute: impl FnMut(LegId, [f64; 3]) -> Outcome<N>,
) -> Result<BatchSummary, BatchError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .buffer_capacity(1 << 16)
        .from_reader(input);
    let Layout {
        header_in,
        input_names,
        header_out,
    } = *layout;
    check_header(&mut rdr, header_in)?;
    let mut sink = Sink::new(output, opts.format, header_out)?;
    let mut fails = Failures {
        summary: BatchSummary::default(),
        strict: opts.strict,
    };
    let mut rec = csv::ByteRecord::new();
    while rdr.read_byte_record(&mut rec)? {
        fails.summary.rows += 1;
        let pos = rec.position().cloned().unwrap_or_else(csv::Position::new);
        if fails.summary.rows % PROGRESS_EVERY_ROWS == 0 {
            progress(pos.byte());
        }
        match parse_row(&rec, input_names) {
            Parsed::Malformed(message) => {
                fails.record(pos.line(), "malformed", message)?;
                let row = Row {
                    names: header_out,
                    leg: None,
                    values: &[],
                    status: "malformed",
                };
                sink.row(&row, Some(&rec))?;
            }
            Parsed::Ok(leg, given) => {
                let out = compute(leg, given);
                if let Some(message) = out.failure {
                    fails.record(pos.line(), &out.status, message)?;
                }
                let mut values = [None; 12];
                values[..3].copy_from_slice(&given.map(Some));
                values[3..3 + N].copy_from_slice(&out.values);
                let row = Row {
                    names: header_out,
                    leg: Some(leg),
                    values: &values[..3 + N],
                    status: &out.status,
                };
                sink.row(&row, None)?;
            }
        }
    }
    progress(rdr.position().byte());
    sink.finish()?;
    Ok(fails.summary)
}

/// Streams IK over `input` (CSV `leg,x,y,z`) into `output`.
///
/// `progress` is called now and then with the number of input bytes read.
/// In strict mode the first malformed or unreachable row ends the run with
/// [`BatchError::Row`]; otherwise it is marked in the status column and
/// counted in the summary.
pub fn solve_stream<R: Read, W: Write>(
    robot: &Robot,
    input: R,
    output: W,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<BatchSummary, BatchError> {
    let knee = opts.knee.unwrap_or(robot.default_knee);
    let (frame, unit) = (opts.frame, opts.unit);
    stream(
        input,
        output,
        opts,
        progress,
        &Layout {
            header_in: IK_HEADER,
            input_names: ["x", "y", "z"],
            header_out: &IK_OUT_HEADER,
        },
        |leg_id, p| {
            let leg = robot.leg(leg_id);
            if let Some(i) = p.iter().position(|v| !v.is_finite()) {
                let e = IkError::NonFinite {
                    leg: leg_id,
                    axis: ['x', 'y', 'z'][i],
                    value: p[i],
                };
                return Outcome {
                    values: [None; 3],
                    status: Cow::Borrowed("non_finite"),
                    failure: Some(e.to_string()),
                };
            }
            let target = Point3::new(p[0], p[1], p[2]);
            let target_leg = match frame {
                Frame::Leg => target,
                Frame::Body => leg.leg_from_body_point(&target),
            };
            match solve_leg(leg, &target_leg, knee) {
                Ok(sol) => Outcome {
                    values: sol.q_rad.map(|a| Some(unit.from_rad(a))),
                    status: Cow::Borrowed("ok"),
                    failure: None,
                },
                Err(e) => Outcome {
                    values: [None; 3],
                    status: match &e {
                        IkError::NonFinite { .. } => Cow::Borrowed("non_finite"),
                        IkError::Unreachable { reason, .. } => Cow::Owned(reason.code(leg_id)),
                    },
                    failure: Some(e.to_string()),
                },
            }
        },
    )
}

/// Streams FK over `input` (CSV `leg,q1,q2,q3`, angles in `opts.unit`) into
/// `output`. Rows whose angles leave the joint limits still get positions
/// but are marked `limit_L{i}{j}` and counted as failed.
pub fn fk_stream<R: Read, W: Write>(
    robot: &Robot,
    input: R,
    output: W,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<BatchSummary, BatchError> {
    let unit = opts.unit;
    stream(
        input,
        output,
        opts,
        progress,
        &Layout {
            header_in: FK_HEADER,
            input_names: ["q1", "q2", "q3"],
            header_out: &FK_OUT_HEADER,
        },
        |leg_id, q_in| {
            let leg = robot.leg(leg_id);
            if let Some(i) = q_in.iter().position(|v| !v.is_finite()) {
                return Outcome {
                    values: [None; 6],
                    status: Cow::Borrowed("non_finite"),
                    failure: Some(format!(
                        "{leg_id}: q{} = {} is not a finite number",
                        i + 1,
                        q_in[i]
                    )),
                };
            }
            let q_rad = q_in.map(|a| unit.to_rad(a));
            let l = foot_leg(leg, &q_rad);
            let b = leg.body_from_leg_point(&l);
            let values = [l.x, l.y, l.z, b.x, b.y, b.z].map(Some);
            match (0..3).find(|&j| !leg.limits[j].contains(q_rad[j])) {
                None => Outcome {
                    values,
                    status: Cow::Borrowed("ok"),
                    failure: None,
                },
                Some(j) => Outcome {
                    values,
                    status: Cow::Owned(format!("limit_{}", leg_id.joint_name(j + 1))),
                    failure: Some(format!(
                        "{leg_id}: q{} = {} {} is outside the joint limits",
                        j + 1,
                        q_in[j],
                        unit.name()
                    )),
                },
            }
        },
    )
}
