//! The checksummed binary table (layout in docs/table-format.md and
//! [`spider_table::format`]): the bytes [`super::encode`] made.

use spider_table::{CRC_SIZE, HEADER_SIZE};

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
        t.binary.len() - HEADER_SIZE - CRC_SIZE
    }
}
