//! CSV: one row per frame, `frame,time_ms,phase,leg,L11,…,L43`, in the
//! chosen units; readable by LabVIEW's Read Delimited Spreadsheet and by
//! spreadsheets. `leg` is the swinging leg's number, 0 when none swings.
//! The numeric form has no header row and the phase as its code.

use super::{EncodedTable, ExportError, Exporter, Format};
use crate::robot::LegId;
use spider_table::ValueUnit;

/// Writes the CSV table with the given delimiter (`b','` or `b'\t'`).
pub struct CsvExporter {
    /// Field delimiter.
    pub delimiter: u8,
    /// The numeric form (`--csv-form numeric`): no header row, the phase
    /// as its code (1 sway, 2 lift, 3 carry, 4 place, 5 push), so that
    /// LabVIEW's Read Delimited Spreadsheet reads a 2-D numeric array.
    pub numeric: bool,
}

/// An encoded value as exact decimal text: µs as integers, hundredths of a
/// degree with two decimals, 1e-4 rad with four.
pub fn value_text(units: ValueUnit, value: i32) -> String {
    let (digits, div) = match units {
        ValueUnit::PwmMicroseconds => return value.to_string(),
        ValueUnit::CentiDegrees => (2, 100),
        ValueUnit::TenThousandthRadians => (4, 10_000),
    };
    let sign = if value < 0 { "-" } else { "" };
    let a = value.unsigned_abs();
    format!("{sign}{}.{:0digits$}", a / div, a % div, digits = digits)
}

impl Exporter for CsvExporter {
    fn format(&self) -> Format {
        Format::Csv
    }

    fn serialize(&self, t: &EncodedTable<'_>) -> Result<Vec<u8>, ExportError> {
        let mut w = csv::WriterBuilder::new()
            .delimiter(self.delimiter)
            .from_writer(Vec::new());
        let mut header = vec![
            "frame".to_string(),
            "time_ms".into(),
            "phase".into(),
            "leg".into(),
        ];
        header.extend(
            LegId::ALL
                .iter()
                .flat_map(|l| (1..=3).map(move |j| l.joint_name(j))),
        );
        let io = |e: csv::Error| ExportError::Serialise {
            gait: t.table.gait_name.clone(),
            message: e.to_string(),
        };
        if !self.numeric {
            w.write_record(&header).map_err(io)?;
        }
        for (f, values) in t.table.frames.iter().zip(&t.values) {
            let mut row = vec![
                f.index.to_string(),
                format!("{:.3}", f.time_ms),
                if self.numeric {
                    f.phase.code().to_string()
                } else {
                    f.phase.name().to_string()
                },
                f.swing_leg.map(|l| l.number()).unwrap_or(0).to_string(),
            ];
            row.extend(values.iter().map(|&v| value_text(t.units, v)));
            w.write_record(&row).map_err(io)?;
        }
        w.into_inner().map_err(|e| io(e.into_error().into()))
    }

    fn payload_bytes(&self, t: &EncodedTable<'_>) -> usize {
        self.serialize(t).map(|b| b.len()).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_exact_decimals() {
        assert_eq!(value_text(ValueUnit::PwmMicroseconds, 1623), "1623");
        assert_eq!(value_text(ValueUnit::CentiDegrees, 1234), "12.34");
        assert_eq!(value_text(ValueUnit::CentiDegrees, -5), "-0.05");
        assert_eq!(value_text(ValueUnit::CentiDegrees, 0), "0.00");
        assert_eq!(
            value_text(ValueUnit::TenThousandthRadians, -31416),
            "-3.1416"
        );
        assert_eq!(value_text(ValueUnit::TenThousandthRadians, 7), "0.0007");
    }
}
