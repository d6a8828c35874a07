//! File-backed outputs: the PWM command stream as CSV and the monitoring
//! log as JSON lines (docs/controller.md).

use std::io::Write;

use super::{Event, EventSink, Flow, PwmFrame, RunError, ServoOutput};
use crate::table::binary::JOINTS;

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
