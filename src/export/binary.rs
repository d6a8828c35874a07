//! The checksummed binary table (layout in docs/table-format.md and
//! [`spider_table::format`]): the bytes [`super::encode`] made.

use spider_table::{FRAME_RECORD_SIZE, JOINTS};

use super::{EncodedTable, ExportError, Exporter, Format};

/// Writes the binary table.
pub struct BinaryExporter;

impl Exporter for BinaryExporter {
    fn format(&self) -> Format {
        Format::Binary
    }

    fn serialize(&self, t: &EncodedTable<'_>) -> Result<Vec<u8>, ExportError> {
        Ok(t.binary.clone())
    }

    fn payload_bytes(&self, t: &EncodedTable<'_>) -> usize {
        t.values.len() * (JOINTS * 2 + FRAME_RECORD_SIZE)
    }
}
