//! The files of `spider-run` (docs/controller.md): the PWM command stream
//! as CSV and the monitoring log as JSON lines (`replay`), the body path as
//! CSV and the events as JSON lines (`sim`). Each is written atomically: it
//! appears under its name only once the run has been written in full.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use spider_table::JOINTS;

use super::sim::SimReport;
use super::{Event, EventSink, Flow, PwmFrame, RunError, ServoOutput, TableId, TableSet};
use crate::io::{AtomicFile, Durability};
use crate::units::tidy;

/// Writes `time_ms,channel,pulse_us`, one line per channel per frame, the
/// channels of a frame in ascending order; time with three decimals
/// (whole microseconds).
pub struct CsvServoStream<W: Write> {
    out: W,
    order: Option<[usize; JOINTS]>,
    what: String,
}

impl<W: Write> CsvServoStream<W> {
    /// Writes the header line into `out` (`what` names it in errors).
    pub fn new(mut out: W, what: &str) -> Result<CsvServoStream<W>, RunError> {
        writeln!(out, "time_ms,channel,pulse_us").map_err(|source| RunError::Write {
            what: what.to_string(),
            source,
        })?;
        Ok(CsvServoStream {
            out,
            order: None,
            what: what.to_string(),
        })
    }

    /// The writer, flushed.
    pub fn finish(self) -> Result<W, RunError> {
        flushed(self.out, &self.what)
    }
}

/// `out`, flushed (`what` names it in the error).
fn flushed<W: Write>(mut out: W, what: &str) -> Result<W, RunError> {
    out.flush().map_err(|source| RunError::Write {
        what: what.to_string(),
        source,
    })?;
    Ok(out)
}

impl<W: Write> ServoOutput for CsvServoStream<W> {
    fn send(&mut self, t_us: u64, frame: &PwmFrame<'_>) -> Result<Flow, RunError> {
        // Every loaded table has the same channel map, so the order is
        // computed once.
        let order = *self.order.get_or_insert_with(|| {
            let mut o: [usize; JOINTS] = core::array::from_fn(|j| j);
            o.sort_by_key(|&j| frame.channels[j]);
            o
        });
        let (whole, frac) = (t_us / 1000, t_us % 1000);
        for j in order {
            writeln!(
                self.out,
                "{whole}.{frac:03},{},{}",
                frame.channels[j], frame.pulses_us[j]
            )
            .map_err(|source| RunError::Write {
                what: self.what.clone(),
                source,
            })?;
        }
        Ok(Flow::Continue)
    }
}

/// Writes each event as one line of JSON.
pub struct JsonLinesLog<W: Write> {
    out: W,
    what: String,
}

impl<W: Write> JsonLinesLog<W> {
    /// A log into `out` (`what` names it in errors).
    pub fn new(out: W, what: &str) -> JsonLinesLog<W> {
        JsonLinesLog {
            out,
            what: what.to_string(),
        }
    }

    /// The writer, flushed.
    pub fn finish(self) -> Result<W, RunError> {
        flushed(self.out, &self.what)
    }
}

impl<W: Write> EventSink for JsonLinesLog<W> {
    fn record(&mut self, event: &Event) -> Result<(), RunError> {
        let write = |out: &mut W| -> std::io::Result<()> {
            serde_json::to_writer(&mut *out, event)?;
            out.write_all(b"\n")
        };
        write(&mut self.out).map_err(|source| RunError::Write {
            what: self.what.clone(),
            source,
        })
    }
}

/// An output file of a run, written beside its name and renamed into place
/// by [`RunFile::commit`] (not fsync'ed: runs are easy to make again).
pub struct RunFile {
    out: BufWriter<AtomicFile>,
    name: String,
}

impl RunFile {
    /// Starts `path` (a temporary file beside it).
    pub fn create(path: &Path) -> Result<RunFile, RunError> {
        let name = path.display().to_string();
        let file = AtomicFile::create(path).map_err(|source| RunError::Write {
            what: name.clone(),
            source,
        })?;
        Ok(RunFile {
            out: BufWriter::with_capacity(1 << 16, file),
            name,
        })
    }

    /// The file's name, for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Flushes the file and renames it into place.
    pub fn commit(self) -> Result<(), RunError> {
        let what = self.name;
        let write = |source| RunError::Write {
            what: what.clone(),
            source,
        };
        let file = self.out.into_inner().map_err(|e| write(e.into_error()))?;
        file.commit(Durability::Unsynced).map_err(write)
    }
}

impl Write for RunFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.out.write_all(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// The two files of `spider-run replay` in `dir`: `pwm.csv` and
/// `monitor.jsonl`.
pub struct ReplayFiles {
    /// The PWM command stream.
    pub pwm: CsvServoStream<RunFile>,
    /// The monitoring log.
    pub log: JsonLinesLog<RunFile>,
}

impl ReplayFiles {
    /// Starts both files in `dir` (which must exist).
    pub fn create(dir: &Path) -> Result<ReplayFiles, RunError> {
        let pwm = RunFile::create(&dir.join("pwm.csv"))?;
        let pwm_name = pwm.name().to_string();
        let log = RunFile::create(&dir.join("monitor.jsonl"))?;
        let log_name = log.name().to_string();
        Ok(ReplayFiles {
            pwm: CsvServoStream::new(pwm, &pwm_name)?,
            log: JsonLinesLog::new(log, &log_name),
        })
    }

    /// Flushes both and renames them into place; returns their paths.
    pub fn commit(self) -> Result<[PathBuf; 2], RunError> {
        let pwm = self.pwm.finish()?;
        let log = self.log.finish()?;
        let paths = [PathBuf::from(pwm.name()), PathBuf::from(log.name())];
        pwm.commit()?;
        log.commit()?;
        Ok(paths)
    }
}

/// The name of the table `id` in the set (`?` when it is not loaded).
fn table_name(tables: &TableSet, id: TableId) -> &str {
    let t = match id {
        TableId::Gait(g) => tables.gait(g),
        TableId::Transition(a, b) => tables.transition(a, b),
    };
    t.map_or("?", |t| t.name.as_str())
}

/// Writes the body path of a simulation as CSV:
/// `time_ms,x_mm,y_mm,heading_deg,table,frame,SENSORS,clearance_mm`, one
/// line per frame, where SENSORS is `sensor_cm` for a robot with one
/// ranger and `sensor_NAME_cm` for each of several (empty without an
/// echo); clearance is −1 without obstacles.
pub fn write_path_csv<W: Write>(
    out: &mut W,
    report: &SimReport,
    tables: &TableSet,
) -> std::io::Result<()> {
    let sensors: Vec<String> = match report.sensor_names.as_slice() {
        [_] => vec!["sensor_cm".to_string()],
        names => names.iter().map(|n| format!("sensor_{n}_cm")).collect(),
    };
    writeln!(
        out,
        "time_ms,x_mm,y_mm,heading_deg,table,frame,{},clearance_mm",
        sensors.join(",")
    )?;
    for p in &report.path {
        let sensors: Vec<String> = p
            .sensors_cm
            .iter()
            .map(|d| d.map(|d| format!("{d:.2}")).unwrap_or_default())
            .collect();
        writeln!(
            out,
            "{}.{:03},{:.3},{:.3},{:.3},{},{},{},{:.3}",
            p.t_us / 1000,
            p.t_us % 1000,
            tidy(p.body_mm.x, 3),
            tidy(p.body_mm.y, 3),
            tidy(crate::units::rad_to_deg(p.heading_rad), 3),
            table_name(tables, p.table),
            p.frame,
            sensors.join(","),
            if p.clearance_mm.is_finite() {
                p.clearance_mm
            } else {
                -1.0
            }
        )?;
    }
    Ok(())
}

/// Writes `path.csv` and `events.jsonl` of a simulation into `dir` (which
/// must exist); returns their paths.
pub fn write_sim_files(
    dir: &Path,
    report: &SimReport,
    tables: &TableSet,
) -> Result<[PathBuf; 2], RunError> {
    let path_csv = dir.join("path.csv");
    let events = dir.join("events.jsonl");
    let mut path_file = RunFile::create(&path_csv)?;
    write_path_csv(&mut path_file, report, tables).map_err(|source| RunError::Write {
        what: path_file.name().to_string(),
        source,
    })?;
    let mut log = JsonLinesLog::new(RunFile::create(&events)?, &events.display().to_string());
    for e in &report.events {
        log.record(e)?;
    }
    path_file.commit()?;
    log.finish()?.commit()?;
    Ok([path_csv, events])
}
