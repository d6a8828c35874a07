//! Streaming batch IK and FK over CSV.
//!
//! Three stages: one thread reads and parses the CSV; two threads solve
//! (IK and its FK check, or FK) and format alternate chunks; the calling
//! thread takes the solved chunks back in input order, counts failures and
//! writes. Chunks of [`CHUNK_ROWS`] rows pass through channels holding at
//! most [`CHANNEL_CHUNKS`] of them and come back to the reader for reuse,
//! so memory stays flat whatever the input size; rows come out in input
//! order and the first failures reported are the first in the input,
//! whatever thread solved them. A failed row keeps its error and its
//! message is written only for the rows reported, so it costs what a good
//! row costs. Formats (documented in README):
//!
//! - IK input `leg,x,y,z` → output `leg,x,y,z,q1,q2,q3,status`;
//! - FK input `leg,q1,q2,q3` → output
//!   `leg,q1,q2,q3,x,y,z,x_body,y_body,z_body,status`;
//!
//! either as CSV or as JSON lines with the same field names. `status` is
//! `ok` or a short reason: `too_far`, `too_close`, `limit_L{i}{j}`,
//! `non_finite`, `malformed`. In CSV the input columns are echoed as given
//! (trimmed); computed numbers are written in the shortest form that reads
//! back to the same `f64` (zmij), so nothing is lost in the file.

use std::io::{self, Read, Write};
use std::ops::Range;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use nalgebra::Point3;
use serde::Serialize;

use super::{IkError, IkSolution, JointAngles, foot_leg, solve_leg};
use crate::robot::{Knee, LegId, Robot};
use crate::units::AngleUnit;

/// The frame in which foot positions are given or reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FootFrame {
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
    pub frame: FootFrame,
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
            frame: FootFrame::Leg,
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
    /// Reading the input failed.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// Writing the output failed (a closed pipe, a full disk).
    #[error("{0}")]
    Write(io::Error),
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

/// Rows per chunk handed from the reading thread to the solving thread.
pub const CHUNK_ROWS: usize = 4096;
/// Chunks the channel holds at most (bounds memory).
pub const CHANNEL_CHUNKS: usize = 4;

/// Column layout of one kind of batch.
struct Layout {
    header_in: &'static str,
    input_names: [&'static str; 3],
    header_out: &'static [&'static str],
}

/// One input row: its trimmed raw fields (ranges into the chunk's bytes,
/// for echoing) and what they parse to.
struct InRow {
    line: u64,
    fields: [Range<u32>; 4],
    field_count: usize,
    parsed: Result<(LegId, [f64; 3]), String>,
}

/// Rows read and parsed, then solved (`outcomes`, one per row; `None` for
/// a malformed row, and `failures` for the rows that failed, in order),
/// then counted, formatted and written.
struct Chunk<const N: usize> {
    rows: Vec<InRow>,
    raw: Vec<u8>,
    end_byte: u64,
    outcomes: Vec<Option<Outcome<N>>>,
    /// Index in `rows` of each failed row and why (`None`: malformed, the
    /// message is in the row).
    failures: Vec<(usize, Option<Failure>)>,
    /// The rows as output text.
    text: Vec<u8>,
}

impl<const N: usize> Chunk<N> {
    fn new() -> Chunk<N> {
        Chunk {
            rows: Vec::with_capacity(CHUNK_ROWS),
            raw: Vec::with_capacity(CHUNK_ROWS * 32),
            end_byte: 0,
            outcomes: Vec::with_capacity(CHUNK_ROWS),
            failures: Vec::new(),
            text: Vec::new(),
        }
    }

    /// Empties the chunk for reuse, keeping its allocations.
    fn clear(&mut self) {
        self.rows.clear();
        self.raw.clear();
        self.outcomes.clear();
        self.failures.clear();
    }

    fn field(&self, row: &InRow, i: usize) -> &[u8] {
        let r = &row.fields[i];
        &self.raw[r.start as usize..r.end as usize]
    }

    fn push(&mut self, rec: &csv::ByteRecord, names: [&str; 3]) {
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        // One copy of the whole record; the fields are trimmed ranges in it.
        let base = self.raw.len();
        let bytes = rec.as_slice();
        self.raw.extend_from_slice(bytes);
        let mut fields: [Range<u32>; 4] = [0..0, 0..0, 0..0, 0..0];
        for (i, slot) in fields.iter_mut().enumerate().take(rec.len()) {
            let r = rec.range(i).unwrap_or(0..0);
            let field = &bytes[r.clone()];
            let start = r.start + (field.len() - field.trim_ascii_start().len());
            let end = r.end - (field.len() - field.trim_ascii_end().len());
            *slot = (base + start) as u32..(base + end.max(start)) as u32;
        }
        let mut row = InRow {
            line,
            fields,
            field_count: rec.len(),
            parsed: Err(String::new()),
        };
        row.parsed = self.parse(&row, names);
        self.rows.push(row);
    }

    /// The row's leg and three numbers. The common forms are read straight
    /// from the bytes (`LegId::from_ascii`, `lexical`, which accepts
    /// exactly what `str::parse::<f64>` accepts); anything else takes the
    /// `str` route, so the accepted forms are those of `str::parse`.
    fn parse(&self, row: &InRow, names: [&str; 3]) -> Result<(LegId, [f64; 3]), String> {
        if row.field_count != 4 {
            return Err(format!("expected 4 fields, found {}", row.field_count));
        }
        let text = |i: usize| String::from_utf8_lossy(self.field(row, i)).into_owned();
        let leg_field = self.field(row, 0);
        let leg = LegId::from_ascii(leg_field)
            .or_else(|| {
                std::str::from_utf8(leg_field)
                    .ok()
                    .and_then(|s| s.parse::<LegId>().ok())
            })
            .ok_or_else(|| format!("leg '{}' is not 1, 2, 3, 4, FR, FL, BL or BR", text(0)))?;
        let mut v = [0.0; 3];
        for (i, slot) in v.iter_mut().enumerate() {
            *slot = parse_f64(self.field(row, i + 1))
                .ok_or_else(|| format!("{} '{}' is not a number", names[i], text(i + 1)))?;
        }
        Ok((leg, v))
    }
}

/// A number field as `str::parse::<f64>` reads it, without the UTF-8 check
/// (lexical's grammar is the same; a test compares the two).
fn parse_f64(field: &[u8]) -> Option<f64> {
    <f64 as lexical_parse_float::FromLexical>::from_lexical(field).ok()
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

/// The reading thread: header check, then chunks of parsed rows until the
/// end of the input, an error, or the consumer hanging up. Message k (a
/// chunk or the error that ends the input) goes to solver k mod
/// [`SOLVERS`].
fn read_chunks<R: Read, const N: usize>(
    input: R,
    layout: &Layout,
    solvers: Vec<SyncSender<Message<N>>>,
    recycled: Receiver<Chunk<N>>,
) {
    let mut sent = 0usize;
    let mut send = |message: Message<N>| {
        let ok = solvers[sent % solvers.len()].send(message).is_ok();
        sent += 1;
        ok
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .buffer_capacity(1 << 16)
        .from_reader(input);
    if let Err(e) = check_header(&mut rdr, layout.header_in) {
        send(Err(e));
        return;
    }
    let mut rec = csv::ByteRecord::new();
    loop {
        // Reuse the chunks already written: no fresh pages per chunk.
        let mut chunk = match recycled.try_recv() {
            Ok(mut c) => {
                c.clear();
                c
            }
            Err(_) => Chunk::new(),
        };
        let mut done = false;
        let mut failure = None;
        while chunk.rows.len() < CHUNK_ROWS {
            match rdr.read_byte_record(&mut rec) {
                Ok(true) => chunk.push(&rec, layout.input_names),
                Ok(false) => {
                    done = true;
                    break;
                }
                Err(e) => {
                    failure = Some(BatchError::from(e));
                    break;
                }
            }
        }
        chunk.end_byte = rdr.position().byte();
        if !send(Ok(chunk)) {
            return;
        }
        if let Some(e) = failure {
            send(Err(e));
            return;
        }
        if done {
            return;
        }
    }
}

/// One output row of JSON lines: `leg`, the named values, `status`, as a
/// JSON object (every field present; unknown or non-finite numbers are
/// `null`). CSV rows are written by [`Formatter`] directly.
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

/// Appends `field` as one CSV field, quoted when it holds a delimiter,
/// quote or line break (RFC 4180).
fn push_csv_field(out: &mut Vec<u8>, field: &[u8]) {
    if field
        .iter()
        .any(|&b| matches!(b, b',' | b'"' | b'\n' | b'\r'))
    {
        out.push(b'"');
        for &b in field {
            if b == b'"' {
                out.push(b'"');
            }
            out.push(b);
        }
        out.push(b'"');
    } else {
        out.extend_from_slice(field);
    }
}

/// The leg number as CSV text.
fn leg_text(leg: LegId) -> &'static [u8] {
    [b"1", b"2", b"3", b"4"][leg.index()]
}

/// A solving thread's formatter: turns a solved chunk's rows into output
/// text (`Chunk::text`), so that formatting runs on the solving threads and
/// the writer only writes.
struct Formatter {
    buf: Vec<u8>,
    format: BatchFormat,
    float: zmij::Buffer,
}

impl Formatter {
    fn new(format: BatchFormat) -> Formatter {
        Formatter {
            buf: Vec::new(),
            format,
            float: zmij::Buffer::new(),
        }
    }

    /// Formats every row of a solved chunk into its `text`.
    fn chunk<const N: usize>(&mut self, chunk: &mut Chunk<N>, layout: &Layout) {
        // The chunk's text buffer, borrowed while its rows are read.
        self.buf = std::mem::take(&mut chunk.text);
        self.buf.clear();
        self.rows(chunk, layout);
        chunk.text = std::mem::take(&mut self.buf);
    }

    fn rows<const N: usize>(&mut self, chunk: &Chunk<N>, layout: &Layout) {
        for (input, outcome) in chunk.rows.iter().zip(&chunk.outcomes) {
            match (&input.parsed, outcome, self.format) {
                (Ok((leg, _)), Some(out), BatchFormat::Csv) => {
                    self.parsed_csv_row(chunk, input, *leg, out)
                }
                (_, _, BatchFormat::Csv) => self.malformed_csv_row(chunk, input, layout),
                (Ok((leg, given)), Some(out), BatchFormat::JsonLines) => {
                    let mut values = [None; 12];
                    values[..3].copy_from_slice(&given.map(Some));
                    values[3..3 + N].copy_from_slice(&out.values);
                    self.json_row(&Row {
                        names: layout.header_out,
                        leg: Some(*leg),
                        values: &values[..3 + N],
                        status: out.status,
                    });
                }
                (_, _, BatchFormat::JsonLines) => self.json_row(&Row {
                    names: layout.header_out,
                    leg: None,
                    values: &[],
                    status: "malformed",
                }),
            }
        }
    }

    /// A CSV row whose input parsed: its fields are a leg and numbers as
    /// given, with no delimiter, quote or line break, so they are echoed
    /// without quoting.
    fn parsed_csv_row<const N: usize>(
        &mut self,
        chunk: &Chunk<N>,
        input: &InRow,
        leg: LegId,
        out: &Outcome<N>,
    ) {
        self.buf.extend_from_slice(leg_text(leg));
        for i in 1..4 {
            self.buf.push(b',');
            self.buf.extend_from_slice(chunk.field(input, i));
        }
        for v in &out.values {
            self.buf.push(b',');
            if let Some(v) = v {
                self.buf.extend_from_slice(self.float.format(*v).as_bytes());
            }
        }
        self.buf.push(b',');
        self.buf.extend_from_slice(out.status.as_bytes());
        self.buf.push(b'\n');
    }

    /// A CSV row whose input did not parse: its first four fields echoed
    /// (quoted where they need it; a row with fewer has empty ranges for
    /// the missing ones, so they come out empty), the computed columns
    /// empty, and the status.
    fn malformed_csv_row<const N: usize>(
        &mut self,
        chunk: &Chunk<N>,
        input: &InRow,
        layout: &Layout,
    ) {
        push_csv_field(&mut self.buf, chunk.field(input, 0));
        for i in 1..4 {
            self.buf.push(b',');
            push_csv_field(&mut self.buf, chunk.field(input, i));
        }
        // The output columns but the echoed four and the status.
        let computed = layout.header_out.len() - 5;
        self.buf.extend(std::iter::repeat_n(b',', computed));
        self.buf.extend_from_slice(b",malformed\n");
    }

    /// One row as a JSON object on its line.
    fn json_row(&mut self, row: &Row<'_>) {
        // Serialising a map of numbers, strings and nulls into a Vec cannot
        // fail.
        let _ = serde_json::to_writer(&mut self.buf, row);
        self.buf.push(b'\n');
    }
}

/// Counts failed rows, keeps the first few, and in strict mode turns the
/// first one into an error.
struct Failures {
    summary: BatchSummary,
    strict: bool,
}

impl Failures {
    /// Counts a failed row; `message` is called only when the row is kept
    /// for the report or stops a strict run.
    fn record(
        &mut self,
        line: u64,
        status: &str,
        message: impl FnOnce() -> String,
    ) -> Result<(), BatchError> {
        let kept = self.summary.first_failures.len() < BatchSummary::KEPT_FAILURES;
        if !self.strict && !kept {
            self.summary.failed += 1;
            return Ok(());
        }
        let failure = RowFailure {
            line,
            status: status.to_string(),
            message: message(),
        };
        if self.strict {
            return Err(BatchError::Row(failure));
        }
        self.summary.failed += 1;
        self.summary.first_failures.push(failure);
        Ok(())
    }
}

/// What one input row became: status, and output values (None = blank).
#[derive(Clone, Copy)]
struct Outcome<const N: usize> {
    values: [Option<f64>; N],
    status: &'static str,
}

/// A row's outcome and, if it failed, why. The failure keeps its error,
/// not its message: the message is written only for the rows that are
/// reported, so a failed row costs what a good one does.
type Computed<const N: usize> = (Outcome<N>, Option<Failure>);

/// Why a row failed, formatted only when it is reported.
#[derive(Debug, Clone, Copy)]
enum Failure {
    Ik(IkError),
    FkNonFinite(FkNonFinite),
    FkLimit {
        leg: LegId,
        joint: usize,
        value: f64,
        unit: AngleUnit,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Ik(e) => e.fmt(f),
            Failure::FkNonFinite(e) => e.fmt(f),
            Failure::FkLimit {
                leg,
                joint,
                value,
                unit,
            } => write!(
                f,
                "{leg}: q{joint} = {value} {} is outside the joint limits",
                unit.name()
            ),
        }
    }
}

/// Solves every row of a chunk: its outcomes, and its failures in order.
fn solve_chunk<const N: usize>(
    chunk: &mut Chunk<N>,
    compute: &impl Fn(LegId, [f64; 3]) -> Computed<N>,
) {
    chunk.outcomes.clear();
    chunk.failures.clear();
    for (i, input) in chunk.rows.iter().enumerate() {
        let outcome = match &input.parsed {
            Err(_) => {
                chunk.failures.push((i, None));
                None
            }
            Ok((leg, given)) => {
                let (out, failure) = compute(*leg, *given);
                if failure.is_some() {
                    chunk.failures.push((i, failure));
                }
                Some(out)
            }
        };
        chunk.outcomes.push(outcome);
    }
}

/// Counts a solved chunk's rows and failures, in input order.
fn count_chunk<const N: usize>(chunk: &Chunk<N>, fails: &mut Failures) -> Result<(), BatchError> {
    fails.summary.rows += chunk.rows.len() as u64;
    for (i, failure) in &chunk.failures {
        let row = &chunk.rows[*i];
        match (failure, &row.parsed, &chunk.outcomes[*i]) {
            (Some(failure), _, Some(out)) => {
                fails.record(row.line, out.status, || failure.to_string())?
            }
            (_, Err(message), _) => fails.record(row.line, "malformed", || message.clone())?,
            // Not produced by `solve_chunk`.
            _ => fails.record(row.line, "malformed", String::new)?,
        }
    }
    Ok(())
}

/// Threads that solve chunks. Solving (IK and its FK check) is the
/// heaviest stage; two solvers beside the reader and the writer keep two
/// cores busy.
const SOLVERS: usize = 2;

/// A chunk of parsed rows, or the error that ended the input.
type Message<const N: usize> = Result<Chunk<N>, BatchError>;

/// Runs the stages: the reading thread (parse) hands chunk k to solver
/// k mod [`SOLVERS`]; the calling thread takes the solved chunks back in
/// the same order, counts failures, reports progress, formats and writes;
/// written chunks go back to the reader for reuse. Rows come out in input
/// order, and the first failures are the first in the input.
fn stream<R: Read + Send, W: Write + Send, const N: usize>(
    input: R,
    output: W,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(u64),
    layout: &Layout,
    compute: impl Fn(LegId, [f64; 3]) -> Computed<N> + Sync,
) -> Result<BatchSummary, BatchError> {
    let compute = &compute;
    std::thread::scope(|scope| {
        let (recycle, recycled) = sync_channel::<Chunk<N>>(CHANNEL_CHUNKS * SOLVERS);
        let mut to_solvers = Vec::with_capacity(SOLVERS);
        let mut solved = Vec::with_capacity(SOLVERS);
        for _ in 0..SOLVERS {
            let (tx, rx) = sync_channel::<Message<N>>(CHANNEL_CHUNKS);
            let (done_tx, done_rx) = sync_channel::<Message<N>>(CHANNEL_CHUNKS);
            let format = opts.format;
            scope.spawn(move || {
                let mut formatter = Formatter::new(format);
                for mut message in rx {
                    if let Ok(chunk) = message.as_mut() {
                        solve_chunk(chunk, compute);
                        formatter.chunk(chunk, layout);
                    }
                    if done_tx.send(message).is_err() {
                        return;
                    }
                }
            });
            to_solvers.push(tx);
            solved.push(done_rx);
        }
        scope.spawn(move || read_chunks(input, layout, to_solvers, recycled));
        collect(solved, output, opts, progress, layout, recycle)
    })
}

/// The calling thread's stage of [`stream`]: solved chunks in input order
/// (from solver k mod [`SOLVERS`]) until the reader is done.
fn collect<W: Write, const N: usize>(
    solved: Vec<Receiver<Message<N>>>,
    output: W,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(u64),
    layout: &Layout,
    recycle: SyncSender<Chunk<N>>,
) -> Result<BatchSummary, BatchError> {
    let mut fails = Failures {
        summary: BatchSummary::default(),
        strict: opts.strict,
    };
    let mut output = output;
    let mut any = false;
    for k in 0.. {
        // A hung-up solver: the reader sent everything it had.
        let Ok(message) = solved[k % SOLVERS].recv() else {
            break;
        };
        let chunk = message?;
        count_chunk(&chunk, &mut fails)?;
        progress(chunk.end_byte);
        // The header is written once the input's header is known good (a
        // chunk came).
        if !any && opts.format == BatchFormat::Csv {
            let header = layout.header_out.join(",") + "\n";
            output
                .write_all(header.as_bytes())
                .map_err(BatchError::Write)?;
        }
        any = true;
        output.write_all(&chunk.text).map_err(BatchError::Write)?;
        // Hand the chunk back for reuse; if the reader is gone or has
        // enough spare chunks, drop it.
        let _ = recycle.try_send(chunk);
    }
    if !any {
        // The reader ended without sending anything (it reports every
        // error it meets, so this is an input without even a header).
        return Err(BatchError::Csv {
            line: 1,
            message: "the input is empty: a header line is needed".to_string(),
        });
    }
    output.flush().map_err(BatchError::Write)?;
    Ok(fails.summary)
}

/// Streams IK over `input` (CSV `leg,x,y,z`) into `output`.
///
/// `progress` is called now and then with the number of input bytes read.
/// In strict mode the first malformed or unreachable row ends the run with
/// [`BatchError::Row`]; otherwise it is marked in the status column and
/// counted in the summary.
pub fn solve_stream<R: Read + Send, W: Write + Send>(
    robot: &Robot,
    input: R,
    output: W,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<BatchSummary, BatchError> {
    let knee = opts.knee.unwrap_or(robot.default_knee);
    let (frame, unit) = (opts.frame, opts.unit);
    let layout = Layout {
        header_in: IK_HEADER,
        input_names: ["x", "y", "z"],
        header_out: &IK_OUT_HEADER,
    };
    stream(
        input,
        output,
        opts,
        progress,
        &layout,
        |leg_id, p| match solve_target(robot, leg_id, p, frame, knee) {
            Ok(sol) => (
                Outcome {
                    values: sol.q_rad.map(|a| Some(unit.from_rad(a))),
                    status: "ok",
                },
                None,
            ),
            Err(e) => (
                Outcome {
                    values: [None; 3],
                    status: e.code(),
                },
                Some(Failure::Ik(e)),
            ),
        },
    )
}

/// One IK target as `spider-ik solve` answers it, alone or in a batch:
/// `p` in `frame` (leg or body), every coordinate finite, solved for
/// `knee`.
pub fn solve_target(
    robot: &Robot,
    leg_id: LegId,
    p: [f64; 3],
    frame: FootFrame,
    knee: Knee,
) -> Result<IkSolution, IkError> {
    let leg = robot.leg(leg_id);
    if let Some(i) = p.iter().position(|v| !v.is_finite()) {
        return Err(IkError::NonFinite {
            leg: leg_id,
            axis: ['x', 'y', 'z'][i],
            value: p[i],
        });
    }
    // Before any frame change, which could overflow.
    if let Some(i) = p.iter().position(|v| v.abs() > super::MAX_TARGET_MM) {
        return Err(IkError::OutOfRange {
            leg: leg_id,
            axis: ['x', 'y', 'z'][i],
            value: p[i],
        });
    }
    let target = Point3::new(p[0], p[1], p[2]);
    let target_leg = match frame {
        FootFrame::Leg => target,
        FootFrame::Body => leg.leg_from_body_point(&target),
    };
    solve_leg(leg, &target_leg, knee)
}

/// A joint angle given for FK is not a finite number.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{leg}: q{joint} = {value} is not a finite number")]
pub struct FkNonFinite {
    /// The leg.
    pub leg: LegId,
    /// Joint 1..=3.
    pub joint: usize,
    /// The value given.
    pub value: f64,
}

/// The answer to one FK query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkAnswer {
    /// The joint angles (rad).
    pub q_rad: JointAngles,
    /// The foot in the leg frame (mm).
    pub foot_leg: Point3<f64>,
    /// The foot in the body frame (mm).
    pub foot_body: Point3<f64>,
    /// Per joint: outside its limits (the position is still computed).
    pub outside_limits: [bool; 3],
}

impl FkAnswer {
    /// The first joint (1..=3) outside its limits.
    pub fn first_outside(&self) -> Option<usize> {
        self.outside_limits.iter().position(|&o| o).map(|j| j + 1)
    }
}

/// One FK query as `spider-ik fk` answers it, alone or in a batch: angles
/// `q_in` in `unit`, every one finite.
pub fn fk_target(
    robot: &Robot,
    leg_id: LegId,
    q_in: [f64; 3],
    unit: AngleUnit,
) -> Result<FkAnswer, FkNonFinite> {
    let leg = robot.leg(leg_id);
    if let Some(i) = q_in.iter().position(|v| !v.is_finite()) {
        return Err(FkNonFinite {
            leg: leg_id,
            joint: i + 1,
            value: q_in[i],
        });
    }
    let q_rad = q_in.map(|a| unit.to_rad(a));
    let foot_leg = foot_leg(leg, &q_rad);
    Ok(FkAnswer {
        q_rad,
        foot_leg,
        foot_body: leg.body_from_leg_point(&foot_leg),
        outside_limits: [0, 1, 2].map(|j| !leg.limits[j].contains(q_rad[j])),
    })
}

/// Streams FK over `input` (CSV `leg,q1,q2,q3`, angles in `opts.unit`) into
/// `output`. Rows whose angles leave the joint limits still get positions
/// but are marked `limit_L{i}{j}` (the first such joint) and counted as
/// failed.
pub fn fk_stream<R: Read + Send, W: Write + Send>(
    robot: &Robot,
    input: R,
    output: W,
    opts: &BatchOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<BatchSummary, BatchError> {
    let unit = opts.unit;
    let layout = Layout {
        header_in: FK_HEADER,
        input_names: ["q1", "q2", "q3"],
        header_out: &FK_OUT_HEADER,
    };
    stream(input, output, opts, progress, &layout, |leg_id, q_in| {
        let a = match fk_target(robot, leg_id, q_in, unit) {
            Ok(a) => a,
            Err(e) => {
                let out = Outcome {
                    values: [None; 6],
                    status: "non_finite",
                };
                return (out, Some(Failure::FkNonFinite(e)));
            }
        };
        let (l, b) = (a.foot_leg, a.foot_body);
        let values = [l.x, l.y, l.z, b.x, b.y, b.z].map(Some);
        match a.first_outside() {
            None => (
                Outcome {
                    values,
                    status: "ok",
                },
                None,
            ),
            Some(j) => (
                Outcome {
                    values,
                    status: super::ik::limit_code(leg_id, j),
                },
                Some(Failure::FkLimit {
                    leg: leg_id,
                    joint: j,
                    value: q_in[j - 1],
                    unit,
                }),
            ),
        }
    })
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::parse_f64;

    /// The byte parser accepts and rejects what `str::parse::<f64>` does,
    /// to the bit.
    fn agrees(text: &str) {
        let std = text.parse::<f64>().ok().map(f64::to_bits);
        let ours = parse_f64(text.as_bytes()).map(f64::to_bits);
        // Every NaN is a NaN; the bits of one need not be those of another.
        let nan = |b: Option<u64>| b.map(|b| f64::from_bits(b).is_nan());
        if nan(std) == Some(true) {
            assert_eq!(nan(ours), Some(true), "{text:?}");
        } else {
            assert_eq!(ours, std, "{text:?}");
        }
    }

    #[test]
    fn parse_f64_reads_what_str_parse_reads() {
        for text in [
            "1",
            "-1.5",
            "+1.5",
            ".5",
            "5.",
            "1e5",
            "1E-5",
            "1e400",
            "-1e400",
            "1e-400",
            "inf",
            "-inf",
            "+Infinity",
            "INF",
            "nan",
            "NaN",
            "-nan",
            "",
            "-",
            "+",
            ".",
            "e5",
            "1e",
            "1e+",
            "0x10",
            " 1",
            "1 ",
            "1_0",
            "1,5",
            "00012.500",
            "1.7976931348623157e308",
            "4.9e-324",
            "0.1234567890123456789012345",
            "123456789012345678901234567890",
            "--1",
            "infinit",
            "nan(1)",
            "1.2.3",
            "١",
            "\u{a0}1",
        ] {
            agrees(text);
        }
    }

    proptest! {
        #[test]
        fn parse_f64_agrees_on_number_like_text(text in "[-+0-9.eEinfatyINFATY_ ]{0,24}") {
            agrees(&text);
        }

        #[test]
        fn parse_f64_agrees_on_printed_numbers(x in any::<f64>(), digits in 0usize..20) {
            agrees(&format!("{x}"));
            agrees(&format!("{x:e}"));
            agrees(&format!("{x:.digits$}"));
        }
    }
}
