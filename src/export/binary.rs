//! The checksummed binary table (layout in docs/table-format.md and
//! [`crate::table::binary`]).

use super::{EncodedTable, ExportError, Exporter, Format, frame_period_us};
use crate::table::binary::{EncodeHeader, FRAME_RECORD_SIZE, JOINTS, encode};

/// Writes the binary table.
pub struct BinaryExporter;

impl Exporter for BinaryExporter {
    fn format(&self) -> Format {
        Format::Binary
    }

    fn serialize(&self, t: &EncodedTable<'_>) -> Result<Vec<u8>, ExportError> {
        encode(
            &EncodeHeader {
                gait_id: t.gait_id,
                name: &t.table.gait_name,
                units: t.units,
                frame_period_us: frame_period_us(t.table),
                stride_um: (t.table.stride_mm * 1000.0).round() as u32,
                channels: t.channels,
            },
            &t.values,
            Some(&t.records),
        )
        .map_err(|source| ExportError::Encode {
            gait: t.table.gait_name.clone(),
            source,
        })
    }

    fn payload_bytes(&self, t: &EncodedTable<'_>) -> usize {
        t.values.len() * (JOINTS * 2 + FRAME_RECORD_SIZE)
    }
}
