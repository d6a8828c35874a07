//! A recorded sensor trace (CSV) as a [`SensorSource`].
//!
//! Columns, in any order, with a header line:
//! `time_ms,distance_cm,smoke,temperature_c` (docs/controller.md), or,
//! for a robot with several rangers, one distance column per sensor named
//! after it: `time_ms,distance_left_cm,distance_right_cm,smoke,temperature_c`.
//! A one-sensor trace (`distance_cm`) stays valid with any robot: its
//! sensor looks straight ahead.
//!
//! - `time_ms`: time of the sample (ms, 0 to 86 400 000, one day;
//!   decimals allowed); never
//!   decreasing (time going backwards is an error; equal times: the later
//!   line wins);
//! - `distance_cm` or `distance_NAME_cm`: ultrasonic distance (cm, ≥ 0);
//!   empty, `none` or `inf` for no echo;
//! - `smoke`: `0` or `1` (also `false`/`true`), the GH-312's digital output;
//! - `temperature_c`: °C.
//!
//! A sample holds until the next one. Before the first sample the first
//! sample holds. The whole file is read and checked before a run starts, so
//! a bad line never leaves half a run behind.

use std::io::Read;
use std::path::Path;

use super::{Ranges, Reading, RunError, SensorSource};
use crate::io::columns::{LineError, NamedCsv};
use crate::robot::{SensorSide, Ultrasonic};

/// A bad trace file (unreadable, or a bad line with its number).
pub type TraceError = crate::io::CsvFileError;

/// The latest sample time (ms): one day, as the simulator's longest run.
pub const MAX_TIME_MS: f64 = 86_400_000.0;
/// The farthest distance a sample may report (cm).
pub const MAX_DISTANCE_CM: f64 = 100_000.0;

/// The columns of a one-sensor trace.
pub const COLUMNS: [&str; 4] = ["time_ms", "distance_cm", "smoke", "temperature_c"];

/// The columns of a trace of `sensors` (the one-sensor form for none or
/// one), and the side each distance column looks to.
pub fn columns(sensors: &[Ultrasonic]) -> (Vec<String>, Vec<SensorSide>) {
    if sensors.len() <= 1 {
        return (
            COLUMNS.iter().map(|c| c.to_string()).collect(),
            vec![SensorSide::Ahead],
        );
    }
    let mut names = vec!["time_ms".to_string()];
    names.extend(sensors.iter().map(|s| format!("distance_{}_cm", s.name)));
    names.extend(["smoke".to_string(), "temperature_c".to_string()]);
    (names, sensors.iter().map(Ultrasonic::side).collect())
}

/// A validated trace in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Sample times (µs), non-decreasing.
    pub times_us: Vec<u64>,
    /// The samples.
    pub readings: Vec<Reading>,
    cursor: usize,
}

impl Trace {
    /// Reads a trace file of a robot with `sensors` (the robot file's
    /// rangers).
    pub fn load(path: &Path, sensors: &[Ultrasonic]) -> Result<Trace, TraceError> {
        Trace::from_reader(TraceError::open(path, "sensor trace")?, path, sensors)
    }

    /// Reads a trace from `input`; `path` names it in errors.
    pub fn from_reader(
        mut input: impl Read,
        path: &Path,
        sensors: &[Ultrasonic],
    ) -> Result<Trace, TraceError> {
        let err = |line: u64, message: String| TraceError::at(path, (line, message));
        let to_err = |e: LineError| TraceError::at(path, e);
        let mut text = String::new();
        input
            .read_to_string(&mut text)
            .map_err(|e| err(1, format!("cannot read the trace: {e}")))?;
        // A one-sensor trace names its distance column `distance_cm`;
        // otherwise the columns are those of the robot's sensors.
        let one_sensor = text
            .lines()
            .next()
            .is_some_and(|h| h.split(',').any(|c| c.trim() == "distance_cm"));
        let (names, sides) = columns(if one_sensor { &[] } else { sensors });
        let n = sides.len();
        let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let what = if n > 1 {
            format!("a trace of the robot's {n} sensors (or a one-sensor trace with distance_cm)")
        } else {
            "a trace".to_string()
        };
        let mut csv = NamedCsv::new(text.as_bytes(), &name_refs, &what).map_err(to_err)?;
        let mut times_us: Vec<u64> = Vec::new();
        let mut readings = Vec::new();
        while let Some(row) = csv.next_row().map_err(to_err)? {
            let line = row.line;
            let field = |k: usize| row.text(k);
            let number = |k: usize| row.number(k).map_err(to_err);
            let t_ms = number(0)?;
            if !(0.0..=MAX_TIME_MS).contains(&t_ms) {
                return Err(err(
                    line,
                    format!(
                        "time_ms must be between 0 and {MAX_TIME_MS} (one day, the longest replay), got {t_ms}"
                    ),
                ));
            }
            let t_us = (t_ms * 1000.0).round() as u64;
            if let Some(&last) = times_us.last() {
                if t_us < last {
                    return Err(err(
                        line,
                        format!(
                            "time goes backwards: {t_ms} ms after {} ms on the line before",
                            last as f64 / 1000.0
                        ),
                    ));
                }
            }
            let mut distances: Vec<(SensorSide, Option<f64>)> = Vec::with_capacity(n);
            for (k, &side) in sides.iter().enumerate() {
                let col = &names[k + 1];
                let d = match field(k + 1).to_ascii_lowercase().as_str() {
                    "" | "none" | "inf" => None,
                    _ => {
                        let d = number(k + 1)?;
                        if d < 0.0 {
                            return Err(err(line, format!("{col} must be >= 0, got {d}")));
                        }
                        if d > MAX_DISTANCE_CM {
                            return Err(err(
                                line,
                                format!(
                                    "{col} must be at most {MAX_DISTANCE_CM} (1 km; empty for no echo), got {d}"
                                ),
                            ));
                        }
                        Some(d)
                    }
                };
                distances.push((side, d));
            }
            let smoke = match field(n + 1).to_ascii_lowercase().as_str() {
                "0" | "false" => false,
                "1" | "true" => true,
                other => {
                    return Err(err(
                        line,
                        format!(
                            "smoke must be 0 or 1 (the sensor's digital output), got '{other}'"
                        ),
                    ));
                }
            };
            let temperature_c = number(n + 2)?;
            if !(-273.15..=1000.0).contains(&temperature_c) {
                return Err(err(
                    line,
                    format!("temperature_c must lie within [-273.15, 1000], got {temperature_c}"),
                ));
            }
            times_us.push(t_us);
            readings.push(Reading {
                ranges: Ranges::new(&distances),
                smoke,
                temperature_c,
            });
        }
        if readings.is_empty() {
            return Err(err(1, "the trace has no samples".to_string()));
        }
        Ok(Trace {
            times_us,
            readings,
            cursor: 0,
        })
    }

    /// Time of the last sample (µs): where a replay ends.
    pub fn end_us(&self) -> u64 {
        self.times_us.last().copied().unwrap_or(0)
    }
}

impl SensorSource for Trace {
    fn read(&mut self, t_us: u64) -> Result<Reading, RunError> {
        while self.cursor + 1 < self.times_us.len() && self.times_us[self.cursor + 1] <= t_us {
            self.cursor += 1;
        }
        Ok(self.readings[self.cursor])
    }

    fn next_change_after(&self, t_us: u64) -> Option<u64> {
        let start = self.times_us.partition_point(|&x| x <= t_us);
        self.times_us.get(start).copied()
    }
}
