//! Board profiles: where a controller keeps its tables and how much room
//! they have there, and whether an exported set fits (docs/boards.md).
//!
//! A profile gives the memory the tables live in (the flash left to a
//! sketch on a microcontroller, the RAM of an sbRIO that loads files), a
//! reserve for the rest of the firmware, and which formats a firmware on
//! that board reads. The tables may use `capacity_bytes − reserve_bytes`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::Format;
use crate::io::FileError;

/// Where a board keeps its tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TableMemory {
    /// Compiled into the program in flash (C headers, embedded binaries).
    Flash,
    /// Loaded from files into RAM.
    Ram,
}

/// A board profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Board {
    /// Short name (`uno`).
    pub name: String,
    /// What it is, and where the figures come from.
    pub description: String,
    /// Where the tables live.
    pub table_memory: TableMemory,
    /// Bytes of that memory a program may use (a sketch's flash: the chip's
    /// flash less its bootloader; or RAM).
    pub capacity_bytes: u64,
    /// SRAM of the board (bytes), for the report.
    pub sram_bytes: u64,
    /// Bytes of `capacity_bytes` kept for the rest of the firmware.
    pub reserve_bytes: u64,
    /// Formats a firmware on this board reads (`c`, `keys-h`, `bin`,
    /// `keys-bin`, `csv`, `json`).
    pub formats: Vec<String>,
}

const MCU_FORMATS: [&str; 4] = ["c", "keys-h", "bin", "keys-bin"];

impl Board {
    /// Bytes the tables may use.
    pub fn table_bytes(&self) -> u64 {
        self.capacity_bytes.saturating_sub(self.reserve_bytes)
    }

    /// True when a firmware on this board reads `format`.
    pub fn reads(&self, format: Format) -> bool {
        self.formats.iter().any(|f| f == format.name())
    }

    /// The shipped profiles.
    pub fn profiles() -> Vec<Board> {
        let mcu = |name: &str, description: &str, capacity, sram, reserve| Board {
            name: name.into(),
            description: description.into(),
            table_memory: TableMemory::Flash,
            capacity_bytes: capacity,
            sram_bytes: sram,
            reserve_bytes: reserve,
            formats: MCU_FORMATS.iter().map(|s| s.to_string()).collect(),
        };
        vec![
            mcu(
                "uno",
                "Arduino Uno (ATmega328P): 32768 bytes of flash less the 512-byte Optiboot bootloader (boards.txt upload.maximum_size 32256), 2048 bytes of SRAM",
                32_256,
                2_048,
                16_384,
            ),
            mcu(
                "nano",
                "Arduino Nano (ATmega328P): 32768 bytes of flash less the 2048-byte bootloader (boards.txt upload.maximum_size 30720), 2048 bytes of SRAM",
                30_720,
                2_048,
                16_384,
            ),
            mcu(
                "mega2560",
                "Arduino Mega 2560 (ATmega2560): 262144 bytes of flash less the 8192-byte bootloader (boards.txt upload.maximum_size 253952), 8192 bytes of SRAM",
                253_952,
                8_192,
                65_536,
            ),
            mcu(
                "esp32",
                "ESP32 (ESP32-WROOM-32, 4 MB flash): the 1310720-byte app partition of the default partition table, 327680 bytes of data RAM",
                1_310_720,
                327_680,
                1_048_576,
            ),
            mcu(
                "rp2040",
                "Raspberry Pi Pico (RP2040): 2097152 bytes of QSPI flash, 270336 bytes of SRAM",
                2_097_152,
                270_336,
                1_048_576,
            ),
            Board {
                name: "sbrio".into(),
                description: "NI sbRIO-9637: 512 MB of DDR3 RAM, tables read from files (LabVIEW) into RAM; 512 MB of nonvolatile storage".into(),
                table_memory: TableMemory::Ram,
                capacity_bytes: 512 * 1024 * 1024,
                sram_bytes: 512 * 1024 * 1024,
                reserve_bytes: 256 * 1024 * 1024,
                formats: ["csv", "json", "bin", "keys-bin"]
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
            },
        ]
    }

    /// The shipped profile `name`, or the board file at `name` (a path, or
    /// a name ending in `.yaml`).
    pub fn find(name: &str) -> Result<Board, BoardError> {
        if let Some(b) = Board::profiles().into_iter().find(|b| b.name == name) {
            return Ok(b);
        }
        if name.ends_with(".yaml") || name.ends_with(".yml") || name.contains('/') {
            return Board::load(Path::new(name)).map_err(BoardError::File);
        }
        Err(BoardError::Unknown {
            name: name.to_string(),
            known: Board::profiles()
                .iter()
                .map(|b| b.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// Loads and checks a board file.
    pub fn load(path: &Path) -> Result<Board, FileError> {
        let text = crate::io::yaml::read(path, "board file")?;
        let board: Board = crate::io::yaml::parse(&text, path)?;
        // The line of a field, for the message (1:1 if it is not found).
        let at = |key: &str| -> (u64, u64) {
            text.lines()
                .position(|l| l.trim_start().starts_with(&format!("{key}:")))
                .map_or((1, 1), |i| (i as u64 + 1, 1))
        };
        let bad = |key: &str, message: String| FileError::invalid(path, at(key), message);
        if board.name.is_empty() {
            return Err(bad("name", "name must not be empty".into()));
        }
        if board.capacity_bytes == 0 {
            return Err(bad(
                "capacity_bytes",
                "capacity_bytes must be above 0".into(),
            ));
        }
        if board.reserve_bytes >= board.capacity_bytes {
            return Err(bad(
                "reserve_bytes",
                format!(
                    "reserve_bytes ({}) must be less than capacity_bytes ({})",
                    board.reserve_bytes, board.capacity_bytes
                ),
            ));
        }
        for f in &board.formats {
            if !Format::EVERY.iter().any(|x| x.name() == f) {
                return Err(bad(
                    "formats",
                    format!(
                        "unknown format '{f}' in formats (expected csv, json, c, bin, keys-h or keys-bin)"
                    ),
                ));
            }
        }
        if board.formats.is_empty() {
            return Err(bad(
                "formats",
                "formats must name at least one format".into(),
            ));
        }
        Ok(board)
    }
}

/// Why a board cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum BoardError {
    /// Not a shipped profile nor a file.
    #[error("unknown board '{name}' (known: {known}; or give a board file, NAME.yaml)")]
    Unknown {
        /// The name given.
        name: String,
        /// The shipped profiles.
        known: String,
    },
    /// The board file is wrong.
    #[error(transparent)]
    File(FileError),
}

/// One table's bytes on the board, per format.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TableFit {
    /// Table name (`forward`, `forward-to-left`).
    pub name: String,
    /// Bytes per format name.
    pub bytes: Vec<(String, u64)>,
}

/// Whether one format of a set fits the board.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FormatFit {
    /// Format name.
    pub format: String,
    /// Bytes of every table together.
    pub bytes: u64,
    /// True when `bytes` ≤ the board's table bytes.
    pub fits: bool,
}

/// The fit of an exported set on a board.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoardFit {
    /// The board's name.
    pub board: String,
    /// Where the tables live.
    pub table_memory: TableMemory,
    /// Bytes of that memory.
    pub capacity_bytes: u64,
    /// Kept for the firmware.
    pub reserve_bytes: u64,
    /// Left for the tables.
    pub table_bytes: u64,
    /// Per exported format the board reads.
    pub formats: Vec<FormatFit>,
    /// Per table.
    pub tables: Vec<TableFit>,
}

/// The bytes a table needs on a board in `format`, given the file bytes
/// and the payload bytes of the export: the C headers' arrays (values or
/// keys, and the 12-byte channel map) sit in flash; binary tables and the
/// files of a RAM board take their whole size.
pub fn bytes_on_board(format: Format, file_bytes: usize, payload_bytes: usize) -> u64 {
    match format {
        Format::CHeader | Format::KeysHeader => payload_bytes as u64 + 12,
        _ => file_bytes as u64,
    }
}

impl BoardFit {
    /// True when the board reads at least one exported format and every
    /// one it reads fits.
    pub fn fits(&self) -> bool {
        !self.formats.is_empty() && self.formats.iter().all(|f| f.fits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A board file in a directory of its own, removed when dropped.
    struct TempBoard(std::path::PathBuf);

    impl TempBoard {
        fn new(tag: &str, text: &str) -> TempBoard {
            let dir =
                std::env::temp_dir().join(format!("spider-board-{}-{tag}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(dir.join("board.yaml"), text).unwrap();
            TempBoard(dir)
        }

        fn path(&self) -> std::path::PathBuf {
            self.0.join("board.yaml")
        }
    }

    impl Drop for TempBoard {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    const GOOD: &str = "name: test\n\
        description: a test board\n\
        table_memory: flash\n\
        capacity_bytes: 1000\n\
        sram_bytes: 100\n\
        reserve_bytes: 400\n\
        formats: [c, keys-bin]\n";

    #[test]
    fn a_board_reads_its_formats_and_leaves_its_tables_what_the_reserve_does_not_take() {
        let uno = Board::find("uno").unwrap();
        assert_eq!(uno.table_bytes(), 32_256 - 16_384);
        let sbrio = Board::find("sbrio").unwrap();
        for f in Format::EVERY {
            let mcu = matches!(f.name(), "c" | "keys-h" | "bin" | "keys-bin");
            let files = matches!(f.name(), "csv" | "json" | "bin" | "keys-bin");
            assert_eq!(uno.reads(f), mcu, "{}", f.name());
            assert_eq!(sbrio.reads(f), files, "{}", f.name());
        }
        let over = Board {
            reserve_bytes: uno.capacity_bytes + 1,
            ..uno
        };
        assert_eq!(over.table_bytes(), 0);
        let names: Vec<String> = Board::profiles().into_iter().map(|b| b.name).collect();
        assert_eq!(
            names,
            ["uno", "nano", "mega2560", "esp32", "rp2040", "sbrio"]
        );
    }

    #[test]
    fn a_board_is_a_profile_name_or_a_file() {
        let file = TempBoard::new("find", GOOD);
        let b = Board::find(file.path().to_str().unwrap()).unwrap();
        assert_eq!(
            (b.name.as_str(), b.table_bytes(), b.table_memory),
            ("test", 600, TableMemory::Flash)
        );
        assert!(b.reads(Format::CHeader) && !b.reads(Format::Json));
        match Board::find("uno2") {
            Err(BoardError::Unknown { name, known }) => {
                assert_eq!(name, "uno2");
                assert_eq!(known, "uno, nano, mega2560, esp32, rp2040, sbrio");
            }
            other => panic!("{other:?}"),
        }
        // A name that looks like a file is read as one.
        for name in ["missing.yaml", "missing.yml", "no/such/board"] {
            assert!(
                matches!(
                    Board::find(name),
                    Err(BoardError::File(FileError::Read { .. }))
                ),
                "{name}"
            );
        }
    }

    #[test]
    fn a_bad_board_file_is_refused_at_the_line_of_its_field() {
        let cases = [
            ("name: ''", 1, "name must not be empty"),
            ("capacity_bytes: 0", 4, "capacity_bytes must be above 0"),
            (
                "reserve_bytes: 1000",
                6,
                "reserve_bytes (1000) must be less than capacity_bytes (1000)",
            ),
            (
                "formats: [c, svg]",
                7,
                "unknown format 'svg' in formats (expected csv, json, c, bin, keys-h or keys-bin)",
            ),
            ("formats: []", 7, "formats must name at least one format"),
        ];
        for (i, (line_text, line, message)) in cases.iter().enumerate() {
            let key = line_text.split(':').next().unwrap();
            let text: String = GOOD
                .lines()
                .map(|l| {
                    if l.starts_with(&format!("{key}:")) {
                        *line_text
                    } else {
                        l
                    }
                })
                .map(|l| format!("{l}\n"))
                .collect();
            let file = TempBoard::new(&format!("bad{i}"), &text);
            let path = file.path();
            match Board::load(&path) {
                Err(FileError::Invalid {
                    path: p,
                    line: l,
                    column: 1,
                    message: m,
                }) => {
                    assert_eq!((p, l, m.as_str()), (path.clone(), *line, *message));
                }
                other => panic!("{line_text}: {other:?}"),
            }
        }
        // A reserve just under the capacity leaves one byte.
        let text = GOOD.replace("reserve_bytes: 400", "reserve_bytes: 999");
        let file = TempBoard::new("edge", &text);
        assert_eq!(Board::load(&file.path()).unwrap().table_bytes(), 1);
    }

    #[test]
    fn a_header_takes_its_arrays_and_channel_map_and_a_file_its_size() {
        for f in Format::EVERY {
            let expected = match f {
                Format::CHeader | Format::KeysHeader => 512 + 12,
                _ => 2000,
            };
            assert_eq!(bytes_on_board(f, 2000, 512), expected, "{}", f.name());
        }
        let fit = |fits: &[bool]| BoardFit {
            board: "test".into(),
            table_memory: TableMemory::Flash,
            capacity_bytes: 1000,
            reserve_bytes: 400,
            table_bytes: 600,
            formats: fits
                .iter()
                .map(|&fits| FormatFit {
                    format: "c".into(),
                    bytes: 1,
                    fits,
                })
                .collect(),
            tables: vec![],
        };
        assert!(!fit(&[]).fits());
        assert!(fit(&[true]).fits() && fit(&[true, true]).fits());
        assert!(!fit(&[true, false]).fits() && !fit(&[false, true]).fits());
    }
}
