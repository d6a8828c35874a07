//! The JSON gait table (as `spider-gait generate --format json` prints it)
//! with the servo pulses `pwm_us` added to every frame.

use super::{EncodedTable, ExportError, Exporter, Format};

/// Writes the JSON table.
pub struct JsonExporter;

impl Exporter for JsonExporter {
    fn format(&self) -> Format {
        Format::Json
    }

    fn serialize(&self, t: &EncodedTable<'_>) -> Result<Vec<u8>, ExportError> {
        let mut doc = t.table.document();
        for (frame, pwm) in doc.frames.iter_mut().zip(&t.pwm_us) {
            frame.pwm_us = Some(std::array::from_fn(|leg| {
                std::array::from_fn(|j| pwm[leg * 3 + j])
            }));
        }
        let mut bytes = serde_json::to_vec_pretty(&doc).unwrap_or_default();
        bytes.push(b'\n');
        Ok(bytes)
    }

    fn payload_bytes(&self, t: &EncodedTable<'_>) -> usize {
        self.serialize(t).map(|b| b.len()).unwrap_or(0)
    }
}
